/* The context of one stylize job, and the map of the module that runs it.
 *
 * The prefix stz_ ("stylize") marks the module's private parts: the context (stz_ctx) and
 * everything inside src/style/ that works on it; nothing outside src/style/ sees them (the
 * public calls are t2s_stylize and t2s_edit_run, style/stylize.h and style/edit.h).
 *
 * Two levels, calls pointing down only:
 *  - stages (stage_<name>*.c): one per row of stages.def, each exporting its one entry point
 *    stz_stage_<name> (stages.h). A stage reads what the earlier ones left in the context,
 *    writes its own results here and into the checkpoint. A stage never includes another
 *    stage's header nor calls another stage (tests/check_stages.py checks the objects); a
 *    stage made of several files shares their pieces in stage_<name>.h.
 *  - services, which know nothing of the stages: the job (job.h: context lifetime,
 *    checkpoints, the stop request, fault points, outputs, summary.json), views (services/views.h:
 *    object and scene cameras, the scene mesh, prompts by view), the room (services/room.h:
 *    structure baking and the material library), the saved state (services/saved.h: finished
 *    results in the checkpoint), and the training pieces (services/fit.h, services/palette.h, ...).
 * stylize.c runs the stages in the order of stages.def; edit.c (restore, edit, rerun what the
 * edits need) and the stage tests drive them the same way, through their entry points. */
#ifndef T2S_STYLE_STYLIZE_INTERNAL_H
#define T2S_STYLE_STYLIZE_INTERNAL_H

#include "io/image.h"
#include "io/scene.h"
#include "io/scene_edit.h"
#include "render/render.h"
#include "style/job/checkpoint.h"
#include "style/job/job.h"
#include "style/job/report.h"
#include "style/materials/materials.h"
#include "style/stylize.h"

#define STZ_MAX_ROUNDS 8

/* The name of the neutral off-white plaster an element keeps without a stage-1 pick. */
#define STZ_DEFAULT_MATERIAL "plaster (default)"

typedef struct stz_structure_choice {
    int material;        /* index into the material library; -1: the neutral default */
    float score;         /* L_hist (+ w·L_region) (+ 0.2 L_clip) of the pick */
    float region_loss;   /* L_region of the pick: masked L_hist of the group's own pixels against
                            its class's region of the target; NAN when not measured (term off,
                            or no scoring pose sees the group) */
    int band_scored;     /* 1: no scoring pose sees its group, so it was scored against the
                            target's band alone (score: that distance, stage_structure_search.c) */
    char name[96];
    /* the element with its texture baked into vertex colours (for renders), made on first use */
    t2s_mesh baked;
    float *baked_col;    /* baked.nv*3 linear */
    t2s_image texture;   /* the chosen texture (linear), made on first use */
    float tile_m;        /* metres per texture tile */
} stz_structure_choice;

/* A term's loss on the views of its first training steps and on held-out views, before and
 * after training: how much of what it learned holds for views it never saw. */
typedef struct stz_generalisation {
    int done;
    float train_before, train_after, heldout_before, heldout_after;
} stz_generalisation;

/* How an object was written by the textured export (services/texture.h). */
typedef struct stz_texture_stats {
    int done;
    int normal_map;        /* 1: the learned displacement written as a normal map (output.pbr) */
    int mr_map;            /* 1: parts' roughness / metallic as a map; 0: as the factors below */
    float roughness, metallic;
    char materials[200];   /* the parts' materials and where each came from: "fabric (class) x2, ..." */
    int from_file;         /* the file's own UVs were kept */
    uint32_t charts, faces;
    float density_spread;  /* texel density, 95th / 5th percentile over the charts */
    float wasted_share;    /* texture area no chart covers */
    float seconds;
} stz_texture_stats;

typedef struct stz_object {
    /* stage 2: parts, per face of the scene mesh (input face order) */
    uint32_t n_parts;
    uint32_t *part_of_face;       /* nf entries */
    int rounds;
    uint32_t round_counts[STZ_MAX_ROUNDS]; /* segments after each round (index 0: initial) */
    /* stage 3: one linear RGB colour per part */
    float *part_color;            /* n_parts*3 */
    float hist_before, hist_after; /* masked L_hist of the object alone vs the target, stage 3 (-1: not run) */
    stz_generalisation parts_gen, detail_gen;
    /* output: the stylized object's render, share of its chromatic pixels in hues the target lacks
     * (services/hue.h), and its chromatic share of covered pixels; -1 until measured */
    float hue_outside, chromatic;
    /* stage 4: the subdivided, stylized mesh (col set; face_group = part) */
    t2s_mesh detail;
    int detail_done;
    float detail_loss;
    stz_texture_stats tex;        /* output, texture export */
    /* edits (edit.c): the object's mesh as loaded and the placements applied to it since, in
     * order; the textured export lays out and bakes the mesh as loaded and then places the
     * result, so a moved or turned object keeps its exact uvs and texture */
    t2s_mesh rest;                /* nv == 0: never placed */
    t2s_placement *placements;
    uint32_t n_placements;
} stz_object;

typedef struct stz_ctx {
    const t2s_shared *shared;
    const t2s_job *job;
    const t2s_settings *S;
    gpu_ctx *gpu;
    struct t2s_clip_guide *clip;  /* NULL without CLIP */
    t2s_matlib *matlib;           /* opened on first use */
    t2s_scene scene;
    t2s_image target;             /* sRGB */
    float *target_hist;           /* T2S_HIST_SIZE floats: normalised histogram of the target */
    char out[1024];
    t2s_runlog log;
    t2s_ckpt ckpt;                /* the state saved so far (stage results + in-progress state) */
    char ckpt_path[1100];
    uint64_t inputs_hash;
    uint64_t scene_files_hash;    /* the scene file and the mesh files it names, as loaded (provenance) */
    uint64_t clip_model_hash;     /* of the CLIP model the results were made with; 0: none */
    const char *report_note;      /* a line for report.html (an edit says what it changed), or NULL */
    stz_structure_choice *structure; /* n_structure */
    stz_object *objects;          /* n_objects */
    t2s_job_result *result;
    double export_seconds;        /* writing scene.glb (atlases, bakes, encoding) */
    uint64_t scene_bytes;         /* size of scene.glb */
    const uint8_t *only_objects;  /* n_objects flags, or NULL: every object. Where it is set the
                                     detail stage trains only the flagged objects among those
                                     without a result (edit --restyle retrains what it changed) */
    stz_run run;                  /* the job service's bookkeeping (job.h) */
} stz_ctx;

#endif

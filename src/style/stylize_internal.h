/* State shared by the stages of one stylize job (src/style/stage_*.c). Each stage reads what
 * the earlier ones produced, writes its own results here, and can save/restore them through
 * the job checkpoint, so --resume skips finished stages and continues unfinished ones.
 * The prefix stz_ ("stylize") marks what the stages share and nothing outside src/style/ sees:
 * stz_ctx, the job's state, and the stz_*.c services (views, fit, palette, texture, …). */
#ifndef T2S_STYLE_STYLIZE_INTERNAL_H
#define T2S_STYLE_STYLIZE_INTERNAL_H

#include "io/image.h"
#include "io/scene.h"
#include "io/scene_edit.h"
#include "render/render.h"
#include "style/checkpoint.h"
#include "style/job.h"
#include "style/materials.h"
#include "style/report.h"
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

/* How an object was written by the textured export (stz_texture.h). */
typedef struct stz_texture_stats {
    int done;
    int subdivided;        /* 1: exported as the displaced detail mesh (the original topology
                              cannot carry the learned displacement), atlas made on that mesh */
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
     * (stz_hue.h), and its chromatic share of covered pixels; -1 until measured */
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
    uint64_t clip_model_hash;     /* of the CLIP model the results were made with; 0: none */
    const char *report_note;      /* a line for report.html (an edit says what it changed), or NULL */
    stz_structure_choice *structure; /* n_structure */
    stz_object *objects;          /* n_objects */
    t2s_job_result *result;
    double export_seconds;        /* writing scene.glb (atlases, bakes, encoding) */
    uint64_t scene_bytes;         /* size of scene.glb */
    stz_run run;                  /* the job service's bookkeeping (job.h) */
} stz_ctx;

/* The job service (checkpoints, stop requests, fault points, outputs) is job.h. */

t2s_status stz_restore_parts(stz_ctx *c, uint32_t oi, int *found);

/* The job's pieces, shared by t2s_stylize and t2s_edit_run (edit.c). */
/* Everything the result depends on (scene and mesh files, target, style, settings but the stage
 * mask, the CLIP model (0: none), user materials, and the edits made to the scene (compact JSON;
 * NULL: none)): a resumed or edited run must be the same job. */
uint64_t stz_inputs_hash(const stz_ctx *c, uint64_t clip_model_hash, const char *edits_json);
uint64_t stz_clip_model_hash(struct t2s_clip_guide *clip); /* 0 for NULL */
t2s_status stz_validate_scene(const stz_ctx *c);
t2s_status stz_target_histogram(stz_ctx *c);      /* c->target (sRGB) loaded */
t2s_status stz_alloc_state(stz_ctx *c);           /* objects and structure arrays for c->scene */
/* summary.json in c->out; extra (consumed, may be NULL) goes in as "edit". Written last: it
 * publishes the outputs begun before it (job.h) and then itself. */
t2s_status stz_write_summary(stz_ctx *c, cJSON *extra);
void stz_ctx_free(stz_ctx *c);
/* Checkpoint entries of one object's stage-2 results (part_of_face, part_color, rounds), of its
 * stage-4 mesh (when detail_done), and of every object's stage-3 colours (the part colours in
 * object order) with the object terms. */
t2s_status stz_save_parts(stz_ctx *c, uint32_t oi);
t2s_status stz_save_detail(stz_ctx *c, uint32_t oi);
t2s_status stz_save_base(stz_ctx *c);
/* Train object oi's detail stage (restoring its unfinished training from the checkpoint, if
 * any), keep the result in the checkpoint and save it. */
t2s_status stz_detail_object(stz_ctx *c, uint32_t oi);

/* Scene poses inside the room (white background). */
t2s_status stz_scene_views(stz_ctx *c, uint64_t key, uint32_t n, t2s_render_view *views);
/* The scene as one mesh: objects split by part (gather rows = global part index), then (when
 * with_structure) every structure element baked with its chosen material (rows after the parts). */
t2s_status stz_build_scene_mesh(stz_ctx *c, int with_structure, t2s_mesh *scene, uint32_t **idx,
                                uint32_t *n_parts, float **fixed, uint32_t *n_fixed);
/* Structure element j subdivided so its chosen material can be baked into vertex colours
 * (linear, nv*3, malloc'd) for the renderer. */
t2s_status stz_structure_baked(stz_ctx *c, uint32_t j, t2s_mesh *mesh, float **colors);

/* The texture chosen for structure element j (linear or sRGB image, malloc'd) and the size of
 * one tile in metres (planar UVs). */
t2s_status stz_structure_texture(stz_ctx *c, uint32_t j, t2s_image *img, float *tile_m);

void stz_structure_free(stz_ctx *c);
/* Element j with planar UVs in metres, subdivided for baking (material independent). */
t2s_status stz_structure_bake_mesh(stz_ctx *c, uint32_t j, t2s_mesh *out);
/* Vertex colours (nv*3 linear) of a bake mesh for a linear texture with tiles of tile_m metres. */
void stz_bake_colors(const t2s_mesh *bm, const t2s_image *tex, float tile_m, float *col);
/* Forget the cached texture/bake of element j (after its choice changed). */
void stz_structure_reset(stz_ctx *c, uint32_t j);
/* The material library (stage_materials.c): texture and tile size of candidate `index`, its
 * name, and the search that fills c->structure[j].material/score/name for every element. */
t2s_status stz_material_texture(stz_ctx *c, int index, t2s_image *img, float *tile_m);
t2s_status stz_material_name(stz_ctx *c, int index, char *name, size_t size);
t2s_status stz_structure_search(stz_ctx *c);
/* The name of the group structure element j belongs to (its elements share one material): the
 * element's own name with structure.per_element, else its manifest "group", else its class. */
const char *stz_structure_group(const stz_ctx *c, uint32_t j);
/* The family of material `index`: t2s_matlib_family_name ("brick", "user"); "default" for -1. */
const char *stz_material_family(const stz_ctx *c, int index);
void stz_materials_free(stz_ctx *c);

t2s_status stz_stage_structure(stz_ctx *c);
t2s_status stz_stage_parts(stz_ctx *c);
t2s_status stz_stage_base(stz_ctx *c);
t2s_status stz_stage_detail(stz_ctx *c);
t2s_status stz_stage_output(stz_ctx *c);

#endif

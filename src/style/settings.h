/* Every knob of `text2scene stylize`, with the presets (paper, fast, tiny) and JSON overrides.
 * The paper preset follows Text2Scene (CVPR 2023; docs/stylize.md audits it); fast is sized so the
 * built-in demo finishes on a 2-core CPU with lavapipe in minutes; tiny is for tests. */
#ifndef T2S_STYLE_SETTINGS_H
#define T2S_STYLE_SETTINGS_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

typedef struct t2s_stage_settings {
    int iterations;      /* optimisation steps */
    int views;           /* renders per step */
    int size;            /* render size in pixels (square) */
    float lr;            /* Adam learning rate */
} t2s_stage_settings;

typedef struct t2s_settings {
    char preset[16];
    uint64_t seed;
    /* stage 1 */
    int structure_candidates;  /* 0: the whole library */
    int structure_poses;       /* scene poses used to score candidates */
    int structure_size;
    float structure_clip_weight; /* 0.2 */
    float structure_region_weight; /* 1.0: w of L_hist(the group's own pixels, the target's region
                                      where that surface appears); 0: the paper's global L_hist only */
    float structure_pattern_weight; /* 1.0: w of L_pattern, the group's fine lightness contrast in the
                                       renders against its band's surface in the target (with the
                                       region term only); 0: colour alone decides */
    int structure_match_colours; /* 1: with the region term, the library also offers every material
                                    white-balanced to the target's colour of each surface */
    int structure_any_surface;   /* 1: every material is a candidate for every element (default 0:
                                    only the families that suit its class: floor, wall, ceiling) */
    int structure_per_element;   /* 1: every element picks its own material (the paper); default 0:
                                    elements of one class (or one manifest "group") share one */
    /* views of the per-object terms (parts, base object terms, detail) */
    int fresh_views;           /* 1 (default): new cameras, backgrounds and crops every step; 0: the
                                  views of two fixed sets drawn once (for comparisons only) */
    int heldout_views;         /* random views that training never sees, to measure generalisation (16) */
    /* stage 2 */
    t2s_stage_settings parts;
    float merge_delta_e;       /* CIE76 ΔE below which neighbouring segments merge (3.0) */
    int parts_max_rounds;      /* rounds of optimise-from-grey + merge (stops when the count stops falling) */
    char segment_method[8];    /* "katz" or "graph" */
    int segment_levels;        /* hierarchy depth of the over-segmentation */
    /* stage 3 */
    t2s_stage_settings base;
    int scene_poses;           /* 20 */
    float base_object_clip_weight; /* 0.2 */
    float base_scene_clip_weight;  /* 0.2 */
    float base_object_hist_weight; /* masked L_hist(object i alone, I_t) per object (colour terms) */
    int base_object_views;     /* views of each object alone per step (new every step): 1 */
    /* stage 4 */
    t2s_stage_settings detail;
    int detail_crops;          /* crops per full view (4) */
    float crop_min_area, crop_max_area; /* 0.10, 0.20 */
    float lr_decay;            /* 0.9 */
    int lr_decay_every;        /* 100 */
    int subdivide_faces;       /* ~120k */
    int eigen_count;           /* 128 */
    float lnsf_alpha;          /* 0.3 */
    int displacement;          /* --displacement */
    int detail_without_clip;   /* 1: train the detail stage on the colour terms when there is no
                                  CLIP model; default 0: skipped then (it has nothing to learn) */
    /* output (not part of the resume key: a resumed run may export differently) */
    char export_mode[8];       /* "texture": own topology + baked base-colour texture (default);
                                  "vertex": the subdivided detail mesh with vertex colours */
    int texture_size;          /* texels per side of each object's texture, 512..4096 (1024) */
    /* bookkeeping */
    int checkpoint_every;      /* iterations between checkpoints inside long stages */
    int stages_mask;           /* T2S_STAGE_* bits of the selectable stages to run (style/stages.def) */
} t2s_settings;

/* The stages (style/stages.def): T2S_STAGE_I_<ID> their index in run order, T2S_N_STAGES their
 * count, T2S_STAGE_<ID> = 1 << index their bit in stages_mask, T2S_STAGE_ALL every selectable
 * one. */
enum {
#define T2S_STAGE(id, name, selectable) T2S_STAGE_I_##id,
#include "style/stages.def"
#undef T2S_STAGE
    T2S_N_STAGES
};
enum {
#define T2S_STAGE(id, name, selectable) T2S_STAGE_##id = 1 << T2S_STAGE_I_##id,
#include "style/stages.def"
#undef T2S_STAGE
    T2S_STAGE_ALL = 0
#define T2S_STAGE(id, name, selectable) | ((selectable) ? T2S_STAGE_##id : 0)
#include "style/stages.def"
#undef T2S_STAGE
};
/* The name of stage i (T2S_STAGE_I_*): "structure", ..., "output". */
const char *t2s_stage_name(int i);

/* Fill s with a preset: "paper", "fast" or "tiny". */
t2s_status t2s_settings_preset(t2s_settings *s, const char *name);
/* Apply overrides from a JSON object (same keys as t2s_settings_to_json writes); unknown keys
 * and wrong types are errors naming the file and key. */
t2s_status t2s_settings_apply_json(t2s_settings *s, const char *json_text, const char *what);
t2s_status t2s_settings_apply_file(t2s_settings *s, const char *path);
/* Parse a comma-separated list of selectable stage names ("structure,parts,base,detail") into a
 * stage mask. */
t2s_status t2s_settings_parse_stages(const char *list, int *mask);
/* The selectable stages' names joined by sep ("structure, parts, base, detail"), cut to size. */
void t2s_stage_list(char *buf, size_t size, const char *sep);
/* A malloc'd JSON object with every setting (for log.jsonl, summary.json and the report). */
char *t2s_settings_to_json(const t2s_settings *s);

#endif

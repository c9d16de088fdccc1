/* Stage 1's own pieces, shared by its files (stage_structure*.c) and by no other stage:
 * stage_structure.c is the stage, stage_structure_search.c the greedy material search (the
 * scoring and the checkpointed scan), stage_structure_setup.c what the search scores on (the
 * groups with their candidates, the bare room, its views and the recorded shade + L_hist
 * sequence, the target's regions). */
#ifndef T2S_STYLE_STAGES_STAGE_STRUCTURE_H
#define T2S_STYLE_STAGES_STAGE_STRUCTURE_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/loss/surface_contrast.h"
#include "style/stylize_internal.h"

/* The greedy search over the material library (stage_structure_search.c): fills
 * c->structure[j].material / score / region_loss / name for every element, checkpointing the
 * scan as it goes (entries structure.scan*). */
t2s_status stz_structure_search(struct stz_ctx *c);

/* ---- groups (stage_structure_setup.c) ---- */

typedef struct group {
    const char *name;
    uint32_t *el, n_el;  /* its elements, in scene order */
    uint32_t surfaces;   /* T2S_SURF_* of its classes: every candidate must suit all of them */
    int rank;            /* greedy order: its first class in floors, walls, ceilings */
    uint32_t *cand, n_cand;
} group;

/* The groups in greedy order (rank, then first element). */
t2s_status structure_groups_build(const stz_ctx *c, group **out, uint32_t *n_out);
void structure_groups_free(group *g, uint32_t n);
/* The room type that narrows the candidates (io/room_type.h): the scene's with
 * structure.room_aware (and not structure.any_surface), else T2S_ROOM_UNKNOWN. Says once what
 * applies: a "room" event in log.jsonl, and one line on stderr when the room type is unknown. */
int structure_room(stz_ctx *c);
/* The group's candidates: what suits its surfaces (all with structure.any_surface) in room type
 * `room` (T2S_ROOM_UNKNOWN: the surfaces alone), or the seeded subset structure.candidates of it. */
t2s_status structure_pick_candidates(const t2s_matlib *lib, const t2s_settings *S, int room, group *g);

/* ---- lightness (stage_structure_lightness.c) ---- */

enum { LSTAR_BINS = 100 }; /* one bin per unit of L* */
/* Add a pixel of CIE L* lstar with weight w to an L* histogram (LSTAR_BINS). */
void structure_lstar_add(float *hist, float lstar, float w);
void structure_lstar_normalise(float *hist);
/* L_lightness: the W1 distance of two normalised L* histograms, in L* / 100. */
double structure_lightness_loss(const float *a, const float *b);
/* A growing list of L*a*b* colours and their median L*C*h (L*, C*, hue in degrees). */
typedef struct structure_lab_list {
    float *lab;
    size_t n, cap;
} structure_lab_list;
t2s_status structure_lab_list_add(structure_lab_list *l, const float lin[3]);
t2s_status structure_lab_list_lch(structure_lab_list *l, float lch[3]);
void structure_lab_list_free(structure_lab_list *l);

/* ---- the scoring set-up (stage_structure_setup.c) ---- */

typedef struct search {
    stz_ctx *c;
    t2s_matlib *lib;
    t2s_clip_guide *clip;
    int room;                /* the room type narrowing the candidates (structure_room) */
    uint32_t n_el, n_poses, size;
    t2s_mesh *bake;          /* n_el elements subdivided for baking */
    uint32_t *first;         /* n_el + 1 first vertex of each element in the room mesh */
    float *trial;            /* baked colours of one element (the largest fits) */
    float *col0;             /* the room's colours before the search (every element's current look) */
    t2s_render_geom geom;
    t2s_viewset vs;
    gpu_buf gcol, gimg, ghist, gloss, gtarget;
    t2s_hist_plan *hist;
    gpu_seq *seq;
    float *text, *img, *emb; /* CLIP: prompt embedding, downloaded renders, image embeddings */
    /* the group's pixels and the region term */
    float region_w;          /* structure.region_weight; 0: the paper's score, recorded as before */
    float pattern_w;         /* structure.pattern_weight (with the region term only) */
    float *region_hist;      /* 3 x T2S_HIST_SIZE: the target's floor, wall and ceiling regions */
    double region_share[3];  /* the part of each band taken as the surface (stz_surface_mask) */
    float *ind, *himg, *cov, *mask; /* host: indicator colours, a downloaded render, coverage, mask */
    gpu_buf gind, gcov, gmask, gregion, grhist, grloss;
    t2s_hist_plan *rhist;    /* the masked histogram (instead of the global one) when w > 0 */
    double region_contrast[3]; /* the fine contrast of each band's surface (surface_contrast.h) */
    float region_lab[3][3];  /* the CIE L*a*b* of each band's surface (its dominant colour) */
    float *cand_rgb;         /* mean linear RGB of every library candidate (rank_candidates) */
    float *cand_spread;      /* the L* standard deviation of every candidate's small render */
    /* the lightness term (with the region term) and the record of every pick's L*C*h */
    float lightness_w;       /* structure.lightness_weight */
    int light_on;            /* the group being scored has a lightness term */
    double lightness;        /* its L_lightness in the renders scored last (when light_on) */
    float region_lhist[3][LSTAR_BINS]; /* the L* histogram of each band's surface */
    float region_lch[3][3];  /* the median L*C*h of each band's surface */
    int have_bands;          /* region_lab / region_lch are measured (target_regions or band_colours) */
    float h_light[LSTAR_BINS];
    double group_shade;      /* the group's mean linear shading in the renders (group_mask) */
    int contrast_on;         /* the group being scored has a pattern term (pattern_loss) */
    double contrast;         /* the group's, in the renders scored last (when contrast_on) */
    t2s_contrast_acc acc;
    gpu_seq *mseq;           /* shade the indicator colours: the group's coverage */
    float *h_rest, *h_grp;   /* normalised histograms of the rest of the renders and of the group */
    double m_rest;           /* the rest's histogram mass (its sum before normalising) */
    /* the small texture of every candidate tried, once: slot[index] or -1 (not rendered yet) */
    int32_t *slot;
    t2s_image *tex;
    float *tile;
    uint32_t n_tex;
} search;

void structure_search_free(search *q);
/* The slots of the candidates' small textures, none rendered yet. */
t2s_status structure_alloc_textures(search *q);
/* The small texture of library candidate index: rendered when first asked for; *slot into
 * q->tex / q->tile. */
t2s_status structure_candidate_texture(search *q, int index, int32_t *slot);
/* Geometry, views, visibility, buffers and the recorded shade + L_hist sequence. */
t2s_status structure_search_setup(search *q);
/* Each band's surface colour and L*C*h without the region term's histograms (host only; once):
 * what a group no scoring pose sees is scored against, and what the log records. */
t2s_status structure_band_colours(search *q);

/* The renders and the target are compared at one angular scale: the renders are square with a
 * 60-degree field of view (stz_scene_views); a target twice as wide as high is taken for an
 * equirectangular panorama (180 degrees high), any other for a photograph framed as the renders
 * are. The box is about 1.5 degrees, where brick courses, wallpaper motifs and wood grain at
 * room distances show and a plain plaster shows only its faint grain. */
#define CONTRAST_COVER 0.75
#define CONTRAST_QUANTILE 0.75
static inline uint32_t contrast_radius(uint32_t size) { return size >= 60 ? (uint32_t)(size / 40.0f + 0.5f) : 1; }

#endif

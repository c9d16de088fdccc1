/* Stage 1's material search (stage_structure.h; the stage itself: stage_structure.c). Elements form groups that
 * share one material: by default one group per class (the four walls of a room get one wall
 * material), split by the manifest's "group" key; with structure.per_element every element is
 * its own group (the paper). Groups are chosen greedily (floors, then walls, then ceilings);
 * each candidate that suits the group's surfaces (materials.h; structure.any_surface lifts
 * this) is applied to every element of the group at once and scored on the bare room from the
 * scene poses with the other elements at their current choice:
 *   score = L_hist(renders, I_t) + w·L_region + w_p·L_pattern + 0.2·L_clip(renders, "a structure of a room")
 *   L_region = L_hist(the group's own pixels of the renders, the target's region for its class)
 *   L_pattern = |ln((c_group + c0) / (c_region + c0))|, c the fine lightness contrast
 *               (surface_contrast.h) of the group's pixels and of its region's surface; 0 on floors
 * (w = structure.region_weight, 1; 0 gives the paper's score; w_p = structure.pattern_weight, 1,
 * only with the region term). The global histogram cannot say which surface carries which of
 * the target's colours (a terrazzo's cream and orange chips match "cream walls + orange wood
 * floor"); the region term compares the floor with the bottom of the target, the walls with its
 * middle band and the ceiling with its top (target_regions). Log-chroma histograms see neither
 * lightness nor layout, so a beige brick matched a plain beige wall as well as a beige paint:
 * the pattern term tells them apart. With the region term the library also holds every wall
 * and ceiling material white-balanced to the target's colour of that surface (services/room.c), and
 * a group's candidate subset is drawn half by colour (rank_candidates).
 * The room geometry and the visibility of every pose are computed once; a candidate only
 * re-uploads the baked vertex colours of the group's elements and re-shades. The group's pixels
 * (a coverage mask, with the rest of the room occluding it as it does in the renders) come from
 * one render per group with the group white and the rest black; a group with no pixels in any
 * pose keeps the neutral default without trying its candidates (they would all tie). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/colour.h"
#include "core/rng.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/loss/surface_contrast.h"
#include "style/loss/terms.h"
#include "style/services/room.h"
#include "style/services/target_surfaces.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stages/stage_structure.h"
#include "style/stylize_internal.h"

enum { BAKE_TEX = 128 }; /* texels per side of the candidates' textures while scoring */

/* ---------------------------------------------------------------------------------------- */
/* groups                                                                                     */

static int class_rank(t2s_structure_class cls) { return cls == T2S_STRUCT_FLOOR ? 0 : cls == T2S_STRUCT_WALL ? 1 : 2; }

static uint32_t class_surface(t2s_structure_class cls)
{
    return cls == T2S_STRUCT_FLOOR ? T2S_SURF_FLOOR : cls == T2S_STRUCT_WALL ? T2S_SURF_WALL : T2S_SURF_CEILING;
}

typedef struct group {
    const char *name;
    uint32_t *el, n_el;  /* its elements, in scene order */
    uint32_t surfaces;   /* T2S_SURF_* of its classes: every candidate must suit all of them */
    int rank;            /* greedy order: its first class in floors, walls, ceilings */
    uint32_t *cand, n_cand;
} group;

static void groups_free(group *g, uint32_t n)
{
    for (uint32_t i = 0; g && i < n; i++) free(g[i].el), free(g[i].cand);
    free(g);
}

static int same_group(const stz_ctx *c, uint32_t a, uint32_t b)
{
    if (c->S->structure_per_element) return a == b; /* names may repeat; elements do not */
    return !strcmp(stz_structure_group(c, a), stz_structure_group(c, b));
}

static int group_before(const group *a, const group *b)
{
    return a->rank != b->rank ? a->rank < b->rank : a->el[0] < b->el[0];
}

/* The groups in greedy order (rank, then first element; insertion sort keeps it stable). */
static t2s_status build_groups(const stz_ctx *c, group **out, uint32_t *n_out)
{
    const uint32_t n_el = c->scene.n_structure;
    group *g = calloc(n_el ? n_el : 1, sizeof *g);
    uint32_t n = 0;
    if (!g) return T2S_NOMEM("allocation");
    for (uint32_t j = 0; j < n_el; j++) {
        uint32_t k = 0;
        while (k < n && !same_group(c, g[k].el[0], j)) k++;
        if (k == n) {
            g[n] = (group){ .name = stz_structure_group(c, j), .el = malloc(sizeof(uint32_t) * n_el), .rank = 3 };
            if (!g[n++].el) { groups_free(g, n); return T2S_NOMEM("allocation"); }
        }
        t2s_structure_class cls = c->scene.structure[j].cls;
        g[k].el[g[k].n_el++] = j;
        g[k].surfaces |= class_surface(cls);
        if (class_rank(cls) < g[k].rank) g[k].rank = class_rank(cls);
    }
    for (uint32_t i = 1; i < n; i++)
        for (uint32_t k = i; k > 0 && group_before(&g[k], &g[k - 1]); k--) {
            group t = g[k];
            g[k] = g[k - 1], g[k - 1] = t;
        }
    *out = g, *n_out = n;
    return T2S_OK;
}

/* The group's candidates: what suits its surfaces (all with structure.any_surface), or the
 * seeded subset structure.candidates of it. */
static t2s_status pick_candidates(const t2s_matlib *lib, const t2s_settings *S, group *g)
{
    uint32_t surfaces = S->structure_any_surface ? 0 : g->surfaces;
    g->cand = malloc(sizeof(uint32_t) * t2s_matlib_count(lib));
    if (!g->cand) return T2S_NOMEM("allocation");
    g->n_cand = t2s_matlib_candidates(lib, surfaces, S->structure_candidates, S->seed, g->cand);
    /* cannot happen with the procedural families (planks and concrete suit every surface) */
    if (g->n_cand == 0) return t2s_fail(T2S_E_INPUT, "structure group '%s': no material suits its surfaces", g->name);
    return T2S_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* the scoring set-up: the bare room, its views, the shading + L_hist sequence                */

typedef struct search {
    stz_ctx *c;
    t2s_matlib *lib;
    t2s_clip_guide *clip;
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

static void search_free(search *q)
{
    stz_ctx *c = q->c;
    gpu_seq_destroy(q->seq);
    gpu_seq_destroy(q->mseq);
    t2s_hist_plan_destroy(q->hist);
    t2s_hist_plan_destroy(q->rhist);
    gpu_free(c->gpu, &q->gind), gpu_free(c->gpu, &q->gcov), gpu_free(c->gpu, &q->gmask);
    gpu_free(c->gpu, &q->gregion), gpu_free(c->gpu, &q->grhist), gpu_free(c->gpu, &q->grloss);
    free(q->region_hist), free(q->ind), free(q->himg), free(q->cov), free(q->mask), free(q->h_rest), free(q->h_grp);
    gpu_free(c->gpu, &q->gcol), gpu_free(c->gpu, &q->gimg), gpu_free(c->gpu, &q->ghist), gpu_free(c->gpu, &q->gloss);
    gpu_free(c->gpu, &q->gtarget);
    if (q->vs.gpu) t2s_viewset_destroy(&q->vs);
    t2s_render_geom_free(c->gpu, &q->geom);
    for (uint32_t k = 0; k < q->n_tex; k++) t2s_image_free(&q->tex[k]);
    for (uint32_t j = 0; q->bake && j < q->n_el; j++) t2s_mesh_free(&q->bake[j]);
    free(q->bake), free(q->first), free(q->trial), free(q->col0), free(q->text), free(q->img), free(q->emb);
    free(q->slot), free(q->tex), free(q->tile);
    t2s_contrast_acc_free(&q->acc);
    free(q->cand_rgb);
}

/* The small textures of the candidates, rendered when a candidate is first painted (a resumed
 * scan renders only what it still tries, and the set-up before the first candidate is short). */
static t2s_status alloc_textures(search *q)
{
    const uint32_t total = t2s_matlib_count(q->lib);
    q->slot = malloc(sizeof(int32_t) * (total ? total : 1));
    q->tex = calloc(total ? total : 1, sizeof *q->tex);
    q->tile = calloc(total ? total : 1, sizeof *q->tile);
    if (!q->slot || !q->tex || !q->tile) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < total; i++) q->slot[i] = -1;
    return T2S_OK;
}

static t2s_status candidate_texture(search *q, int index, int32_t *slot)
{
    if (q->slot[index] < 0) {
        T2S_TRY(t2s_matlib_render(q->lib, (uint32_t)index, BAKE_TEX, &q->tex[q->n_tex], &q->tile[q->n_tex]));
        t2s_image_to_linear(&q->tex[q->n_tex]);
        q->slot[index] = (int32_t)q->n_tex++;
    }
    *slot = q->slot[index];
    return T2S_OK;
}

/* The bare room as one mesh, element after element, each coloured with its current choice. */
static t2s_status build_room(search *q, t2s_mesh *room, float **col)
{
    stz_ctx *c = q->c;
    uint32_t max_nv = 1;
    for (uint32_t j = 0; j < q->n_el; j++) {
        T2S_TRY(stz_structure_bake_mesh(c, j, &q->bake[j]));
        q->first[j + 1] = q->first[j] + q->bake[j].nv;
        room->nf += q->bake[j].nf;
        if (q->bake[j].nv > max_nv) max_nv = q->bake[j].nv;
    }
    room->nv = q->first[q->n_el];
    room->pos = malloc(sizeof(float) * 3 * (room->nv ? room->nv : 1));
    room->tri = malloc(sizeof(uint32_t) * 3 * (room->nf ? room->nf : 1));
    *col = malloc(sizeof(float) * 3 * (room->nv ? room->nv : 1));
    q->trial = malloc(sizeof(float) * 3 * max_nv);
    if (!room->pos || !room->tri || !*col || !q->trial) return T2S_NOMEM("allocation");
    for (uint32_t j = 0, f0 = 0; j < q->n_el; f0 += q->bake[j].nf, j++) {
        const t2s_mesh *b = &q->bake[j];
        memcpy(room->pos + 3 * q->first[j], b->pos, sizeof(float) * 3 * b->nv);
        for (uint32_t i = 0; i < 3 * b->nf; i++) room->tri[3 * f0 + i] = b->tri[i] + q->first[j];
        t2s_mesh bm;
        float *bc;
        T2S_TRY(stz_structure_baked(c, j, &bm, &bc)); /* the default look */
        memcpy(*col + 3 * q->first[j], bc, sizeof(float) * 3 * bm.nv);
        free(bc);
        t2s_mesh_free(&bm);
    }
    return T2S_OK;
}

static float lab_d2(const float *a, const float *b)
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

/* The renders and the target are compared at one angular scale: the renders are square with a
 * 60-degree field of view (stz_scene_views); a target twice as wide as high is taken for an
 * equirectangular panorama (180 degrees high), any other for a photograph framed as the renders
 * are. The box is about 1.5 degrees, where brick courses, wallpaper motifs and wood grain at
 * room distances show and a plain plaster shows only its faint grain. */
#define CONTRAST_COVER 0.75
#define CONTRAST_QUANTILE 0.75
static uint32_t contrast_radius(uint32_t size) { return size >= 60 ? (uint32_t)(size / 40.0f + 0.5f) : 1; }

static t2s_status band_contrast(search *q, const t2s_image *band, double *out)
{
    const t2s_image *t = &q->c->target;
    const double aspect = (double)t->w / (double)t->h, vfov = aspect > 1.9 && aspect < 2.1 ? 180.0 : 60.0;
    const double scale = q->size * (vfov / 60.0) / (double)t->h; /* target pixels -> render pixels */
    uint32_t w = (uint32_t)(band->w * scale + 0.5), h = (uint32_t)(band->h * scale + 0.5);
    if (w < 4 || h < 4) {
        *out = 0;
        return T2S_OK;
    }
    t2s_image small;
    T2S_TRY(t2s_image_resize(band, w, h, &small));
    float *l = malloc(sizeof(float) * w * h), *mask = malloc(sizeof(float) * w * h);
    double share;
    t2s_status s = l && mask ? stz_surface_mask(&small, mask, &share, NULL, NULL) : T2S_NOMEM("allocation");
    for (uint32_t p = 0; s == T2S_OK && p < w * h; p++) l[p] = t2s_srgb_lstar(small.px[4 * p], small.px[4 * p + 1], small.px[4 * p + 2]);
    t2s_contrast_acc acc = { 0 };
    if (s == T2S_OK) s = t2s_contrast_add(&acc, l, mask, w, h, contrast_radius(q->size), CONTRAST_COVER);
    if (s == T2S_OK) *out = t2s_contrast_quantile(&acc, CONTRAST_QUANTILE);
    t2s_contrast_acc_free(&acc);
    t2s_image_free(&small);
    free(l), free(mask);
    return s;
}

/* The normalised histogram of the surface in each class's band of the target (as
 * target_histogram in stylize.c makes the whole image's: resized to 256², the band's shape
 * does not matter to a colour distribution; masked to the band's dominant colour family,
 * stz_surface_mask). share: the part of each band kept. */
static t2s_status target_regions(search *q, double share[3])
{
    enum { N = 256 };
    const t2s_image *t = &q->c->target; /* sRGB */
    q->region_hist = malloc(sizeof(float) * 3 * T2S_HIST_SIZE);
    float *planar = malloc(sizeof(float) * 3 * N * N), *mask = malloc(sizeof(float) * N * N);
    t2s_status s = q->region_hist && planar && mask ? T2S_OK : T2S_NOMEM("allocation");
    for (int r = 0; r < 3 && s == T2S_OK; r++) {
        t2s_image band = stz_target_band(t, r), small;
        if ((s = t2s_image_resize(&band, N, N, &small)) != T2S_OK) break;
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++)
                for (int k = 0; k < 3; k++) planar[(k * N + y) * N + x] = small.px[4 * (y * N + x) + k];
        s = stz_surface_mask(&small, mask, &share[r], q->region_lab[r], NULL);
        t2s_image_free(&small);
        if (s == T2S_OK) s = band_contrast(q, &band, &q->region_contrast[r]);
        t2s_hist_desc d = { .batch = 1, .width = N, .height = N, .pooled = 1, .has_mask = 1 };
        if (s == T2S_OK) s = t2s_hist_compute(q->c->gpu, &d, planar, mask, q->region_hist + (size_t)r * T2S_HIST_SIZE);
    }
    free(planar), free(mask);
    return s;
}

/* Geometry, views, visibility, buffers and the recorded shade + L_hist sequence. */
static t2s_status search_setup(search *q)
{
    stz_ctx *c = q->c;
    const t2s_settings *S = c->S;
    q->bake = calloc(q->n_el, sizeof *q->bake);
    q->first = calloc(q->n_el + 1, sizeof *q->first);
    t2s_render_view *views = calloc(q->n_poses, sizeof *views);
    t2s_mesh room = { 0 };
    t2s_render_opts ro;
    t2s_render_opts_default(&ro);
    t2s_status s = q->bake && q->first && views ? build_room(q, &room, &q->col0) : T2S_NOMEM("allocation");
    if (s == T2S_OK) s = t2s_render_geom_upload(c->gpu, &room, &q->geom);
    if (s == T2S_OK) s = stz_scene_views(c, t2s_rng_key(S->seed, 1, 1), q->n_poses, views);
    if (s == T2S_OK) s = t2s_viewset_create(c->gpu, q->n_poses, q->size, q->size, 1, &q->vs);
    if (s == T2S_OK) s = t2s_viewset_set_views(&q->vs, views);
    if (s == T2S_OK) s = t2s_render_visibility(&q->vs, &q->geom, &ro);
    const uint64_t px = (uint64_t)q->n_poses * q->size * q->size;
    if (s == T2S_OK) s = gpu_alloc(c->gpu, (uint64_t)room.nv * 12, &q->gcol);
    if (s == T2S_OK) s = gpu_upload(c->gpu, q->gcol, 0, q->col0, (uint64_t)room.nv * 12);
    if (s == T2S_OK) s = gpu_alloc(c->gpu, px * 12, &q->gimg);
    if (s == T2S_OK) s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &q->ghist);
    if (s == T2S_OK) s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &q->gtarget);
    if (s == T2S_OK) s = gpu_upload(c->gpu, q->gtarget, 0, c->target_hist, T2S_HIST_SIZE * 4);
    if (s == T2S_OK) s = gpu_alloc(c->gpu, 4, &q->gloss);
    t2s_hist_desc hd = { .batch = q->n_poses, .width = q->size, .height = q->size, .pooled = 1 };
    if (s == T2S_OK && !(q->region_w > 0)) s = t2s_hist_plan_create(c->gpu, &hd, &q->hist);
    /* the group's coverage: the indicator colours (1 on the group, 0 elsewhere) shaded */
    q->ind = malloc(sizeof(float) * 3 * (room.nv ? room.nv : 1));
    q->himg = malloc(px * 12);
    q->cov = malloc(px * 4);
    q->mask = malloc(px * 4);
    q->h_rest = malloc(sizeof(float) * T2S_HIST_SIZE);
    q->h_grp = malloc(sizeof(float) * T2S_HIST_SIZE);
    if (s == T2S_OK && !(q->ind && q->himg && q->cov && q->mask && q->h_rest && q->h_grp))
        s = T2S_NOMEM("allocation");
    if (s == T2S_OK) s = gpu_alloc(c->gpu, (uint64_t)room.nv * 12, &q->gind);
    if (s == T2S_OK) s = gpu_alloc(c->gpu, px * 4, &q->gcov);
    if (s == T2S_OK) s = gpu_seq_create(c->gpu, &q->mseq);
    if (s == T2S_OK) {
        t2s_render_record_shade(q->mseq, &q->vs, &q->geom, q->gind, (gpu_buf){ 0 }, q->gimg, q->gcov, &ro);
        s = gpu_seq_end(q->mseq);
    }
    if (s == T2S_OK && q->region_w > 0) {
        t2s_hist_desc rd = hd;
        rd.has_mask = 1;
        s = target_regions(q, q->region_share);
        if (s == T2S_OK) s = gpu_alloc(c->gpu, px * 4, &q->gmask);
        if (s == T2S_OK) s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &q->gregion);
        if (s == T2S_OK) s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &q->grhist);
        if (s == T2S_OK) s = gpu_alloc(c->gpu, 4, &q->grloss);
        if (s == T2S_OK) s = t2s_hist_plan_create(c->gpu, &rd, &q->rhist);
    }
    if (s == T2S_OK) s = gpu_seq_create(c->gpu, &q->seq);
    if (s == T2S_OK) {
        /* with the region term only the group's pixels are histogrammed on the device: the rest
         * of the room does not change while the group tries its candidates (score_room) */
        t2s_render_record_shade(q->seq, &q->vs, &q->geom, q->gcol, (gpu_buf){ 0 }, q->gimg, (gpu_buf){ 0 }, &ro);
        if (q->rhist) t2s_hist_record_forward(q->rhist, q->seq, q->gimg, q->gmask, q->gregion, q->grhist, q->grloss, 1.0f);
        else t2s_hist_record_forward(q->hist, q->seq, q->gimg, (gpu_buf){ 0 }, q->gtarget, q->ghist, q->gloss, 1.0f);
        s = gpu_seq_end(q->seq);
    }
    if (s == T2S_OK && q->clip) {
        q->text = malloc(sizeof(float) * q->clip->proj_dim);
        q->img = malloc(px * 12);
        q->emb = malloc(sizeof(float) * q->clip->proj_dim * q->n_poses);
        s = q->text && q->img && q->emb ? t2s_clip_guide_text(q->clip, "a structure of a room", q->text)
                                        : T2S_NOMEM("allocation");
    }
    t2s_mesh_free(&room);
    free(views);
    return s;
}

/* ---------------------------------------------------------------------------------------- */
/* scoring                                                                                     */

/* Put library candidate `index` on every element of the group (device colours only); -1: the
 * look the elements had before the search. */
static t2s_status paint_group(search *q, const group *g, int index)
{
    for (uint32_t e = 0; e < g->n_el; e++) {
        uint32_t j = g->el[e];
        const float *col = q->col0 + 3 * (size_t)q->first[j];
        if (index >= 0) {
            int32_t k;
            T2S_TRY(candidate_texture(q, index, &k));
            stz_bake_colors(&q->bake[j], &q->tex[k], q->tile[k], q->trial);
            col = q->trial;
        }
        T2S_TRY(gpu_upload(q->c->gpu, q->gcol, (uint64_t)q->first[j] * 12, col, (uint64_t)q->bake[j].nv * 12));
    }
    return T2S_OK;
}

/* K(x) = sum_i k(x - c_i): the kernel summed over the 64 bin centres (hist.h). */
static double kernel_sum(double x)
{
    const double inv_s2 = 1.0 / (T2S_HIST_SIGMA * T2S_HIST_SIGMA);
    double k = 0;
    for (int i = 0; i < T2S_HIST_BINS; i++) {
        double d = x - (-3.0 + 6.0 * i / (T2S_HIST_BINS - 1));
        k += 1.0 / (1.0 + d * d * inv_s2);
    }
    return k;
}

/* The mass of the histogram of the masked pixels of n renders (planar sRGB): what its three
 * channels sum to before normalising, sum_pixels w·sum_c K(u_c)·K(v_c) (hist.h). The bin
 * centres are symmetric about 0, so K(-x) = K(x) and the six log-chroma pairs take three
 * values: a = lR-lG, b = lR-lB, c = lG-lB give K(a)K(b) + K(a)K(c) + K(b)K(c). */
static double hist_mass(const float *img, const float *mask, uint32_t n, uint32_t hw)
{
    double mass = 0;
    for (uint32_t v = 0; v < n; v++)
        for (uint32_t p = 0; p < hw; p++) {
            float m = mask[(size_t)v * hw + p];
            if (m == 0) continue;
            double rgb[3], l[3];
            for (int k = 0; k < 3; k++) {
                double x = img[((size_t)v * 3 + k) * hw + p];
                rgb[k] = x < 0 ? 0 : x > 1 ? 1 : x;
                l[k] = log(rgb[k] + T2S_HIST_EPS);
            }
            double w = m * sqrt(rgb[0] * rgb[0] + rgb[1] * rgb[1] + rgb[2] * rgb[2] + T2S_HIST_EPS);
            double ka = kernel_sum(l[0] - l[1]), kb = kernel_sum(l[0] - l[2]), kc = kernel_sum(l[1] - l[2]);
            mass += w * (ka * kb + ka * kc + kb * kc);
        }
    return mass;
}

/* The group's pixels in the renders (the rest of the room occludes it as in the scoring
 * renders: same geometry, views and visibility): the indicator colours, 1 on the group's
 * vertices and 0 elsewhere, shaded. A group pixel comes out at least sRGB(ambient 0.45) = 0.70,
 * any other pixel of the room at 0, the background is left out by the coverage (one sample
 * per pixel: coverage is 0 or 1). Uploads the mask and the group's region of the target for
 * the region term; *share: the group's share of all pixels (0: no pose sees it). */
static t2s_status group_mask(search *q, const group *g, double *share)
{
    stz_ctx *c = q->c;
    const uint32_t nv = q->first[q->n_el], hw = q->size * q->size;
    const uint64_t px = (uint64_t)q->n_poses * hw;
    memset(q->ind, 0, sizeof(float) * 3 * nv);
    for (uint32_t e = 0; e < g->n_el; e++) {
        uint32_t j = g->el[e];
        for (uint32_t v = q->first[j]; v < q->first[j + 1]; v++) q->ind[3 * v] = q->ind[3 * v + 1] = q->ind[3 * v + 2] = 1.0f;
    }
    T2S_TRY(gpu_upload(c->gpu, q->gind, 0, q->ind, (uint64_t)nv * 12));
    T2S_TRY(gpu_seq_run(q->mseq));
    T2S_TRY(gpu_download(c->gpu, q->gimg, 0, q->himg, px * 12));
    T2S_TRY(gpu_download(c->gpu, q->gcov, 0, q->cov, px * 4));
    double sum = 0;
    for (uint32_t b = 0; b < q->n_poses; b++)
        for (uint32_t p = 0; p < hw; p++) {
            float m = q->himg[(size_t)b * 3 * hw + p] > 0.35f ? q->cov[(size_t)b * hw + p] : 0.0f;
            q->mask[(size_t)b * hw + p] = m;
            sum += m;
        }
    *share = sum / (double)px;
    if (!q->rhist) return T2S_OK;
    /* a group spanning classes is compared with the region of its first class (its rank) */
    T2S_TRY(gpu_upload(c->gpu, q->gregion, 0, q->region_hist + (size_t)g->rank * T2S_HIST_SIZE, T2S_HIST_SIZE * 4));
    /* the rest of the renders (the other elements, the background) once: mask 1 - m */
    for (uint64_t p = 0; p < px; p++) q->cov[p] = 1.0f - q->mask[p];
    T2S_TRY(gpu_upload(c->gpu, q->gmask, 0, q->cov, px * 4));
    T2S_TRY(gpu_seq_run(q->seq));
    T2S_TRY(gpu_download(c->gpu, q->grhist, 0, q->h_rest, T2S_HIST_SIZE * 4));
    T2S_TRY(gpu_download(c->gpu, q->gimg, 0, q->himg, px * 12));
    q->m_rest = hist_mass(q->himg, q->cov, q->n_poses, hw);
    return gpu_upload(c->gpu, q->gmask, 0, q->mask, px * 4);
}

/* ---------------------------------------------------------------------------------------- */
/* candidates by colour                                                                        */

/* The mean linear RGB of every candidate, from one small render each (once per search). */
static t2s_status candidate_colours(search *q)
{
    enum { SIZE = 32 };
    if (q->cand_rgb) return T2S_OK;
    stz_ctx *c = q->c;
    const uint32_t n = t2s_matlib_count(q->lib), batch = t2s_matlib_max_batch(q->lib, SIZE) < 64 ? t2s_matlib_max_batch(q->lib, SIZE) : 64;
    const uint32_t hw = SIZE * SIZE;
    q->cand_rgb = malloc(sizeof(float) * 3 * n);
    float *px = malloc(sizeof(float) * 3 * hw * batch);
    gpu_buf b = { 0 };
    t2s_status s = q->cand_rgb && px ? gpu_alloc(c->gpu, (uint64_t)batch * 3 * hw * 4, &b) : T2S_NOMEM("allocation");
    for (uint32_t first = 0; s == T2S_OK && first < n; first += batch) {
        uint32_t k = n - first < batch ? n - first : batch;
        s = t2s_matlib_render_batch(q->lib, first, k, SIZE, b);
        if (s == T2S_OK) s = gpu_download(c->gpu, b, 0, px, (uint64_t)k * 3 * hw * 4);
        for (uint32_t i = 0; s == T2S_OK && i < k; i++)
            for (int ch = 0; ch < 3; ch++) {
                double sum = 0;
                for (uint32_t p = 0; p < hw; p++) sum += px[((size_t)i * 3 + ch) * hw + p];
                q->cand_rgb[3 * (first + i) + ch] = (float)(sum / hw);
            }
    }
    gpu_free(c->gpu, &b);
    free(px);
    return s;
}

typedef struct ranked {
    float d;
    uint32_t index;
} ranked;

static int ranked_cmp(const void *a, const void *b)
{
    const ranked *x = a, *y = b;
    return x->d < y->d ? -1 : x->d > y->d ? 1 : x->index < y->index ? -1 : x->index > y->index;
}

/* A library offers the target's wall colour in a few of its hundreds of candidates at most, and
 * a seeded subset of them rarely holds one: the scan then picks whatever comes closest in hue,
 * a dark brick for a beige paint. With the region term the subset is drawn by colour instead:
 * half of it the candidates whose mean colour, shaded as the group's pixels are (the mean of the
 * white indicator render, group_mask), is nearest (CIE76) to the dominant colour of the group's
 * band of the target, the other half the seeded subset's first candidates not already in (so
 * other looks still compete). Deterministic: the renders, shading and ranking repeat exactly, so
 * a resumed scan walks the same list. */
static t2s_status rank_candidates(search *q, group *g)
{
    const t2s_settings *S = q->c->S;
    const uint32_t n_lib = t2s_matlib_count(q->lib), surfaces = S->structure_any_surface ? 0 : g->surfaces;
    uint32_t *all = malloc(sizeof(uint32_t) * n_lib);
    if (!all) return T2S_NOMEM("allocation");
    const uint32_t n_all = t2s_matlib_candidates(q->lib, surfaces, 0, S->seed, all);
    if (n_all <= g->n_cand) { /* every suiting candidate is tried anyway */
        free(all);
        return T2S_OK;
    }
    t2s_status s = candidate_colours(q);
    /* the group's mean shading: its white indicator render (q->himg, sRGB) over its pixels */
    const uint32_t hw = q->size * q->size;
    double shade = 0, cnt = 0;
    for (uint32_t b = 0; s == T2S_OK && b < q->n_poses; b++)
        for (uint32_t p = 0; p < hw; p++) {
            float m = q->mask[(size_t)b * hw + p];
            if (m > 0) shade += m * t2s_srgb_to_linear(q->himg[(size_t)b * 3 * hw + p]), cnt += m;
        }
    shade = cnt > 0 ? shade / cnt : 1.0;
    ranked *r = s == T2S_OK ? malloc(sizeof(ranked) * n_all) : NULL;
    if (s == T2S_OK && !r) s = T2S_NOMEM("allocation");
    for (uint32_t i = 0; s == T2S_OK && i < n_all; i++) {
        float lin[3], lab[3];
        for (int ch = 0; ch < 3; ch++) lin[ch] = (float)(q->cand_rgb[3 * all[i] + ch] * shade);
        t2s_linear_to_lab(lin, lab);
        r[i] = (ranked){ sqrtf(lab_d2(lab, q->region_lab[g->rank])), all[i] };
    }
    if (s == T2S_OK) {
        qsort(r, n_all, sizeof *r, ranked_cmp);
        const uint32_t k = g->n_cand, near = k / 2;
        uint8_t *taken = calloc(n_lib, 1);
        uint32_t *cand = malloc(sizeof(uint32_t) * n_lib);
        if (!taken || !cand) s = T2S_NOMEM("allocation");
        uint32_t m = 0;
        for (uint32_t i = 0; s == T2S_OK && i < near; i++) cand[m++] = r[i].index, taken[r[i].index] = 1;
        for (uint32_t i = 0; s == T2S_OK && i < g->n_cand && m < k; i++) /* the seeded subset, in its order */
            if (!taken[g->cand[i]]) cand[m++] = g->cand[i], taken[g->cand[i]] = 1;
        for (uint32_t i = near; s == T2S_OK && m < k; i++) /* only when the subset overlapped the nearest */
            if (!taken[r[i].index]) cand[m++] = r[i].index, taken[r[i].index] = 1;
        if (s == T2S_OK) free(g->cand), g->cand = cand, cand = NULL;
        free(taken), free(cand);
    }
    free(r), free(all);
    return s;
}

/* Mean CLIP distance of the current renders to the prompt. */
static t2s_status clip_term(search *q, double *out)
{
    const int d_n = q->clip->proj_dim;
    T2S_TRY(gpu_download(q->c->gpu, q->gimg, 0, q->img, (uint64_t)q->n_poses * q->size * q->size * 12));
    T2S_TRY(clip_gpu_encode_images(q->clip->model, q->img, q->n_poses, q->emb));
    double lc = 0;
    for (uint32_t b = 0; b < q->n_poses; b++) {
        double dot = 0, nn = 0;
        for (int d = 0; d < d_n; d++) {
            dot += (double)q->emb[b * d_n + d] * q->text[d];
            nn += (double)q->emb[b * d_n + d] * q->emb[b * d_n + d];
        }
        lc += 1.0 - dot / (sqrt(nn) > 1e-12 ? sqrt(nn) : 1e-12);
    }
    *out = lc / q->n_poses;
    return T2S_OK;
}

/* The fine contrast of the group's pixels in the renders (q->himg, planar sRGB; q->mask),
 * over all poses. */
static t2s_status group_contrast(search *q, double *out)
{
    const uint32_t hw = q->size * q->size;
    float *l = q->cov; /* free while the group is scored: group_mask is done with it */
    t2s_contrast_clear(&q->acc);
    for (uint32_t b = 0; b < q->n_poses; b++) {
        const float *img = q->himg + (size_t)b * 3 * hw;
        for (uint32_t p = 0; p < hw; p++) l[p] = t2s_srgb_lstar(img[p], img[hw + p], img[2 * hw + p]);
        T2S_TRY(t2s_contrast_add(&q->acc, l, q->mask + (size_t)b * hw, q->size, q->size, contrast_radius(q->size), CONTRAST_COVER));
    }
    *out = t2s_contrast_quantile(&q->acc, CONTRAST_QUANTILE);
    return T2S_OK;
}

/* The score of the room as it is painted now without the region term (L_hist + 0.2 L_clip, the
 * paper's), and the group's L_region (NAN when the term is off). With the region term the
 * device histograms the group's pixels only, and the histogram of the whole renders is put
 * together here: the histogram is a sum over pixels, so the whole one is the rest's (fixed
 * while the group tries candidates, group_mask) plus the group's, each its normalised
 * histogram times its mass: H = (m_r·H_r + m_g·H_g) / (m_r + m_g). */
static t2s_status score_room(search *q, float *global, float *region)
{
    float lh;
    T2S_TRY(gpu_seq_run(q->seq));
    *region = NAN;
    if (q->rhist) {
        const uint32_t hw = q->size * q->size;
        T2S_TRY(gpu_download(q->c->gpu, q->grloss, 0, region, 4));
        T2S_TRY(gpu_download(q->c->gpu, q->grhist, 0, q->h_grp, T2S_HIST_SIZE * 4));
        T2S_TRY(gpu_download(q->c->gpu, q->gimg, 0, q->himg, (uint64_t)q->n_poses * hw * 12));
        double m_g = hist_mass(q->himg, q->mask, q->n_poses, hw), m = q->m_rest + m_g + T2S_HIST_EPS, d = 0;
        for (int k = 0; k < T2S_HIST_SIZE; k++) {
            double h = (q->m_rest * q->h_rest[k] + m_g * q->h_grp[k]) / m, e = sqrt(h) - sqrt((double)q->c->target_hist[k]);
            d += e * e;
        }
        lh = (float)(sqrt(d) / sqrt(2.0));
        if (q->contrast_on) T2S_TRY(group_contrast(q, &q->contrast));
    } else {
        T2S_TRY(gpu_download(q->c->gpu, q->gloss, 0, &lh, 4));
    }
    t2s_loss_sum score = { 0 };
    t2s_loss_add(&score, 1.0, lh);
    if (q->clip) {
        double lc;
        T2S_TRY(clip_term(q, &lc));
        t2s_loss_add(&score, q->c->S->structure_clip_weight, (float)lc);
    }
    *global = t2s_loss_value(&score);
    return T2S_OK;
}

/* L_pattern: how far the group's fine contrast in the renders is from its band's surface in the
 * target, as a ratio (a plain plaster against a plain wall scores about 0, a brick against it
 * about 1, and the other way round alike). C0 keeps the faint grain of plain surfaces, of which
 * the ratio would be mostly noise, from counting. */
#define PATTERN_C0 0.25
static double pattern_loss(const search *q, const group *g)
{
    if (!q->contrast_on) return 0.0;
    return fabs(log((q->contrast + PATTERN_C0) / (q->region_contrast[g->rank] + PATTERN_C0)));
}

/* Record the group's pick (-1: the neutral default) on every element of it, and in the log. */
static t2s_status record_choice(search *q, const group *g, int index, float score, float region, double share)
{
    stz_ctx *c = q->c;
    for (uint32_t e = 0; e < g->n_el; e++) {
        uint32_t j = g->el[e];
        stz_structure_choice *ch = &c->structure[j];
        ch->material = index;
        ch->score = score;
        ch->region_loss = region;
        if (index < 0) snprintf(ch->name, sizeof ch->name, "%s", STZ_DEFAULT_MATERIAL);
        else T2S_TRY(t2s_matlib_name(q->lib, (uint32_t)index, ch->name, sizeof ch->name));
        stz_structure_reset(c, j); /* re-made from the full-size texture when next needed */
        cJSON *ev = cJSON_CreateObject();
        cJSON_AddStringToObject(ev, "element", c->scene.structure[j].name);
        cJSON_AddStringToObject(ev, "class", t2s_structure_class_name(c->scene.structure[j].cls));
        cJSON_AddStringToObject(ev, "group", g->name);
        cJSON_AddStringToObject(ev, "material", ch->name);
        cJSON_AddStringToObject(ev, "family", stz_material_family(c, ch->material));
        cJSON_AddNumberToObject(ev, "index", ch->material);
        cJSON_AddNumberToObject(ev, "score", score);
        if (isfinite(region)) cJSON_AddNumberToObject(ev, "region_loss", region);
        else cJSON_AddNullToObject(ev, "region_loss");
        cJSON_AddNumberToObject(ev, "region_weight", q->rhist ? q->region_w : 0.0);
        if (q->contrast_on && isfinite(region)) {
            cJSON_AddNumberToObject(ev, "pattern_loss", pattern_loss(q, g));
            cJSON_AddNumberToObject(ev, "contrast", q->contrast);
            cJSON_AddNumberToObject(ev, "target_contrast", q->region_contrast[g->rank]);
            cJSON_AddNumberToObject(ev, "pattern_weight", q->pattern_w);
        }
        cJSON_AddNumberToObject(ev, "pixel_share", share); /* the group's share of the scoring renders */
        if (q->rhist) cJSON_AddNumberToObject(ev, "target_share", q->region_share[g->rank]); /* of its band */
        cJSON_AddNumberToObject(ev, "candidates", g->n_cand);
        cJSON_AddBoolToObject(ev, "seen", index >= 0);
        t2s_runlog_event(&c->log, "structure_choice", ev);
    }
    return T2S_OK;
}

/* Try every candidate of the group on all its elements at once; keep the best there. A group
 * no scoring pose sees (a ceiling above every view of a few low poses) would score the same
 * for every candidate and the pick would be an arbitrary first one, so it keeps the neutral
 * default instead, which is what a ceiling nobody looked at should be; its candidates are not
 * tried (the room is scored once, with the default, for the record: the score every candidate
 * would have had). When every candidate still scores the same, the same holds. A group with a
 * single candidate takes it, seen or not, as before. */
/* The scan in progress, checkpointed after every scored candidate (entries structure.scan*):
 * the group being scanned, how many of its candidates are scored, the best and worst score so
 * far with the best's index and region loss, and every element's pick so far (the groups
 * before it are finished). A candidate's score depends only on the room as painted (the
 * groups before with their picks, the rest with their look before the search), so a resumed
 * scan repaints the finished groups and continues with the next candidate. */
typedef struct scan_state {
    uint32_t group, next;
    float best, worst, best_region;
    int32_t best_i;
} scan_state;

enum { SCAN_WORDS = 6 };

static t2s_status save_scan(stz_ctx *c, void *user)
{
    const scan_state *st = user;
    const uint32_t n = c->scene.n_structure;
    uint32_t w[SCAN_WORDS] = {st->group, st->next, 0, 0, 0, (uint32_t)st->best_i};
    memcpy(&w[2], &st->best, 4), memcpy(&w[3], &st->worst, 4), memcpy(&w[4], &st->best_region, 4);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, "structure.scan", w, sizeof w));
    int32_t *idx = malloc(sizeof(int32_t) * n);
    float *sr = malloc(sizeof(float) * 2 * n);
    t2s_status s = idx && sr ? T2S_OK : T2S_NOMEM("malloc(scan picks)");
    for (uint32_t j = 0; s == T2S_OK && j < n; j++)
        idx[j] = c->structure[j].material, sr[j] = c->structure[j].score, sr[n + j] = c->structure[j].region_loss;
    if (s == T2S_OK) s = t2s_ckpt_put(&c->ckpt, "structure.scan.picks", idx, sizeof(int32_t) * n);
    if (s == T2S_OK) s = t2s_ckpt_put(&c->ckpt, "structure.scan.scores", sr, sizeof(float) * 2 * n);
    free(idx), free(sr);
    return s;
}

/* The checkpointed scan, when there is one: the picks of the finished groups back on their
 * elements and painted, and *st where the scan goes on (group 0, candidate 0: none saved). */
static t2s_status restore_scan(search *q, const group *g, uint32_t n_groups, scan_state *st)
{
    stz_ctx *c = q->c;
    const uint32_t n = c->scene.n_structure;
    st->group = 0, st->next = 0;
    const t2s_ckpt_entry *e = t2s_ckpt_get(&c->ckpt, "structure.scan");
    if (!e) return T2S_OK;
    uint32_t w[SCAN_WORDS];
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, "structure.scan", w, sizeof w, c->ckpt_path));
    int32_t *idx = malloc(sizeof(int32_t) * (n ? n : 1));
    float *sr = malloc(sizeof(float) * 2 * (n ? n : 1));
    t2s_status s = idx && sr ? T2S_OK : T2S_NOMEM("malloc(scan picks)");
    if (s == T2S_OK) s = t2s_ckpt_read_exact(&c->ckpt, "structure.scan.picks", idx, sizeof(int32_t) * n, c->ckpt_path);
    if (s == T2S_OK) s = t2s_ckpt_read_exact(&c->ckpt, "structure.scan.scores", sr, sizeof(float) * 2 * n, c->ckpt_path);
    if (s == T2S_OK && (w[0] >= n_groups || w[1] > g[w[0]].n_cand))
        s = t2s_fail(T2S_E_INPUT, "%s: structure scan state does not fit this scene", c->ckpt_path);
    for (uint32_t gi = 0; s == T2S_OK && gi < w[0]; gi++) {
        for (uint32_t e2 = 0; s == T2S_OK && e2 < g[gi].n_el; e2++) {
            uint32_t j = g[gi].el[e2];
            stz_structure_choice *ch = &c->structure[j];
            ch->material = idx[j], ch->score = sr[j], ch->region_loss = sr[n + j];
            if (idx[j] < 0) snprintf(ch->name, sizeof ch->name, "%s", STZ_DEFAULT_MATERIAL);
            else s = t2s_matlib_name(q->lib, (uint32_t)idx[j], ch->name, sizeof ch->name);
            stz_structure_reset(c, j);
        }
        if (s == T2S_OK) s = paint_group(q, &g[gi], idx[g[gi].el[0]]); /* the elements that follow see the pick */
    }
    free(idx), free(sr);
    T2S_TRY(s);
    st->group = w[0], st->next = w[1], st->best_i = (int32_t)w[5];
    memcpy(&st->best, &w[2], 4), memcpy(&st->worst, &w[3], 4), memcpy(&st->best_region, &w[4], 4);
    return T2S_OK;
}

static t2s_status choose_group(search *q, group *g, uint32_t gi, const scan_state *resume, uint32_t *scored)
{
    char item[120];
    if (g->n_el > 1) snprintf(item, sizeof item, "%s x%u", g->name, g->n_el); /* the progress column is narrow */
    else snprintf(item, sizeof item, "%s", g->name);
    double share;
    T2S_TRY(group_mask(q, g, &share));
    if (q->rhist && share > 0) T2S_TRY(rank_candidates(q, g));
    /* Floors have no pattern term: the floor band of a photograph sees the floor at grazing
     * angles, which blurs and compresses its pattern (wood grain, board joints) far more than
     * the renders' views do, so a wooden floor would lose to a plain one. */
    q->contrast_on = q->rhist && q->pattern_w > 0 && g->rank != 0;
    float best = INFINITY, worst = -INFINITY, best_region = NAN;
    int best_i = (int)g->cand[0];
    uint32_t k0 = 0;
    if (resume) best = resume->best, worst = resume->worst, best_region = resume->best_region, best_i = resume->best_i, k0 = resume->next;
    if (share == 0 && g->n_cand > 1) {
        float region; /* of no pixels: meaningless, left out */
        T2S_TRY(paint_group(q, g, -1));
        T2S_TRY(score_room(q, &best, &region)); /* the same for every candidate: the group is not in it */
        t2s_runlog_progress(&q->c->log, "structure", item, (int)g->n_cand, (int)g->n_cand, best);
        return record_choice(q, g, -1, best, NAN, share);
    }
    for (uint32_t k = k0; k < g->n_cand; k++) {
        float score, region;
        T2S_TRY(paint_group(q, g, (int)g->cand[k]));
        T2S_TRY(score_room(q, &score, &region));
        if (share == 0) region = NAN; /* of no pixels (a lone candidate nobody sees) */
        if (isfinite(region)) {
            t2s_loss_sum sum = { 0 };
            t2s_loss_add(&sum, 1.0, score);
            t2s_loss_add(&sum, q->region_w, region);
            t2s_loss_add(&sum, q->pattern_w, pattern_loss(q, g));
            score = t2s_loss_value(&sum);
        }
        if (score < best) best = score, best_i = (int)g->cand[k], best_region = region;
        worst = fmaxf(worst, score);
        t2s_runlog_progress(&q->c->log, "structure", item, (int)k + 1, (int)g->n_cand, best);
        if (k + 1 < g->n_cand) {
            scan_state st = {gi, k + 1, best, worst, best_region, best_i};
            ++*scored;
            T2S_TRY(stz_maybe_checkpoint(q->c, "structure", (int)*scored, q->c->S->checkpoint_every, save_scan, &st));
        }
    }
    if (g->n_cand > 1 && worst == best) best_i = -1, best_region = NAN;
    T2S_TRY(paint_group(q, g, best_i)); /* the elements that follow see the pick */
    if (q->contrast_on && isfinite(best_region)) { /* the pick's contrast for the log (a resumed scan did not keep it) */
        T2S_TRY(gpu_seq_run(q->seq));
        T2S_TRY(gpu_download(q->c->gpu, q->gimg, 0, q->himg, (uint64_t)q->n_poses * q->size * q->size * 12));
        T2S_TRY(group_contrast(q, &q->contrast));
    }
    return record_choice(q, g, best_i, best, best_region, share);
}

t2s_status stz_structure_search(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    search q = { .c = c, .clip = c->clip, .n_el = c->scene.n_structure, .n_poses = (uint32_t)S->structure_poses,
                 .region_w = S->structure_region_weight, .pattern_w = S->structure_pattern_weight };
    q.size = q.clip ? (uint32_t)q.clip->image_size : (uint32_t)S->structure_size;
    T2S_TRY(stz_room_library(c, &q.lib));
    group *g = NULL;
    uint32_t n_groups = 0;
    T2S_TRY(build_groups(c, &g, &n_groups));
    t2s_status s = T2S_OK;
    for (uint32_t gi = 0; gi < n_groups && s == T2S_OK; gi++) s = pick_candidates(q.lib, S, &g[gi]);
    if (s == T2S_OK) s = alloc_textures(&q);
    if (s == T2S_OK) s = search_setup(&q);
    if (s == T2S_OK) s = stz_check_stop(c, "structure");
    scan_state resume = {0};
    if (s == T2S_OK) s = restore_scan(&q, g, n_groups, &resume);
    uint32_t scored = 0;
    for (uint32_t gi = resume.group; gi < n_groups && s == T2S_OK; gi++) {
        const int inside = gi == resume.group && resume.next > 0;
        s = choose_group(&q, &g[gi], gi, inside ? &resume : NULL, &scored);
        /* a finished group is a unit of work too: time-based and stop checkpoints between groups */
        scan_state st = {gi + 1, 0, INFINITY, -INFINITY, NAN, 0};
        if (s == T2S_OK && gi + 1 < n_groups)
            s = stz_maybe_checkpoint(c, "structure", (int)++scored, S->checkpoint_every, save_scan, &st);
    }
    search_free(&q);
    groups_free(g, n_groups);
    return s;
}

/* Stage 1's material search (stage_structure.h; the stage itself: stage_structure.c; what it
 * scores on: stage_structure_setup.c). Elements form groups that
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

static float lab_d2(const float *a, const float *b)
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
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
            T2S_TRY(structure_candidate_texture(q, index, &k));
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
    double sum = 0, shade = 0;
    for (uint32_t b = 0; b < q->n_poses; b++)
        for (uint32_t p = 0; p < hw; p++) {
            float m = q->himg[(size_t)b * 3 * hw + p] > 0.35f ? q->cov[(size_t)b * hw + p] : 0.0f;
            q->mask[(size_t)b * hw + p] = m;
            sum += m;
            shade += m * t2s_srgb_to_linear(q->himg[(size_t)b * 3 * hw + p]);
        }
    *share = sum / (double)px;
    q->group_shade = sum > 0 ? shade / sum : NAN;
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
    q->cand_spread = malloc(sizeof(float) * n);
    float *px = malloc(sizeof(float) * 3 * hw * batch);
    gpu_buf b = { 0 };
    t2s_status s = q->cand_rgb && q->cand_spread && px ? gpu_alloc(c->gpu, (uint64_t)batch * 3 * hw * 4, &b) : T2S_NOMEM("allocation");
    for (uint32_t first = 0; s == T2S_OK && first < n; first += batch) {
        uint32_t k = n - first < batch ? n - first : batch;
        s = t2s_matlib_render_batch(q->lib, first, k, SIZE, b);
        if (s == T2S_OK) s = gpu_download(c->gpu, b, 0, px, (uint64_t)k * 3 * hw * 4);
        for (uint32_t i = 0; s == T2S_OK && i < k; i++) {
            for (int ch = 0; ch < 3; ch++) {
                double sum = 0;
                for (uint32_t p = 0; p < hw; p++) sum += px[((size_t)i * 3 + ch) * hw + p];
                q->cand_rgb[3 * (first + i) + ch] = (float)(sum / hw);
            }
            double l1 = 0, l2 = 0;
            for (uint32_t p = 0; p < hw; p++) {
                float lin[3] = { px[((size_t)i * 3) * hw + p], px[((size_t)i * 3 + 1) * hw + p], px[((size_t)i * 3 + 2) * hw + p] }, lab[3];
                t2s_linear_to_lab(lin, lab);
                l1 += lab[0], l2 += (double)lab[0] * lab[0];
            }
            q->cand_spread[first + i] = (float)sqrt(fmax(0.0, l2 / hw - (l1 / hw) * (l1 / hw)));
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
    const uint32_t n_all = t2s_matlib_candidates_in_room(q->lib, surfaces, q->room, 0, S->seed, all);
    if (n_all <= g->n_cand) { /* every suiting candidate is tried anyway */
        free(all);
        return T2S_OK;
    }
    t2s_status s = candidate_colours(q);
    /* the group's mean shading: its white indicator render over its pixels (group_mask; q->himg
     * holds the room's render by now, whose colours would count the current look twice) */
    const double shade = isfinite(q->group_shade) ? q->group_shade : 1.0;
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

/* L_lightness of the group's pixels in the renders (q->himg, q->mask) against its band's surface. */
static double group_lightness(search *q, int rank)
{
    const uint32_t hw = q->size * q->size;
    memset(q->h_light, 0, sizeof q->h_light);
    for (uint32_t b = 0; b < q->n_poses; b++) {
        const float *img = q->himg + (size_t)b * 3 * hw, *m = q->mask + (size_t)b * hw;
        for (uint32_t p = 0; p < hw; p++)
            if (m[p] > 0) structure_lstar_add(q->h_light, t2s_srgb_lstar(img[p], img[hw + p], img[2 * hw + p]), m[p]);
    }
    structure_lstar_normalise(q->h_light);
    return structure_lightness_loss(q->h_light, q->region_lhist[rank]);
}

/* The median L*C*h of the group's pixels in the renders scored last (q->himg, q->mask). */
static t2s_status group_lch(search *q, float lch[3])
{
    const uint32_t hw = q->size * q->size;
    structure_lab_list list = { 0 };
    t2s_status s = T2S_OK;
    for (uint32_t b = 0; s == T2S_OK && b < q->n_poses; b++) {
        const float *img = q->himg + (size_t)b * 3 * hw, *m = q->mask + (size_t)b * hw;
        for (uint32_t p = 0; s == T2S_OK && p < hw; p++)
            if (m[p] > 0) {
                float lin[3] = { t2s_srgb_to_linear(img[p]), t2s_srgb_to_linear(img[hw + p]), t2s_srgb_to_linear(img[2 * hw + p]) };
                s = structure_lab_list_add(&list, lin);
            }
    }
    if (s == T2S_OK) s = structure_lab_list_lch(&list, lch);
    structure_lab_list_free(&list);
    return s;
}

/* The median L*C*h of a candidate's own texture (its albedo, as the swatch shows it). */
static t2s_status swatch_lch(search *q, int index, float lch[3])
{
    int32_t k;
    T2S_TRY(structure_candidate_texture(q, index, &k));
    const t2s_image *t = &q->tex[k]; /* linear */
    structure_lab_list list = { 0 };
    t2s_status s = T2S_OK;
    for (uint32_t p = 0; s == T2S_OK && p < t->w * t->h; p++) s = structure_lab_list_add(&list, t->px + 4 * (size_t)p);
    if (s == T2S_OK) s = structure_lab_list_lch(&list, lch);
    structure_lab_list_free(&list);
    return s;
}

/* The score of the room as it is painted now without the region term (L_hist + 0.2 L_clip, the
 * paper's), and the group's L_region (NAN when the term is off). With the region term the
 * device histograms the group's pixels only, and the histogram of the whole renders is put
 * together here: the histogram is a sum over pixels, so the whole one is the rest's (fixed
 * while the group tries candidates, group_mask) plus the group's, each its normalised
 * histogram times its mass: H = (m_r·H_r + m_g·H_g) / (m_r + m_g). */
static t2s_status score_room(search *q, int g_rank, float *global, float *region)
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
        if (q->light_on) q->lightness = group_lightness(q, g_rank);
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

static void add_lch(cJSON *ev, const char *key, const float lch[3])
{
    const double v[3] = { round(lch[0] * 10) / 10, round(lch[1] * 10) / 10, round(lch[2] * 10) / 10 };
    cJSON_AddItemToObject(ev, key, cJSON_CreateDoubleArray(v, 3));
}

/* How a pick was scored, for the log: "renders" (the scoring renders see the group), "band"
 * (none does: against the target's band alone, choose_by_band) or "single" (one candidate);
 * the median L*C*h of the pick in the renders (when seen) and of its swatch. */
typedef struct pick_info {
    const char *scored_by;
    int seen_lch, swatch;
    float render_lch[3], swatch_lch[3];
} pick_info;

/* Record the group's pick (-1: the neutral default) on every element of it, and in the log. */
static t2s_status record_choice(search *q, const group *g, int index, float score, float region, double share,
                                const pick_info *pi)
{
    stz_ctx *c = q->c;
    for (uint32_t e = 0; e < g->n_el; e++) {
        uint32_t j = g->el[e];
        stz_structure_choice *ch = &c->structure[j];
        ch->material = index;
        ch->score = score;
        ch->region_loss = region;
        ch->band_scored = !strcmp(pi->scored_by, "band");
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
        if (q->light_on && isfinite(region)) {
            cJSON_AddNumberToObject(ev, "lightness_loss", q->lightness);
            cJSON_AddNumberToObject(ev, "lightness_weight", q->lightness_w);
        }
        cJSON_AddStringToObject(ev, "scored_by", pi->scored_by);
        if (q->have_bands) add_lch(ev, "target_lch", q->region_lch[g->rank]);
        if (pi->seen_lch) add_lch(ev, "render_lch", pi->render_lch);
        if (pi->swatch) add_lch(ev, "swatch_lch", pi->swatch_lch);
        if (share > 0) cJSON_AddNumberToObject(ev, "shade", q->group_shade); /* its mean linear shading in them */
        cJSON_AddNumberToObject(ev, "pixel_share", share); /* the group's share of the scoring renders */
        if (q->rhist) cJSON_AddNumberToObject(ev, "target_share", q->region_share[g->rank]); /* of its band */
        cJSON_AddNumberToObject(ev, "candidates", g->n_cand);
        cJSON_AddBoolToObject(ev, "seen", share > 0);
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

/* A group no scoring pose sees (the ceiling above the few low poses of the fast preset): every
 * candidate would score the same in the renders, and a neutral default is what a person would
 * never choose for a room they style after a photograph (a near-black ceiling in the 3D view). It
 * is scored against its band of the target alone: the colour distance (CIE76 / 100) of each
 * suiting candidate's mean colour, shaded as the scene poses shade a wall (BAND_SHADE), to the band's
 * surface colour, plus its own L* spread / 100 so that among equals the plainest wins (a pattern
 * nobody can compare should not be guessed). All suiting candidates are tried: it costs one small
 * render each, once per search. */
#define BAND_SHADE 0.86f /* services/room.c's MATCH_SHADE */
static t2s_status choose_by_band(search *q, group *g, const char *item)
{
    const t2s_settings *S = q->c->S;
    T2S_TRY(structure_band_colours(q));
    T2S_TRY(candidate_colours(q));
    const uint32_t n_lib = t2s_matlib_count(q->lib);
    uint32_t *all = malloc(sizeof(uint32_t) * (n_lib ? n_lib : 1));
    if (!all) return T2S_NOMEM("allocation");
    const uint32_t n_all = t2s_matlib_candidates(q->lib, S->structure_any_surface ? 0 : g->surfaces, 0, S->seed, all);
    float best = INFINITY;
    int best_i = (int)g->cand[0];
    for (uint32_t i = 0; i < n_all; i++) {
        float lin[3], lab[3];
        for (int ch = 0; ch < 3; ch++) lin[ch] = q->cand_rgb[3 * all[i] + ch] * BAND_SHADE;
        t2s_linear_to_lab(lin, lab);
        const float score = sqrtf(lab_d2(lab, q->region_lab[g->rank])) / 100.0f + q->cand_spread[all[i]] / 100.0f;
        if (score < best || (score == best && (int)all[i] < best_i)) best = score, best_i = (int)all[i];
    }
    free(all);
    t2s_runlog_progress(&q->c->log, "structure", item, (int)g->n_cand, (int)g->n_cand, best);
    T2S_TRY(paint_group(q, g, best_i)); /* the elements that follow see the pick */
    pick_info pi = { .scored_by = "band", .swatch = 1 };
    T2S_TRY(swatch_lch(q, best_i, pi.swatch_lch));
    const int light_on = q->light_on;
    q->light_on = 0; /* no renders of it: no lightness term to log */
    t2s_status s = record_choice(q, g, best_i, best, NAN, 0.0, &pi);
    q->light_on = light_on;
    return s;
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
    q->light_on = q->rhist && q->lightness_w > 0;
    float best = INFINITY, worst = -INFINITY, best_region = NAN;
    int best_i = (int)g->cand[0];
    uint32_t k0 = 0;
    if (resume) best = resume->best, worst = resume->worst, best_region = resume->best_region, best_i = resume->best_i, k0 = resume->next;
    if (share == 0 && g->n_cand > 1) return choose_by_band(q, g, item);
    for (uint32_t k = k0; k < g->n_cand; k++) {
        float score, region;
        T2S_TRY(paint_group(q, g, (int)g->cand[k]));
        T2S_TRY(score_room(q, g->rank, &score, &region));
        if (share == 0) region = NAN; /* of no pixels (a lone candidate nobody sees) */
        if (isfinite(region)) {
            t2s_loss_sum sum = { 0 };
            t2s_loss_add(&sum, 1.0, score);
            t2s_loss_add(&sum, q->region_w, region);
            t2s_loss_add(&sum, q->pattern_w, pattern_loss(q, g));
            if (q->light_on) t2s_loss_add(&sum, q->lightness_w, (float)q->lightness);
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
    pick_info pi = { .scored_by = g->n_cand > 1 ? "renders" : "single" };
    if (share > 0) { /* the pick's contrast, lightness and L*C*h for the log (a resumed scan did not keep them) */
        T2S_TRY(gpu_seq_run(q->seq));
        T2S_TRY(gpu_download(q->c->gpu, q->gimg, 0, q->himg, (uint64_t)q->n_poses * q->size * q->size * 12));
        if (q->contrast_on && isfinite(best_region)) T2S_TRY(group_contrast(q, &q->contrast));
        if (q->light_on && isfinite(best_region)) q->lightness = group_lightness(q, g->rank);
        T2S_TRY(group_lch(q, pi.render_lch));
        pi.seen_lch = 1;
    }
    if (best_i >= 0) {
        T2S_TRY(swatch_lch(q, best_i, pi.swatch_lch));
        pi.swatch = 1;
    }
    return record_choice(q, g, best_i, best, best_region, share, &pi);
}

t2s_status stz_structure_search(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    search q = { .c = c, .clip = c->clip, .n_el = c->scene.n_structure, .n_poses = (uint32_t)S->structure_poses,
                 .region_w = S->structure_region_weight, .pattern_w = S->structure_pattern_weight,
                 .lightness_w = S->structure_lightness_weight };
    q.size = q.clip ? (uint32_t)q.clip->image_size : (uint32_t)S->structure_size;
    T2S_TRY(stz_room_library(c, &q.lib));
    group *g = NULL;
    uint32_t n_groups = 0;
    T2S_TRY(structure_groups_build(c, &g, &n_groups));
    q.room = structure_room(c);
    t2s_status s = T2S_OK;
    for (uint32_t gi = 0; gi < n_groups && s == T2S_OK; gi++) s = structure_pick_candidates(q.lib, S, q.room, &g[gi]);
    if (s == T2S_OK) s = structure_alloc_textures(&q);
    if (s == T2S_OK) s = structure_search_setup(&q);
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
    structure_search_free(&q);
    structure_groups_free(g, n_groups);
    return s;
}

/* What stage 1's material search scores on (stage_structure.h): the groups of elements that
 * share a material, with their candidates; the bare room as one mesh with every element's
 * current look, its views and visibility, the recorded shade + L_hist sequence, and the
 * target's floor, wall and ceiling regions (histogram, dominant colour, fine contrast) for the
 * region and pattern terms. The search itself: stage_structure_search.c. */
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/colour.h"
#include "core/log.h"
#include "core/rng.h"
#include "io/room_type.h"
#include "style/loss/hist.h"
#include "style/loss/surface_contrast.h"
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

void structure_groups_free(group *g, uint32_t n)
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
t2s_status structure_groups_build(const stz_ctx *c, group **out, uint32_t *n_out)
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
            if (!g[n++].el) { structure_groups_free(g, n); return T2S_NOMEM("allocation"); }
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

int structure_room(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    if (!S->structure_room_aware || S->structure_any_surface) return T2S_ROOM_UNKNOWN;
    const t2s_scene *sc = &c->scene;
    const int known = sc->room_from != NULL;
    cJSON *ev = cJSON_CreateObject();
    cJSON_AddStringToObject(ev, "room", known ? t2s_room_type_name(sc->room) : "unknown");
    cJSON_AddStringToObject(ev, "from", known ? sc->room_from : sc->room_key ? "room (not a room type)" : "none");
    t2s_runlog_event(&c->log, "room", ev);
    if (!known) {
        char list[256];
        t2s_room_type_list(list, sizeof list, ", ");
        if (sc->room_key)
            T2S_WARN("%s: room \"%s\" is not a room type (%s): the structure candidates follow the class rules alone",
                     sc->path, sc->room_key, list);
        else
            T2S_WARN("%s: room type unknown (no \"room\" key and no room word in a scene_text): the structure candidates "
                     "follow the class rules alone", sc->path);
    }
    return known ? sc->room : T2S_ROOM_UNKNOWN;
}

/* The group's candidates: what suits its surfaces (all with structure.any_surface) in the room
 * type, or the seeded subset structure.candidates of it. */
t2s_status structure_pick_candidates(const t2s_matlib *lib, const t2s_settings *S, int room, group *g)
{
    uint32_t surfaces = S->structure_any_surface ? 0 : g->surfaces;
    g->cand = malloc(sizeof(uint32_t) * t2s_matlib_count(lib));
    if (!g->cand) return T2S_NOMEM("allocation");
    g->n_cand = t2s_matlib_candidates_in_room(lib, surfaces, room, S->structure_candidates, S->seed, g->cand);
    /* cannot happen with the procedural families (planks and concrete suit every surface) */
    if (g->n_cand == 0) return t2s_fail(T2S_E_INPUT, "structure group '%s': no material suits its surfaces", g->name);
    return T2S_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* the scoring set-up: the bare room, its views, the shading + L_hist sequence                */

void structure_search_free(search *q)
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
    free(q->cand_rgb), free(q->cand_spread);
}

/* The small textures of the candidates, rendered when a candidate is first painted (a resumed
 * scan renders only what it still tries, and the set-up before the first candidate is short). */
t2s_status structure_alloc_textures(search *q)
{
    const uint32_t total = t2s_matlib_count(q->lib);
    q->slot = malloc(sizeof(int32_t) * (total ? total : 1));
    q->tex = calloc(total ? total : 1, sizeof *q->tex);
    q->tile = calloc(total ? total : 1, sizeof *q->tile);
    if (!q->slot || !q->tex || !q->tile) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < total; i++) q->slot[i] = -1;
    return T2S_OK;
}

t2s_status structure_candidate_texture(search *q, int index, int32_t *slot)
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

static t2s_status band_contrast(search *q, const t2s_image *band, int r, double *out)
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
    t2s_status s = l && mask ? stz_surface_mask(&small, r, mask, &share, NULL, NULL) : T2S_NOMEM("allocation");
    for (uint32_t p = 0; s == T2S_OK && p < w * h; p++) l[p] = t2s_srgb_lstar(small.px[4 * p], small.px[4 * p + 1], small.px[4 * p + 2]);
    if (s == T2S_OK) s = t2s_contrast_clean_mask(l, mask, w, h, NULL); /* not the rims of what stands before it */
    t2s_contrast_acc acc = { 0 };
    if (s == T2S_OK) s = t2s_contrast_add(&acc, l, mask, w, h, contrast_radius(q->size), CONTRAST_COVER);
    if (s == T2S_OK) *out = t2s_contrast_quantile(&acc, CONTRAST_QUANTILE);
    t2s_contrast_acc_free(&acc);
    t2s_image_free(&small);
    free(l), free(mask);
    return s;
}

/* The L* histogram and median L*C*h of the surface in band r (small: sRGB; mask: its surface). */
static t2s_status band_lightness(const t2s_image *small, const float *mask, int r, search *q)
{
    structure_lab_list list = { 0 };
    t2s_status s = T2S_OK;
    memset(q->region_lhist[r], 0, sizeof q->region_lhist[r]);
    for (uint32_t p = 0; s == T2S_OK && p < small->w * small->h; p++) {
        if (!(mask[p] > 0)) continue;
        float lin[3];
        for (int k = 0; k < 3; k++) lin[k] = t2s_srgb_to_linear(small->px[4 * p + k]);
        s = structure_lab_list_add(&list, lin);
        if (s == T2S_OK) structure_lstar_add(q->region_lhist[r], list.lab[3 * (list.n - 1)], 1.0f);
    }
    structure_lstar_normalise(q->region_lhist[r]);
    if (s == T2S_OK) s = structure_lab_list_lch(&list, q->region_lch[r]);
    structure_lab_list_free(&list);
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
        s = stz_surface_mask(&small, r, mask, &share[r], q->region_lab[r], NULL);
        if (s == T2S_OK) s = band_lightness(&small, mask, r, q);
        t2s_image_free(&small);
        if (s == T2S_OK) s = band_contrast(q, &band, r, &q->region_contrast[r]);
        t2s_hist_desc d = { .batch = 1, .width = N, .height = N, .pooled = 1, .has_mask = 1 };
        if (s == T2S_OK) s = t2s_hist_compute(q->c->gpu, &d, planar, mask, q->region_hist + (size_t)r * T2S_HIST_SIZE);
    }
    free(planar), free(mask);
    if (s == T2S_OK) q->have_bands = 1;
    return s;
}

t2s_status structure_band_colours(search *q)
{
    enum { N = 256 };
    if (q->have_bands) return T2S_OK;
    float *mask = malloc(sizeof(float) * N * N);
    double share;
    t2s_status s = mask ? T2S_OK : T2S_NOMEM("allocation");
    for (int r = 0; r < 3 && s == T2S_OK; r++) {
        t2s_image band = stz_target_band(&q->c->target, r), small;
        if ((s = t2s_image_resize(&band, N, N, &small)) != T2S_OK) break;
        s = stz_surface_mask(&small, r, mask, &share, q->region_lab[r], NULL);
        if (s == T2S_OK) s = band_lightness(&small, mask, r, q);
        t2s_image_free(&small);
    }
    free(mask);
    if (s == T2S_OK) q->have_bands = 1;
    return s;
}

/* Geometry, views, visibility, buffers and the recorded shade + L_hist sequence. */
t2s_status structure_search_setup(search *q)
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

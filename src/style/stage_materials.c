/* The structure material search of stage 1 (see stage_structure.c). Elements form groups that
 * share one material: by default one group per class (the four walls of a room get one wall
 * material), split by the manifest's "group" key; with structure.per_element every element is
 * its own group (the paper). Groups are chosen greedily (floors, then walls, then ceilings);
 * each candidate that suits the group's surfaces (materials.h; structure.any_surface lifts
 * this) is applied to every element of the group at once and scored on the bare room from the
 * scene poses with the other elements at their current choice:
 *   score = L_hist(renders, I_t) + 0.2·L_clip(renders, "a structure of a room")
 * The room geometry and the visibility of every pose are computed once; a candidate only
 * re-uploads the baked vertex colours of the group's elements and re-shades. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "style/clip_guide.h"
#include "style/hist.h"
#include "style/stylize_internal.h"

enum { BAKE_TEX = 128, FINAL_TEX = 512 };

static t2s_status library(stz_ctx *c, t2s_matlib **out)
{
    if (!c->matlib) T2S_TRY(t2s_matlib_create(c->gpu, c->job->materials_dir, c->S->seed, (t2s_matlib **)&c->matlib));
    *out = c->matlib;
    return T2S_OK;
}

t2s_status stz_material_texture(stz_ctx *c, int index, t2s_image *img, float *tile_m)
{
    t2s_matlib *lib;
    T2S_TRY(library(c, &lib));
    return t2s_matlib_render(lib, (uint32_t)index, FINAL_TEX, img, tile_m);
}

t2s_status stz_material_name(stz_ctx *c, int index, char *name, size_t size)
{
    t2s_matlib *lib;
    T2S_TRY(library(c, &lib));
    return t2s_matlib_name(lib, (uint32_t)index, name, size);
}

void stz_materials_free(stz_ctx *c)
{
    t2s_matlib_destroy(c->matlib);
    c->matlib = NULL;
}

/* ---------------------------------------------------------------------------------------- */
/* groups                                                                                     */

static int class_rank(t2s_structure_class cls) { return cls == T2S_STRUCT_FLOOR ? 0 : cls == T2S_STRUCT_WALL ? 1 : 2; }

static uint32_t class_surface(t2s_structure_class cls)
{
    return cls == T2S_STRUCT_FLOOR ? T2S_SURF_FLOOR : cls == T2S_STRUCT_WALL ? T2S_SURF_WALL : T2S_SURF_CEILING;
}

const char *stz_structure_group(const stz_ctx *c, uint32_t j)
{
    const t2s_scene_structure *e = &c->scene.structure[j];
    if (c->S->structure_per_element) return e->name;
    return e->group ? e->group : t2s_structure_class_name(e->cls);
}

const char *stz_material_family(const stz_ctx *c, int index)
{
    t2s_mat_info in;
    if (index < 0) return "default";
    if (!c->matlib || t2s_matlib_info(c->matlib, (uint32_t)index, &in) != T2S_OK) return "?";
    return t2s_matlib_family_name(in.family);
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
    if (!g) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    for (uint32_t j = 0; j < n_el; j++) {
        uint32_t k = 0;
        while (k < n && !same_group(c, g[k].el[0], j)) k++;
        if (k == n) {
            g[n] = (group){ .name = stz_structure_group(c, j), .el = malloc(sizeof(uint32_t) * n_el), .rank = 3 };
            if (!g[n++].el) { groups_free(g, n); return t2s_fail(T2S_E_RUNTIME, "out of memory"); }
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
    if (!g->cand) return t2s_fail(T2S_E_RUNTIME, "out of memory");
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
    /* the small texture of every candidate of any group, once: slot[index] or -1 */
    int32_t *slot;
    t2s_image *tex;
    float *tile;
    uint32_t n_tex;
} search;

static void search_free(search *q)
{
    stz_ctx *c = q->c;
    gpu_seq_destroy(q->seq);
    t2s_hist_plan_destroy(q->hist);
    gpu_free(c->gpu, &q->gcol), gpu_free(c->gpu, &q->gimg), gpu_free(c->gpu, &q->ghist), gpu_free(c->gpu, &q->gloss);
    gpu_free(c->gpu, &q->gtarget);
    if (q->vs.gpu) t2s_viewset_destroy(&q->vs);
    t2s_render_geom_free(c->gpu, &q->geom);
    for (uint32_t k = 0; k < q->n_tex; k++) t2s_image_free(&q->tex[k]);
    for (uint32_t j = 0; q->bake && j < q->n_el; j++) t2s_mesh_free(&q->bake[j]);
    free(q->bake), free(q->first), free(q->trial), free(q->col0), free(q->text), free(q->img), free(q->emb);
    free(q->slot), free(q->tex), free(q->tile);
}

/* Render the small texture of every candidate any group will try. */
static t2s_status cache_textures(search *q, const group *g, uint32_t n_groups)
{
    const uint32_t total = t2s_matlib_count(q->lib);
    q->slot = malloc(sizeof(int32_t) * total);
    q->tex = calloc(total, sizeof *q->tex);
    q->tile = calloc(total, sizeof *q->tile);
    if (!q->slot || !q->tex || !q->tile) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    for (uint32_t i = 0; i < total; i++) q->slot[i] = -1;
    for (uint32_t gi = 0; gi < n_groups; gi++)
        for (uint32_t k = 0; k < g[gi].n_cand; k++) {
            uint32_t i = g[gi].cand[k];
            if (q->slot[i] >= 0) continue;
            T2S_TRY(t2s_matlib_render(q->lib, i, BAKE_TEX, &q->tex[q->n_tex], &q->tile[q->n_tex]));
            t2s_image_to_linear(&q->tex[q->n_tex]);
            q->slot[i] = (int32_t)q->n_tex++;
        }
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
    if (!room->pos || !room->tri || !*col || !q->trial) return t2s_fail(T2S_E_RUNTIME, "out of memory");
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
    t2s_status s = q->bake && q->first && views ? build_room(q, &room, &q->col0) : t2s_fail(T2S_E_RUNTIME, "out of memory");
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
    if (s == T2S_OK) s = t2s_hist_plan_create(c->gpu, &hd, &q->hist);
    if (s == T2S_OK) s = gpu_seq_create(c->gpu, &q->seq);
    if (s == T2S_OK) {
        t2s_render_record_shade(q->seq, &q->vs, &q->geom, q->gcol, (gpu_buf){ 0 }, q->gimg, (gpu_buf){ 0 }, &ro);
        t2s_hist_record_forward(q->hist, q->seq, q->gimg, (gpu_buf){ 0 }, q->gtarget, q->ghist, q->gloss, 1.0f);
        s = gpu_seq_end(q->seq);
    }
    if (s == T2S_OK && q->clip) {
        q->text = malloc(sizeof(float) * q->clip->proj_dim);
        q->img = malloc(px * 12);
        q->emb = malloc(sizeof(float) * q->clip->proj_dim * q->n_poses);
        s = q->text && q->img && q->emb ? t2s_clip_guide_text(q->clip, "a structure of a room", q->text)
                                        : t2s_fail(T2S_E_RUNTIME, "out of memory");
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
            int32_t k = q->slot[index];
            stz_bake_colors(&q->bake[j], &q->tex[k], q->tile[k], q->trial);
            col = q->trial;
        }
        T2S_TRY(gpu_upload(q->c->gpu, q->gcol, (uint64_t)q->first[j] * 12, col, (uint64_t)q->bake[j].nv * 12));
    }
    return T2S_OK;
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

/* The score of the room as it is painted now. */
static t2s_status score_room(search *q, float *score)
{
    float lh;
    T2S_TRY(gpu_seq_run(q->seq));
    T2S_TRY(gpu_download(q->c->gpu, q->gloss, 0, &lh, 4));
    *score = lh;
    if (q->clip) {
        double lc;
        T2S_TRY(clip_term(q, &lc));
        *score += q->c->S->structure_clip_weight * (float)lc;
    }
    return T2S_OK;
}

/* Record the group's pick (-1: the neutral default) on every element of it, and in the log. */
static t2s_status record_choice(search *q, const group *g, int index, float score)
{
    stz_ctx *c = q->c;
    for (uint32_t e = 0; e < g->n_el; e++) {
        uint32_t j = g->el[e];
        stz_structure_choice *ch = &c->structure[j];
        ch->material = index;
        ch->score = score;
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
        cJSON_AddNumberToObject(ev, "candidates", g->n_cand);
        cJSON_AddBoolToObject(ev, "seen", index >= 0);
        t2s_runlog_event(&c->log, "structure_choice", ev);
    }
    return T2S_OK;
}

/* Try every candidate of the group on all its elements at once; keep the best there. When every
 * candidate scores the same, no scoring pose sees the group (a ceiling above every view of a
 * few low poses): the pick would be an arbitrary first candidate, so it keeps the neutral
 * default instead, which is what a ceiling nobody looked at should be. */
static t2s_status choose_group(search *q, const group *g)
{
    char item[120];
    if (g->n_el > 1) snprintf(item, sizeof item, "%s x%u", g->name, g->n_el); /* the progress column is narrow */
    else snprintf(item, sizeof item, "%s", g->name);
    float best = INFINITY, worst = -INFINITY;
    int best_i = (int)g->cand[0];
    for (uint32_t k = 0; k < g->n_cand; k++) {
        float score;
        T2S_TRY(paint_group(q, g, (int)g->cand[k]));
        T2S_TRY(score_room(q, &score));
        if (score < best) best = score, best_i = (int)g->cand[k];
        worst = fmaxf(worst, score);
        t2s_runlog_progress(&q->c->log, "structure", item, (int)k + 1, (int)g->n_cand, best);
    }
    if (g->n_cand > 1 && worst == best) best_i = -1;
    T2S_TRY(paint_group(q, g, best_i)); /* the elements that follow see the pick */
    return record_choice(q, g, best_i, best);
}

t2s_status stz_structure_search(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    search q = { .c = c, .clip = c->clip, .n_el = c->scene.n_structure, .n_poses = (uint32_t)S->structure_poses };
    q.size = q.clip ? (uint32_t)q.clip->image_size : (uint32_t)S->structure_size;
    T2S_TRY(library(c, &q.lib));
    group *g = NULL;
    uint32_t n_groups = 0;
    T2S_TRY(build_groups(c, &g, &n_groups));
    t2s_status s = T2S_OK;
    for (uint32_t gi = 0; gi < n_groups && s == T2S_OK; gi++) s = pick_candidates(q.lib, S, &g[gi]);
    if (s == T2S_OK) s = cache_textures(&q, g, n_groups);
    if (s == T2S_OK) s = search_setup(&q);
    for (uint32_t gi = 0; gi < n_groups && s == T2S_OK; gi++) s = choose_group(&q, &g[gi]);
    search_free(&q);
    groups_free(g, n_groups);
    return s;
}

/* The structure material search of stage 1 (see stage_structure.c): greedy per element (floors,
 * then walls, then ceilings), every candidate of the library scored on the bare room from the
 * scene poses with the other elements at their current choice:
 *   score = L_hist(renders, I_t) + 0.2·L_clip(renders, "a structure of a room")
 * The room geometry and the visibility of every pose are computed once; a candidate only
 * re-uploads the baked vertex colours of the element it is tried on and re-shades. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "style/clip_guide.h"
#include "style/hist.h"
#include "style/materials.h"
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

/* The candidates to try: the whole library, or a seeded subset of `limit` distinct indices. */
static uint32_t pick_candidates(uint32_t n, int limit, uint64_t seed, uint32_t **out)
{
    uint32_t k = limit > 0 && (uint32_t)limit < n ? (uint32_t)limit : n;
    uint32_t *all = malloc(sizeof(uint32_t) * n);
    for (uint32_t i = 0; i < n; i++) all[i] = i;
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 1, 0));
    for (uint32_t i = 0; i < k && k < n; i++) { /* partial Fisher-Yates */
        uint32_t j = i + t2s_rng_below(&r, n - i);
        uint32_t t = all[i];
        all[i] = all[j], all[j] = t;
    }
    *out = all;
    return k;
}

static int class_rank(t2s_structure_class cls) { return cls == T2S_STRUCT_FLOOR ? 0 : cls == T2S_STRUCT_WALL ? 1 : 2; }

t2s_status stz_structure_search(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    const uint32_t n_el = c->scene.n_structure;
    t2s_matlib *lib;
    T2S_TRY(library(c, &lib));
    uint32_t *cand;
    uint32_t n_cand = pick_candidates(t2s_matlib_count(lib), S->structure_candidates, S->seed, &cand);
    t2s_clip_guide *clip = c->clip;
    const uint32_t size = clip ? (uint32_t)clip->image_size : (uint32_t)S->structure_size;
    const uint32_t n_poses = (uint32_t)S->structure_poses;

    /* every candidate's small texture, once */
    t2s_image *tex = calloc(n_cand, sizeof *tex);
    float *tile = calloc(n_cand, sizeof *tile);
    t2s_mesh *bake = calloc(n_el, sizeof *bake);
    uint32_t *first = calloc(n_el + 1, sizeof *first);
    t2s_mesh room = {0};
    float *col = NULL, *img = NULL, *text = NULL;
    t2s_render_geom geom = {0};
    t2s_viewset vs = {0};
    t2s_render_opts ro;
    t2s_render_opts_default(&ro);
    gpu_buf gcol = {0}, gimg = {0}, ghist = {0}, gloss = {0}, gtarget = {0};
    t2s_hist_plan *hist = NULL;
    gpu_seq *seq = NULL;
    t2s_render_view *views = calloc(n_poses, sizeof *views);
    t2s_status s = T2S_OK;
    for (uint32_t k = 0; k < n_cand && s == T2S_OK; k++) {
        s = t2s_matlib_render(lib, cand[k], BAKE_TEX, &tex[k], &tile[k]);
        if (s == T2S_OK) t2s_image_to_linear(&tex[k]);
    }
    /* the bare room as one mesh, element after element, each starting at its current choice */
    for (uint32_t j = 0; j < n_el && s == T2S_OK; j++) {
        if ((s = stz_structure_bake_mesh(c, j, &bake[j])) != T2S_OK) break;
        first[j + 1] = first[j] + bake[j].nv;
    }
    if (s != T2S_OK) goto out;
    room.nv = first[n_el];
    room.pos = malloc(sizeof(float) * 3 * room.nv);
    col = malloc(sizeof(float) * 3 * room.nv);
    for (uint32_t j = 0; j < n_el; j++) room.nf += bake[j].nf;
    room.tri = malloc(sizeof(uint32_t) * 3 * room.nf);
    for (uint32_t j = 0, f0 = 0; j < n_el; f0 += bake[j].nf, j++) {
        memcpy(room.pos + 3 * first[j], bake[j].pos, sizeof(float) * 3 * bake[j].nv);
        for (uint32_t i = 0; i < 3 * bake[j].nf; i++) room.tri[3 * f0 + i] = bake[j].tri[i] + first[j];
        t2s_mesh bm;
        float *bc;
        if ((s = stz_structure_baked(c, j, &bm, &bc)) != T2S_OK) goto out; /* the default look */
        memcpy(col + 3 * first[j], bc, sizeof(float) * 3 * bm.nv);
        free(bc);
        t2s_mesh_free(&bm);
    }
    if ((s = t2s_render_geom_upload(c->gpu, &room, &geom)) != T2S_OK) goto out;
    if ((s = stz_scene_views(c, t2s_rng_key(S->seed, 1, 1), n_poses, views)) != T2S_OK) goto out;
    if ((s = t2s_viewset_create(c->gpu, n_poses, size, size, 1, &vs)) != T2S_OK) goto out;
    if ((s = t2s_viewset_set_views(&vs, views)) != T2S_OK) goto out;
    if ((s = t2s_render_visibility(&vs, &geom, &ro)) != T2S_OK) goto out;
    const uint64_t px = (uint64_t)n_poses * size * size;
    if ((s = gpu_alloc(c->gpu, (uint64_t)room.nv * 12, &gcol)) != T2S_OK) goto out;
    if ((s = gpu_upload(c->gpu, gcol, 0, col, (uint64_t)room.nv * 12)) != T2S_OK) goto out;
    if ((s = gpu_alloc(c->gpu, px * 12, &gimg)) != T2S_OK) goto out;
    if ((s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &ghist)) != T2S_OK) goto out;
    if ((s = gpu_alloc(c->gpu, T2S_HIST_SIZE * 4, &gtarget)) != T2S_OK) goto out;
    if ((s = gpu_upload(c->gpu, gtarget, 0, c->target_hist, T2S_HIST_SIZE * 4)) != T2S_OK) goto out;
    if ((s = gpu_alloc(c->gpu, 4, &gloss)) != T2S_OK) goto out;
    t2s_hist_desc hd = {.batch = n_poses, .width = size, .height = size, .pooled = 1};
    if ((s = t2s_hist_plan_create(c->gpu, &hd, &hist)) != T2S_OK) goto out;
    if ((s = gpu_seq_create(c->gpu, &seq)) != T2S_OK) goto out;
    t2s_render_record_shade(seq, &vs, &geom, gcol, (gpu_buf){0}, gimg, (gpu_buf){0}, &ro);
    t2s_hist_record_forward(hist, seq, gimg, (gpu_buf){0}, gtarget, ghist, gloss, 1.0f);
    if ((s = gpu_seq_end(seq)) != T2S_OK) goto out;
    if (clip) {
        text = malloc(sizeof(float) * clip->proj_dim);
        img = malloc(px * 12);
        if ((s = t2s_clip_guide_text(clip, "a structure of a room", text)) != T2S_OK) goto out;
    }
    /* elements in class order: floors, walls, ceilings */
    uint32_t *order = malloc(sizeof(uint32_t) * n_el), n_order = 0;
    for (int rank = 0; rank < 3; rank++)
        for (uint32_t j = 0; j < n_el; j++)
            if (class_rank(c->scene.structure[j].cls) == rank) order[n_order++] = j;
    float *trial = malloc(sizeof(float) * 3 * (room.nv ? room.nv : 1));
    float *emb = clip ? malloc(sizeof(float) * clip->proj_dim * n_poses) : NULL;
    for (uint32_t oi = 0; oi < n_order && s == T2S_OK; oi++) {
        uint32_t j = order[oi];
        float best = INFINITY;
        uint32_t best_k = 0;
        char item[80];
        snprintf(item, sizeof item, "%s", c->scene.structure[j].name);
        for (uint32_t k = 0; k < n_cand && s == T2S_OK; k++) {
            stz_bake_colors(&bake[j], &tex[k], tile[k], trial);
            if ((s = gpu_upload(c->gpu, gcol, (uint64_t)first[j] * 12, trial, (uint64_t)bake[j].nv * 12)) != T2S_OK) break;
            if ((s = gpu_seq_run(seq)) != T2S_OK) break;
            float lh, score;
            if ((s = gpu_download(c->gpu, gloss, 0, &lh, 4)) != T2S_OK) break;
            score = lh;
            if (clip) {
                if ((s = gpu_download(c->gpu, gimg, 0, img, px * 12)) != T2S_OK) break;
                if ((s = clip_gpu_encode_images(clip->model, img, n_poses, emb)) != T2S_OK) break;
                double lc = 0;
                for (uint32_t b = 0; b < n_poses; b++) {
                    double dot = 0, nn = 0;
                    for (int d = 0; d < clip->proj_dim; d++) {
                        dot += (double)emb[b * clip->proj_dim + d] * text[d];
                        nn += (double)emb[b * clip->proj_dim + d] * emb[b * clip->proj_dim + d];
                    }
                    lc += 1.0 - dot / (sqrt(nn) > 1e-12 ? sqrt(nn) : 1e-12);
                }
                score += S->structure_clip_weight * (float)(lc / n_poses);
            }
            if (score < best) best = score, best_k = k;
            t2s_runlog_progress(&c->log, "structure", item, (int)k + 1, (int)n_cand, best);
        }
        if (s != T2S_OK) break;
        /* keep the best on this element for the elements that follow */
        stz_bake_colors(&bake[j], &tex[best_k], tile[best_k], trial);
        if ((s = gpu_upload(c->gpu, gcol, (uint64_t)first[j] * 12, trial, (uint64_t)bake[j].nv * 12)) != T2S_OK) break;
        stz_structure_choice *ch = &c->structure[j];
        ch->material = (int)cand[best_k];
        ch->score = best;
        if ((s = t2s_matlib_name(lib, cand[best_k], ch->name, sizeof ch->name)) != T2S_OK) break;
        stz_structure_reset(c, j); /* re-made from the full-size texture when next needed */
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "element", c->scene.structure[j].name);
        cJSON_AddStringToObject(e, "material", ch->name);
        cJSON_AddNumberToObject(e, "index", ch->material);
        cJSON_AddNumberToObject(e, "score", best);
        cJSON_AddNumberToObject(e, "candidates", n_cand);
        t2s_runlog_event(&c->log, "structure_choice", e);
    }
    free(order), free(trial), free(emb);
out:
    gpu_seq_destroy(seq);
    t2s_hist_plan_destroy(hist);
    gpu_free(c->gpu, &gcol), gpu_free(c->gpu, &gimg), gpu_free(c->gpu, &ghist), gpu_free(c->gpu, &gloss);
    gpu_free(c->gpu, &gtarget);
    if (vs.gpu) t2s_viewset_destroy(&vs);
    t2s_render_geom_free(c->gpu, &geom);
    for (uint32_t k = 0; k < n_cand; k++) t2s_image_free(&tex[k]);
    for (uint32_t j = 0; j < n_el; j++) t2s_mesh_free(&bake[j]);
    t2s_mesh_free(&room);
    free(tex), free(tile), free(bake), free(first), free(col), free(img), free(text), free(views), free(cand);
    return s;
}

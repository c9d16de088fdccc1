/* Stage 3, base colours (Text2Scene §3.3): one colour per discovered part, all objects jointly,
 * starting from the part colours of stage 2:
 *   L = L_hist(scene renders, I_t) + 0.2·Σ_i L_clip(renders of object i, T_i) + 0.2·L_clip(scene renders, scene_text)
 * T_i = the object's text, or "a <class>, <style> style". Scene renders come from scene_poses
 * poses inside the room, with the structure textures chosen in stage 1 (baked into vertex
 * colours of a subdivided copy of each element). Without CLIP weights only L_hist remains. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "render/camera.h"
#include "style/services/fit.h"
#include "style/services/palette.h"
#include "style/services/saved.h"
#include "style/services/target_palette.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stages/stage_base.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

/* One object seen alone, sharing the scene's palette: 0.2·L_clip(object i, T_i) with CLIP, and
 * w·L_hist(object i's pixels, I_t), which pulls every object toward the target's colours
 * (the scene histogram alone is dominated by the walls, floor and ceiling). */
typedef struct object_term {
    t2s_mesh mesh;
    t2s_render_geom geom;
    stz_gather gather;
    stz_fit fit;
    float *text;
    int32_t *view_text;
    t2s_render_view *views;
    int *labels;
    stz_view_stream stream;
} object_term;

/* The evaluation forward of one object term (palette → its gather → its fit). */
typedef struct term_eval_ctx { stz_palette *pal; object_term *t; } term_eval_ctx;

static void record_term_eval(void *user, gpu_seq *s)
{
    term_eval_ctx *e = user;
    stz_palette_record_table(e->pal, s);
    stz_gather_record_forward(e->pal, &e->t->gather, s);
    stz_fit_record_loss(&e->t->fit, s, 0, e->t->gather.col.buf);
}

/* Masked L_hist of every object alone vs the target, on its held-out views. */
static t2s_status object_hists(stz_ctx *c, stz_palette *pal, object_term *terms, uint32_t n_terms, float *out)
{
    const uint32_t n = stz_base_heldout_views(c->S->heldout_views);
    for (uint32_t t = 0; t < n_terms; t++) {
        term_eval_ctx e = {pal, &terms[t]};
        float h, cl;
        T2S_TRY(stz_fit_eval_stream(&terms[t].fit, record_term_eval, &e, &terms[t].stream, 1, n, 0, &h, &cl));
        out[t] = h;
    }
    return T2S_OK;
}

/* Without CLIP, stage 2 leaves the parts grey: start them at the target's own colours. Each
 * object tries STZ_BASE_PALETTE_DRAWS seeded deals of the target palette to its parts and keeps the
 * one whose masked L_hist is lowest on the views of its first training steps (never the held-out
 * views that summary.json reports), so an object whose first deal lands far from the target's
 * distribution (a histogram gradient does not reach far) starts from a better one. */
static t2s_status palette_start(stz_ctx *c, stz_palette *pal, object_term *terms, uint32_t n_terms, float *init)
{
    stz_target_palette tp;
    T2S_TRY(stz_target_palette_compute(&c->target, 8, t2s_rng_key(c->S->seed, 3, 0x9a1e77e), &tp));
    const uint32_t n_obj = c->scene.n_objects;
    uint32_t total = 0;
    for (uint32_t oi = 0; oi < n_obj; oi++) total += c->objects[oi].n_parts;
    float *cand = malloc(sizeof(float) * 3 * (total ? total : 1)), *best = malloc(sizeof(float) * n_obj);
    t2s_status s = cand && best ? T2S_OK : T2S_NOMEM("allocation");
    const int draws = n_terms ? STZ_BASE_PALETTE_DRAWS : 1;
    for (int d = 0; s == T2S_OK && d < draws; d++) {
        for (uint32_t oi = 0, b = 0; s == T2S_OK && oi < n_obj; b += c->objects[oi].n_parts, oi++) {
            const stz_object *so = &c->objects[oi];
            float *weight = calloc(so->n_parts ? so->n_parts : 1, sizeof *weight); /* faces per part */
            if (!weight) { s = T2S_NOMEM("allocation"); break; }
            for (uint32_t f = 0; f < c->scene.objects[oi].mesh.nf; f++) weight[so->part_of_face[f]] += 1.0f;
            uint64_t key = t2s_rng_key(c->S->seed, 3, 0x9a1e000 + ((uint64_t)d << 24) + oi);
            stz_target_palette_assign(&tp, key, so->n_parts, weight, cand + 3 * b);
            free(weight);
        }
        if (s != T2S_OK || draws == 1) break;
        if ((s = stz_palette_set_colors(pal, cand)) != T2S_OK) break;
        for (uint32_t t = 0, b = 0; s == T2S_OK && t < n_terms; b += c->objects[t].n_parts, t++) {
            term_eval_ctx e = {pal, &terms[t]};
            float h, cl;
            s = stz_fit_eval_stream(&terms[t].fit, record_term_eval, &e, &terms[t].stream, 0, STZ_BASE_PALETTE_SEARCH_VIEWS, 0,
                                    &h, &cl);
            if (s == T2S_OK && (d == 0 || h < best[t])) {
                best[t] = h;
                memcpy(init + 3 * b, cand + 3 * b, sizeof(float) * 3 * c->objects[t].n_parts);
            }
        }
    }
    if (s == T2S_OK && draws == 1) memcpy(init, cand, sizeof(float) * 3 * total);
    if (s == T2S_OK) s = stz_palette_set_colors(pal, init);
    free(cand), free(best);
    return s;
}

/* The state of the stage after `next` steps: the palette with its optimiser moments and the
 * step count; the views of every step come from (seed, step), so nothing else is carried. */
typedef struct base_progress { stz_palette *pal; uint64_t next; } base_progress;

static t2s_status save_base_progress(stz_ctx *c, void *user)
{
    base_progress *bp = user;
    T2S_TRY(stz_palette_save(bp->pal, &c->ckpt, "base.pal"));
    return t2s_ckpt_put_u64(&c->ckpt, "base.iter", bp->next);
}

t2s_status stz_stage_base(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) c->objects[oi].hist_before = c->objects[oi].hist_after = -1;
    int done;
    T2S_TRY(stz_restore_base(c, &done)); /* finished before: its colours */
    if (done) return T2S_OK;
    if (!(S->stages_mask & T2S_STAGE_BASE)) return T2S_OK; /* keep stage 2's colours */

    t2s_clip_guide *clip = c->clip;
    const uint32_t size = clip ? (uint32_t)clip->image_size : (uint32_t)S->base.size;
    const uint32_t per = (uint32_t)S->base.views;
    const uint32_t n_sets = ((uint32_t)S->scene_poses + per - 1) / per;
    t2s_mesh scene;
    uint32_t *idx, n_parts, n_fixed;
    float *fixed;
    T2S_TRY(stz_build_scene_mesh(c, 1, &scene, &idx, &n_parts, &fixed, &n_fixed));
    float *init = malloc(sizeof(float) * 3 * (n_parts ? n_parts : 1));
    if (!init) { free(idx), free(fixed), t2s_mesh_free(&scene); return T2S_NOMEM("malloc(init colours)"); }
    for (uint32_t oi = 0, b = 0; oi < c->scene.n_objects; b += c->objects[oi].n_parts, oi++)
        memcpy(init + 3 * b, c->objects[oi].part_color, sizeof(float) * 3 * c->objects[oi].n_parts);
    t2s_render_geom geom = {0};
    stz_fit fit = {0};
    stz_palette pal = {0};
    gpu_seq **seq = calloc(n_sets, sizeof *seq);
    t2s_render_view *views = calloc((size_t)n_sets * per, sizeof *views);
    object_term *terms = NULL;
    uint32_t n_terms = 0;
    float *scene_text = NULL, *hist0 = NULL;
    int32_t *scene_view_text = NULL;
    t2s_status s = seq && views ? t2s_render_geom_upload(c->gpu, &scene, &geom) : T2S_NOMEM("calloc(base views)");
    if (s != T2S_OK) goto out;
    uint64_t key = t2s_rng_key(S->seed, 3, 0);
    if ((s = stz_scene_views(c, key, n_sets * per, views)) != T2S_OK) goto out;
    stz_fit_desc fd = {.n_sets = n_sets, .views_per_set = per, .size = size, .views = views, .masked = 0,
                       .target_hist = c->target_hist, .hist_weight = 1.0f};
    if (clip) {
        scene_text = malloc(sizeof(float) * clip->proj_dim);
        scene_view_text = calloc((size_t)n_sets * per, sizeof(int32_t));
        if (!scene_text || !scene_view_text) { s = T2S_NOMEM("malloc(scene text)"); goto out; }
        if ((s = t2s_clip_guide_text(clip, c->scene.scene_text, scene_text)) != T2S_OK) goto out;
        fd.clip = clip, fd.clip_weight = S->base_scene_clip_weight, fd.texts = scene_text, fd.n_texts = 1;
        fd.view_text = scene_view_text;
    }
    if ((s = stz_fit_create(c->gpu, &geom, &fd, &fit)) != T2S_OK) goto out;
    if ((s = stz_palette_create(c->gpu, n_parts, init, n_fixed, fixed, scene.nv, idx, S->base.lr, &pal)) != T2S_OK) goto out;
    const int object_clip = clip && S->base_object_clip_weight > 0;
    if (object_clip || S->base_object_hist_weight > 0) {
        /* each object seen by itself, on new views every step, sharing the palette */
        terms = calloc(c->scene.n_objects, sizeof *terms);
        if (!terms) { s = T2S_NOMEM("calloc(object terms)"); goto out; }
        for (uint32_t oi = 0, b = 0; oi < c->scene.n_objects; b += c->objects[oi].n_parts, oi++, n_terms++) {
            object_term *t = &terms[oi];
            const t2s_scene_object *o = &c->scene.objects[oi];
            uint32_t *gov;
            if ((s = stz_split_by_group(&o->mesh, c->objects[oi].part_of_face, &t->mesh, &gov)) != T2S_OK) goto out;
            for (uint32_t v = 0; v < t->mesh.nv; v++) gov[v] += b;
            s = stz_gather_create(&pal, t->mesh.nv, gov, &t->gather);
            free(gov);
            if (s != T2S_OK || (s = t2s_render_geom_upload(c->gpu, &t->mesh, &t->geom)) != T2S_OK) goto out;
            /* one fit set, its views rewritten every step (fixed mode: alternating two sets) */
            const uint32_t oper = (uint32_t)S->base_object_views;
            t->stream = (stz_view_stream){.o = o, .key = t2s_rng_key(S->seed, 3, 1 + oi), .per = oper, .fresh = S->fresh_views};
            t->view_text = calloc(oper, sizeof(int32_t));
            t->views = calloc(STZ_FIXED_SETS * oper, sizeof *t->views);
            t->labels = calloc(STZ_FIXED_SETS * oper, sizeof *t->labels);
            if (!t->view_text || !t->views || !t->labels) { s = T2S_NOMEM("allocation"); goto out; }
            if ((s = stz_stream_initial(&t->stream, t->views, t->labels)) != T2S_OK) goto out;
            stz_fit_desc od = {.n_sets = 1, .views_per_set = oper, .size = size, .views = t->views, .masked = 1,
                               .target_hist = c->target_hist, .hist_weight = S->base_object_hist_weight};
            if (object_clip) {
                char prompt[2048]; /* see stage_parts.c */
                stz_prompt_styled(o, c->job->style, prompt, sizeof prompt);
                t->text = malloc(sizeof(float) * clip->proj_dim);
                if (!t->text) { s = T2S_NOMEM("malloc(object text)"); goto out; }
                if ((s = t2s_clip_guide_text(clip, prompt, t->text)) != T2S_OK) goto out;
                od.clip = clip, od.clip_weight = S->base_object_clip_weight, od.texts = t->text, od.n_texts = 1;
                od.view_text = t->view_text, od.warp = 1;
            }
            if ((s = stz_fit_create(c->gpu, &t->geom, &od, &t->fit)) != T2S_OK) goto out;
        }
    }
    for (uint32_t k = 0; k < n_sets; k++) {
        if ((s = gpu_seq_create(c->gpu, &seq[k])) != T2S_OK) goto out;
        stz_palette_record_forward(&pal, seq[k]);
        for (uint32_t t = 0; t < n_terms; t++) stz_gather_record_forward(&pal, &terms[t].gather, seq[k]);
        stz_fit_record(&fit, seq[k], k, pal.main.col.buf, pal.main.gcol.buf);
        for (uint32_t t = 0; t < n_terms; t++)
            stz_fit_record(&terms[t].fit, seq[k], 0, terms[t].gather.col.buf, terms[t].gather.gcol.buf);
        stz_gather_record_backward(&pal, &pal.main, seq[k], 0);
        for (uint32_t t = 0; t < n_terms; t++) stz_gather_record_backward(&pal, &terms[t].gather, seq[k], 1);
        stz_palette_record_update(&pal, seq[k]);
        if ((s = gpu_seq_end(seq[k])) != T2S_OK) goto out;
    }
    int start = 0;
    if (t2s_ckpt_get(&c->ckpt, "base.iter")) { /* resume inside the stage */
        uint64_t it;
        if ((s = t2s_ckpt_get_u64(&c->ckpt, "base.iter", &it, c->ckpt_path)) != T2S_OK) goto out;
        if ((s = stz_palette_load(&pal, &c->ckpt, "base.pal", c->ckpt_path)) != T2S_OK) goto out;
        start = (int)it;
    } else {
        if (n_terms) { /* each object as stage 2 left it (grey without CLIP) */
            hist0 = malloc(sizeof(float) * n_terms);
            if (!hist0) { s = T2S_NOMEM("malloc(object hists)"); goto out; }
            if ((s = object_hists(c, &pal, terms, n_terms, hist0)) != T2S_OK) goto out;
            for (uint32_t t = 0; t < n_terms; t++) c->objects[t].hist_before = hist0[t];
            if ((s = stz_save_object_hists(c)) != T2S_OK) goto out;
        }
        if (!clip && (s = palette_start(c, &pal, terms, n_terms, init)) != T2S_OK) goto out;
    }
    for (int it = start; it < S->base.iterations; it++) {
        for (uint32_t t = 0; t < n_terms; t++) { /* this step's object views, from (seed, object, step) */
            uint32_t set;
            uint64_t aug;
            object_term *ot = &terms[t];
            if ((s = stz_stream_step(&ot->stream, (uint64_t)it, ot->views, ot->labels, &set, &aug)) != T2S_OK) goto out;
            if ((s = stz_fit_set_views(&ot->fit, 0, ot->views, NULL)) != T2S_OK) goto out;
            if ((s = stz_fit_randomize(&ot->fit, aug)) != T2S_OK) goto out;
        }
        if ((s = gpu_seq_run(seq[(uint32_t)it % n_sets])) != T2S_OK) goto out;
        float lh;
        t2s_loss_sum sum = { 0 };
        if ((s = stz_fit_add_losses(&fit, 1.0, &sum, &lh, NULL)) != T2S_OK) goto out;
        for (uint32_t t = 0; t < n_terms; t++)
            if ((s = stz_fit_add_losses(&terms[t].fit, S->base_object_hist_weight, &sum, NULL, NULL)) != T2S_OK) goto out;
        const float total = t2s_loss_value(&sum);
        c->result->base_loss = total;
        t2s_runlog_curve(&c->log, "base/hist", it, lh);
        t2s_runlog_curve(&c->log, "base/total", it, total);
        t2s_runlog_progress(&c->log, "base", "scene", it + 1, S->base.iterations, total);
        int last = it + 1 == S->base.iterations;
        if (!last) {
            base_progress bp = {&pal, (uint64_t)it + 1};
            if ((s = stz_maybe_checkpoint(c, "base", it + 1, S->checkpoint_every, save_base_progress, &bp)) != T2S_OK) goto out;
        }
    }
    if (n_terms) {
        free(hist0);
        hist0 = malloc(sizeof(float) * n_terms);
        if (!hist0) { s = T2S_NOMEM("malloc(object hists)"); goto out; }
        if ((s = object_hists(c, &pal, terms, n_terms, hist0)) != T2S_OK) goto out;
        for (uint32_t t = 0; t < n_terms; t++) c->objects[t].hist_after = hist0[t];
        if ((s = stz_save_object_hists(c)) != T2S_OK) goto out;
    }
    {
        float *colors = malloc(sizeof(float) * 3 * (n_parts ? n_parts : 1));
        if (!colors) s = T2S_NOMEM("malloc(colours)");
        else if ((s = stz_palette_colors(&pal, colors)) == T2S_OK) {
            for (uint32_t oi = 0, b = 0; oi < c->scene.n_objects; b += c->objects[oi].n_parts, oi++)
                memcpy(c->objects[oi].part_color, colors + 3 * b, sizeof(float) * 3 * c->objects[oi].n_parts);
            s = stz_save_base(c);
        }
        free(colors);
    }
out:
    for (uint32_t k = 0; seq && k < n_sets; k++) gpu_seq_destroy(seq[k]);
    free(seq);
    for (uint32_t t = 0; terms && t < c->scene.n_objects; t++) {
        stz_fit_destroy(&terms[t].fit);
        if (terms[t].gather.nv) stz_gather_destroy(&pal, &terms[t].gather);
        t2s_render_geom_free(c->gpu, &terms[t].geom);
        t2s_mesh_free(&terms[t].mesh);
        free(terms[t].text), free(terms[t].view_text), free(terms[t].views), free(terms[t].labels);
    }
    free(terms);
    stz_palette_destroy(&pal);
    stz_fit_destroy(&fit);
    t2s_render_geom_free(c->gpu, &geom);
    t2s_mesh_free(&scene);
    free(views), free(idx), free(fixed), free(init), free(scene_text), free(scene_view_text), free(hist0);
    return s;
}

/* Stage 4, detail (Text2Scene §3.4): per object, a local neural style field (style/field/lnsf.h) on
 * the subdivided mesh adds detail to the base colours: colour = clamp(base(part) + 0.3·F, 0, 1),
 * trained against L_clip(object views, "<front|side|back> view of <T_i>"), T_i = the object's
 * text or "a <class>", ", <style> style"; Adam 5e-4 ×0.9 every 100 steps. Without CLIP weights
 * the colour-histogram term over the object's pixels guides it instead. Objects are processed
 * one at a time, so device memory stays bounded by the largest object. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "core/rng.h"
#include "geom/laplace.h"
#include "geom/subdivide.h"
#include "nn/ops.h"
#include "render/camera.h"
#include "style/field/lnsf.h"
#include "style/services/fit.h"
#include "style/services/saved.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

/* The object split by part and subdivided; part per vertex. */
static t2s_status detail_mesh(stz_ctx *c, uint32_t oi, t2s_mesh *out, int32_t **part_of_vertex)
{
    t2s_subdiv sd;
    T2S_TRY(stz_subdivide_by_part(&c->scene.objects[oi].mesh, c->objects[oi].part_of_face,
                                  (uint32_t)c->S->subdivide_faces, &sd));
    *out = sd.mesh;
    sd.mesh = (t2s_mesh){0};
    t2s_subdiv_free(&sd);
    /* every vertex lies in one part (the mesh was split), so any incident face tells which */
    *part_of_vertex = calloc(out->nv, sizeof(int32_t));
    if (!*part_of_vertex) return T2S_NOMEM("allocation");
    for (uint32_t f = 0; f < out->nf; f++)
        for (int k = 0; k < 3; k++) (*part_of_vertex)[out->tri[3 * f + k]] = (int32_t)out->face_group[f];
    return T2S_OK;
}

/* The evaluation forward of the detail fit: field → colours (→ displaced positions) → losses. */
typedef struct detail_eval_ctx {
    t2s_lnsf *net;
    stz_fit *fit;
    nn_tensor *col, *gcol, *off, *goff;
    gpu_buf p0, nrm, pos;
    uint32_t nv;
} detail_eval_ctx;

static void record_detail_eval(void *user, gpu_seq *s)
{
    detail_eval_ctx *e = user;
    t2s_lnsf_record_forward(e->net, s, e->col, e->off);
    if (e->off) {
        t2s_render_record_displace(s, e->nv, e->p0, e->nrm, e->off->buf, e->pos);
    }
    stz_fit_record_loss(e->fit, s, 0, e->col->buf);
}

/* Train-view and held-out loss of the field as it is now (before or after training). */
static t2s_status detail_evaluate(stz_ctx *c, detail_eval_ctx *e, const stz_view_stream *vs, float *train, float *held)
{
    const uint32_t n = (uint32_t)c->S->heldout_views;
    const uint32_t n_train = n < (uint32_t)c->S->detail.iterations * vs->per ? n : (uint32_t)c->S->detail.iterations * vs->per;
    float h, cl;
    T2S_TRY(stz_fit_eval_stream(e->fit, record_detail_eval, e, vs, 0, n_train, c->clip != NULL, &h, &cl));
    *train = stz_fit_term_loss(e->fit, h, cl);
    T2S_TRY(stz_fit_eval_stream(e->fit, record_detail_eval, e, vs, 1, n, c->clip != NULL, &h, &cl));
    *held = stz_fit_term_loss(e->fit, h, cl);
    return T2S_OK;
}

static void detail_key(char *k, size_t n, uint32_t oi, const char *what) { snprintf(k, n, "detail.%u.%s", oi, what); }

/* In-progress training lives in the one job checkpoint (field weights, Adam state, step count and
 * the before-training evaluation), written atomically, so a kill at any instant resumes from a
 * consistent state. */
typedef struct detail_progress {
    uint32_t oi;
    t2s_lnsf *net;
    uint64_t next;
    const stz_generalisation *gen;
} detail_progress;

static t2s_status detail_save_progress(stz_ctx *c, void *user)
{
    const detail_progress *p = user;
    char k[64];
    detail_key(k, sizeof k, p->oi, "");
    T2S_TRY(t2s_lnsf_to_ckpt(p->net, &c->ckpt, k));
    detail_key(k, sizeof k, p->oi, "gen_before");
    float gb[2] = {p->gen->train_before, p->gen->heldout_before};
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, gb, sizeof gb));
    detail_key(k, sizeof k, p->oi, "iter");
    return t2s_ckpt_put_u64(&c->ckpt, k, p->next);
}

static t2s_status detail_restore_progress(stz_ctx *c, uint32_t oi, t2s_lnsf *net, int *start, stz_generalisation *g)
{
    char k[64];
    detail_key(k, sizeof k, oi, "iter");
    *start = -1;
    if (!t2s_ckpt_get(&c->ckpt, k)) return T2S_OK;
    uint64_t it;
    T2S_TRY(t2s_ckpt_get_u64(&c->ckpt, k, &it, c->ckpt_path));
    detail_key(k, sizeof k, oi, "");
    T2S_TRY(t2s_lnsf_from_ckpt(net, &c->ckpt, k, c->ckpt_path));
    float gb[2];
    detail_key(k, sizeof k, oi, "gen_before");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, gb, sizeof gb, c->ckpt_path));
    g->train_before = gb[0], g->heldout_before = gb[1];
    *start = (int)it;
    return T2S_OK;
}

static t2s_status detail_for_object(stz_ctx *c, uint32_t oi)
{
    const t2s_settings *S = c->S;
    const t2s_scene_object *o = &c->scene.objects[oi];
    stz_object *so = &c->objects[oi];
    t2s_clip_guide *clip = c->clip;
    /* with crops CLIP gets resized crops of the render, so the render keeps its own size */
    const uint32_t crops = clip ? (uint32_t)S->detail_crops : 0;
    const uint32_t size = clip && !crops ? (uint32_t)clip->image_size : (uint32_t)S->detail.size;
    const uint32_t per = (uint32_t)S->detail.views;
    const stz_view_stream stream = {.o = o, .key = t2s_rng_key(S->seed, 4, 0x100 + oi), .per = per, .fresh = S->fresh_views};
    const uint32_t n_sets = stz_stream_sets(&stream);
    t2s_mesh dm = {0};
    int32_t *pov = NULL;
    float *eig = NULL, *pos_unit = NULL, *texts = NULL, *col_host = NULL;
    int32_t *view_text = NULL;
    int *labels = NULL;
    t2s_render_view *views = NULL;
    t2s_render_geom geom = {0};
    t2s_lnsf net = {0};
    stz_fit fit = {0}, gfit = {0};
    nn_tensor col = {0}, gcol = {0}, off = {0}, goff = {0}, goff2 = {0}, grey = {0}, gcol2 = {0};
    gpu_buf p0 = {0};
    gpu_seq *seq[STZ_FIXED_SETS] = {0};
    t2s_lnsf_vstep vstep = {0};
    t2s_lb lb = {0};
    stz_generalisation gen = {0};
    int redo_at = -1;
    t2s_status s = detail_mesh(c, oi, &dm, &pov);
    if (s != T2S_OK) goto out;
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "object", o->id);
        cJSON_AddNumberToObject(e, "vertices", dm.nv);
        cJSON_AddNumberToObject(e, "faces", dm.nf);
        t2s_runlog_event(&c->log, "subdivided", e);
    }
    /* Laplace–Beltrami eigenfunctions (cached on disk by mesh hash) */
    t2s_lb_opts lo;
    t2s_lb_opts_default(&lo);
    lo.nev = (uint32_t)S->eigen_count;
    if ((s = t2s_lb_compute_cached(&dm, &lo, &lb)) != T2S_OK) goto out;
    eig = malloc(sizeof(float) * T2S_LNSF_EIG * dm.nv);
    pos_unit = malloc(sizeof(float) * 3 * dm.nv);
    if (!eig || !pos_unit) { s = T2S_NOMEM("allocation"); goto out; }
    t2s_lb_features(&lb, T2S_LNSF_EIG, eig);
    float lo3[3], hi3[3], center[3], scale;
    t2s_mesh_bounds(&dm, lo3, hi3);
    t2s_unit_box_transform(lo3, hi3, center, &scale);
    for (uint32_t v = 0; v < dm.nv; v++)
        for (int k = 0; k < 3; k++) pos_unit[3 * v + k] = (dm.pos[3 * v + k] - center[k]) * scale;

    const int disp = S->displacement;
    t2s_lnsf_cfg cfg = {.n_points = dm.nv, .n_parts = so->n_parts, .displacement = disp,
                        .seed = t2s_rng_key(S->seed, 4, oi), .optim = T2S_OPTIM_DEFAULT(S->detail.lr)};
    cfg.optim.decay = S->lr_decay;
    cfg.optim.period = (uint32_t)S->lr_decay_every;
    if ((s = t2s_lnsf_create(c->gpu, &cfg, &net)) != T2S_OK) goto out;
    if ((s = t2s_lnsf_set_inputs(&net, pos_unit, eig, pov, so->part_color)) != T2S_OK) goto out;

    /* views and prompts: "<front|side|back> view of <T_i>, <style> style", new every step */
    views = calloc((size_t)n_sets * per, sizeof *views);
    labels = calloc((size_t)n_sets * per, sizeof *labels);
    view_text = calloc((size_t)n_sets * per, sizeof *view_text);
    if (!views || !labels || !view_text) { s = T2S_NOMEM("allocation"); goto out; }
    if ((s = stz_stream_initial(&stream, views, labels)) != T2S_OK) goto out;
    for (uint32_t i = 0; i < n_sets * per; i++) view_text[i] = labels[i] >= 0 && labels[i] < 3 ? labels[i] : 1;
    if ((s = t2s_render_geom_upload(c->gpu, &dm, &geom)) != T2S_OK) goto out;
    stz_fit_desc fd = {.n_sets = n_sets, .views_per_set = per, .size = size, .views = views, .masked = 1,
                       .target_hist = c->target_hist, .hist_weight = clip ? 0.0f : 1.0f, .dynamic = disp};
    if (clip) {
        texts = malloc(sizeof(float) * 3 * clip->proj_dim);
        if (!texts) { s = T2S_NOMEM("malloc(texts)"); goto out; }
        for (int k = 0; k < 3 && s == T2S_OK; k++) {
            char prompt[2048]; /* see stage_parts.c */
            stz_prompt_view(o, c->job->style, k, prompt, sizeof prompt);
            s = t2s_clip_guide_text(clip, prompt, texts + k * clip->proj_dim);
        }
        if (s != T2S_OK) goto out;
        fd.clip = clip, fd.clip_weight = 1.0f, fd.texts = texts, fd.n_texts = 3, fd.view_text = view_text;
        fd.crops = crops, fd.crop_min = S->crop_min_area, fd.crop_max = S->crop_max_area, fd.warp = 1;
    }
    if ((s = stz_fit_create(c->gpu, &geom, &fd, &fit)) != T2S_OK) goto out;
    if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 3, &col)) != T2S_OK) goto out;
    if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 3, &gcol)) != T2S_OK) goto out;
    if (disp) {
        /* the undisplaced positions stay in p0; geom.pos receives p0 + offset * normal each step */
        if ((s = gpu_alloc(c->gpu, (uint64_t)dm.nv * 12, &p0)) != T2S_OK) goto out;
        if ((s = gpu_upload(c->gpu, p0, 0, dm.pos, (uint64_t)dm.nv * 12)) != T2S_OK) goto out;
        if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 1, &off)) != T2S_OK) goto out;
        if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 1, &goff)) != T2S_OK) goto out;
        if (clip) {
            /* Text2Mesh's geometry term: the displaced shape in plain grey, judged by CLIP alone */
            stz_fit_desc gd = fd;
            gd.hist_weight = 0.0f;
            if ((s = stz_fit_create(c->gpu, &geom, &gd, &gfit)) != T2S_OK) goto out;
            float *g = malloc(sizeof(float) * 3 * dm.nv);
            if (!g) { s = T2S_NOMEM("malloc(grey)"); goto out; }
            for (uint32_t i = 0; i < 3 * dm.nv; i++) g[i] = 0.5f;
            s = nn_tensor_from_host(c->gpu, 2, (uint32_t[]){dm.nv, 3}, g, &grey);
            free(g);
            if (s != T2S_OK) goto out;
            if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 3, &gcol2)) != T2S_OK) goto out;
            if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 1, &goff2)) != T2S_OK) goto out;
        }
    }
    detail_eval_ctx ev = {.net = &net, .fit = &fit, .col = &col, .gcol = &gcol, .off = disp ? &off : NULL,
                          .goff = &goff, .p0 = p0, .nrm = geom.nrm, .pos = geom.pos, .nv = dm.nv};
    /* Each step evaluates the field on the vertices its views see (the gradient is exactly the
     * full evaluation's: style/field/lnsf.h); displaced geometry is only known after the forward, so
     * there the forward covers every vertex and the backward the displaced raster's vertices. */
    s = disp ? t2s_lnsf_dstep_init(&vstep, &net, &gcol, &goff) : t2s_lnsf_vstep_init(&vstep, &net, &col, &gcol);
    if (s != T2S_OK) goto out;
    int start;
    if ((s = detail_restore_progress(c, oi, &net, &start, &gen)) != T2S_OK) goto out;
    if (start < 0) { /* a fresh start: the untrained field's losses first */
        start = 0;
        if (S->heldout_views > 0 && (s = detail_evaluate(c, &ev, &stream, &gen.train_before, &gen.heldout_before)) != T2S_OK)
            goto out;
    }
record:
    for (uint32_t k = 0; k < n_sets; k++) {
        gpu_seq_destroy(seq[k]);
        seq[k] = NULL;
        if ((s = gpu_seq_create(c->gpu, &seq[k])) != T2S_OK) goto out;
        if (disp) {
            t2s_lnsf_record_forward(&net, seq[k], &col, &off);
            t2s_render_record_displace(seq[k], dm.nv, p0, geom.nrm, off.buf, geom.pos);
            stz_fit_record_disp(&fit, seq[k], k, col.buf, gcol.buf, goff.buf);
            if (gfit.g) {
                stz_fit_record_disp(&gfit, seq[k], k, grey.buf, gcol2.buf, goff2.buf);
                nn_axpy(seq[k], 1.0f, &goff2, &goff);
            }
            const t2s_viewset *seen[2] = {&fit.sets[k], gfit.g ? &gfit.sets[k] : NULL};
            t2s_lnsf_record_visible(&net, seq[k], seen, gfit.g ? 2 : 1, &geom); /* backward: dstep */
        } else {
            stz_fit_record(&fit, seq[k], k, col.buf, gcol.buf); /* the field's passes: vstep */
        }
        if ((s = gpu_seq_end(seq[k])) != T2S_OK) goto out;
    }
    if (redo_at >= 0) start = redo_at;
    char curve[128];
    snprintf(curve, sizeof curve, "detail/%s", o->id);
    float loss = 0;
    for (int it = start; it < S->detail.iterations; it++) {
        /* this step's views, backgrounds, prompts and crops, drawn from (seed, object, step):
         * written into the buffers the recorded sequence reads, so a resumed run draws the same */
        uint32_t set;
        uint64_t aug;
        if ((s = stz_stream_step(&stream, (uint64_t)it, views, labels, &set, &aug)) != T2S_OK) goto out;
        for (uint32_t i = 0; i < per; i++) view_text[i] = labels[i] >= 0 && labels[i] < 3 ? labels[i] : 1;
        if ((s = stz_fit_set_views(&fit, set, views, view_text)) != T2S_OK) goto out;
        if ((s = stz_fit_randomize(&fit, aug)) != T2S_OK) goto out;
        if (gfit.g) {
            if ((s = stz_fit_set_views(&gfit, set, views, view_text)) != T2S_OK) goto out;
            if ((s = stz_fit_randomize(&gfit, aug)) != T2S_OK) goto out;
        }
        if (!disp && (s = t2s_lnsf_vstep_forward(&vstep, &fit.sets[set], &geom)) != T2S_OK) goto out;
        if ((s = gpu_seq_run(seq[set])) != T2S_OK) goto out;
        if ((s = disp ? t2s_lnsf_dstep_backward(&vstep) : t2s_lnsf_vstep_backward(&vstep)) != T2S_OK) goto out;
        if (disp && (stz_fit_overflowed(&fit) || (gfit.g && stz_fit_overflowed(&gfit)))) {
            /* displaced triangles needed more raster chunks than recorded: grow, re-record and
             * carry on from the next step */
            T2S_WARN("detail %s: raster chunk list grew at step %d; re-recording", o->id, it);
            if ((s = stz_fit_regrow(&fit)) != T2S_OK) goto out;
            if (gfit.g && (s = stz_fit_regrow(&gfit)) != T2S_OK) goto out;
            redo_at = it + 1;
            goto record;
        }
        float lh, lc;
        if ((s = stz_fit_loss(&fit, &lh, &lc)) != T2S_OK) goto out;
        t2s_loss_sum sum = { 0 };
        t2s_loss_add(&sum, 1.0, clip ? lc : lh);
        if (gfit.g) { /* the grey-render geometry term: its CLIP term only */
            float gh, gc;
            if ((s = stz_fit_loss(&gfit, &gh, &gc)) != T2S_OK) goto out;
            t2s_loss_add(&sum, 1.0, gc);
        }
        loss = t2s_loss_value(&sum);
        t2s_runlog_curve(&c->log, curve, it, loss);
        t2s_runlog_progress(&c->log, "detail", o->id, it + 1, S->detail.iterations, loss);
        int last = it + 1 == S->detail.iterations;
        if (!last) {
            detail_progress dp = {oi, &net, (uint64_t)it + 1, &gen};
            if ((s = stz_maybe_checkpoint(c, "detail", it + 1, S->checkpoint_every, detail_save_progress, &dp)) != T2S_OK) goto out;
        }
    }
    if (S->heldout_views > 0) {
        if ((s = detail_evaluate(c, &ev, &stream, &gen.train_after, &gen.heldout_after)) != T2S_OK) goto out;
        gen.done = 1;
        stz_log_generalisation(c, "detail", oi, -1, &gen);
    }
    so->detail_gen = gen;
    /* the trained field's colours at every vertex */
    gpu_seq_destroy(seq[0]);
    seq[0] = NULL;
    if ((s = gpu_seq_create(c->gpu, &seq[0])) != T2S_OK) goto out;
    t2s_lnsf_record_forward(&net, seq[0], &col, disp ? &off : NULL);
    if ((s = gpu_seq_run(seq[0])) != T2S_OK) goto out;
    col_host = malloc(sizeof(float) * 3 * dm.nv);
    if (!col_host) { s = T2S_NOMEM("malloc(colours)"); goto out; }
    if ((s = nn_tensor_download(c->gpu, &col, col_host)) != T2S_OK) goto out;
    if (disp) {
        /* bake the learned displacement into the exported shape, with fresh vertex normals */
        float *o_host = malloc(sizeof(float) * dm.nv), *nrm = malloc(sizeof(float) * 3 * dm.nv);
        s = o_host && nrm ? nn_tensor_download(c->gpu, &off, o_host) : T2S_NOMEM("malloc(displacement)");
        if (s == T2S_OK) s = gpu_download(c->gpu, geom.nrm, 0, nrm, (uint64_t)dm.nv * 12);
        if (s == T2S_OK) {
            for (uint32_t v = 0; v < dm.nv; v++)
                for (int k = 0; k < 3; k++) dm.pos[3 * v + k] += o_host[v] * nrm[3 * v + k];
            free(dm.nrm);
            dm.nrm = malloc(sizeof(float) * 3 * dm.nv);
            if (dm.nrm) t2s_mesh_vertex_normals(&dm, dm.nrm);
            else s = T2S_NOMEM("malloc(normals)");
        }
        free(o_host), free(nrm);
        if (s != T2S_OK) goto out;
    }
    free(dm.col);
    dm.col = malloc(sizeof(float) * 4 * dm.nv);
    if (!dm.col) { s = T2S_NOMEM("malloc(vertex colours)"); goto out; }
    for (uint32_t v = 0; v < dm.nv; v++) {
        for (int k = 0; k < 3; k++) dm.col[4 * v + k] = col_host[3 * v + k];
        dm.col[4 * v + 3] = 1.0f;
    }
    free(dm.uv), dm.uv = NULL;
    t2s_mesh_free(&so->detail);
    so->detail = dm;
    dm = (t2s_mesh){0};
    so->detail_done = 1;
    so->detail_loss = loss;
out:
    t2s_lnsf_vstep_destroy(&vstep);
    for (int k = 0; k < STZ_FIXED_SETS; k++) gpu_seq_destroy(seq[k]);
    nn_tensor *ts[] = {&col, &gcol, &off, &goff, &goff2, &grey, &gcol2};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++)
        if (ts[i]->buf.chunk) nn_tensor_free(c->gpu, ts[i]);
    gpu_free(c->gpu, &p0);
    stz_fit_destroy(&gfit);
    stz_fit_destroy(&fit);
    if (net.gpu) t2s_lnsf_destroy(&net);
    t2s_render_geom_free(c->gpu, &geom);
    t2s_lb_free(&lb);
    t2s_mesh_free(&dm);
    free(pov), free(eig), free(pos_unit), free(texts), free(view_text), free(labels), free(views), free(col_host);
    return s;
}

/* Train object oi's field (continuing its training from the checkpoint, if any), keep the
 * result in the checkpoint and write it. */
static t2s_status detail_object(stz_ctx *c, uint32_t oi)
{
    T2S_TRY(detail_for_object(c, oi));
    char prefix[32];
    snprintf(prefix, sizeof prefix, "detail.%u.lnsf.", oi);
    t2s_ckpt_remove_prefix(&c->ckpt, prefix); /* finished: its mesh replaces the training state */
    T2S_TRY(stz_save_detail(c, oi));
    c->objects[oi].detail_done = 1;
    return stz_checkpoint(c);
}

t2s_status stz_stage_detail(stz_ctx *c)
{
    const int run = (c->S->stages_mask & T2S_STAGE_DETAIL) && (c->clip || c->S->detail_without_clip);
    if ((c->S->stages_mask & T2S_STAGE_DETAIL) && !run)
        t2s_runlog_event(&c->log, "note", cJSON_CreateString("no CLIP weights: detail stage skipped (it learns from text; "
                                                             "setting detail.without_clip runs it on the colour terms)"));
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        int found;
        T2S_TRY(stz_restore_detail(c, oi, &found));
        if (found || !run || (c->only_objects && !c->only_objects[oi])) continue;
        T2S_TRY(detail_object(c, oi));
        T2S_TRY(stz_check_stop(c, "detail"));
    }
    return T2S_OK;
}

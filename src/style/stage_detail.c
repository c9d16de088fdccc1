/* Stage 4, detail (Text2Scene §3.4): per object, a local neural style field (style/lnsf.h) on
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
#include "nn/ops.h"
#include "geom/subdivide.h"
#include "render/camera.h"
#include "style/lnsf.h"
#include "style/stylize_internal.h"
#include "style/stz_fit.h"
#include "style/stz_util.h"

enum { DETAIL_SETS = 2 };

/* The object split by part and subdivided; part per vertex. */
static t2s_status detail_mesh(stz_ctx *c, uint32_t oi, t2s_mesh *out, int32_t **part_of_vertex)
{
    const stz_object *so = &c->objects[oi];
    t2s_mesh sm;
    uint32_t *gov;
    T2S_TRY(stz_split_by_group(&c->scene.objects[oi].mesh, so->part_of_face, &sm, &gov));
    free(gov);
    t2s_subdiv sd;
    t2s_status s = t2s_geom_subdivide(&sm, (uint32_t)c->S->subdivide_faces, &sd);
    t2s_mesh_free(&sm);
    T2S_TRY(s);
    *out = sd.mesh;
    sd.mesh = (t2s_mesh){0};
    t2s_subdiv_free(&sd);
    /* every vertex lies in one part (the mesh was split), so any incident face tells which */
    *part_of_vertex = calloc(out->nv, sizeof(int32_t));
    if (!*part_of_vertex) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    for (uint32_t f = 0; f < out->nf; f++)
        for (int k = 0; k < 3; k++) (*part_of_vertex)[out->tri[3 * f + k]] = (int32_t)out->face_group[f];
    return T2S_OK;
}

static void lnsf_path(stz_ctx *c, uint32_t oi, char *p, size_t n) { snprintf(p, n, "%s/detail_%u.lnsf", c->out, oi); }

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
    gpu_seq *seq[DETAIL_SETS] = {0};
    t2s_lb lb = {0};
    int start_at = -1;
    char key[64], path[1200];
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
    if (!eig || !pos_unit) { s = t2s_fail(T2S_E_RUNTIME, "out of memory"); goto out; }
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

    /* views and prompts: "<front|side|back> view of <T_i>, <style> style" */
    const uint32_t n_views = DETAIL_SETS * per;
    views = calloc(n_views, sizeof *views);
    labels = calloc(n_views, sizeof *labels);
    if ((s = stz_object_views(o, t2s_rng_key(S->seed, 4, 0x100 + oi), n_views, 1, views, labels)) != T2S_OK) goto out;
    if ((s = t2s_render_geom_upload(c->gpu, &dm, &geom)) != T2S_OK) goto out;
    stz_fit_desc fd = {.n_sets = DETAIL_SETS, .views_per_set = per, .size = size, .views = views, .masked = 1,
                       .target_hist = c->target_hist, .hist_weight = clip ? 0.0f : 1.0f, .dynamic = disp};
    if (clip) {
        static const char *names[3] = {"front", "side", "back"};
        texts = malloc(sizeof(float) * 3 * clip->proj_dim);
        view_text = malloc(sizeof(int32_t) * n_views);
        for (int k = 0; k < 3 && s == T2S_OK; k++) {
            char prompt[700];
            if (o->text && *o->text) snprintf(prompt, sizeof prompt, "%s view of %s, %s style", names[k], o->text, c->job->style);
            else snprintf(prompt, sizeof prompt, "%s view of a %s, %s style", names[k], o->cls, c->job->style);
            s = t2s_clip_guide_text(clip, prompt, texts + k * clip->proj_dim);
        }
        if (s != T2S_OK) goto out;
        for (uint32_t i = 0; i < n_views; i++) view_text[i] = labels[i] >= 0 && labels[i] < 3 ? labels[i] : 1;
        fd.clip = clip, fd.clip_weight = 1.0f, fd.texts = texts, fd.n_texts = 3, fd.view_text = view_text;
        fd.crops = crops, fd.crop_min = S->crop_min_area, fd.crop_max = S->crop_max_area;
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
            for (uint32_t i = 0; i < 3 * dm.nv; i++) g[i] = 0.5f;
            s = nn_tensor_from_host(c->gpu, 2, (uint32_t[]){dm.nv, 3}, g, &grey);
            free(g);
            if (s != T2S_OK) goto out;
            if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 3, &gcol2)) != T2S_OK) goto out;
            if ((s = nn_tensor_alloc_2d(c->gpu, dm.nv, 1, &goff2)) != T2S_OK) goto out;
        }
    }
record:
    for (int k = 0; k < DETAIL_SETS; k++) {
        gpu_seq_destroy(seq[k]);
        seq[k] = NULL;
        if ((s = gpu_seq_create(c->gpu, &seq[k])) != T2S_OK) goto out;
        t2s_lnsf_record_forward(&net, seq[k], &col, disp ? &off : NULL);
        if (disp) {
            t2s_render_record_displace(seq[k], dm.nv, p0, geom.nrm, off.buf, geom.pos);
            stz_fit_record_disp(&fit, seq[k], (uint32_t)k, col.buf, gcol.buf, goff.buf);
            if (gfit.g) {
                stz_fit_record_disp(&gfit, seq[k], (uint32_t)k, grey.buf, gcol2.buf, goff2.buf);
                nn_axpy(seq[k], 1.0f, &goff2, &goff);
            }
        } else {
            stz_fit_record(&fit, seq[k], (uint32_t)k, col.buf, gcol.buf);
        }
        t2s_lnsf_record_backward(&net, seq[k], &gcol, disp ? &goff : NULL);
        t2s_lnsf_record_step(&net, seq[k]);
        if ((s = gpu_seq_end(seq[k])) != T2S_OK) goto out;
    }
    /* resume inside this object's training */
    snprintf(key, sizeof key, "detail.%u.iter", oi);
    lnsf_path(c, oi, path, sizeof path);
    int start = 0;
    if (start_at >= 0) {
        start = start_at; /* re-recorded after a visibility overflow */
    } else if (t2s_ckpt_get(&c->ckpt, key)) {
        uint64_t it;
        if ((s = t2s_ckpt_get_u64(&c->ckpt, key, &it, c->ckpt_path)) != T2S_OK) goto out;
        if ((s = t2s_lnsf_load(&net, path)) != T2S_OK) goto out;
        start = (int)it;
    }
    char curve[128];
    snprintf(curve, sizeof curve, "detail/%s", o->id);
    float loss = 0;
    for (int it = start; it < S->detail.iterations; it++) {
        /* new crops every step, drawn from (seed, object, step): a resumed run draws the same */
        if ((s = stz_fit_randomize(&fit, t2s_rng_key(S->seed, 4, ((uint64_t)oi << 32) | (uint64_t)it))) != T2S_OK) goto out;
        if ((s = gpu_seq_run(seq[it % DETAIL_SETS])) != T2S_OK) goto out;
        if (disp && (stz_fit_overflowed(&fit) || (gfit.g && stz_fit_overflowed(&gfit)))) {
            /* displaced triangles needed more raster chunks than recorded: grow, re-record and
             * redo this step (the weights were not updated from a complete picture) */
            T2S_WARN("detail %s: raster chunk list grew at step %d; re-recording", o->id, it);
            if ((s = t2s_lnsf_save(&net, path)) != T2S_OK) goto out;
            if ((s = stz_fit_regrow(&fit)) != T2S_OK) goto out;
            if (gfit.g && (s = stz_fit_regrow(&gfit)) != T2S_OK) goto out;
            if ((s = t2s_lnsf_load(&net, path)) != T2S_OK) goto out;
            start_at = it;
            goto record;
        }
        float lh, lc;
        if ((s = stz_fit_loss(&fit, &lh, &lc)) != T2S_OK) goto out;
        loss = clip ? lc : lh;
        if (gfit.g) {
            float a, b;
            if ((s = stz_fit_loss(&gfit, &a, &b)) != T2S_OK) goto out;
            loss += b;
        }
        t2s_runlog_curve(&c->log, curve, it, loss);
        t2s_runlog_progress(&c->log, "detail", o->id, it + 1, S->detail.iterations, loss);
        int last = it + 1 == S->detail.iterations;
        if (!last && ((it + 1) % S->checkpoint_every == 0 || stz_interrupted(c))) {
            if ((s = t2s_lnsf_save(&net, path)) != T2S_OK) goto out;
            if ((s = t2s_ckpt_put_u64(&c->ckpt, key, (uint64_t)it + 1)) != T2S_OK) goto out;
            if ((s = stz_checkpoint(c)) != T2S_OK) goto out;
            stz_fault_point("detail", it + 1);
            if (stz_interrupted(c)) { s = t2s_fail(T2S_E_INTERRUPTED, "interrupted in the detail stage; resume with --resume"); goto out; }
        }
    }
    /* the trained field's colours at every vertex */
    gpu_seq_destroy(seq[0]);
    seq[0] = NULL;
    if ((s = gpu_seq_create(c->gpu, &seq[0])) != T2S_OK) goto out;
    t2s_lnsf_record_forward(&net, seq[0], &col, disp ? &off : NULL);
    if ((s = gpu_seq_run(seq[0])) != T2S_OK) goto out;
    col_host = malloc(sizeof(float) * 3 * dm.nv);
    if ((s = nn_tensor_download(c->gpu, &col, col_host)) != T2S_OK) goto out;
    if (disp) {
        /* bake the learned displacement into the exported shape, with fresh vertex normals */
        float *o_host = malloc(sizeof(float) * dm.nv), *nrm = malloc(sizeof(float) * 3 * dm.nv);
        s = nn_tensor_download(c->gpu, &off, o_host);
        if (s == T2S_OK) s = gpu_download(c->gpu, geom.nrm, 0, nrm, (uint64_t)dm.nv * 12);
        if (s == T2S_OK) {
            for (uint32_t v = 0; v < dm.nv; v++)
                for (int k = 0; k < 3; k++) dm.pos[3 * v + k] += o_host[v] * nrm[3 * v + k];
            free(dm.nrm);
            dm.nrm = malloc(sizeof(float) * 3 * dm.nv);
            t2s_mesh_vertex_normals(&dm, dm.nrm);
        }
        free(o_host), free(nrm);
        if (s != T2S_OK) goto out;
    }
    free(dm.col);
    dm.col = malloc(sizeof(float) * 4 * dm.nv);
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
    for (int k = 0; k < DETAIL_SETS; k++) gpu_seq_destroy(seq[k]);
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

/* A finished object is kept in the checkpoint as its subdivided mesh with colours. */
static t2s_status save_detail(stz_ctx *c, uint32_t oi)
{
    const t2s_mesh *m = &c->objects[oi].detail;
    char k[64];
    uint32_t hdr[2] = {m->nv, m->nf};
    snprintf(k, sizeof k, "detail.%u.size", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, hdr, sizeof hdr));
    snprintf(k, sizeof k, "detail.%u.pos", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->pos, sizeof(float) * 3 * m->nv));
    snprintf(k, sizeof k, "detail.%u.col", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->col, sizeof(float) * 4 * m->nv));
    snprintf(k, sizeof k, "detail.%u.tri", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->tri, sizeof(uint32_t) * 3 * m->nf));
    snprintf(k, sizeof k, "detail.%u.group", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->face_group, sizeof(uint32_t) * m->nf));
    snprintf(k, sizeof k, "detail.%u.loss", oi);
    return t2s_ckpt_put(&c->ckpt, k, &c->objects[oi].detail_loss, sizeof(float));
}

static t2s_status restore_detail(stz_ctx *c, uint32_t oi, int *found)
{
    char k[64];
    uint32_t hdr[2];
    snprintf(k, sizeof k, "detail.%u.size", oi);
    *found = 0;
    if (!t2s_ckpt_get(&c->ckpt, k)) return T2S_OK;
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, hdr, sizeof hdr, c->ckpt_path));
    t2s_mesh *m = &c->objects[oi].detail;
    t2s_mesh_free(m);
    m->nv = hdr[0], m->nf = hdr[1];
    m->pos = malloc(sizeof(float) * 3 * m->nv);
    m->col = malloc(sizeof(float) * 4 * m->nv);
    m->tri = malloc(sizeof(uint32_t) * 3 * m->nf);
    m->face_group = malloc(sizeof(uint32_t) * m->nf);
    if (!m->pos || !m->col || !m->tri || !m->face_group) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    snprintf(k, sizeof k, "detail.%u.pos", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->pos, sizeof(float) * 3 * m->nv, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.col", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->col, sizeof(float) * 4 * m->nv, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.tri", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->tri, sizeof(uint32_t) * 3 * m->nf, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.group", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->face_group, sizeof(uint32_t) * m->nf, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.loss", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, &c->objects[oi].detail_loss, sizeof(float), c->ckpt_path));
    c->objects[oi].detail_done = 1;
    *found = 1;
    return T2S_OK;
}

t2s_status stz_stage_detail(stz_ctx *c)
{
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        int found;
        T2S_TRY(restore_detail(c, oi, &found));
        if (found || !(c->S->stages_mask & T2S_STAGE_DETAIL)) continue;
        T2S_TRY(detail_for_object(c, oi));
        T2S_TRY(save_detail(c, oi));
        T2S_TRY(stz_checkpoint(c));
        char path[1200];
        lnsf_path(c, oi, path, sizeof path);
        remove(path); /* the object's finished mesh is in the checkpoint now */
        if (stz_interrupted(c)) return t2s_fail(T2S_E_INTERRUPTED, "interrupted; resume with --resume");
    }
    return T2S_OK;
}

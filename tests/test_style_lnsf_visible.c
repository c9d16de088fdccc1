/* The LNSF's visible-set evaluation (style/field/lnsf_visible.c) against the full evaluation: the same
 * field trained side by side for several steps through the real render -> histogram loss ->
 * colour-gradient path (stz_fit), views changing every step, one copy evaluated at every vertex,
 * the other only at the vertices its views see. Expected bit-identical weights, gradients and
 * visible colours after every step: invisible vertices get exactly zero colour gradient, so
 * their rows add exact zeros to every sum over rows; the compact rows keep the vertex order, so
 * the nonzero terms of each sum meet in the same order; the embedding gradient is a fixed-point
 * scatter. A small row step makes the padding rows and the re-recording on a new count part of
 * the test. The same for a displacement model (forward on every vertex, the backward on the
 * vertices of the displaced raster). Also: the CPU devices' fused row passes give the bits of the
 * generic ops. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "nn/ops.h"
#include "render_testmesh.h"
#include "style/field/lnsf.h"
#include "style/services/fit.h"
#include "testutil.h"

#define NPARTS 3
#define STEPS 5
#define SIZE 32

/* A normalised target histogram, `peak` times higher in every `every`-th bin: far from any
 * render, so the histogram term has a gradient everywhere. */
static float *spiky_target(int every, float peak)
{
    float *t = malloc(sizeof(float) * T2S_HIST_SIZE);
    assert_non_null(t);
    double sum = 0;
    for (int i = 0; i < T2S_HIST_SIZE; i++) sum += t[i] = (i % every == 0 ? peak : 1.0f);
    for (int i = 0; i < T2S_HIST_SIZE; i++) t[i] = (float)(t[i] / sum);
    return t;
}

/* The field's inputs on a sphere in the unit box: positions, random eigenfunctions (seed) and
 * base colours (seed + 1), parts in turn. */
typedef struct sphere_inputs {
    t2s_mesh m;
    uint32_t n;
    float *pos, *eig, base[NPARTS * 3];
    int32_t *part;
} sphere_inputs;

static void sphere_inputs_make(sphere_inputs *in, uint64_t seed)
{
    tm_sphere(&in->m, 0.5f, 24, 32);
    const uint32_t n = in->n = in->m.nv;
    in->pos = malloc(sizeof(float) * 3 * n), in->eig = malloc(sizeof(float) * T2S_LNSF_EIG * n);
    in->part = malloc(sizeof(int32_t) * n);
    assert_true(in->pos && in->eig && in->part);
    for (uint32_t v = 0; v < n; v++) {
        for (int k = 0; k < 3; k++) in->pos[3 * v + k] = in->m.pos[3 * v + k] + 0.5f;
        in->part[v] = (int32_t)(v % NPARTS);
    }
    tu_fill_uniform(in->eig, (size_t)T2S_LNSF_EIG * n, -1, 1, seed);
    tu_fill_uniform(in->base, NPARTS * 3, 0.2f, 0.8f, seed + 1);
}

static void sphere_inputs_free(sphere_inputs *in)
{
    t2s_mesh_free(&in->m);
    free(in->pos), free(in->eig), free(in->part);
}

static void test_visible_equals_full(void **state)
{
    (void)state;
    sphere_inputs in;
    sphere_inputs_make(&in, 11);
    t2s_mesh m = in.m;
    const uint32_t n = in.n;
    float *pos = in.pos, *eig = in.eig, *base = in.base;
    int32_t *part = in.part;
    t2s_lnsf_cfg cfg = {n, NPARTS, 0, 7, T2S_OPTIM_DEFAULT(5e-3f)};
    t2s_lnsf full, vis;
    assert_int_equal(t2s_lnsf_create(tu_gpu, &cfg, &full), T2S_OK);
    assert_int_equal(t2s_lnsf_create(tu_gpu, &cfg, &vis), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&full, pos, eig, part, base), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&vis, pos, eig, part, base), T2S_OK);

    t2s_render_geom geom;
    assert_int_equal(t2s_render_geom_upload(tu_gpu, &m, &geom), T2S_OK);
    t2s_render_view view;
    tm_view(&view, 0.3f, 0.4f, 1.4f, 50, 0.01f);
    float *target = spiky_target(7, 3.0f);
    stz_fit_desc fd = {.n_sets = 1, .views_per_set = 1, .size = SIZE, .views = &view, .masked = 1,
                       .target_hist = target, .hist_weight = 1.0f};
    stz_fit fit;
    assert_int_equal(stz_fit_create(tu_gpu, &geom, &fd, &fit), T2S_OK);
    nn_tensor col_f, gcol_f, col_v, gcol_v;
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &col_f), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &gcol_f), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &col_v), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &gcol_v), T2S_OK);
    /* the full evaluation, as the detail stage recorded it before */
    gpu_seq *sf, *sv;
    assert_int_equal(gpu_seq_create(tu_gpu, &sf), T2S_OK);
    t2s_lnsf_record_forward(&full, sf, &col_f, NULL);
    stz_fit_record(&fit, sf, 0, col_f.buf, gcol_f.buf);
    t2s_lnsf_record_backward(&full, sf, &gcol_f, NULL);
    t2s_lnsf_record_step(&full, sf);
    assert_int_equal(gpu_seq_end(sf), T2S_OK);
    /* the visible-set step: the fit alone between vstep's forward and backward */
    assert_int_equal(gpu_seq_create(tu_gpu, &sv), T2S_OK);
    stz_fit_record(&fit, sv, 0, col_v.buf, gcol_v.buf);
    assert_int_equal(gpu_seq_end(sv), T2S_OK);
    t2s_lnsf_vstep st;
    assert_int_equal(t2s_lnsf_vstep_init(&st, &vis, &col_v, &gcol_v), T2S_OK);
    st.row_step = 64;

    const uint32_t np = full.lay.total;
    float *pf = malloc(sizeof(float) * np), *pv = malloc(sizeof(float) * np);
    float *gf = malloc(sizeof(float) * np), *gvv = malloc(sizeof(float) * np);
    float *cf = malloc(sizeof(float) * 3 * n), *cv = malloc(sizeof(float) * 3 * n), *dg = malloc(sizeof(float) * 3 * n);
    int32_t *idx = malloc(sizeof(int32_t) * n);
    uint32_t rows_seen[STEPS];
    for (int it = 0; it < STEPS; it++) {
        /* a camera going round the sphere and closer: the visible set changes every step */
        float a = 0.9f * (float)it, r = 2.0f - 0.25f * (float)it;
        tm_view(&view, r * sinf(a), 0.3f - 0.2f * (float)it, r * cosf(a), 50, 0.01f);
        assert_int_equal(stz_fit_set_views(&fit, 0, &view, NULL), T2S_OK);
        assert_int_equal(gpu_seq_run(sf), T2S_OK);
        assert_int_equal(t2s_lnsf_vstep_forward(&st, &fit.sets[0], &geom), T2S_OK);
        assert_int_equal(gpu_seq_run(sv), T2S_OK);
        assert_int_equal(t2s_lnsf_vstep_backward(&st), T2S_OK);
        rows_seen[it] = st.rows;
        printf("step %d: %u of %u vertices visible, %u rows\n", it, st.visible, n, st.rows);
        /* not a vacuous test: part of the sphere is hidden, part seen, and the gradient lives */
        assert_true(st.visible > 0 && st.visible < n / 2 + n / 4);
        assert_true(st.rows >= st.visible && st.rows < n);
        assert_int_equal(nn_tensor_download(tu_gpu, &gcol_f, dg), T2S_OK);
        assert_int_equal(gpu_download(tu_gpu, vis.vis_idx.buf, 0, idx, sizeof(int32_t) * n), T2S_OK);
        char *seen = calloc(n, 1);
        for (uint32_t i = 0; i < st.visible; i++) {
            assert_true(idx[i] >= 0 && (uint32_t)idx[i] < n && (i == 0 || idx[i] > idx[i - 1]));
            seen[idx[i]] = 1;
        }
        for (uint32_t i = st.visible; i < n; i++) assert_int_equal(idx[i], -1);
        uint32_t live = 0;
        for (uint32_t v = 0; v < n; v++) {
            int nz = dg[3 * v] != 0 || dg[3 * v + 1] != 0 || dg[3 * v + 2] != 0;
            live += nz;
            if (nz && !seen[v]) fail_msg("step %d: vertex %u has a colour gradient but is not in the visible set", it, v);
        }
        free(seen);
        assert_true(live > 0);
        /* weights after the step, their gradients, and the colours the views saw */
        assert_int_equal(nn_tensor_download(tu_gpu, &full.opt.param, pf), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &vis.opt.param, pv), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &full.opt.grad, gf), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &vis.opt.grad, gvv), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &col_f, cf), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &col_v, cv), T2S_OK);
        double gnorm = 0;
        for (uint32_t i = 0; i < np; i++) {
            gnorm += (double)gf[i] * gf[i];
            if (gf[i] != gvv[i]) fail_msg("step %d: gradient %u: full %.9g, visible set %.9g", it, i, gf[i], gvv[i]);
        }
        assert_true(gnorm > 0);
        if (memcmp(pf, pv, sizeof(float) * np)) {
            for (uint32_t i = 0; i < np; i++)
                if (memcmp(&pf[i], &pv[i], 4)) fail_msg("step %d: weight %u: full %.9g, visible set %.9g", it, i, pf[i], pv[i]);
        }
        for (uint32_t i = 0; i < st.visible; i++)
            for (int c = 0; c < 3; c++)
                if (memcmp(&cf[3 * idx[i] + c], &cv[3 * idx[i] + c], 4))
                    fail_msg("step %d: colour of visible vertex %d differs", it, idx[i]);
    }
    int rerecorded = 0;
    for (int it = 1; it < STEPS; it++) rerecorded |= rows_seen[it] != rows_seen[0];
    assert_true(rerecorded); /* the row count changed at least once: new sequences were recorded */

    free(pf), free(pv), free(gf), free(gvv), free(cf), free(cv), free(dg), free(idx), free(target);
    t2s_lnsf_vstep_destroy(&st);
    gpu_seq_destroy(sf), gpu_seq_destroy(sv);
    nn_tensor_free(tu_gpu, &col_f), nn_tensor_free(tu_gpu, &gcol_f);
    nn_tensor_free(tu_gpu, &col_v), nn_tensor_free(tu_gpu, &gcol_v);
    stz_fit_destroy(&fit);
    t2s_render_geom_free(tu_gpu, &geom);
    t2s_lnsf_destroy(&full), t2s_lnsf_destroy(&vis);
    sphere_inputs_free(&in);
}

/* One displacement model trained through the dynamic fit: its own copy of the geometry, the
 * undisplaced positions, colours, offsets and their gradients. */
typedef struct disp_run {
    t2s_lnsf net;
    t2s_render_geom geom;
    stz_fit fit;
    gpu_buf p0;
    nn_tensor col, gcol, off, goff;
    gpu_seq *seq;
} disp_run;

static void disp_run_init(disp_run *r, const t2s_mesh *m, const t2s_lnsf_cfg *cfg, const float *pos, const float *eig,
                          const int32_t *part, const float *base, const stz_fit_desc *fd)
{
    const uint32_t n = m->nv;
    memset(r, 0, sizeof *r);
    assert_int_equal(t2s_lnsf_create(tu_gpu, cfg, &r->net), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&r->net, pos, eig, part, base), T2S_OK);
    assert_int_equal(t2s_render_geom_upload(tu_gpu, m, &r->geom), T2S_OK);
    assert_int_equal(stz_fit_create(tu_gpu, &r->geom, fd, &r->fit), T2S_OK);
    assert_int_equal(gpu_alloc(tu_gpu, (uint64_t)n * 12, &r->p0), T2S_OK);
    assert_int_equal(gpu_upload(tu_gpu, r->p0, 0, m->pos, (uint64_t)n * 12), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &r->col), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &r->gcol), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 1, &r->off), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 1, &r->goff), T2S_OK);
    assert_int_equal(gpu_seq_create(tu_gpu, &r->seq), T2S_OK);
    /* as the detail stage records a displacement step */
    t2s_lnsf_record_forward(&r->net, r->seq, &r->col, &r->off);
    t2s_render_record_displace(r->seq, n, r->p0, r->geom.nrm, r->off.buf, r->geom.pos);
    stz_fit_record_disp(&r->fit, r->seq, 0, r->col.buf, r->gcol.buf, r->goff.buf);
}

static void disp_run_free(disp_run *r)
{
    gpu_seq_destroy(r->seq);
    nn_tensor *ts[] = {&r->col, &r->gcol, &r->off, &r->goff};
    for (int i = 0; i < 4; i++) nn_tensor_free(tu_gpu, ts[i]);
    gpu_free(tu_gpu, &r->p0);
    stz_fit_destroy(&r->fit);
    t2s_render_geom_free(tu_gpu, &r->geom);
    t2s_lnsf_destroy(&r->net);
}

static void download_all(const nn_tensor *t, float *out) { assert_int_equal(nn_tensor_download(tu_gpu, t, out), T2S_OK); }

/* generic: the GPU path's element-wise ops instead of the CPU devices' fused row passes */
static void displaced_case(int generic)
{
    t2s_lnsf_force_generic = generic;
    sphere_inputs in;
    sphere_inputs_make(&in, 21);
    t2s_mesh m = in.m;
    const uint32_t n = in.n;
    float *pos = in.pos, *eig = in.eig, *base = in.base;
    int32_t *part = in.part;
    t2s_lnsf_cfg cfg = {n, NPARTS, 1, 9, T2S_OPTIM_DEFAULT(5e-3f)};
    t2s_render_view view;
    tm_view(&view, 0.3f, 0.4f, 1.4f, 50, 0.01f);
    float *target = spiky_target(5, 4.0f);
    stz_fit_desc fd = {.n_sets = 1, .views_per_set = 1, .size = SIZE, .views = &view, .masked = 1,
                       .target_hist = target, .hist_weight = 1.0f, .dynamic = 1};
    disp_run full, vis;
    disp_run_init(&full, &m, &cfg, pos, eig, part, base, &fd);
    disp_run_init(&vis, &m, &cfg, pos, eig, part, base, &fd);
    /* the full evaluation: the backward over every vertex in the same sequence */
    t2s_lnsf_record_backward(&full.net, full.seq, &full.gcol, &full.goff);
    t2s_lnsf_record_step(&full.net, full.seq);
    assert_int_equal(gpu_seq_end(full.seq), T2S_OK);
    /* the visible set of the displaced raster, then the gathered backward */
    t2s_lnsf_vstep st;
    assert_int_equal(t2s_lnsf_dstep_init(&st, &vis.net, &vis.gcol, &vis.goff), T2S_OK);
    st.row_step = 16;
    const t2s_viewset *seen[1] = {&vis.fit.sets[0]};
    t2s_lnsf_record_visible(&vis.net, vis.seq, seen, 1, &vis.geom);
    assert_int_equal(gpu_seq_end(vis.seq), T2S_OK);

    const uint32_t np = full.net.lay.total;
    float *pf = malloc(sizeof(float) * np), *pv = malloc(sizeof(float) * np);
    float *gf = malloc(sizeof(float) * np), *gvv = malloc(sizeof(float) * np);
    float *of = malloc(sizeof(float) * n), *ov = malloc(sizeof(float) * n), *go = malloc(sizeof(float) * n);
    float *dg = malloc(sizeof(float) * 3 * n);
    int32_t *idx = malloc(sizeof(int32_t) * n);
    uint32_t rows_seen[STEPS];
    double off_max = 0;
    for (int it = 0; it < STEPS; it++) {
        float a = 1.1f * (float)it, r = 2.0f - 0.2f * (float)it;
        tm_view(&view, r * sinf(a), 0.2f - 0.25f * (float)it, r * cosf(a), 50, 0.01f);
        assert_int_equal(stz_fit_set_views(&full.fit, 0, &view, NULL), T2S_OK);
        assert_int_equal(stz_fit_set_views(&vis.fit, 0, &view, NULL), T2S_OK);
        assert_int_equal(gpu_seq_run(full.seq), T2S_OK);
        assert_int_equal(gpu_seq_run(vis.seq), T2S_OK);
        assert_int_equal(t2s_lnsf_dstep_backward(&st), T2S_OK);
        assert_false(stz_fit_overflowed(&full.fit) || stz_fit_overflowed(&vis.fit));
        rows_seen[it] = st.rows;
        printf("displaced step %d%s: %u of %u vertices visible, %u rows\n", it, generic ? " (generic ops)" : "", st.visible,
               n, st.rows);
        assert_true(st.visible > 0 && st.visible < n / 2 + n / 4);
        assert_true(st.rows >= st.visible && st.rows < n);
        /* both gradients live only on the visible set, and both are used */
        download_all(&full.gcol, dg);
        download_all(&full.goff, go);
        assert_int_equal(gpu_download(tu_gpu, vis.net.vis_idx.buf, 0, idx, sizeof(int32_t) * n), T2S_OK);
        char *in_set = calloc(n, 1);
        for (uint32_t i = 0; i < st.visible; i++) {
            assert_true(idx[i] >= 0 && (uint32_t)idx[i] < n && (i == 0 || idx[i] > idx[i - 1]));
            in_set[idx[i]] = 1;
        }
        for (uint32_t i = st.visible; i < n; i++) assert_int_equal(idx[i], -1);
        uint32_t live_c = 0, live_o = 0;
        for (uint32_t v = 0; v < n; v++) {
            int nc = dg[3 * v] != 0 || dg[3 * v + 1] != 0 || dg[3 * v + 2] != 0, no = go[v] != 0;
            live_c += nc, live_o += no;
            if ((nc || no) && !in_set[v])
                fail_msg("step %d: vertex %u has a gradient but is not in the displaced raster's set", it, v);
        }
        free(in_set);
        assert_true(live_c > 0 && live_o > 0);
        download_all(&full.net.opt.param, pf);
        download_all(&vis.net.opt.param, pv);
        download_all(&full.net.opt.grad, gf);
        download_all(&vis.net.opt.grad, gvv);
        double gnorm = 0, gdisp = 0;
        for (uint32_t i = 0; i < np; i++) {
            gnorm += (double)gf[i] * gf[i];
            if (i >= full.net.lay.dw5 && i < full.net.lay.db6 + 1) gdisp += (double)gf[i] * gf[i];
            if (memcmp(&gf[i], &gvv[i], 4)) fail_msg("step %d: gradient %u: full %.9g, visible set %.9g", it, i, gf[i], gvv[i]);
            if (memcmp(&pf[i], &pv[i], 4)) fail_msg("step %d: weight %u: full %.9g, visible set %.9g", it, i, pf[i], pv[i]);
        }
        assert_true(gnorm > 0 && gdisp > 0);
        /* the offsets (every vertex: the raster needs them all) */
        download_all(&full.off, of);
        download_all(&vis.off, ov);
        assert_memory_equal(of, ov, sizeof(float) * n);
        for (uint32_t v = 0; v < n; v++) off_max = fmax(off_max, fabs(of[v]));
    }
    printf("largest offset after the steps %d: %.3g\n", STEPS - 1, off_max);
    /* the mesh did move (later rasters saw displaced positions), and not to the tanh limit 0.1,
     * where the offset gradient would vanish */
    assert_true(off_max > 1e-3 && off_max < 0.09);
    int rerecorded = 0;
    for (int it = 1; it < STEPS; it++) rerecorded |= rows_seen[it] != rows_seen[0];
    assert_true(rerecorded);

    free(pf), free(pv), free(gf), free(gvv), free(of), free(ov), free(go), free(dg), free(idx), free(target);
    t2s_lnsf_vstep_destroy(&st);
    disp_run_free(&full), disp_run_free(&vis);
    sphere_inputs_free(&in);
    t2s_lnsf_force_generic = 0;
}

static void test_displaced_visible_equals_full(void **state)
{
    (void)state;
    displaced_case(0);
    displaced_case(1);
}

/* The fused row passes of CPU devices (shaders/style/lnsf_rows.comp) against the generic
 * element-wise ops they replace (the GPU path): the same bits forward and backward; likewise
 * the fused passes reading storage buffers instead of texel views, and with the part
 * embedding's gradient folded into layer 1's row pass instead of its own (nn_embedding_bwd). */
static void test_fused_rows_equal_generic(void **state)
{
    (void)state;
    const uint32_t n = 300;
    float *pos = malloc(sizeof(float) * 3 * n), *eig = malloc(sizeof(float) * T2S_LNSF_EIG * n);
    float *dcol = malloc(sizeof(float) * 3 * n), base[NPARTS * 3];
    int32_t *part = malloc(sizeof(int32_t) * n);
    tu_fill_uniform(pos, 3 * n, 0, 1, 1);
    tu_fill_uniform(eig, (size_t)T2S_LNSF_EIG * n, -1, 1, 2);
    tu_fill_uniform(dcol, 3 * n, -1, 1, 3);
    tu_fill_uniform(base, NPARTS * 3, 0.2f, 0.8f, 4);
    for (uint32_t i = 0; i < n; i++) part[i] = (int32_t)((i * 5) % NPARTS);
    t2s_lnsf_cfg cfg = {n, NPARTS, 0, 3, T2S_OPTIM_DEFAULT(5e-3f)};
    enum { WAYS = 4 };
    float *out[WAYS][3];
    uint32_t np = 0;
    for (int generic = 0; generic < WAYS; generic++) {
        t2s_lnsf_force_generic = generic == 1;
        t2s_lnsf_texel_rows = generic != 2;
        t2s_lnsf_fuse_emb_grad = generic != 3;
        t2s_lnsf l;
        assert_int_equal(t2s_lnsf_create(tu_gpu, &cfg, &l), T2S_OK);
        assert_int_equal(t2s_lnsf_set_inputs(&l, pos, eig, part, base), T2S_OK);
        np = l.lay.total;
        nn_tensor col, dc;
        assert_int_equal(nn_tensor_alloc_2d(tu_gpu, n, 3, &col), T2S_OK);
        assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){n, 3}, dcol, &dc), T2S_OK);
        gpu_seq *s;
        assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
        /* three steps, so the zero-initialised head has learned something the trunk sees */
        t2s_lnsf_record_forward(&l, s, &col, NULL);
        t2s_lnsf_record_backward(&l, s, &dc, NULL);
        t2s_lnsf_record_step(&l, s);
        for (int it = 0; it < 3; it++) assert_int_equal(gpu_seq_run(s), T2S_OK);
        out[generic][0] = malloc(sizeof(float) * np), out[generic][1] = malloc(sizeof(float) * np);
        out[generic][2] = malloc(sizeof(float) * 3 * n);
        assert_int_equal(nn_tensor_download(tu_gpu, &l.opt.param, out[generic][0]), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &l.opt.grad, out[generic][1]), T2S_OK);
        assert_int_equal(nn_tensor_download(tu_gpu, &col, out[generic][2]), T2S_OK);
        gpu_seq_destroy(s);
        nn_tensor_free(tu_gpu, &col), nn_tensor_free(tu_gpu, &dc);
        t2s_lnsf_destroy(&l);
    }
    t2s_lnsf_force_generic = 0, t2s_lnsf_texel_rows = 1, t2s_lnsf_fuse_emb_grad = 1;
    static const char *way[WAYS] = {"fused", "generic", "fused, storage rows", "fused, emb grad apart (its own scatter)"};
    double gnorm = 0;
    for (uint32_t i = 0; i < np; i++) gnorm += (double)out[0][1][i] * out[0][1][i];
    assert_true(gnorm > 0);
    for (int w = 1; w < WAYS; w++) {
        for (uint32_t i = 0; i < np; i++) {
            if (memcmp(&out[0][1][i], &out[w][1][i], 4))
                fail_msg("gradient %u: fused %.9g, %s %.9g", i, out[0][1][i], way[w], out[w][1][i]);
            if (memcmp(&out[0][0][i], &out[w][0][i], 4))
                fail_msg("weight %u: fused %.9g, %s %.9g", i, out[0][0][i], way[w], out[w][0][i]);
        }
        assert_memory_equal(out[0][2], out[w][2], sizeof(float) * 3 * n);
    }
    for (int g = 0; g < WAYS; g++)
        for (int k = 0; k < 3; k++) free(out[g][k]);
    free(pos), free(eig), free(dcol), free(part);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_visible_equals_full),
        cmocka_unit_test(test_displaced_visible_equals_full),
        cmocka_unit_test(test_fused_rows_equal_generic),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

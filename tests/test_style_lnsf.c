/* LNSF forward/backward on the device against the C reference (src/style/field/lnsf_ref.c), the
 * reference backward against finite differences, determinism, checkpoints, and Adam + StepLR
 * against a plain C loop. Tolerances: forward NMSE <= 1e-7 (fp32 ops vs double-accumulated C);
 * weight gradients NMSE <= 1e-6 (sums over all points); directional finite differences within 2%
 * (+1e-4 absolute for the fp32 forward); Adam relative error <= 1e-5 after 12 steps. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "nn/ops.h"
#include "style/field/lnsf.h"
#include "style/job/checkpoint.h"
#include "testutil.h"

#define NPTS 150
#define NPARTS 3

typedef struct inputs {
    float pos[NPTS * 3], eig[NPTS * T2S_LNSF_EIG], base[NPARTS * 3], dcol[NPTS * 3], doff[NPTS];
    int32_t part[NPTS];
} inputs;

static void make_inputs(inputs *in)
{
    tu_fill_uniform(in->pos, NPTS * 3, 0, 1, 1);
    tu_fill_uniform(in->eig, NPTS * T2S_LNSF_EIG, -1, 1, 2);
    tu_fill_uniform(in->base, NPARTS * 3, 0.2f, 0.8f, 3);
    tu_fill_uniform(in->dcol, NPTS * 3, -1, 1, 4);
    tu_fill_uniform(in->doff, NPTS, -1, 1, 5);
    for (int i = 0; i < NPTS; i++) in->part[i] = (i * 7) % NPARTS;
}

static t2s_lnsf_cfg cfg_of(int disp, uint64_t seed)
{
    t2s_lnsf_cfg c = {NPTS, NPARTS, disp, seed, T2S_OPTIM_DEFAULT(5e-4f)};
    return c;
}

/* Trained-looking weights: the initial ones plus noise everywhere (also in the zero output
 * layers, or no gradient would reach the trunk). */
static float *perturbed_params(const t2s_lnsf_layout *L, const t2s_lnsf_cfg *c, float *bmat)
{
    float *p = malloc(sizeof(float) * L->total), *noise = malloc(sizeof(float) * L->total);
    t2s_lnsf_init_host(c, L, p, bmat);
    tu_fill_uniform(noise, L->total, -0.05f, 0.05f, 99);
    for (uint32_t i = 0; i < L->total; i++) p[i] += noise[i];
    free(noise);
    return p;
}

/* Device forward (+ backward when dcol) of l with its current params. */
static void run_device(t2s_lnsf *l, const inputs *in, float *colour, float *offset, float *grad)
{
    nn_tensor col, off, dc, dof;
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, NPTS, 3, &col), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, NPTS, 1, &off), T2S_OK);
    assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){NPTS, 3}, in->dcol, &dc), T2S_OK);
    assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){NPTS, 1}, in->doff, &dof), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    int disp = l->cfg.displacement;
    t2s_lnsf_record_forward(l, s, &col, disp ? &off : NULL);
    if (grad) t2s_lnsf_record_backward(l, s, &dc, disp ? &dof : NULL);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    assert_int_equal(nn_tensor_download(tu_gpu, &col, colour), T2S_OK);
    if (disp && offset) assert_int_equal(nn_tensor_download(tu_gpu, &off, offset), T2S_OK);
    if (grad) assert_int_equal(nn_tensor_download(tu_gpu, &l->opt.grad, grad), T2S_OK);
    gpu_seq_destroy(s);
    nn_tensor_free(tu_gpu, &col); nn_tensor_free(tu_gpu, &off); nn_tensor_free(tu_gpu, &dc); nn_tensor_free(tu_gpu, &dof);
    tu_assert_no_validation_messages();
}

static void test_init_is_base_colour(void **st)
{
    inputs *in = malloc(sizeof *in);
    make_inputs(in);
    t2s_lnsf_cfg c = cfg_of(1, 7);
    t2s_lnsf l;
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &l), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&l, in->pos, in->eig, in->part, in->base), T2S_OK);
    float col[NPTS * 3], off[NPTS];
    run_device(&l, in, col, off, NULL);
    for (int i = 0; i < NPTS; i++) {
        for (int k = 0; k < 3; k++) assert_true(col[3 * i + k] == in->base[3 * in->part[i] + k]);
        assert_true(off[i] == 0.0f);
    }
    /* B ~ N(0, 5^2): sample std of the 384 entries within 15% */
    double ss = 0;
    for (int i = 0; i < T2S_LNSF_FOURIER * 3; i++) ss += (double)l.bmat[i] * l.bmat[i];
    assert_true(fabs(sqrt(ss / (T2S_LNSF_FOURIER * 3)) - 5.0) < 0.75);
    t2s_lnsf_destroy(&l);
    free(in);
}

static void check_vs_ref(int disp)
{
    inputs *in = malloc(sizeof *in);
    make_inputs(in);
    t2s_lnsf_cfg c = cfg_of(disp, 11);
    t2s_lnsf l;
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &l), T2S_OK);
    float *p = perturbed_params(&l.lay, &c, l.bmat);
    assert_int_equal(nn_tensor_upload(tu_gpu, &l.opt.param, p), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&l, in->pos, in->eig, in->part, in->base), T2S_OK);
    uint32_t n = l.lay.total;
    float col[NPTS * 3], off[NPTS], rcol[NPTS * 3], roff[NPTS];
    float *g = malloc(sizeof(float) * n), *rg = malloc(sizeof(float) * n);
    run_device(&l, in, col, off, g);
    t2s_lnsf_ref_forward(&c, &l.lay, p, l.bmat, NPTS, in->pos, in->eig, in->part, in->base, rcol, disp ? roff : NULL);
    t2s_lnsf_ref_backward(&c, &l.lay, p, l.bmat, NPTS, in->pos, in->eig, in->part, in->base, in->dcol,
                          disp ? in->doff : NULL, rg);
    tu_assert_nmse("colour", col, rcol, NPTS * 3, TU_NMSE_TOL);
    if (disp) tu_assert_nmse("offset", off, roff, NPTS, TU_NMSE_TOL);
    tu_assert_nmse("all weight gradients", g, rg, n, 1e-6);
    /* every block separately, so a small layer cannot hide in the total */
    const t2s_lnsf_layout *L = &l.lay;
    struct { const char *name; uint32_t off, len; } blk[] = {
        {"W1", L->w[1], L->b[1] - L->w[1]}, {"emb", L->emb, NPARTS * T2S_LNSF_WIDTH}, {"W2", L->w[2], L->b[2] - L->w[2]},
        {"W5", L->w[5], L->b[5] - L->w[5]}, {"W6", L->w[6], 3 * T2S_LNSF_WIDTH}, {"b6", L->b[6], 3},
        {"dW6", L->dw6, disp ? T2S_LNSF_WIDTH : 0}};
    for (size_t k = 0; k < sizeof blk / sizeof blk[0]; k++)
        if (blk[k].len) tu_assert_nmse(blk[k].name, g + blk[k].off, rg + blk[k].off, blk[k].len, 1e-6);
    free(p); free(g); free(rg);
    t2s_lnsf_destroy(&l);
    free(in);
}

static void test_vs_ref_colour_only(void **st) { check_vs_ref(0); }
static void test_vs_ref_displacement(void **st) { check_vs_ref(1); }

/* Reference backward vs central differences of the reference forward, loss = <dcol, colour> +
 * <doff, offset>, as a directional derivative along a random direction inside each weight
 * block (single parameters give too small a signal for an fp32 forward). */
static void test_ref_finite_differences(void **st)
{
    inputs *in = malloc(sizeof *in);
    make_inputs(in);
    t2s_lnsf_cfg c = cfg_of(1, 13);
    c.n_points = 40;
    t2s_lnsf_layout L;
    t2s_lnsf_layout_of(NPARTS, 1, &L);
    float bmat[T2S_LNSF_FOURIER * 3];
    float *p = perturbed_params(&L, &c, bmat), *dp = malloc(sizeof(float) * L.total), *q = malloc(sizeof(float) * L.total);
    float *e = malloc(sizeof(float) * L.total);
    tu_fill_uniform(e, L.total, -1, 1, 77);
    t2s_lnsf_ref_backward(&c, &L, p, bmat, 40, in->pos, in->eig, in->part, in->base, in->dcol, in->doff, dp);
    struct { const char *name; uint32_t off, len; } blk[] = {
        {"W1", L.w[1], L.b[1] - L.w[1]}, {"b1", L.b[1], 256}, {"emb", L.emb, NPARTS * 256}, {"W3", L.w[3], 65536},
        {"b4", L.b[4], 256}, {"W5", L.w[5], 65536}, {"W6", L.w[6], 768}, {"b6", L.b[6], 3}, {"dW5", L.dw5, 65536},
        {"dW6", L.dw6, 256}, {"db6", L.db6, 1}};
    const double h = 1e-3;
    for (size_t k = 0; k < sizeof blk / sizeof blk[0]; k++) {
        /* unit-length direction per block: a large block moved by h per weight would push
         * pre-activations across ReLU kinks */
        double norm = 0, loss[2], an = 0;
        for (uint32_t i = 0; i < blk[k].len; i++) norm += (double)e[blk[k].off + i] * e[blk[k].off + i];
        for (uint32_t i = 0; i < blk[k].len; i++) e[blk[k].off + i] /= (float)sqrt(norm);
        for (uint32_t i = 0; i < blk[k].len; i++) an += (double)dp[blk[k].off + i] * e[blk[k].off + i];
        for (int sgn = 0; sgn < 2; sgn++) {
            memcpy(q, p, sizeof(float) * L.total);
            for (uint32_t i = 0; i < blk[k].len; i++) q[blk[k].off + i] += (float)((sgn ? h : -h) * e[blk[k].off + i]);
            float col[40 * 3], off[40];
            t2s_lnsf_ref_forward(&c, &L, q, bmat, 40, in->pos, in->eig, in->part, in->base, col, off);
            loss[sgn] = 0;
            for (int i = 0; i < 40 * 3; i++) loss[sgn] += (double)in->dcol[i] * col[i];
            for (int i = 0; i < 40; i++) loss[sgn] += (double)in->doff[i] * off[i];
        }
        double fd = (loss[1] - loss[0]) / (2 * h);
        if (fabs(fd - an) > 0.02 * fabs(an) + 1e-4) fail_msg("%s: finite difference %.6g vs analytic %.6g", blk[k].name, fd, an);
    }
    free(p); free(dp); free(q); free(e); free(in);
}

static void test_deterministic(void **st)
{
    inputs *in = malloc(sizeof *in);
    make_inputs(in);
    t2s_lnsf_cfg c = cfg_of(1, 17);
    t2s_lnsf l;
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &l), T2S_OK);
    float bm[T2S_LNSF_FOURIER * 3], *p = perturbed_params(&l.lay, &c, bm);
    assert_int_equal(nn_tensor_upload(tu_gpu, &l.opt.param, p), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&l, in->pos, in->eig, in->part, in->base), T2S_OK);
    uint32_t n = l.lay.total;
    float col[NPTS * 3], off[NPTS], col2[NPTS * 3], off2[NPTS], *g = malloc(4 * n), *g2 = malloc(4 * n);
    run_device(&l, in, col, off, g);
    run_device(&l, in, col2, off2, g2);
    assert_memory_equal(col, col2, sizeof col);
    assert_memory_equal(off, off2, sizeof off);
    assert_memory_equal(g, g2, 4 * (size_t)n);
    free(p); free(g); free(g2); free(in);
    t2s_lnsf_destroy(&l);
}

/* A recorded training step (fwd + bwd + Adam) resubmitted; save, load into a fresh model, and
 * the loaded one continues bit-identically. Bad files are rejected with clear errors. */
static void test_checkpoint(void **st)
{
    inputs *in = malloc(sizeof *in);
    make_inputs(in);
    t2s_lnsf_cfg c = cfg_of(1, 19);
    t2s_lnsf a, b;
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &a), T2S_OK);
    assert_int_equal(t2s_lnsf_set_inputs(&a, in->pos, in->eig, in->part, in->base), T2S_OK);
    nn_tensor col, off, dc, dof;
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, NPTS, 3, &col), T2S_OK);
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, NPTS, 1, &off), T2S_OK);
    assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){NPTS, 3}, in->dcol, &dc), T2S_OK);
    assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){NPTS, 1}, in->doff, &dof), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_lnsf_record_forward(&a, s, &col, &off);
    t2s_lnsf_record_backward(&a, s, &dc, &dof);
    t2s_lnsf_record_step(&a, s);
    for (int i = 0; i < 3; i++) assert_int_equal(gpu_seq_run(s), T2S_OK);
    char dir[512], path[600], bad[600];
    tu_tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/lnsf.ckpt", dir);
    assert_int_equal(t2s_lnsf_save(&a, path), T2S_OK);
    t2s_lnsf_cfg c2 = cfg_of(1, 12345);
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c2, &b), T2S_OK);
    assert_int_equal(t2s_lnsf_load(&b, path), T2S_OK);
    assert_memory_equal(a.bmat, b.bmat, sizeof a.bmat);
    uint32_t n = a.lay.total;
    float *pa = malloc(4 * n), *pb = malloc(4 * n), ha[4], hb[4];
    assert_int_equal(nn_tensor_download(tu_gpu, &a.opt.param, pa), T2S_OK);
    assert_int_equal(nn_tensor_download(tu_gpu, &b.opt.param, pb), T2S_OK);
    assert_memory_equal(pa, pb, 4 * (size_t)n);
    assert_int_equal(nn_tensor_download(tu_gpu, &a.opt.v, pa), T2S_OK);
    assert_int_equal(nn_tensor_download(tu_gpu, &b.opt.v, pb), T2S_OK);
    assert_memory_equal(pa, pb, 4 * (size_t)n);
    assert_int_equal(t2s_optim_get_hyper(&b.opt, hb), T2S_OK);
    assert_int_equal(t2s_optim_get_hyper(&a.opt, ha), T2S_OK);
    assert_memory_equal(ha, hb, sizeof ha);
    assert_true(hb[1] == 4.0f); /* three steps taken, the next is t = 4 */
    /* trained weights moved the colour away from the base */
    float cc[NPTS * 3];
    assert_int_equal(t2s_lnsf_set_inputs(&b, in->pos, in->eig, in->part, in->base), T2S_OK);
    run_device(&b, in, cc, NULL, NULL);
    int moved = 0;
    for (int i = 0; i < NPTS * 3; i++) moved += cc[i] != in->base[3 * in->part[i / 3] + i % 3];
    assert_true(moved > NPTS);
    /* corrupt one byte: hash mismatch */
    char *data; size_t size;
    assert_int_equal(t2s_read_file(path, &data, &size), T2S_OK);
    data[size / 2] ^= 1;
    snprintf(bad, sizeof bad, "%s/bad.ckpt", dir);
    assert_int_equal(t2s_write_file_atomic(bad, data, size), T2S_OK);
    assert_int_equal(t2s_lnsf_load(&b, bad), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "corrupt"));
    assert_int_equal(t2s_write_file_atomic(bad, data, size / 3), T2S_OK);
    assert_int_equal(t2s_lnsf_load(&b, bad), T2S_E_INPUT);
    free(data);
    /* a model of another shape */
    t2s_lnsf other;
    t2s_lnsf_cfg c3 = cfg_of(0, 1);
    assert_int_equal(t2s_lnsf_create(tu_gpu, &c3, &other), T2S_OK);
    assert_int_equal(t2s_lnsf_load(&other, path), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "parts"));
    t2s_lnsf_destroy(&other);
    gpu_seq_destroy(s);
    nn_tensor_free(tu_gpu, &col); nn_tensor_free(tu_gpu, &off); nn_tensor_free(tu_gpu, &dc); nn_tensor_free(tu_gpu, &dof);
    t2s_lnsf_destroy(&a);
    t2s_lnsf_destroy(&b);
    free(pa); free(pb); free(in);
}

/* Adam + StepLR (period 5 here so the decay shows within the test) against a C loop: the same
 * recorded step is resubmitted 12 times with new gradients uploaded in between. */
static void test_adam_steplr(void **st)
{
    enum { N = 1000, STEPS = 12 };
    t2s_optim_cfg cfg = {0.01f, 0.9f, 5, 0.9f, 0.999f, 1e-8f};
    t2s_optim o;
    assert_int_equal(t2s_optim_create(tu_gpu, N, &cfg, &o), T2S_OK);
    float p[N], g[N], got[N];
    double rp[N], m[N] = {0}, v[N] = {0};
    tu_fill_uniform(p, N, -1, 1, 31);
    for (int i = 0; i < N; i++) rp[i] = p[i];
    assert_int_equal(nn_tensor_upload(tu_gpu, &o.param, p), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_optim_record_step(&o, s);
    for (int t = 1; t <= STEPS; t++) {
        tu_fill_uniform(g, N, -1, 1, 100 + t);
        assert_int_equal(nn_tensor_upload(tu_gpu, &o.grad, g), T2S_OK);
        assert_int_equal(gpu_seq_run(s), T2S_OK);
        double lr = cfg.lr * pow(cfg.decay, (t - 1) / (int)cfg.period);
        assert_true(fabs(lr - t2s_optim_lr_at(&cfg, t)) < 1e-9);
        for (int i = 0; i < N; i++) {
            m[i] = 0.9 * m[i] + 0.1 * g[i];
            v[i] = 0.999 * v[i] + 0.001 * (double)g[i] * g[i];
            rp[i] -= lr * (m[i] / (1 - pow(0.9, t))) / (sqrt(v[i] / (1 - pow(0.999, t))) + 1e-8);
        }
    }
    assert_int_equal(nn_tensor_download(tu_gpu, &o.param, got), T2S_OK);
    double err = 0, ref = 0;
    for (int i = 0; i < N; i++) err += (got[i] - rp[i]) * (got[i] - rp[i]), ref += rp[i] * rp[i];
    if (sqrt(err / ref) > 1e-5) fail_msg("Adam after %d steps: relative error %.3g", STEPS, sqrt(err / ref));
    float h[4];
    assert_int_equal(t2s_optim_get_hyper(&o, h), T2S_OK);
    assert_true(h[1] == STEPS + 1);
    gpu_seq_destroy(s);
    t2s_optim_destroy(&o);
}

/* A version-1 checkpoint (before the weight blocks were padded to multiples of 4 floats: no
 * float after b6, none after db6) loads into the padded layout with every weight in place. */
static void test_checkpoint_v1(void **st)
{
    (void)st;
    for (int disp = 0; disp < 2; disp++) {
        t2s_lnsf_cfg c = cfg_of(disp, 23);
        t2s_lnsf a, b;
        assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &a), T2S_OK);
        assert_int_equal(t2s_lnsf_create(tu_gpu, &c, &b), T2S_OK);
        /* the checkpoint's layout: the device's without its row padding */
        t2s_lnsf_layout packed;
        t2s_lnsf_layout_packed(NPARTS, disp, &packed);
        const t2s_lnsf_layout *L = &packed;
        uint32_t n = L->total, n1 = n - 1 - (disp ? 3 : 0), head = L->b[6] + 3, nd = a.lay.total;
        float *p = malloc(4 * n), *p1 = malloc(4 * n1), *got = malloc(4 * nd), *want = malloc(4 * nd);
        tu_fill_uniform(p, n, -1, 1, 31 + disp);
        for (uint32_t i = L->b[6] + 3; i < L->b[6] + 4; i++) p[i] = 0; /* the padding */
        if (disp) p[L->db6 + 1] = p[L->db6 + 2] = p[L->db6 + 3] = 0;
        memcpy(p1, p, 4 * head);
        if (disp) memcpy(p1 + head, p + L->dw5, 4 * (n1 - head));
        t2s_ckpt ck;
        t2s_ckpt_init(&ck);
        assert_int_equal(t2s_lnsf_to_ckpt(&a, &ck, ""), T2S_OK);
        uint32_t shape[8] = {1, NPARTS, (uint32_t)disp, T2S_LNSF_FOURIER, T2S_LNSF_EIG, T2S_LNSF_WIDTH, n1, 0};
        assert_int_equal(t2s_ckpt_put(&ck, "lnsf.shape", shape, sizeof shape), T2S_OK);
        const char *names[3] = {"lnsf.params", "lnsf.adam_m", "lnsf.adam_v"};
        for (int i = 0; i < 3; i++) assert_int_equal(t2s_ckpt_put(&ck, names[i], p1, 4 * (size_t)n1), T2S_OK);
        assert_int_equal(t2s_lnsf_from_ckpt(&b, &ck, "", "v1"), T2S_OK);
        t2s_lnsf_relayout(L, p, &a.lay, want);
        const nn_tensor *t[3] = {&b.opt.param, &b.opt.m, &b.opt.v};
        for (int i = 0; i < 3; i++) {
            assert_int_equal(nn_tensor_download(tu_gpu, t[i], got), T2S_OK);
            assert_memory_equal(got, want, 4 * (size_t)nd);
        }
        /* W2's first row in place, its padding zero */
        for (uint32_t j = 0; j < T2S_LNSF_WIDTH; j++) assert_true(want[a.lay.w[2] + j] == p[L->w[2] + j]);
        for (uint32_t j = T2S_LNSF_WIDTH; j < a.lay.w_ld[2]; j++) assert_true(want[a.lay.w[2] + j] == 0);
        shape[6] = n1 + 1; /* a wrong parameter count is still refused */
        assert_int_equal(t2s_ckpt_put(&ck, "lnsf.shape", shape, sizeof shape), T2S_OK);
        assert_int_equal(t2s_lnsf_from_ckpt(&b, &ck, "", "v1"), T2S_E_INPUT);
        t2s_ckpt_free(&ck);
        free(p), free(p1), free(got), free(want);
        t2s_lnsf_destroy(&a), t2s_lnsf_destroy(&b);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_is_base_colour),
        cmocka_unit_test(test_vs_ref_colour_only),
        cmocka_unit_test(test_vs_ref_displacement),
        cmocka_unit_test(test_ref_finite_differences),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_checkpoint),
        cmocka_unit_test(test_checkpoint_v1),
        cmocka_unit_test(test_adam_steplr),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

/* Stylization building blocks: histogram loss fwd+bwd on a batch of renders and LNSF fwd+bwd
 * over an object's vertices, each with its plain C reference measured side by side. */
#include <stdio.h>
#include <stdlib.h>

#include "app/bench.h"
#include "core/rng.h"
#include "nn/ops.h"
#include "style/hist.h"
#include "style/lnsf.h"


static void fill_uniform(float *x, size_t n, uint64_t seed)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 77, 0));
    for (size_t i = 0; i < n; i++) x[i] = t2s_rng_uniform(&r);
}

static int bench_hist(bench_ctx *b)
{
    gpu_ctx *g = b->gpu;
    t2s_hist_desc d = {8, 224, 224, 0, 0};
    size_t hw = (size_t)d.width * d.height, n = d.batch * 3 * hw;
    float *img = malloc(n * sizeof *img), *target = malloc(T2S_HIST_SIZE * sizeof *target);
    if (!img || !target) {
        free(img), free(target);
        return T2S_NOMEM("malloc(bench images)"), 1;
    }
    fill_uniform(img, n, 1);
    t2s_hist_desc td = {1, 224, 224, 0, 0};
    t2s_hist_plan *p = NULL;
    gpu_buf bi = {0}, bt = {0}, bh = {0}, bl = {0}, bd = {0};
    gpu_seq *s = NULL;
    int rc = 1;
    if (t2s_hist_compute(g, &td, img + 3 * hw, NULL, target) != T2S_OK) goto done;
    if (t2s_hist_plan_create(g, &d, &p) != T2S_OK || gpu_alloc(g, n * 4, &bi) != T2S_OK ||
        gpu_upload(g, bi, 0, img, n * 4) != T2S_OK || gpu_alloc(g, T2S_HIST_SIZE * 4, &bt) != T2S_OK ||
        gpu_upload(g, bt, 0, target, T2S_HIST_SIZE * 4) != T2S_OK ||
        gpu_alloc(g, (uint64_t)d.batch * T2S_HIST_SIZE * 4, &bh) != T2S_OK || gpu_alloc(g, d.batch * 4, &bl) != T2S_OK ||
        gpu_alloc(g, n * 4, &bd) != T2S_OK || gpu_seq_create(g, &s) != T2S_OK)
        goto done;
    t2s_hist_record_forward(p, s, bi, (gpu_buf){0}, bt, bh, bl, 1.0f / d.batch);
    double t0 = bench_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done;
    double fwd_est = bench_now_ms() - t0;
    int reps = bench_reps(b, fwd_est);
    t0 = bench_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) goto done;
    double fwd_ms = (bench_now_ms() - t0) / reps;
    if (gpu_seq_reset(s) != T2S_OK) goto done;
    t2s_hist_record_forward(p, s, bi, (gpu_buf){0}, bt, bh, bl, 1.0f / d.batch);
    t2s_hist_record_backward(p, s, bi, (gpu_buf){0}, bd, 0);
    t0 = bench_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done;
    double est = bench_now_ms() - t0;
    reps = bench_reps(b, est);
    t0 = bench_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) goto done;
    double both_ms = (bench_now_ms() - t0) / reps;
    /* The C reference (double precision, single thread) takes seconds per image: time one image
     * (two with --quick off) and scale to the batch. */
    uint32_t ref_imgs = b->quick ? 1 : 2;
    t2s_hist_desc rd = {ref_imgs, 224, 224, 0, 0};
    float *rh = malloc(ref_imgs * T2S_HIST_SIZE * sizeof *rh), *rl = malloc(ref_imgs * sizeof *rl);
    float *rdi = malloc(ref_imgs * 3 * hw * sizeof *rdi);
    t2s_status st = rh && rl && rdi ? T2S_OK : T2S_NOMEM("malloc(bench reference histograms)");
    t0 = bench_now_ms();
    if (st == T2S_OK) st = t2s_hist_ref(&rd, img, NULL, target, rh, rl, 1.0f, NULL);
    double ref_fwd = (bench_now_ms() - t0) * d.batch / ref_imgs;
    t0 = bench_now_ms();
    if (st == T2S_OK) st = t2s_hist_ref(&rd, img, NULL, target, rh, rl, 1.0f, rdi);
    double ref_both = (bench_now_ms() - t0) * d.batch / ref_imgs;
    free(rh); free(rl); free(rdi);
    if (st != T2S_OK) goto done;
    double px = (double)d.batch * hw;
    /* work: 3 channels x 64x64 multiply-adds per pixel forward, twice that backward */
    bench_result *r = bench_add(b, "hist fwd", "8 x 3 x 224 x 224", fwd_ms, px * 3 * 4096 * 2, "GFLOP/s", ref_fwd, -1);
    snprintf(r->note, sizeof r->note, "C ref: double, 1 thread, timed on %u image(s)", ref_imgs);
    r = bench_add(b, "hist fwd+bwd", "8 x 3 x 224 x 224", both_ms, px * 3 * 4096 * 2 * 3, "GFLOP/s", ref_both, -1);
    snprintf(r->note, sizeof r->note, "C ref: double, 1 thread, timed on %u image(s)", ref_imgs);
    rc = 0;
done:
    gpu_seq_destroy(s);
    gpu_free(g, &bi); gpu_free(g, &bt); gpu_free(g, &bh); gpu_free(g, &bl); gpu_free(g, &bd);
    t2s_hist_plan_destroy(p);
    free(img);
    free(target);
    return rc;
}

/* LNSF fwd+bwd over an object's 60k vertices (colour head; the displacement head adds one
 * 256x256 layer more), recorded once and resubmitted as in training. */
static int bench_lnsf(bench_ctx *b)
{
    gpu_ctx *g = b->gpu;
    const uint32_t n = 60000, parts = 8;
    t2s_lnsf_cfg cfg = {n, parts, 0, 1, T2S_OPTIM_DEFAULT(5e-4f)};
    float *pos = malloc(sizeof(float) * n * 3), *eig = malloc(sizeof(float) * n * T2S_LNSF_EIG);
    float *dcol = malloc(sizeof(float) * n * 3), base[8 * 3];
    int32_t *part = malloc(sizeof(int32_t) * n);
    if (!pos || !eig || !dcol || !part) {
        free(pos); free(eig); free(dcol); free(part);
        return T2S_NOMEM("malloc(bench points)"), 1;
    }
    fill_uniform(pos, (size_t)n * 3, 2);
    fill_uniform(eig, (size_t)n * T2S_LNSF_EIG, 3);
    fill_uniform(dcol, (size_t)n * 3, 4);
    fill_uniform(base, 24, 5);
    for (uint32_t i = 0; i < n; i++) part[i] = (int32_t)(i % parts), dcol[3 * i] -= 0.5f;
    t2s_lnsf l = {0};
    nn_tensor col = {0}, dc = {0};
    gpu_seq *s = NULL;
    int rc = 1;
    if (t2s_lnsf_create(g, &cfg, &l) != T2S_OK || t2s_lnsf_set_inputs(&l, pos, eig, part, base) != T2S_OK ||
        nn_tensor_alloc_2d(g, n, 3, &col) != T2S_OK || nn_tensor_from_host(g, 2, (uint32_t[]){n, 3}, dcol, &dc) != T2S_OK ||
        gpu_seq_create(g, &s) != T2S_OK)
        goto done;
    t2s_lnsf_record_forward(&l, s, &col, NULL);
    t2s_lnsf_record_backward(&l, s, &dc, NULL);
    double t0 = bench_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done;
    int reps = bench_reps(b, bench_now_ms() - t0);
    t0 = bench_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) goto done;
    double gpu_ms = (bench_now_ms() - t0) / reps;
    /* C reference (double accumulation, one thread): timed on a slice of the points, scaled */
    uint32_t ref_n = b->quick ? 300 : 1200;
    float *p = malloc(sizeof(float) * l.lay.total), *dp = malloc(sizeof(float) * l.lay.total);
    float *rc3 = malloc(sizeof(float) * ref_n * 3);
    if (!p || !dp || !rc3) {
        free(p); free(dp); free(rc3);
        T2S_NOMEM("malloc(bench reference)");
        goto done;
    }
    nn_tensor_download(g, &l.opt.param, p);
    t2s_lnsf_cfg rcfg = cfg;
    rcfg.n_points = ref_n;
    t0 = bench_now_ms();
    t2s_lnsf_ref_forward(&rcfg, &l.lay, p, l.bmat, ref_n, pos, eig, part, base, rc3, NULL);
    t2s_lnsf_ref_backward(&rcfg, &l.lay, p, l.bmat, ref_n, pos, eig, part, base, dcol, NULL, dp);
    double ref_ms = (bench_now_ms() - t0) * n / ref_n;
    free(p); free(dp); free(rc3);
    /* MACs per point: forward 384*256 + 4*256*256 + 256*3; backward twice that (dW and dx,
     * minus the unneeded dx of layer 1) */
    double fwd = 384.0 * 256 + 4.0 * 65536 + 768, flops = 2.0 * n * (fwd + 2 * fwd - 384.0 * 256);
    bench_result *r = bench_add(b, "lnsf fwd+bwd", "60000 pts, 5 x 256, colour head", gpu_ms, flops, "GFLOP/s", ref_ms, -1);
    snprintf(r->note, sizeof r->note, "C ref: double acc., 1 thread, timed on %u points", ref_n);
    bench_torch_rows(b, "lnsf", (int)n, "pytorch lnsf fwd+bwd", "60000 pts, 384 in, 5 x 256", "lnsf fwd+bwd");
    rc = 0;
done:
    gpu_seq_destroy(s);
    if (col.buf.chunk) nn_tensor_free(g, &col);
    if (dc.buf.chunk) nn_tensor_free(g, &dc);
    t2s_lnsf_destroy(&l);
    free(pos); free(eig); free(dcol); free(part);
    return rc;
}

int bench_style(bench_ctx *b)
{
    if (bench_hist(b)) return 1;
    if (bench_lnsf(b)) return 1;
    return 0;
}

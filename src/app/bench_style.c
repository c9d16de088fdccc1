/* Stylization building blocks: histogram loss fwd+bwd on a batch of renders and LNSF fwd+bwd
 * over an object's vertices, each with its plain C reference (and PyTorch's LNSF) measured side by
 * side, and one detail-stage step at the paper preset with its stage breakdown (and the step of
 * a displacement model, its backward on the visible vertices against every vertex). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/bench.h"
#include "core/clock.h"
#include "core/rng.h"
#include "nn/clip_gpu.h"
#include "nn/clip_random.h"
#include "nn/ops.h"
#include "render/augment.h"
#include "render/camera.h"
#include "render/render.h"
#include "style/field/lnsf.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/services/fit.h"


static void fill_uniform(float *x, size_t n, uint64_t seed)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 77, 0));
    for (size_t i = 0; i < n; i++) x[i] = t2s_rng_uniform(&r);
}

/* The tool's side of a PyTorch comparison: one run of a recorded sequence. */
static int sample_seq(void *arg, double *ms)
{
    double t0 = t2s_now_ms();
    if (gpu_seq_run(arg) != T2S_OK) return 1;
    *ms = t2s_now_ms() - t0;
    return 0;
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
    t2s_hist_plan *p = NULL, *ps = NULL;
    gpu_buf bi = {0}, bt = {0}, bh = {0}, bl = {0}, bd = {0};
    gpu_seq *s = NULL, *ss = NULL;
    int rc = 1;
    if (t2s_hist_compute(g, &td, img + 3 * hw, NULL, target) != T2S_OK) goto done;
    if (t2s_hist_plan_create(g, &d, &p) != T2S_OK || gpu_alloc(g, n * 4, &bi) != T2S_OK ||
        gpu_upload(g, bi, 0, img, n * 4) != T2S_OK || gpu_alloc(g, T2S_HIST_SIZE * 4, &bt) != T2S_OK ||
        gpu_upload(g, bt, 0, target, T2S_HIST_SIZE * 4) != T2S_OK ||
        gpu_alloc(g, (uint64_t)d.batch * T2S_HIST_SIZE * 4, &bh) != T2S_OK || gpu_alloc(g, d.batch * 4, &bl) != T2S_OK ||
        gpu_alloc(g, n * 4, &bd) != T2S_OK || gpu_seq_create(g, &s) != T2S_OK)
        goto done;
    t2s_hist_record_forward(p, s, bi, (gpu_buf){0}, bt, bh, bl, 1.0f / d.batch);
    double t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done;
    double fwd_est = t2s_now_ms() - t0;
    int reps = bench_reps(b, fwd_est);
    t0 = t2s_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) goto done;
    double fwd_ms = (t2s_now_ms() - t0) / reps;
    if (gpu_seq_reset(s) != T2S_OK) goto done;
    t2s_hist_record_forward(p, s, bi, (gpu_buf){0}, bt, bh, bl, 1.0f / d.batch);
    t2s_hist_record_backward(p, s, bi, (gpu_buf){0}, bd, 0);
    t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done;
    double est = t2s_now_ms() - t0;
    reps = bench_reps(b, est);
    t0 = t2s_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) goto done;
    double both_ms = (t2s_now_ms() - t0) / reps;
    /* beside it, interleaved: the matmul path with its kernel values stored (hist_kprep) for
     * nn_gemm and hist_bwd_mm to read, where the default forms them in the tiles (the same bits) */
    bench_spread stored_sp = {0}, tile_sp = {0}, ratio_sp = {0};
    if (t2s_hist_kv_tiles(p)) {
        t2s_hist_kv_in_tile = 0;
        t2s_status cs = t2s_hist_plan_create(g, &d, &ps);
        t2s_hist_kv_in_tile = 1;
        if (cs != T2S_OK || gpu_seq_create(g, &ss) != T2S_OK) goto done;
        t2s_hist_record_forward(ps, ss, bi, (gpu_buf){0}, bt, bh, bl, 1.0f / d.batch);
        t2s_hist_record_backward(ps, ss, bi, (gpu_buf){0}, bd, 0);
        if (gpu_seq_run(ss) != T2S_OK) goto done;
        const int rounds = bench_interleaved_rounds(b);
        gpu_seq *pair[2] = {s, ss};
        bench_spread sp[2], rp[2];
        if (bench_interleave_seqs(pair, 2, rounds, reps / rounds, sp, rp)) goto done;
        tile_sp = sp[0], stored_sp = sp[1], ratio_sp = rp[1];
    }
    /* The C reference (double precision, single thread) takes seconds per image: time one image
     * (two with --quick off) and scale to the batch. */
    uint32_t ref_imgs = b->quick ? 1 : 2;
    t2s_hist_desc rd = {ref_imgs, 224, 224, 0, 0};
    float *rh = malloc(ref_imgs * T2S_HIST_SIZE * sizeof *rh), *rl = malloc(ref_imgs * sizeof *rl);
    float *rdi = malloc(ref_imgs * 3 * hw * sizeof *rdi);
    t2s_status st = rh && rl && rdi ? T2S_OK : T2S_NOMEM("malloc(bench reference histograms)");
    t0 = t2s_now_ms();
    if (st == T2S_OK) st = t2s_hist_ref(&rd, img, NULL, target, rh, rl, 1.0f, NULL);
    double ref_fwd = (t2s_now_ms() - t0) * d.batch / ref_imgs;
    t0 = t2s_now_ms();
    if (st == T2S_OK) st = t2s_hist_ref(&rd, img, NULL, target, rh, rl, 1.0f, rdi);
    double ref_both = (t2s_now_ms() - t0) * d.batch / ref_imgs;
    free(rh); free(rl); free(rdi);
    if (st != T2S_OK) goto done;
    double px = (double)d.batch * hw;
    /* work: 3 channels x 64x64 multiply-adds per pixel forward, twice that backward */
    bench_result *r = bench_add(b, "hist fwd", "8 x 3 x 224 x 224", fwd_ms, px * 3 * 4096 * 2, "GFLOP/s", ref_fwd, -1);
    snprintf(r->note, sizeof r->note, "C ref: double, 1 thread, timed on %u image(s)", ref_imgs);
    r = bench_add(b, "hist fwd+bwd", "8 x 3 x 224 x 224", both_ms, px * 3 * 4096 * 2 * 3, "GFLOP/s", ref_both, -1);
    snprintf(r->note, sizeof r->note, "C ref: double, 1 thread, timed on %u image(s)", ref_imgs);
    if (stored_sp.n) {
        r = bench_add(b, "hist, kernel values stored", "8 x 3 x 224 x 224", stored_sp.median, px * 3 * 4096 * 2 * 3,
                      "GFLOP/s", -1, -1);
        bench_set_spread(r, &stored_sp, NULL);
        bench_ratio_note(r->note, sizeof r->note, "'hist fwd+bwd'", &stored_sp, &tile_sp, &ratio_sp);
    }
    rc = 0;
done:
    gpu_seq_destroy(s);
    gpu_seq_destroy(ss);
    gpu_free(g, &bi); gpu_free(g, &bt); gpu_free(g, &bh); gpu_free(g, &bl); gpu_free(g, &bd);
    t2s_hist_plan_destroy(p);
    t2s_hist_plan_destroy(ps);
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
    /* the recording the stage uses, and beside it (interleaved, best of each) the same pass with
     * the part embedding's gradient apart from layer 1's row pass (its own scatter), with the generic element-wise ops (the GPU
     * path) instead of the CPU devices' fused row passes, and with the fused passes reading
     * storage buffers instead of texel views; every variant gives the same bits */
    enum { VARIANTS = 4 };
    static const char *vname[VARIANTS] = {"lnsf fwd+bwd", "lnsf, emb grad apart", "lnsf, generic ops",
                                          "lnsf, storage rows"};
    gpu_seq *vs[VARIANTS] = {s, NULL, NULL};
    for (int v = 0; v < VARIANTS; v++) {
        if (v && gpu_seq_create(g, &vs[v]) != T2S_OK) goto done_v;
        t2s_lnsf_fuse_emb_grad = v != 1;
        t2s_lnsf_force_generic = v == 2;
        t2s_lnsf_texel_rows = v != 3;
        t2s_lnsf_record_forward(&l, vs[v], &col, NULL);
        t2s_lnsf_record_backward(&l, vs[v], &dc, NULL);
        t2s_lnsf_fuse_emb_grad = 1, t2s_lnsf_force_generic = 0, t2s_lnsf_texel_rows = 1;
    }
    bench_spread vsp[VARIANTS], vratio[VARIANTS];
    double t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) goto done_v;
    int reps = bench_reps(b, t2s_now_ms() - t0);
    if (reps < bench_interleaved_rounds(b)) reps = bench_interleaved_rounds(b);
    if (reps > BENCH_MAX_ROUNDS) reps = BENCH_MAX_ROUNDS;
    if (bench_interleave_seqs(vs, VARIANTS, reps, 1, vsp, vratio)) goto done_v;
    double gpu_ms = vsp[0].median;
    /* C reference (double accumulation, one thread): timed on a slice of the points, scaled */
    uint32_t ref_n = b->quick ? 300 : 1200;
    float *p = malloc(sizeof(float) * l.lay.total), *dp = malloc(sizeof(float) * l.lay.total);
    float *rc3 = malloc(sizeof(float) * ref_n * 3);
    if (!p || !dp || !rc3) {
        free(p); free(dp); free(rc3);
        T2S_NOMEM("malloc(bench reference)");
        goto done_v;
    }
    nn_tensor_download(g, &l.opt.param, p);
    t2s_lnsf_cfg rcfg = cfg;
    rcfg.n_points = ref_n;
    t0 = t2s_now_ms();
    t2s_lnsf_ref_forward(&rcfg, &l.lay, p, l.bmat, ref_n, pos, eig, part, base, rc3, NULL);
    t2s_lnsf_ref_backward(&rcfg, &l.lay, p, l.bmat, ref_n, pos, eig, part, base, dcol, NULL, dp);
    double ref_ms = (t2s_now_ms() - t0) * n / ref_n;
    free(p); free(dp); free(rc3);
    /* MACs per point: forward 384*256 + 4*256*256 + 256*3; backward twice that (dW and dx,
     * minus the unneeded dx of layer 1) */
    double fwd = 384.0 * 256 + 4.0 * 65536 + 768, flops = 2.0 * n * (fwd + 2 * fwd - 384.0 * 256);
    bench_result *r = bench_add(b, "lnsf fwd+bwd", "60000 pts, 5 x 256, colour head", gpu_ms, flops, "GFLOP/s", ref_ms, -1);
    bench_set_spread(r, &vsp[0], NULL);
    snprintf(r->note, sizeof r->note, "C ref: double acc., 1 thread, timed on %u points", ref_n);
    for (int v = 1; v < VARIANTS; v++) {
        r = bench_add(b, vname[v], "60000 pts, 5 x 256, colour head", vsp[v].median, flops, "GFLOP/s", -1, -1);
        bench_set_spread(r, &vsp[v], NULL);
        bench_ratio_note(r->note, sizeof r->note, "'lnsf fwd+bwd'", &vsp[v], &vsp[0], &vratio[v]);
    }
    /* the embedding gradient's two ways again with the parts in runs of consecutive vertices (the
     * points above alternate parts every row, the worst case for the fused pass's runs) */
    for (uint32_t i = 0; i < n; i++) part[i] = (int32_t)((uint64_t)i * parts / n);
    if (t2s_lnsf_set_inputs(&l, pos, eig, part, base) != T2S_OK) goto done_v;
    double rms[2] = {1e300, 1e300};
    for (int v = 0; v < 2; v++) {
        if (gpu_seq_reset(vs[v + 1]) != T2S_OK) goto done_v;
        t2s_lnsf_fuse_emb_grad = v == 0;
        t2s_lnsf_record_forward(&l, vs[v + 1], &col, NULL);
        t2s_lnsf_record_backward(&l, vs[v + 1], &dc, NULL);
        t2s_lnsf_fuse_emb_grad = 1;
    }
    for (int r2 = 0; r2 < reps + 1; r2++)
        for (int v = 0; v < 2; v++) {
            t0 = t2s_now_ms();
            if (gpu_seq_run(vs[v + 1]) != T2S_OK) goto done_v;
            double t = t2s_now_ms() - t0;
            if (r2 > 0 && t < rms[v]) rms[v] = t;
        }
    r = bench_add(b, "lnsf, parts in runs", "60000 pts, 8 runs of parts", rms[0], flops, "GFLOP/s", -1, -1);
    snprintf(r->note, sizeof r->note, "embedding gradient apart from layer 1's pass (interleaved): %.0f ms, %.2fx its time", rms[1],
             rms[1] / rms[0]);
    bench_torch_rows(b, "lnsf", (int)n, "pytorch lnsf fwd+bwd", "60000 pts, 384 in, 5 x 256", "lnsf fwd+bwd", sample_seq, s);
    rc = 0;
done_v:
    for (int v = 1; v < VARIANTS; v++) gpu_seq_destroy(vs[v]);
done:
    gpu_seq_destroy(s);
    if (col.buf.chunk) nn_tensor_free(g, &col);
    if (dc.buf.chunk) nn_tensor_free(g, &dc);
    t2s_lnsf_destroy(&l);
    free(pos); free(eig); free(dcol); free(part);
    return rc;
}

/* A bumpy UV sphere of (rings + 1) x segs vertices, part = latitude band. */
static t2s_status bumpy_sphere(uint32_t rings, uint32_t segs, uint32_t parts, t2s_mesh *m, int32_t **part)
{
    memset(m, 0, sizeof *m);
    m->nv = (rings + 1) * segs, m->nf = 2 * rings * segs;
    m->pos = malloc((size_t)m->nv * 12);
    m->tri = malloc((size_t)m->nf * 12);
    *part = malloc((size_t)m->nv * 4);
    if (!m->pos || !m->tri || !*part) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i <= rings; i++)
        for (uint32_t j = 0; j < segs; j++) {
            float th = 3.14159265f * (0.001f + 0.998f * i / rings), ph = 6.2831853f * j / segs;
            float rr = 0.5f * (1.0f + 0.05f * sinf(7 * th) * cosf(5 * ph));
            float *p = m->pos + 3 * ((size_t)i * segs + j);
            p[0] = rr * sinf(th) * sinf(ph), p[1] = rr * cosf(th), p[2] = rr * sinf(th) * cosf(ph);
            (*part)[i * segs + j] = (int32_t)(i * parts / (rings + 1));
        }
    uint32_t f = 0;
    for (uint32_t i = 0; i < rings; i++)
        for (uint32_t j = 0; j < segs; j++, f += 2) {
            uint32_t a = i * segs + j, bb = i * segs + (j + 1) % segs, c = a + segs, d = bb + segs;
            uint32_t t[6] = {a, c, bb, bb, c, d};
            memcpy(m->tri + 3 * (size_t)f, t, 24);
        }
    return T2S_OK;
}

/* ms per run of a recorded sequence (best of the repetitions bench_reps picks, after one run). */
static t2s_status time_seq(bench_ctx *b, gpu_seq *s, double *ms)
{
    double t0 = t2s_now_ms();
    T2S_TRY(gpu_seq_run(s));
    int reps = bench_reps(b, t2s_now_ms() - t0);
    *ms = 1e300;
    for (int r = 0; r < reps; r++) {
        t0 = t2s_now_ms();
        T2S_TRY(gpu_seq_run(s));
        double t = t2s_now_ms() - t0;
        if (t < *ms) *ms = t;
    }
    return T2S_OK;
}

/* One detail step at the paper preset, as stage_detail.c runs it: a ~60k-vertex object, one
 * 224² view + four crops (10-20 % of the view, random perspective) through CLIP ViT-B/32 (random
 * weights), the LNSF on the visible vertices; the whole step, its stages one by one, and the
 * same step with the field evaluated at every vertex (the detail stage before). */
typedef struct detail_bench {
    t2s_mesh m;
    int32_t *part;
    float *pos, *eig, base[8 * 3], *texts;
    clip_model *cm;
    t2s_clip_guide guide;
    t2s_render_geom geom;
    t2s_lnsf net;
    stz_fit fit;
    nn_tensor col, gcol;
    t2s_lnsf_vstep st;
    gpu_seq *fit_seq, *scatter_seq, *shade_seq, *clipf_seq, *clipfb_seq, *adam_seq, *full_seq;
    /* the same step with the displacement head (its own copy of the geometry, moved every step) */
    t2s_lnsf dnet;
    t2s_render_geom dgeom;
    stz_fit dfit;
    gpu_buf dp0;
    nn_tensor dcol, dgcol, doff, dgoff;
    t2s_lnsf_vstep dst;
    gpu_seq *dvis_seq, *dfull_seq;
} detail_bench;

static void detail_bench_free(gpu_ctx *g, detail_bench *d)
{
    gpu_seq *seqs[] = {d->fit_seq, d->scatter_seq, d->shade_seq, d->clipf_seq, d->clipfb_seq, d->adam_seq, d->full_seq};
    for (size_t i = 0; i < sizeof seqs / sizeof seqs[0]; i++) gpu_seq_destroy(seqs[i]);
    gpu_seq_destroy(d->dvis_seq), gpu_seq_destroy(d->dfull_seq);
    t2s_lnsf_vstep_destroy(&d->st);
    t2s_lnsf_vstep_destroy(&d->dst);
    nn_tensor *ts[] = {&d->col, &d->gcol, &d->dcol, &d->dgcol, &d->doff, &d->dgoff};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++)
        if (ts[i]->buf.chunk) nn_tensor_free(g, ts[i]);
    gpu_free(g, &d->dp0);
    stz_fit_destroy(&d->fit);
    stz_fit_destroy(&d->dfit);
    t2s_lnsf_destroy(&d->net);
    t2s_lnsf_destroy(&d->dnet);
    t2s_render_geom_free(g, &d->geom);
    t2s_render_geom_free(g, &d->dgeom);
    clip_gpu_free(d->guide.model);
    clip_model_free(d->cm);
    t2s_mesh_free(&d->m);
    free(d->part), free(d->pos), free(d->eig), free(d->texts);
}

static t2s_status detail_bench_setup(gpu_ctx *g, detail_bench *d)
{
    const uint32_t parts = 8;
    T2S_TRY(bumpy_sphere(199, 300, parts, &d->m, &d->part)); /* 60000 vertices, 119400 triangles */
    const uint32_t n = d->m.nv;
    d->pos = malloc(sizeof(float) * 3 * n);
    d->eig = malloc(sizeof(float) * T2S_LNSF_EIG * n);
    if (!d->pos || !d->eig) return T2S_NOMEM("allocation");
    for (size_t i = 0; i < 3 * (size_t)n; i++) d->pos[i] = d->m.pos[i] + 0.5f;
    fill_uniform(d->eig, (size_t)T2S_LNSF_EIG * n, 3);
    fill_uniform(d->base, 24, 5);
    clip_config cfg;
    clip_config_vit_b32(&cfg);
    T2S_TRY(clip_random_model(&cfg, 42, &d->cm));
    T2S_TRY(clip_gpu_load_ex(g, d->cm, 0, &d->guide.model));
    d->guide.image_size = cfg.image_size, d->guide.proj_dim = cfg.proj_dim;
    d->texts = malloc(sizeof(float) * 3 * cfg.proj_dim);
    if (!d->texts) return T2S_NOMEM("allocation");
    fill_uniform(d->texts, 3 * (size_t)cfg.proj_dim, 6);
    for (int k = 0; k < 3; k++) {
        double nn = 0;
        for (int i = 0; i < cfg.proj_dim; i++) nn += (double)d->texts[k * cfg.proj_dim + i] * d->texts[k * cfg.proj_dim + i];
        for (int i = 0; i < cfg.proj_dim; i++) d->texts[k * cfg.proj_dim + i] /= (float)sqrt(nn);
    }
    T2S_TRY(t2s_render_geom_upload(g, &d->m, &d->geom));
    t2s_lnsf_cfg lc = {n, parts, 0, 1, T2S_OPTIM_DEFAULT(5e-4f)};
    T2S_TRY(t2s_lnsf_create(g, &lc, &d->net));
    T2S_TRY(t2s_lnsf_set_inputs(&d->net, d->pos, d->eig, d->part, d->base));
    t2s_camera cam = {.eye = {0.4f, 0.5f, 1.6f}, .up = {0, 1, 0}, .fov_y = 0.8f};
    t2s_render_view view;
    t2s_render_view_from_camera(&cam, 1.0f, 0.01f, 100.0f, &view);
    t2s_render_view_bg_noise(&view, 0.5f, 0.2f, 7);
    static float hist_target[T2S_HIST_SIZE];
    for (int i = 0; i < T2S_HIST_SIZE; i++) hist_target[i] = 1.0f / T2S_HIST_SIZE;
    int32_t view_text = 0;
    stz_fit_desc fd = {.n_sets = 1, .views_per_set = 1, .size = 224, .views = &view, .masked = 1,
                       .target_hist = hist_target, .hist_weight = 0.0f, .clip = &d->guide, .clip_weight = 1.0f,
                       .texts = d->texts, .n_texts = 3, .view_text = &view_text, .crops = 4, .crop_min = 0.10f,
                       .crop_max = 0.20f, .warp = 1};
    T2S_TRY(stz_fit_create(g, &d->geom, &fd, &d->fit));
    T2S_TRY(stz_fit_set_views(&d->fit, 0, &view, &view_text));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 3, &d->col));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 3, &d->gcol));
    T2S_TRY(t2s_lnsf_vstep_init(&d->st, &d->net, &d->col, &d->gcol));
    stz_fit *f = &d->fit;
    T2S_TRY(gpu_seq_create(g, &d->fit_seq));
    stz_fit_record(f, d->fit_seq, 0, d->col.buf, d->gcol.buf);
    /* the backward after CLIP's: crops to the render, histogram (weight 0 here, as in the stage),
     * render to the vertex colours (deterministic fixed-point scatters) */
    T2S_TRY(gpu_seq_create(g, &d->scatter_seq));
    t2s_augment_record_bwd(d->scatter_seq, f->aug_grad, f->aug_params, f->n_clip, 1, 224, 224, f->clip_size, f->aug_fixed,
                           f->gimg, 4294967296.0f);
    t2s_hist_record_backward(f->hist, d->scatter_seq, f->img, f->mask, f->gimg, 1);
    t2s_render_record_backward(d->scatter_seq, &f->sets[0], f->geom, d->col.buf, (gpu_buf){0}, f->gimg, &f->rg,
                               d->gcol.buf, (gpu_buf){0}, &f->ro);
    T2S_TRY(gpu_seq_create(g, &d->shade_seq));
    stz_fit_record_shade(f, d->shade_seq, 0, d->col.buf);
    t2s_augment_record(d->shade_seq, f->img, f->aug_params, f->n_clip, 224, 224, f->clip_size, f->aug_out);
    nn_tensor vt = nn_view_rows(&f->view_text, 0, 1);
    T2S_TRY(gpu_seq_create(g, &d->clipf_seq));
    clip_gpu_record_image_fwd(d->clipf_seq, f->clip_ws, f->aug_out);
    T2S_TRY(gpu_seq_create(g, &d->clipfb_seq));
    clip_gpu_record_image_fwd(d->clipfb_seq, f->clip_ws, f->aug_out);
    clip_gpu_record_loss_bwd(d->clipfb_seq, f->clip_ws, &f->texts, &vt, 1.0f, &f->clip_loss, f->aug_grad);
    T2S_TRY(gpu_seq_create(g, &d->adam_seq));
    t2s_lnsf_record_step(&d->net, d->adam_seq);
    T2S_TRY(gpu_seq_create(g, &d->full_seq)); /* every vertex, one sequence: the stage before */
    t2s_lnsf_record_forward(&d->net, d->full_seq, &d->col, NULL);
    stz_fit_record(f, d->full_seq, 0, d->col.buf, d->gcol.buf);
    t2s_lnsf_record_backward(&d->net, d->full_seq, &d->gcol, NULL);
    t2s_lnsf_record_step(&d->net, d->full_seq);
    return T2S_OK;
}

/* The displacement model's step, both ways the stage could record it: the backward on the
 * vertices of the displaced raster (dvis_seq + t2s_lnsf_dstep_backward, as stage_detail.c) and
 * on every vertex (dfull_seq). No grey geometry term here: it adds a second CLIP pass to both. */
static t2s_status detail_disp_setup(gpu_ctx *g, detail_bench *d, const t2s_render_view *view)
{
    const uint32_t n = d->m.nv;
    t2s_lnsf_cfg lc = {n, 8, 1, 1, T2S_OPTIM_DEFAULT(5e-4f)};
    T2S_TRY(t2s_lnsf_create(g, &lc, &d->dnet));
    T2S_TRY(t2s_lnsf_set_inputs(&d->dnet, d->pos, d->eig, d->part, d->base));
    T2S_TRY(t2s_render_geom_upload(g, &d->m, &d->dgeom));
    static const int32_t view_text = 0;
    stz_fit_desc fd = d->fit.d; /* the colour step's fit, on moving geometry */
    fd.dynamic = 1;
    fd.views = view, fd.view_text = &view_text;
    T2S_TRY(stz_fit_create(g, &d->dgeom, &fd, &d->dfit));
    T2S_TRY(gpu_alloc(g, (uint64_t)n * 12, &d->dp0));
    T2S_TRY(gpu_upload(g, d->dp0, 0, d->m.pos, (uint64_t)n * 12));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 3, &d->dcol));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 3, &d->dgcol));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 1, &d->doff));
    T2S_TRY(nn_tensor_alloc_2d(g, n, 1, &d->dgoff));
    T2S_TRY(t2s_lnsf_dstep_init(&d->dst, &d->dnet, &d->dgcol, &d->dgoff));
    gpu_seq **seqs[2] = {&d->dvis_seq, &d->dfull_seq};
    for (int k = 0; k < 2; k++) {
        T2S_TRY(gpu_seq_create(g, seqs[k]));
        gpu_seq *s = *seqs[k];
        t2s_lnsf_record_forward(&d->dnet, s, &d->dcol, &d->doff);
        t2s_render_record_displace(s, n, d->dp0, d->dgeom.nrm, d->doff.buf, d->dgeom.pos);
        stz_fit_record_disp(&d->dfit, s, 0, d->dcol.buf, d->dgcol.buf, d->dgoff.buf);
        if (k == 0) {
            const t2s_viewset *seen[1] = {&d->dfit.sets[0]};
            t2s_lnsf_record_visible(&d->dnet, s, seen, 1, &d->dgeom);
        } else {
            t2s_lnsf_record_backward(&d->dnet, s, &d->dgcol, &d->dgoff);
            t2s_lnsf_record_step(&d->dnet, s);
        }
        T2S_TRY(gpu_seq_end(s));
    }
    return T2S_OK;
}

/* ms of one displacement step (visible: the backward on the displaced raster's vertices). */
static t2s_status detail_disp_step(detail_bench *d, const t2s_render_view *view, uint64_t key, int visible, double *ms)
{
    int32_t vt = 0;
    double t0 = t2s_now_ms();
    T2S_TRY(stz_fit_set_views(&d->dfit, 0, view, &vt));
    T2S_TRY(stz_fit_randomize(&d->dfit, key));
    T2S_TRY(gpu_seq_run(visible ? d->dvis_seq : d->dfull_seq));
    if (visible) T2S_TRY(t2s_lnsf_dstep_backward(&d->dst));
    *ms = t2s_now_ms() - t0;
    return T2S_OK;
}

/* The visible-set step exactly as the stage runs it (views and crops new every step). */
static t2s_status detail_step(detail_bench *d, const t2s_render_view *view, uint64_t key)
{
    int32_t vt = 0;
    T2S_TRY(stz_fit_set_views(&d->fit, 0, view, &vt));
    T2S_TRY(stz_fit_randomize(&d->fit, key));
    T2S_TRY(t2s_lnsf_vstep_forward(&d->st, &d->fit.sets[0], &d->geom));
    T2S_TRY(gpu_seq_run(d->fit_seq));
    return t2s_lnsf_vstep_backward(&d->st);
}

static int bench_detail(bench_ctx *b)
{
    gpu_ctx *g = b->gpu;
    detail_bench d;
    memset(&d, 0, sizeof d);
    int rc = 1;
    t2s_render_view view;
    t2s_camera cam = {.eye = {0.4f, 0.5f, 1.6f}, .up = {0, 1, 0}, .fov_y = 0.8f};
    t2s_render_view_from_camera(&cam, 1.0f, 0.01f, 100.0f, &view);
    t2s_render_view_bg_noise(&view, 0.5f, 0.2f, 7);
    if (detail_bench_setup(g, &d) != T2S_OK) goto done;
    /* the whole step, twice untimed (records the row-count sequences), then timed */
    if (detail_step(&d, &view, 1) != T2S_OK || detail_step(&d, &view, 2) != T2S_OK) goto done;
    double t0 = t2s_now_ms();
    if (detail_step(&d, &view, 3) != T2S_OK) goto done;
    int reps = bench_reps(b, t2s_now_ms() - t0);
    double step_ms = 1e300;
    for (int r = 0; r < reps; r++) {
        t0 = t2s_now_ms();
        if (detail_step(&d, &view, 4 + (uint64_t)r) != T2S_OK) goto done;
        double t = t2s_now_ms() - t0;
        if (t < step_ms) step_ms = t;
    }
    /* the stages one by one (same views; crops of the last step) */
    int32_t vt = 0;
    double raster = 1e300;
    for (int r = 0; r < 2; r++) {
        t0 = t2s_now_ms();
        if (stz_fit_set_views(&d.fit, 0, &view, &vt) != T2S_OK) goto done;
        double t = t2s_now_ms() - t0;
        if (t < raster) raster = t;
    }
    double mark, lfwd, lbwd, adam, shade, scatter, clipf, clipfb, full;
    uint32_t count;
    t0 = t2s_now_ms();
    if (gpu_seq_run(d.st.mark) != T2S_OK || t2s_lnsf_visible_count(&d.net, &count) != T2S_OK) goto done;
    mark = t2s_now_ms() - t0;
    if (time_seq(b, d.st.fwd, &lfwd) != T2S_OK || time_seq(b, d.shade_seq, &shade) != T2S_OK ||
        time_seq(b, d.clipf_seq, &clipf) != T2S_OK || time_seq(b, d.clipfb_seq, &clipfb) != T2S_OK ||
        time_seq(b, d.scatter_seq, &scatter) != T2S_OK ||
        time_seq(b, d.st.bwd, &lbwd) != T2S_OK || time_seq(b, d.adam_seq, &adam) != T2S_OK ||
        time_seq(b, d.full_seq, &full) != T2S_OK)
        goto done;
    const uint32_t n = d.m.nv;
    char shape[96];
    snprintf(shape, sizeof shape, "%u verts (%u seen), 224^2 + 4 crops", n, d.st.visible);
    bench_result *r = bench_add(b, "detail step", shape, step_ms, 0, "", -1, -1);
    snprintf(r->note, sizeof r->note, "paper preset, LNSF on the %u visible vertices (%u rows); every vertex: %.0f ms "
             "(%.2fx)", d.st.visible, d.st.rows, full + raster, (full + raster) / step_ms);
    r = bench_add(b, "detail: raster", "visibility pass, 1 view 224^2", raster, 0, "", -1, -1);
    r = bench_add(b, "detail: visible set", "mark + compact + count", mark, 0, "", -1, -1);
    r = bench_add(b, "detail: lnsf fwd", "visible rows", lfwd, 0, "", -1, -1);
    snprintf(r->note, sizeof r->note, "%u rows (gather, 5 x 256 MLP, colour scatter)", d.st.rows);
    r = bench_add(b, "detail: shade + crops", "1 view, 5 CLIP inputs", shade, 0, "", -1, -1);
    r = bench_add(b, "detail: clip fwd", "ViT-B/32, 5 x 224^2", clipf, 0, "", -1, -1);
    r = bench_add(b, "detail: clip bwd", "loss + backward to the pixels", clipfb - clipf, 0, "", -1, -1);
    snprintf(r->note, sizeof r->note, "CLIP fwd+bwd %.0f ms minus its forward", clipfb);
    r = bench_add(b, "detail: scatter", "crop + render backward to vertex colours", scatter, 0, "", -1, -1);
    r = bench_add(b, "detail: lnsf bwd", "visible rows", lbwd - adam, 0, "", -1, -1);
    r = bench_add(b, "detail: adam", "every LNSF weight", adam, 0, "", -1, -1);
    /* displacement: the two recordings interleaved, best of each (one untimed run first) */
    if (detail_disp_setup(g, &d, &view) != T2S_OK) goto done;
    double dvis = 1e300, dfull = 1e300, t;
    for (int r2 = 0; r2 < 3; r2++)
        for (int v = 1; v >= 0; v--) {
            if (detail_disp_step(&d, &view, 100 + (uint64_t)r2, v, &t) != T2S_OK) goto done;
            if (r2 > 0 && t < (v ? dvis : dfull)) *(v ? &dvis : &dfull) = t;
        }
    snprintf(shape, sizeof shape, "%u verts (%u seen), 224^2 + 4 crops", n, d.dst.visible);
    r = bench_add(b, "detail step, displaced", shape, dvis, 0, "", -1, -1);
    snprintf(r->note, sizeof r->note, "LNSF forward on every vertex, backward on the %u of the displaced raster (%u rows); "
             "backward on every vertex: %.0f ms (%.2fx)", d.dst.visible, d.dst.rows, dfull, dfull / dvis);
    rc = 0;
done:
    detail_bench_free(g, &d);
    return rc;
}

int bench_style(bench_ctx *b)
{
    /* developer filter (T2S_BENCH_ONLY, as for ops): hist, lnsf or detail */
    const char *only = getenv("T2S_BENCH_ONLY");
    if ((!only || strstr("hist", only)) && bench_hist(b)) return 1;
    if ((!only || strstr("lnsf", only)) && bench_lnsf(b)) return 1;
    if ((!only || strstr("detail", only)) && bench_detail(b)) return 1;
    return 0;
}

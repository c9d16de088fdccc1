/* CLIP image tower at full ViT-B/32 size (random weights): ms per image for the forward and for
 * forward + loss + backward to the pixels, at batch 1 and 8, plus the text tower per prompt and
 * the device memory high-water mark, and PyTorch's figures for the same tower on the same CPU in
 * the same run (tools/torch_baseline.py, when python3-torch is importable).
 * Then the same batch-8 figures with fp16 weight storage, its device memory, and its error
 * against fp32 on the same inputs (embedding cosine, pixel-gradient relative L2); last, batch 8
 * with the weights in the other layout (row-major where the device default is 32-column slabs).
 * The speed levers are also timed against the kernels they replaced, interleaved in one loop:
 * fwd+bwd at batch 5 and 8 with the texel-read row ops and the fused attention turned off one
 * after the other (nn_texel_reads, nn_attention_impl). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "app/bench.h"
#include "core/clock.h"
#include "core/rng.h"
#include "nn/clip_gpu.h"
#include "nn/clip_random.h"
#include "nn/ops.h"
#include "nn/ops_internal.h" /* nn_texel_reads, nn_attention_impl */

/* Multiply-adds x 2 of the image tower forward, per image (the last block's output projection
 * and MLP run on the class row only). */
static double fwd_flops(const clip_config *c)
{
    double T = 1 + clip_config_patches(c), W = c->vision.width, M = c->vision.mlp, K = 3.0 * c->patch_size * c->patch_size;
    double attn = 2 * T * W * 3 * W + 2 * 2 * T * T * W, rest = 2 * W * W + 2 * 2 * W * M; /* rest: per row */
    return 2 * T * K * W + c->vision.layers * attn + (c->vision.layers - 1 + 1 / T) * T * rest + 2 * W * c->proj_dim;
}

/* Backward to the activations only: one product per linear layer, four per attention (dP, dV,
 * dQ, dK) against two forward. */
static double bwd_flops(const clip_config *c)
{
    double T = 1 + clip_config_patches(c), W = c->vision.width;
    return fwd_flops(c) + c->vision.layers * 2 * 2 * T * T * W;
}

/* min / median / max ms of the runs of a recorded sequence, after one warm-up run; at least
 * min_reps runs. Returns the median, < 0 on failure. */
static double time_seq(bench_ctx *b, gpu_seq *s, int min_reps, bench_spread *spread)
{
    double t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) return -1; /* warm-up: pipelines, first touch of memory */
    double est = t2s_now_ms() - t0;
    enum { MAX_SAMPLES = 64 };
    int reps = bench_reps(b, est);
    if (reps < min_reps) reps = min_reps;
    /* a sample per run while runs are long; for short ones a sample per batch of runs */
    int per = (reps + MAX_SAMPLES - 1) / MAX_SAMPLES, n = reps / per;
    double ms[MAX_SAMPLES];
    for (int i = 0; i < n; i++) {
        t0 = t2s_now_ms();
        for (int r = 0; r < per; r++)
            if (gpu_seq_run(s) != T2S_OK) return -1;
        ms[i] = (t2s_now_ms() - t0) / per;
    }
    *spread = bench_spread_of(ms, n);
    return spread->median;
}

/* The tool's side of the PyTorch comparison: one fwd+bwd step, ms per image. */
typedef struct step_sample { clip_gpu_step *st; uint32_t batch; } step_sample;
static int sample_step(void *arg, double *ms)
{
    const step_sample *p = arg;
    double t0 = t2s_now_ms();
    if (clip_gpu_step_run(p->st, NULL) != T2S_OK) return 1;
    *ms = (t2s_now_ms() - t0) / p->batch;
    return 0;
}

/* A row per image from samples per batch: the spread scaled alike. */
static void note_spread(bench_result *res, const bench_spread *per_batch, uint32_t batch, double median_ms)
{
    bench_spread per_image = {per_batch->min / batch, per_batch->median / batch, per_batch->max / batch, per_batch->n};
    bench_set_spread(res, &per_image, NULL);
    snprintf(res->note, sizeof res->note, "ms per image (%.1f ms per batch, median of %d)%s", median_ms, per_batch->n,
             bench_spread_wide(per_batch) ? "; spread too wide to conclude (max/min > 1.25)" : "");
}

static void random_pixels(float *px, size_t n, uint32_t batch)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(3, 0xC11B, batch));
    for (size_t i = 0; i < n; i++) px[i] = t2s_rng_uniform(&r);
}

/* tag: "" or " fp16" (row names); in_use: device bytes in use while the fwd+bwd step exists;
 * peer_row: the name of PyTorch's row for this batch, measured interleaved with the step (NULL:
 * none). */
static int bench_batch(bench_ctx *b, clip_gpu *cg, uint32_t batch, const char *tag, uint64_t *in_use,
                       const char *peer_row)
{
    gpu_ctx *g = b->gpu;
    const clip_config *cfg = clip_gpu_config(cg);
    uint32_t S = (uint32_t)cfg->image_size;
    size_t n = (size_t)batch * 3 * S * S;
    float *px = malloc(n * sizeof *px);
    if (!px) return 1;
    random_pixels(px, n, batch);
    char shape[96], name[64];
    snprintf(shape, sizeof shape, "ViT-B/32 %ux3x%ux%u", batch, S, S);
    int rc = 1;
    clip_gpu_images *w = NULL;
    clip_gpu_step *st = NULL;
    gpu_seq *s = NULL;
    gpu_buf pix = {0};
    double ms;
    bench_spread spread;

    if (gpu_alloc(g, n * 4, &pix) != T2S_OK || gpu_upload(g, pix, 0, px, n * 4) != T2S_OK) goto done;
    if (clip_gpu_images_create(cg, batch, 0, &w) != T2S_OK || gpu_seq_create(g, &s) != T2S_OK) goto done;
    clip_gpu_record_image_fwd(s, w, pix);
    if ((ms = time_seq(b, s, 3, &spread)) < 0) goto done;
    snprintf(name, sizeof name, "image fwd b%u%s", batch, tag);
    bench_result *res = bench_add(b, name, shape, ms / batch, fwd_flops(cfg), "GFLOP/s", -1, -1);
    note_spread(res, &spread, batch, ms);
    gpu_seq_destroy(s);
    s = NULL;
    clip_gpu_images_free(w);
    w = NULL;

    float *text = calloc((size_t)cfg->proj_dim, sizeof *text);
    int32_t *views = calloc(batch, sizeof *views);
    t2s_status ok = text && views ? T2S_OK : T2S_NOMEM("calloc(bench texts and views)");
    if (text) text[0] = 1;
    if (ok == T2S_OK) ok = clip_gpu_step_create(cg, batch, 1, 1.0f, &st);
    if (ok == T2S_OK) ok = clip_gpu_step_set_texts(st, text, 1);
    if (ok == T2S_OK) ok = clip_gpu_step_set_views(st, views);
    if (ok == T2S_OK) ok = gpu_upload(g, clip_gpu_step_pixels(st), 0, px, n * 4);
    free(text);
    free(views);
    if (ok != T2S_OK) goto done;
    if ((ms = time_seq(b, clip_gpu_step_seq(st), 3, &spread)) < 0) goto done;
    if (in_use) *in_use = gpu_bytes_in_use(g);
    snprintf(name, sizeof name, "image fwd+bwd b%u%s", batch, tag);
    res = bench_add(b, name, shape, ms / batch, fwd_flops(cfg) + bwd_flops(cfg), "GFLOP/s", -1, -1);
    note_spread(res, &spread, batch, ms);
    if (peer_row) {
        char pshape[96];
        snprintf(pshape, sizeof pshape, "ViT-B/32 %ux3x%ux%u", batch, S, S);
        step_sample arg = {st, batch};
        bench_torch_rows(b, "clip", (int)batch, peer_row, pshape, name, sample_step, &arg);
    }
    rc = 0;
done:
    if (s) gpu_seq_destroy(s);
    clip_gpu_images_free(w);
    clip_gpu_step_free(st);
    gpu_free(g, &pix);
    free(px);
    return rc;
}

static int bench_text(bench_ctx *b, clip_gpu *cg)
{
    const clip_config *cfg = clip_gpu_config(cg);
    float *emb = malloc((size_t)cfg->proj_dim * sizeof *emb);
    if (!emb) return T2S_NOMEM("malloc(bench text embedding)"), 1;
    int failed = 1;
    int reps = b->quick ? 2 : 5;
    /* a different prompt each time: the cache must not answer */
    int32_t ids[77] = {49406, 320, 1125, 539, 320, 0, 286, 269, 49407};
    if (clip_gpu_encode_text(cg, ids, 77, emb) != T2S_OK) goto done; /* pipelines */
    double t0 = t2s_now_ms();
    for (int r = 0; r < reps; r++) {
        ids[5] = 1000 + r;
        if (clip_gpu_encode_text(cg, ids, 77, emb) != T2S_OK) goto done;
    }
    bench_result *res = bench_add(b, "text encode", "ViT-B/32 text, 9 tokens", (t2s_now_ms() - t0) / reps, 0, "", -1, -1);
    snprintf(res->note, sizeof res->note, "ms per new prompt (cached prompts: no GPU work)");
    failed = 0;
done:
    free(emb);
    return failed;
}

static double cosine(const float *a, const float *b, uint32_t n)
{
    double ab = 0, aa = 0, bb = 0;
    for (uint32_t i = 0; i < n; i++) ab += (double)a[i] * b[i], aa += (double)a[i] * a[i], bb += (double)b[i] * b[i];
    return ab / (sqrt(aa * bb) + 1e-30);
}

/* fp16 weights against fp32 on the same 8 images: worst embedding cosine, and the relative L2
 * difference of d cos(image 0, a text) / d pixels. */
static int bench_fp16_error(bench_ctx *b, clip_gpu *c32, clip_gpu *c16)
{
    const clip_config *cfg = clip_gpu_config(c32);
    uint32_t S = (uint32_t)cfg->image_size, P = (uint32_t)cfg->proj_dim, B = 8;
    size_t npix = (size_t)3 * S * S;
    float *px = malloc(B * npix * sizeof *px), *e32 = malloc(B * P * sizeof *e32), *e16 = malloc(B * P * sizeof *e16);
    float *g32 = malloc(npix * sizeof *g32), *g16 = malloc(npix * sizeof *g16), cs;
    int rc = 1;
    if (!px || !e32 || !e16 || !g32 || !g16) goto done;
    random_pixels(px, B * npix, B);
    if (clip_gpu_encode_images(c32, px, B, e32) != T2S_OK || clip_gpu_encode_images(c16, px, B, e16) != T2S_OK) goto done;
    double worst = 1;
    for (uint32_t i = 0; i < B; i++) {
        double c = cosine(e32 + i * P, e16 + i * P, P);
        if (c < worst) worst = c;
    }
    /* the text: the embedding of image 1, so the cosine (and its gradient) is far from flat */
    if (clip_gpu_image_text_grad(c32, px, e32 + P, &cs, NULL, g32) != T2S_OK ||
        clip_gpu_image_text_grad(c16, px, e32 + P, &cs, NULL, g16) != T2S_OK)
        goto done;
    double d = 0, n = 0;
    for (size_t i = 0; i < npix; i++) d += ((double)g16[i] - g32[i]) * ((double)g16[i] - g32[i]), n += (double)g32[i] * g32[i];
    bench_result *res = bench_add(b, "fp16 weights error", "ViT-B/32, 8 images, vs fp32", 0, 0, "", -1, -1);
    snprintf(res->note, sizeof res->note, "1 - embedding cosine <= %.1e; pixel gradient relative L2 %.1e", 1 - worst,
             sqrt(d / (n + 1e-300)));
    rc = 0;
done:
    free(px), free(e32), free(e16), free(g32), free(g16);
    return rc;
}

/* One recorded fwd+bwd step per lever setting, timed round-robin (best of the rounds), so a
 * loaded machine slows every setting alike. */
enum { LEVER_SETTINGS = 3 };
static const char *const lever_names[LEVER_SETTINGS] = {"storage-read row ops, gemm attention",
                                                        "texel row ops, gemm attention",
                                                        "texel row ops, fused attention (default)"};

static int bench_levers(bench_ctx *b, clip_gpu *cg, uint32_t batch)
{
    gpu_ctx *g = b->gpu;
    const clip_config *cfg = clip_gpu_config(cg);
    uint32_t S = (uint32_t)cfg->image_size;
    size_t n = (size_t)batch * 3 * S * S;
    float *px = malloc(n * sizeof *px), *text = calloc((size_t)cfg->proj_dim, sizeof *text);
    int32_t *views = calloc(batch, sizeof *views);
    clip_gpu_step *st[LEVER_SETTINGS] = {0};
    int rc = 1;
    if (!px || !text || !views) goto done;
    random_pixels(px, n, batch);
    text[0] = 1;
    for (int v = 0; v < LEVER_SETTINGS; v++) {
        nn_texel_reads = v >= 1;
        nn_attention_impl = v >= 2 ? NN_ATTN_AUTO : NN_ATTN_GEMM;
        t2s_status ok = clip_gpu_step_create(cg, batch, 1, 1.0f, &st[v]);
        if (ok == T2S_OK) ok = clip_gpu_step_set_texts(st[v], text, 1);
        if (ok == T2S_OK) ok = clip_gpu_step_set_views(st[v], views);
        if (ok == T2S_OK) ok = gpu_upload(g, clip_gpu_step_pixels(st[v]), 0, px, n * 4);
        if (ok == T2S_OK) ok = clip_gpu_step_run(st[v], NULL); /* warm-up */
        if (ok != T2S_OK) goto done;
    }
    enum { MAX_ROUNDS = 16 };
    const int rounds = bench_interleaved_rounds(b) < MAX_ROUNDS ? bench_interleaved_rounds(b) : MAX_ROUNDS;
    double ms[LEVER_SETTINGS][MAX_ROUNDS], ratio[LEVER_SETTINGS][MAX_ROUNDS];
    for (int r = 0; r < rounds; r++)
        for (int v = 0; v < LEVER_SETTINGS; v++) {
            double t0 = t2s_now_ms();
            if (clip_gpu_step_run(st[v], NULL) != T2S_OK) goto done;
            ms[v][r] = t2s_now_ms() - t0;
        }
    for (int r = 0; r < rounds; r++) /* against the default, round by round */
        for (int v = 0; v < LEVER_SETTINGS; v++) ratio[v][r] = ms[v][r] / ms[LEVER_SETTINGS - 1][r];
    char name[64], shape[96];
    snprintf(shape, sizeof shape, "ViT-B/32 %ux3x%ux%u", batch, S, S);
    for (int v = 0; v < LEVER_SETTINGS; v++) {
        bench_spread sp = bench_spread_of(ms[v], rounds), dflt = bench_spread_of(ms[LEVER_SETTINGS - 1], rounds);
        bench_spread rs = bench_spread_of(ratio[v], rounds), per_image = {sp.min / batch, sp.median / batch, sp.max / batch, sp.n};
        snprintf(name, sizeof name, "levers b%u: %d of 2 on", batch, v);
        bench_result *res = bench_add(b, name, shape, per_image.median, fwd_flops(cfg) + bwd_flops(cfg), "GFLOP/s", -1, -1);
        bench_set_spread(res, &per_image, NULL);
        char cmp[144];
        bench_ratio_note(cmp, sizeof cmp, "the default", &sp, &dflt, &rs);
        snprintf(res->note, sizeof res->note, "ms per image fwd+bwd: %s; %s", lever_names[v], cmp);
    }
    rc = 0;
done:
    nn_texel_reads = 1;
    nn_attention_impl = NN_ATTN_AUTO;
    for (int v = 0; v < LEVER_SETTINGS; v++) clip_gpu_step_free(st[v]);
    free(px), free(text), free(views);
    return rc;
}

int bench_clip(bench_ctx *b)
{
    clip_config cfg;
    clip_config_vit_b32(&cfg);
    clip_model *m;
    clip_gpu *cg = NULL, *c16 = NULL;
    if (clip_random_model(&cfg, 42, &m) != T2S_OK) return 1;
    t2s_status s = clip_gpu_load_ex(b->gpu, m, 0, &cg);
    if (s != T2S_OK) {
        clip_model_free(m);
        return 1;
    }
    uint64_t weights = clip_gpu_weight_bytes(cg);
    int slab_default = clip_gpu_slab(cg);
    int rc = bench_text(b, cg);
    if (!rc) rc = bench_batch(b, cg, 1, "", NULL, NULL);
    /* b5: the detail stage (one view + four crops); the peer interleaved with each */
    if (!rc) rc = bench_batch(b, cg, 5, "", NULL, "pytorch fwd+bwd b5");
    if (!rc) rc = bench_batch(b, cg, 8, "", NULL, "pytorch fwd+bwd b8");
    if (!rc) rc = bench_levers(b, cg, 5);
    if (!rc) rc = bench_levers(b, cg, 8);
    if (!rc) {
        bench_result *res = bench_add(b, "peak device memory", "weights + batch-8 workspace", 0, 0, "", -1, -1);
        snprintf(res->note, sizeof res->note, "gpu_bytes_peak %.0f MiB (weights %.0f MiB)",
                 gpu_bytes_peak(b->gpu) / 1048576.0, weights / 1048576.0);
    }
    /* fp16 weight storage where the device can read it */
    if (!rc && nn_gemm_f16_supported(gpu_get_profile(b->gpu))) {
        rc = clip_gpu_load_ex(b->gpu, m, 1, &c16) != T2S_OK;
        if (!rc) rc = bench_fp16_error(b, cg, c16);
        clip_gpu_free(cg);
        cg = NULL;
        uint64_t in_use = 0;
        if (!rc) rc = bench_batch(b, c16, 8, " fp16", &in_use, NULL);
        if (!rc) {
            bench_result *res = bench_add(b, "device memory fp16", "weights + batch-8 workspace", 0, 0, "", -1, -1);
            snprintf(res->note, sizeof res->note, "gpu_bytes_in_use %.0f MiB (weights %.0f MiB)", in_use / 1048576.0,
                     clip_gpu_weight_bytes(c16) / 1048576.0);
        }
    }
    clip_gpu_free(c16);
    clip_gpu_free(cg);
    c16 = cg = NULL;
    /* the other weight layout, side by side with the default */
    if (!rc) {
        rc = clip_gpu_load_layout(b->gpu, m, 0, !slab_default, &cg) != T2S_OK;
        if (!rc) rc = bench_batch(b, cg, 8, slab_default ? " row-major W" : " slab W", NULL, NULL);
    }
    clip_model_free(m);
    clip_gpu_free(cg);
    clip_gpu_free(c16);
    return rc;
}

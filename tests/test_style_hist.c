/* Histogram loss on the device against the plain C formula (src/style/loss/hist_ref.c), finite
 * differences, determinism and edge cases. Tolerances: loss relative error <= 1e-5 (fp32
 * device vs double reference); histograms normalised MSE <= 1e-7; pixel gradients NMSE <= 1e-6
 * (the bin gradient is a difference of nearly equal terms, so fp32 loses a little more);
 * directional finite differences within 1%. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "io/image.h"

#include "style/loss/hist.h"
#include "testutil.h"

typedef struct run_out {
    float *hist, *loss, *dimg;
} run_out;

static void free_out(run_out *o)
{
    free(o->hist);
    free(o->loss);
    free(o->dimg);
}

static gpu_buf upload_on(gpu_ctx *g, const float *x, size_t n)
{
    gpu_buf b = {0};
    assert_int_equal(gpu_alloc(g, n * sizeof(float), &b), T2S_OK);
    if (x) assert_int_equal(gpu_upload(g, b, 0, x, n * sizeof(float)), T2S_OK);
    return b;
}

static float *download_on(gpu_ctx *g, gpu_buf b, size_t n)
{
    float *x = malloc(n * sizeof *x);
    assert_non_null(x);
    assert_int_equal(gpu_download(g, b, 0, x, n * sizeof *x), T2S_OK);
    return x;
}

/* Forward + backward on device g in one recorded sequence. */
static run_out run_gpu_on(gpu_ctx *g, const t2s_hist_desc *d, const float *img, const float *mask, const float *target,
                          float scale)
{
    size_t hw = (size_t)d->width * d->height, n_img = (size_t)d->batch * 3 * hw;
    t2s_hist_plan *p;
    assert_int_equal(t2s_hist_plan_create(g, d, &p), T2S_OK);
    uint32_t nh = t2s_hist_count(p);
    gpu_buf bi = upload_on(g, img, n_img), bm = mask ? upload_on(g, mask, d->batch * hw) : (gpu_buf){0};
    gpu_buf bt = upload_on(g, target, T2S_HIST_SIZE), bh = upload_on(g, NULL, (size_t)nh * T2S_HIST_SIZE);
    gpu_buf bl = upload_on(g, NULL, nh), bd = upload_on(g, NULL, n_img);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(g, &s), T2S_OK);
    t2s_hist_record_forward(p, s, bi, bm, bt, bh, bl, scale);
    t2s_hist_record_backward(p, s, bi, bm, bd, 0);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    run_out o = {download_on(g, bh, (size_t)nh * T2S_HIST_SIZE), download_on(g, bl, nh), download_on(g, bd, n_img)};
    gpu_seq_destroy(s);
    gpu_free(g, &bi); gpu_free(g, &bm); gpu_free(g, &bt);
    gpu_free(g, &bh); gpu_free(g, &bl); gpu_free(g, &bd);
    t2s_hist_plan_destroy(p);
    if (gpu_validation_messages(g)) fail_msg("%u validation messages", gpu_validation_messages(g));
    return o;
}

static run_out run_gpu(const t2s_hist_desc *d, const float *img, const float *mask, const float *target, float scale)
{
    run_out o = run_gpu_on(tu_gpu, d, img, mask, target, scale);
    tu_assert_no_validation_messages();
    return o;
}

/* A random image with some saturated and out-of-range values, and a target histogram. */
static float *make_images(const t2s_hist_desc *d, uint64_t seed, float lo, float hi)
{
    size_t n = (size_t)d->batch * 3 * d->width * d->height;
    float *x = malloc(n * sizeof *x);
    tu_fill_uniform(x, n, lo, hi, seed);
    return x;
}

static float *make_target(uint64_t seed)
{
    t2s_hist_desc td = {1, 17, 13, 0, 0};
    float *img = make_images(&td, seed, 0.0f, 1.0f), *t = malloc(T2S_HIST_SIZE * sizeof *t);
    t2s_hist_ref(&td, img, NULL, NULL, t, NULL, 1, NULL);
    free(img);
    return t;
}

static void check_ref_shape(uint32_t batch, uint32_t w, uint32_t h, int pooled, int with_mask, int kernels)
{
    t2s_hist_desc d = {batch, w, h, pooled, with_mask, kernels};
    size_t hw = (size_t)d.width * d.height, n_img = 3 * hw * d.batch;
    float *img = make_images(&d, 11 + pooled, -0.05f, 1.05f), *t = make_target(5), *mask = NULL;
    if (with_mask) {
        mask = malloc(d.batch * hw * sizeof *mask);
        tu_fill_uniform(mask, d.batch * hw, 0, 1, 9);
        for (size_t i = 0; i < d.batch * hw; i++) mask[i] = mask[i] < 0.3f ? 0.0f : mask[i] < 0.6f ? 1.0f : mask[i];
    }
    uint32_t nh = pooled ? 1 : d.batch;
    float scale = 1.0f / nh;
    run_out g = run_gpu(&d, img, mask, t, scale);
    float *rh = malloc(sizeof(float) * nh * T2S_HIST_SIZE), *rl = malloc(sizeof(float) * nh), *rd = malloc(sizeof(float) * n_img);
    t2s_hist_ref(&d, img, mask, t, rh, rl, scale, rd);
    tu_assert_nmse("histogram", g.hist, rh, (size_t)nh * T2S_HIST_SIZE, TU_NMSE_TOL);
    for (uint32_t h = 0; h < nh; h++) {
        double rel = fabs(g.loss[h] - rl[h]) / fabs(rl[h]);
        if (rel > 1e-5) fail_msg("loss[%u]: device %.9g, reference %.9g, relative error %.3g > 1e-5", h, g.loss[h], rl[h], rel);
    }
    tu_assert_nmse("dL/dpixels", g.dimg, rd, n_img, 1e-6);
    free_out(&g);
    free(img); free(t); free(mask); free(rh); free(rl); free(rd);
}

static void check_against_ref(int pooled, int with_mask, int kernels) { check_ref_shape(3, 37, 29, pooled, with_mask, kernels); }

static void test_ref_per_image(void **st) { check_against_ref(0, 0, 0); }
static void test_ref_pooled_masked(void **st) { check_against_ref(1, 1, 0); }
static void test_ref_per_image_masked(void **st) { check_against_ref(0, 1, 0); }
/* both kernel sets, whatever the device would pick: direct (GPU default), matmul (CPU default) */
static void test_ref_generic_kernels(void **st) { check_against_ref(0, 1, 1); }
static void test_ref_matmul_kernels(void **st)
{
    const gpu_profile *prof = gpu_get_profile(tu_gpu);
    if (prof->subgroup_size % 8 || !prof->subgroup_shuffle) {
        /* 4-lane devices (the *_lanes4 entry, SwiftShader): the plan refuses the matmul kernels
         * and the device's own choice is the direct ones (test_ref_per_image) */
        t2s_hist_desc d = {3, 37, 29, 0, 1, 2};
        t2s_hist_plan *p = NULL;
        assert_int_equal(t2s_hist_plan_create(tu_gpu, &d, &p), T2S_E_USAGE);
        assert_null(p);
        assert_non_null(strstr(t2s_last_error(), "multiple of 8 lanes"));
        t2s_clear_error();
        return;
    }
    check_against_ref(1, 0, 2);
    check_against_ref(0, 1, 2);
}

/* Directional derivative: (L(x + h e) - L(x - h e)) / 2h against <dL/dx, e>, on the device and
 * on the reference. Pixels stay inside [0.15, 0.9] so that h moves log-chroma by << sigma. */
static void test_finite_differences(void **st)
{
    t2s_hist_desc d = {2, 16, 12, 0, 0};
    size_t n = (size_t)d.batch * 3 * d.width * d.height;
    float *img = make_images(&d, 21, 0.15f, 0.9f), *t = make_target(6), *e = malloc(n * sizeof *e);
    float *xp = malloc(n * sizeof *xp), *xm = malloc(n * sizeof *xm);
    tu_fill_uniform(e, n, -1, 1, 22);
    const float h = 2e-4f;
    for (size_t i = 0; i < n; i++) xp[i] = img[i] + h * e[i], xm[i] = img[i] - h * e[i];
    run_out g = run_gpu(&d, img, NULL, t, 1.0f), gp = run_gpu(&d, xp, NULL, t, 1.0f), gm = run_gpu(&d, xm, NULL, t, 1.0f);
    double fd = 0, an = 0;
    for (uint32_t b = 0; b < d.batch; b++) fd += ((double)gp.loss[b] - gm.loss[b]) / (2 * h);
    for (size_t i = 0; i < n; i++) an += (double)g.dimg[i] * e[i];
    if (fabs(fd - an) > 1e-2 * fabs(an)) fail_msg("device: finite difference %.7g vs analytic %.7g", fd, an);
    /* the reference's own gradient, with its double-precision losses */
    float lp[2], lm[2], hh[2 * T2S_HIST_SIZE], *rd = malloc(n * sizeof *rd);
    float l0[2];
    t2s_hist_ref(&d, xp, NULL, t, hh, lp, 1, NULL);
    t2s_hist_ref(&d, xm, NULL, t, hh, lm, 1, NULL);
    t2s_hist_ref(&d, img, NULL, t, hh, l0, 1, rd);
    double rfd = ((double)lp[0] + lp[1] - lm[0] - lm[1]) / (2 * h), ran = 0;
    for (size_t i = 0; i < n; i++) ran += (double)rd[i] * e[i];
    if (fabs(rfd - ran) > 1e-2 * fabs(ran)) fail_msg("reference: finite difference %.7g vs analytic %.7g", rfd, ran);
    free_out(&g); free_out(&gp); free_out(&gm);
    free(img); free(t); free(e); free(xp); free(xm); free(rd);
}

static void test_deterministic(void **st)
{
    t2s_hist_desc d = {2, 64, 48, 0, 0};
    size_t n = (size_t)d.batch * 3 * d.width * d.height;
    float *img = make_images(&d, 31, 0, 1), *t = make_target(7);
    run_out a = run_gpu(&d, img, NULL, t, 0.5f), b = run_gpu(&d, img, NULL, t, 0.5f);
    assert_memory_equal(a.hist, b.hist, 2 * T2S_HIST_SIZE * sizeof(float));
    assert_memory_equal(a.loss, b.loss, 2 * sizeof(float));
    assert_memory_equal(a.dimg, b.dimg, n * sizeof(float));
    free_out(&a); free_out(&b); free(img); free(t);
}

/* Everything masked out: H = 0, L = ||sqrt T|| / sqrt 2 = 1/sqrt 2, zero gradient, no NaN. */
static void test_empty_mask(void **st)
{
    t2s_hist_desc d = {1, 8, 8, 0, 1};
    float *img = make_images(&d, 41, 0, 1), *t = make_target(8), mask[64] = {0};
    run_out g = run_gpu(&d, img, mask, t, 1.0f);
    assert_true(fabs(g.loss[0] - 0.70710678f) < 1e-5);
    for (int i = 0; i < 3 * 64; i++) assert_true(g.dimg[i] == 0.0f);
    free_out(&g); free(img); free(t);
}

/* An image larger than one scratch pass (about 84k pixels) is split into sub-image passes. */
static void test_large_image_passes(void **st)
{
    t2s_hist_desc d = {1, 310, 300, 0, 0};
    float *img = make_images(&d, 51, 0, 1), *h = malloc(T2S_HIST_SIZE * sizeof *h), *rh = malloc(T2S_HIST_SIZE * sizeof *rh);
    assert_int_equal(t2s_hist_compute(tu_gpu, &d, img, NULL, h), T2S_OK);
    t2s_hist_ref(&d, img, NULL, NULL, rh, NULL, 1, NULL);
    tu_assert_nmse("large-image histogram", h, rh, T2S_HIST_SIZE, TU_NMSE_TOL);
    double s = 0;
    for (int k = 0; k < T2S_HIST_SIZE; k++) s += h[k];
    assert_true(fabs(s - 1.0) < 1e-5);
    free(img); free(h); free(rh);
}

/* Forward and backward where each image takes several scratch passes (the matmul path's pass
 * holds about 2.7k pixels: 100 x 80 = 8000 is split mid-image), against the reference. */
static void test_multi_pass_backward(void **st)
{
    check_ref_shape(2, 100, 80, 0, 1, 0);
    check_ref_shape(2, 100, 80, 1, 0, 0);
}

/* A second context on the same device with one limit lowered (T2S_MAX_STORAGE_RANGE by default). */
static gpu_ctx *capped_gpu_by(const char *var, const char *value)
{
    setenv(var, value, 1);
    gpu_options opt = {.device = NULL, .validate = gpu_validation_enabled(tu_gpu), .profile = 0};
    char idx[16];
    snprintf(idx, sizeof idx, "%u", gpu_device_index(tu_gpu));
    opt.device = idx;
    gpu_ctx *g = NULL;
    t2s_status s = gpu_create(&opt, &g);
    unsetenv(var);
    if (s != T2S_OK) fail_msg("capped context: %s", t2s_last_error());
    return g;
}

static gpu_ctx *capped_gpu(const char *range) { return capped_gpu_by("T2S_MAX_STORAGE_RANGE", range); }

/* Partials that do not fit one binding are folded window by window (src/style/loss/hist.c): with
 * the binding range cut to 4 MiB (85 partial slots; the direct kernels' scratch capped too) the
 * histograms, losses and gradients equal the unsplit plan's to the last bit: windows of whole
 * images, a pooled histogram whose sum spans windows, and one image larger than a window. */
static void check_split_same_bits(gpu_ctx *small, uint32_t batch, uint32_t w, uint32_t h, int pooled, int with_mask,
                                  int kernels)
{
    t2s_hist_desc d = {batch, w, h, pooled, with_mask, kernels};
    size_t hw = (size_t)w * h, n = (size_t)batch * 3 * hw;
    float *img = make_images(&d, 71 + batch + pooled, -0.1f, 1.1f), *t = make_target(72), *mask = NULL;
    if (with_mask) {
        mask = malloc(batch * hw * sizeof *mask);
        tu_fill_uniform(mask, batch * hw, 0, 1, 73);
    }
    run_out a = run_gpu(&d, img, mask, t, 0.5f), b = run_gpu_on(small, &d, img, mask, t, 0.5f);
    uint32_t nh = pooled ? 1 : batch;
    if (memcmp(a.hist, b.hist, (size_t)nh * T2S_HIST_SIZE * sizeof(float)) || memcmp(a.loss, b.loss, nh * sizeof(float)) ||
        memcmp(a.dimg, b.dimg, n * sizeof(float)))
        fail_msg("split plan differs from the unsplit one (%ux%ux%u pooled %d mask %d kernels %d): loss %.9g vs %.9g", batch, w,
                 h, pooled, with_mask, kernels, a.loss[0], b.loss[0]);
    free_out(&a); free_out(&b); free(img); free(t); free(mask);
}

static void test_split_windows_same_bits(void **st)
{
    gpu_ctx *small = capped_gpu("4M");
    assert_int_equal(gpu_get_profile(small)->max_storage_range, 4u << 20);
    const gpu_profile *prof = gpu_get_profile(tu_gpu);
    int mm_ok = prof->int64 && prof->subgroup_size >= 8 && prof->subgroup_shuffle;
    for (int kernels = 1; kernels <= (mm_ok ? 2 : 1); kernels++) {
        check_split_same_bits(small, 12, 100, 80, 0, 1, kernels); /* 96 slots: windows of whole images */
        check_split_same_bits(small, 12, 100, 80, 1, 0, kernels); /* one pooled sum over two windows */
        check_split_same_bits(small, 1, 400, 300, 0, 0, kernels); /* 118 chunks of one image, two windows */
    }
    if (!mm_ok) tu_skip_note(0, "matmul kernels not run: device lacks int64 or 8-lane subgroups");
    gpu_destroy(small);
}

/* With 256 workgroups per dimension (T2S_MAX_WORKGROUP_COUNT) a pass covers at most 16384 pixels,
 * the reduction one histogram per dispatch, and the direct backward kernel's 30000 pixels of one
 * image (469 workgroups in x) spill into z: the same bits as the uncapped plan, both kernels. */
static void test_split_workgroups_same_bits(void **st)
{
    gpu_ctx *small = capped_gpu_by("T2S_MAX_WORKGROUP_COUNT", "256");
    assert_int_equal(gpu_get_profile(small)->max_workgroup_count[0], 256);
    const gpu_profile *prof = gpu_get_profile(tu_gpu);
    int mm_ok = prof->int64 && prof->subgroup_size >= 8 && prof->subgroup_shuffle;
    for (int kernels = 1; kernels <= (mm_ok ? 2 : 1); kernels++) {
        check_split_same_bits(small, 4, 100, 80, 0, 1, kernels); /* passes of two whole images */
        check_split_same_bits(small, 1, 200, 150, 1, 0, kernels); /* one image over several passes */
    }
    if (!mm_ok) tu_skip_note(0, "matmul kernels not run: device lacks int64 or 8-lane subgroups");
    gpu_destroy(small);
}

/* A binding range too small for one chunk's scratch is a runtime failure (exit 1), not bad usage. */
/* The matmul path's forward with its kernel values formed in the tile (hist_fwd_mm) against
 * stored ones (hist_kprep fwd + nn_gemm): the same histograms, losses and gradients to the last
 * bit, per image and pooled, masked, a chunk tail (37 x 29), and on a 4 MiB binding (windows and
 * sub-image passes). */
static void test_fwd_in_tile_same_bits(void **st)
{
    (void)st;
    const gpu_profile *prof = gpu_get_profile(tu_gpu);
    if (!(prof->int64 && prof->subgroup_shuffle && prof->image_texels &&
          (prof->subgroup_size == 8 || prof->subgroup_size == 16))) {
        tu_skip_note(0, "hist_fwd_mm not run: needs 8- or 16-lane subgroups with shuffles and rgba32f storage texel views");
        return;
    }
    /* the knob reaches the plan: both passes in the tiles, then neither */
    t2s_hist_desc probe = {1, 37, 29, 0, 0, 2};
    t2s_hist_plan *pl;
    assert_int_equal(t2s_hist_plan_create(tu_gpu, &probe, &pl), T2S_OK);
    assert_int_equal(t2s_hist_kv_tiles(pl), 3);
    t2s_hist_plan_destroy(pl);
    t2s_hist_kv_in_tile = 0;
    assert_int_equal(t2s_hist_plan_create(tu_gpu, &probe, &pl), T2S_OK);
    t2s_hist_kv_in_tile = 1;
    assert_int_equal(t2s_hist_kv_tiles(pl), 0);
    t2s_hist_plan_destroy(pl);
    gpu_ctx *small = capped_gpu("4M");
    static const struct { uint32_t batch, w, h; int pooled, mask, small; } cases[] = {
        {3, 37, 29, 0, 1, 0}, {3, 37, 29, 1, 0, 0}, {12, 100, 80, 0, 1, 1}, {1, 400, 300, 0, 0, 1},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        t2s_hist_desc d = {cases[c].batch, cases[c].w, cases[c].h, cases[c].pooled, cases[c].mask, 2};
        size_t hw = (size_t)d.width * d.height, n = (size_t)d.batch * 3 * hw;
        float *img = make_images(&d, 81 + (unsigned)c, -0.1f, 1.1f), *t = make_target(82), *mask = NULL;
        if (d.has_mask) {
            mask = malloc(d.batch * hw * sizeof *mask);
            tu_fill_uniform(mask, d.batch * hw, 0, 1, 83);
        }
        gpu_ctx *g = cases[c].small ? small : tu_gpu;
        t2s_hist_kv_in_tile = 1;
        run_out a = run_gpu_on(g, &d, img, mask, t, 0.5f);
        t2s_hist_kv_in_tile = 0;
        run_out b = run_gpu_on(g, &d, img, mask, t, 0.5f);
        t2s_hist_kv_in_tile = 1;
        tu_assert_no_validation_messages();
        uint32_t nh = d.pooled ? 1 : d.batch;
        if (memcmp(a.hist, b.hist, (size_t)nh * T2S_HIST_SIZE * sizeof(float)) || memcmp(a.loss, b.loss, nh * sizeof(float)) ||
            memcmp(a.dimg, b.dimg, n * sizeof(float)))
            fail_msg("kernel values in the tile differ from stored ones (%ux%ux%u pooled %d mask %d): loss %.9g vs %.9g", d.batch,
                     d.width, d.height, d.pooled, d.has_mask, a.loss[0], b.loss[0]);
        free_out(&a); free_out(&b); free(img); free(t); free(mask);
    }
    gpu_destroy(small);
}

static void test_too_small_binding_is_runtime(void **st)
{
    gpu_ctx *tiny = capped_gpu("64K");
    t2s_hist_desc d = {2, 64, 48, 0, 0, 1};
    t2s_hist_plan *p = NULL;
    assert_int_equal(t2s_hist_plan_create(tiny, &d, &p), T2S_E_RUNTIME);
    assert_null(p);
    assert_non_null(strstr(t2s_last_error(), "storage binding"));
    gpu_destroy(tiny);
}

/* `text2scene hist A B --json`: the printed L_hist equals the reference on the decoded PNGs;
 * a missing file exits 1, a missing argument 2. */
static float *planar_of(const char *path, t2s_hist_desc *d)
{
    t2s_image img;
    assert_int_equal(t2s_image_load(path, &img), T2S_OK);
    size_t hw = (size_t)img.w * img.h;
    float *x = malloc(3 * hw * sizeof *x);
    for (size_t i = 0; i < hw; i++)
        for (int c = 0; c < 3; c++) x[c * hw + i] = img.px[4 * i + c];
    *d = (t2s_hist_desc){1, img.w, img.h, 0, 0};
    t2s_image_free(&img);
    return x;
}

static void test_cli(void **st)
{
    const char *tool = tu_tool();
    if (!tool) skip();
    char dir[512], pa[600], pb[600], cmd[2048];
    tu_tmpdir(dir, sizeof dir);
    snprintf(pa, sizeof pa, "%s/a.png", dir);
    snprintf(pb, sizeof pb, "%s/b.png", dir);
    t2s_image ia, ib;
    assert_int_equal(t2s_image_alloc(&ia, 40, 30, 1), T2S_OK);
    assert_int_equal(t2s_image_alloc(&ib, 35, 35, 1), T2S_OK);
    tu_fill_uniform(ia.px, 40 * 30 * 4, 0, 1, 61);
    tu_fill_uniform(ib.px, 35 * 35 * 4, 0.2f, 0.7f, 62);
    for (int i = 0; i < 40 * 30; i++) ia.px[4 * i + 3] = 1;
    for (int i = 0; i < 35 * 35; i++) ib.px[4 * i + 3] = 1;
    assert_int_equal(t2s_image_write_png(pa, &ia, 0), T2S_OK);
    assert_int_equal(t2s_image_write_png(pb, &ib, 0), T2S_OK);
    t2s_image_free(&ia);
    t2s_image_free(&ib);
    snprintf(cmd, sizeof cmd, "T2S_VALIDATE=0 '%s' hist '%s' '%s' --json", tool, pa, pb);
    FILE *f = popen(cmd, "r");
    assert_non_null(f);
    char line[1024] = "";
    assert_non_null(fgets(line, sizeof line, f));
    assert_int_equal(pclose(f), 0);
    cJSON *j = cJSON_Parse(line);
    assert_non_null(j);
    assert_true(cJSON_IsNumber(cJSON_GetObjectItem(j, "l_hist")));
    double got = cJSON_GetNumberValue(cJSON_GetObjectItem(j, "l_hist"));
    cJSON_Delete(j);
    t2s_hist_desc da, db;
    float *xa = planar_of(pa, &da), *xb = planar_of(pb, &db), *t = malloc(T2S_HIST_SIZE * sizeof *t), *h = malloc(T2S_HIST_SIZE * sizeof *h), want;
    t2s_hist_ref(&db, xb, NULL, NULL, t, NULL, 1, NULL);
    t2s_hist_ref(&da, xa, NULL, t, h, &want, 1, NULL);
    if (fabs(got - want) > 1e-5 * want) fail_msg("hist CLI printed %.9g, reference %.9g", got, (double)want);
    free(xa); free(xb); free(t); free(h);
    snprintf(cmd, sizeof cmd, "T2S_VALIDATE=0 '%s' hist '%s' '%s/missing.png' 2>/dev/null >/dev/null", tool, pa, dir);
    int rc = system(cmd);
    assert_int_equal(WEXITSTATUS(rc), 1);
    snprintf(cmd, sizeof cmd, "T2S_VALIDATE=0 '%s' hist '%s' 2>/dev/null >/dev/null", tool, pa);
    rc = system(cmd);
    assert_int_equal(WEXITSTATUS(rc), 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ref_per_image),
        cmocka_unit_test(test_ref_pooled_masked),
        cmocka_unit_test(test_ref_per_image_masked),
        cmocka_unit_test(test_ref_generic_kernels),
        cmocka_unit_test(test_ref_matmul_kernels),
        cmocka_unit_test(test_finite_differences),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_empty_mask),
        cmocka_unit_test(test_large_image_passes),
        cmocka_unit_test(test_multi_pass_backward),
        cmocka_unit_test(test_split_windows_same_bits),
        cmocka_unit_test(test_split_workgroups_same_bits),
        cmocka_unit_test(test_fwd_in_tile_same_bits),
        cmocka_unit_test(test_too_small_binding_is_runtime),
        cmocka_unit_test(test_cli),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

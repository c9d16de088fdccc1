/* The fine lightness contrast of a surface (src/style/loss/surface_contrast.h), on images with known
 * answers: a flat surface and a smooth ramp give 0; a checkerboard of two lightnesses finer than
 * the box gives about half their difference; the outline of a flat surface against a dark
 * neighbour adds nothing (only the surface's pixels enter the local means); the quantile is the
 * sorted order's; differences of several images are pooled. Cleaning a photograph's surface mask
 * drops the blended rims of a frame in front of a flat wall (which the colour mask keeps) and
 * keeps a real pattern. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "style/loss/surface_contrast.h"

enum { W = 40, H = 30 };

static double contrast_of(const float *l, const float *m, uint32_t r, double q)
{
    t2s_contrast_acc a = { 0 };
    assert_int_equal(t2s_contrast_add(&a, l, m, W, H, r, 0.75), T2S_OK);
    double c = t2s_contrast_quantile(&a, q);
    t2s_contrast_acc_free(&a);
    return c;
}

static void fill(float *v, float x)
{
    for (int i = 0; i < W * H; i++) v[i] = x;
}

static void test_flat_and_ramp_are_plain(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    fill(m, 1), fill(l, 60);
    assert_true(contrast_of(l, m, 2, 0.75) == 0.0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) l[y * W + x] = 30.0f + 0.5f * (float)x; /* a shading gradient */
    /* a linear ramp equals its box mean inside the image; only the edge boxes are one-sided */
    assert_true(contrast_of(l, m, 2, 0.5) < 1e-4);
}

static void test_checkerboard(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    fill(m, 1);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) l[y * W + x] = ((x + y) & 1) ? 70.0f : 50.0f;
    /* a 5x5 box holds 13 of one colour and 12 of the other: the mean is 20/25 = 0.8 from the
     * centre's colour the other way, so every inner pixel differs by 20 * 12/25 = 9.6 */
    double c = contrast_of(l, m, 2, 0.5);
    assert_true(fabs(c - 9.6) < 1e-3);
    /* coarser than the box: 16-pixel squares; most pixels see only their own square */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) l[y * W + x] = ((x / 16 + y / 16) & 1) ? 70.0f : 50.0f;
    assert_true(contrast_of(l, m, 2, 0.5) == 0.0);
    assert_true(contrast_of(l, m, 2, 0.9) > 1.0); /* near the square's edges it shows */
}

static void test_outline_adds_nothing(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    /* a flat light wall on the left, a dark door on the right, the mask on the wall only */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            l[y * W + x] = x < 25 ? 80.0f : 20.0f;
            m[y * W + x] = x < 25 ? 1.0f : 0.0f;
        }
    assert_true(contrast_of(l, m, 2, 1.0) == 0.0);
    /* the same image with the mask over both: the boundary shows */
    fill(m, 1);
    assert_true(contrast_of(l, m, 2, 1.0) > 10.0);
}

static void test_quantile_and_pooling(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    fill(m, 1);
    srand(7);
    for (int i = 0; i < W * H; i++) l[i] = 50.0f + (float)(rand() % 1000) / 100.0f;
    t2s_contrast_acc a = { 0 };
    assert_int_equal(t2s_contrast_add(&a, l, m, W, H, 1, 1.0), T2S_OK);
    const uint64_t n = a.n;
    assert_true(n == (uint64_t)(W - 2) * (H - 2)); /* full boxes only at min_cover 1 */
    float *sorted = malloc(sizeof(float) * n);
    assert_non_null(sorted);
    memcpy(sorted, a.d, sizeof(float) * n);
    for (uint64_t i = 1; i < n; i++) /* insertion sort: the reference order */
        for (uint64_t j = i; j > 0 && sorted[j - 1] > sorted[j]; j--) {
            float t = sorted[j];
            sorted[j] = sorted[j - 1], sorted[j - 1] = t;
        }
    static const double qs[] = { 0.0, 0.1, 0.5, 0.75, 0.9, 1.0 };
    for (size_t k = 0; k < sizeof qs / sizeof qs[0]; k++) {
        uint64_t idx = (uint64_t)(qs[k] * (double)(n - 1));
        assert_true(t2s_contrast_quantile(&a, qs[k]) == sorted[idx]);
    }
    /* a second, flat image pooled in: the median falls to 0 (more than half the pixels are 0) */
    float flat[W * H];
    fill(flat, 40);
    assert_int_equal(t2s_contrast_add(&a, flat, m, W, H, 1, 1.0), T2S_OK);
    assert_true(a.n == 2 * n);
    assert_true(t2s_contrast_quantile(&a, 0.4) == 0.0);
    assert_true(t2s_contrast_quantile(&a, 0.9) > 0.0);
    t2s_contrast_clear(&a);
    assert_true(t2s_contrast_quantile(&a, 0.5) == 0.0); /* nothing gathered */
    t2s_contrast_acc_free(&a);
    free(sorted);
}

static void test_lstar(void **state)
{
    (void)state;
    assert_true(fabsf(t2s_srgb_lstar(1, 1, 1) - 100.0f) < 0.01f);
    assert_true(fabsf(t2s_srgb_lstar(0, 0, 0)) < 0.01f);
    assert_true(fabsf(t2s_srgb_lstar(0.5f, 0.5f, 0.5f) - 53.39f) < 0.05f); /* sRGB 128 grey */
}

/* A flat wall (L* 80) with a dark picture frame (L* 25, outside the colour mask) whose outline
 * blended into the wall when the photograph was resampled: one ring of L* 55-70 pixels of the
 * wall's hue, which the colour mask keeps. They read as pattern; cleaned, the wall is plain. */
static void test_clean_mask_drops_rims(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const int in_frame = x >= 10 && x < 22 && y >= 8 && y < 18;
            const int rim = !in_frame && x >= 9 && x < 23 && y >= 7 && y < 19;
            l[y * W + x] = in_frame ? 25.0f : rim ? 55.0f + (float)((x + y) % 4) * 5.0f : 80.0f + 0.1f * (float)(x % 3);
            m[y * W + x] = in_frame ? 0.0f : 1.0f;
        }
    const double before = contrast_of(l, m, 2, 0.9);
    uint64_t kept;
    assert_int_equal(t2s_contrast_clean_mask(l, m, W, H, &kept), T2S_OK);
    const double after = contrast_of(l, m, 2, 0.9);
    assert_true(before > 3.0);
    assert_true(after < 0.2);
    for (int y = 7; y < 19; y++) /* every rim pixel is gone, and the frame stays out */
        for (int x = 9; x < 23; x++) assert_true(m[y * W + x] == 0.0f);
    assert_true(kept == (uint64_t)(W * H - 14 * 12)); /* the frame and its rim, nothing else */
    /* a frame thinner than a pixel at this scale: a line blended all along into the wall, with
     * no pixel outside the colour mask next to it; the L* outliers (4 % of it) go */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            l[y * W + x] = y == 12 && x >= 5 && x < 35 ? 60.0f : 80.0f + 0.1f * (float)(x % 3);
            m[y * W + x] = 1.0f;
        }
    assert_true(contrast_of(l, m, 2, 0.9) > 3.0);
    assert_int_equal(t2s_contrast_clean_mask(l, m, W, H, &kept), T2S_OK);
    assert_true(kept == (uint64_t)(W * H - 30));
    assert_true(contrast_of(l, m, 2, 0.9) < 0.2);
}

/* A real pattern: mortar lines a third of the pixels, the bricks one lightness, so the median
 * deviation is 0 and the mortar lies far outside it; cleaning keeps it and its contrast. */
static void test_clean_mask_keeps_pattern(void **state)
{
    (void)state;
    float l[W * H], m[W * H];
    fill(m, 1);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) l[y * W + x] = (y % 4 == 0 || x % 8 == 0) ? 85.0f : 45.0f; /* mortar and bricks */
    const double before = contrast_of(l, m, 2, 0.75);
    uint64_t kept;
    assert_int_equal(t2s_contrast_clean_mask(l, m, W, H, &kept), T2S_OK);
    assert_true(kept == (uint64_t)W * H);
    assert_true(contrast_of(l, m, 2, 0.75) == before);
    assert_true(before > 5.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_and_ramp_are_plain),
        cmocka_unit_test(test_checkerboard),
        cmocka_unit_test(test_outline_adds_nothing),
        cmocka_unit_test(test_quantile_and_pooling),
        cmocka_unit_test(test_lstar),
        cmocka_unit_test(test_clean_mask_drops_rims),
        cmocka_unit_test(test_clean_mask_keeps_pattern),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

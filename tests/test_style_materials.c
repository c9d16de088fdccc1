/* Structure material library (src/style/materials.h): enumeration, tileability, determinism,
 * the brick family against its C reference (src/style/materials_ref.c), user folders.
 * Tolerances and criteria:
 *   - GPU vs C reference: normalised MSE <= 1e-7 (fp32; the noise is integer-hashed and every
 *     edge is a smoothstep, so only float rounding differs).
 *   - Tileable: for two variants of every family, the mean absolute difference between the
 *     first and last column (and row), D_wrap, is no larger than the largest mean difference
 *     between neighbouring columns (rows) inside the image: across a seamless wrap the last
 *     and first columns are just one more pair of neighbours. (For a periodic texture the
 *     wrap pair exceeds all 190 inner pairs with chance 1/191; the seeds are fixed.) To show
 *     the criterion has teeth, a non-periodic crop (the left 55%) must fail it for at least a
 *     third of the (texture, axis) cases: textures with fine noise cannot tell a crop apart,
 *     those with structure (boards, joints, chips, veins) do.
 *   - Deterministic: two renders are bit-identical. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/image.h"
#include "style/materials.h"
#include "testutil.h"

#define S_PROC T2S_MAT_FAMILIES

static float *render_batch(t2s_matlib *lib, uint32_t first, uint32_t n, uint32_t size)
{
    size_t count = (size_t)n * 3 * size * size;
    gpu_buf b = tu_alloc(count);
    assert_int_equal(t2s_matlib_render_batch(lib, first, n, size, b), T2S_OK);
    float *x = tu_download(b, count);
    gpu_free(tu_gpu, &b);
    tu_assert_no_validation_messages();
    return x;
}

static void test_enumeration(void **state)
{
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 7, &lib), T2S_OK);
    assert_true(T2S_MAT_FAMILIES >= 12);
    assert_int_equal(t2s_matlib_count(lib), T2S_MAT_FAMILIES * T2S_MAT_VARIANTS * T2S_MAT_TINTS);
    assert_true(t2s_matlib_count(lib) >= 300);
    /* the first S candidates are one of each family, distinct names */
    for (uint32_t f = 0; f < T2S_MAT_FAMILIES; f++) {
        t2s_mat_info in;
        assert_int_equal(t2s_matlib_info(lib, f, &in), T2S_OK);
        assert_int_equal(in.family, f);
        assert_int_equal(in.variant, 0);
        assert_int_equal(in.tint, 0);
        assert_true(in.tile_m > 0.1f && in.tile_m < 4.0f);
        for (uint32_t g = 0; g < f; g++) assert_string_not_equal(t2s_matlib_family_name(f), t2s_matlib_family_name(g));
    }
    char name[128];
    uint32_t i = (1 * T2S_MAT_VARIANTS + 2) * S_PROC + T2S_MAT_BRICK;
    assert_int_equal(t2s_matlib_name(lib, i, name, sizeof name), T2S_OK);
    assert_string_equal(name, "brick 3, warm tint");
    t2s_mat_info in;
    assert_int_equal(t2s_matlib_info(lib, t2s_matlib_count(lib), &in), T2S_E_USAGE);
    /* tints share the variant's pattern and size */
    assert_memory_equal(t2s_matlib_params(lib, T2S_MAT_BRICK) + 16, t2s_matlib_params(lib, i - 2 * S_PROC) + 16, 32 * 4);
    t2s_matlib_destroy(lib);
}

static double col_diff(const float *img, uint32_t n, uint32_t w, uint32_t a, uint32_t b, int rows)
{
    double s = 0;
    for (int c = 0; c < 3; c++)
        for (uint32_t k = 0; k < n; k++) {
            size_t ia = rows ? (size_t)a * w + k : (size_t)k * w + a, ib = rows ? (size_t)b * w + k : (size_t)k * w + b;
            s += fabs(img[c * (size_t)n * w + ia] - img[c * (size_t)n * w + ib]);
        }
    return s / (3.0 * n);
}

/* D_wrap <= max inner neighbour difference over the first `extent` columns (rows) of an n x n
 * planar image. */
static int tiles(const float *img, uint32_t n, uint32_t extent, int rows, double *wrap, double *inner)
{
    double in = 0;
    for (uint32_t x = 0; x + 1 < extent; x++) in = fmax(in, col_diff(img, n, n, x, x + 1, rows));
    *wrap = col_diff(img, n, n, 0, extent - 1, rows);
    *inner = in;
    return *wrap <= in;
}

static void test_tileable(void **state)
{
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 3, &lib), T2S_OK);
    const uint32_t n = 192;
    /* two variants of every family */
    float *img = render_batch(lib, 0, 2 * S_PROC, n);
    int crop_fails = 0;
    for (uint32_t k = 0; k < 2 * S_PROC; k++) {
        const float *t = img + (size_t)k * 3 * n * n;
        char name[128];
        t2s_matlib_name(lib, k, name, sizeof name);
        for (int rows = 0; rows < 2; rows++) {
            double w, in;
            int ok = tiles(t, n, n, rows, &w, &in);
            if (!ok) fail_msg("%s: %s wrap difference %.4f > largest inner %.4f", name, rows ? "row" : "column", w, in);
            if (!tiles(t, n, n * 55 / 100, rows, &w, &in)) crop_fails++;
        }
    }
    /* the crop test: at least a third of the 52 (texture, axis) crops are caught */
    if (crop_fails < (int)(4 * S_PROC / 3)) fail_msg("tileability criterion too weak: only %d of %u crops fail", crop_fails, 4 * S_PROC);
    free(img);
    t2s_matlib_destroy(lib);
}

static void test_deterministic(void **state)
{
    t2s_matlib *a, *b;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 11, &a), T2S_OK);
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 11, &b), T2S_OK);
    uint32_t first = 5 * S_PROC, cnt = S_PROC, n = 64;
    float *x = render_batch(a, first, cnt, n), *y = render_batch(b, first, cnt, n);
    assert_memory_equal(x, y, sizeof(float) * 3 * n * n * cnt);
    /* single renders agree with the batch */
    t2s_image img;
    float tile;
    assert_int_equal(t2s_matlib_render(a, first + 3, n, &img, &tile), T2S_OK);
    assert_int_equal(img.srgb, 0);
    for (size_t p = 0; p < (size_t)n * n; p++)
        for (int c = 0; c < 3; c++) assert_true(img.px[4 * p + c] == x[(3 * 3 + c) * (size_t)n * n + p]);
    t2s_image_free(&img);
    /* another seed gives other textures */
    t2s_matlib *c;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 12, &c), T2S_OK);
    float *z = render_batch(c, first, cnt, n);
    assert_true(memcmp(x, z, sizeof(float) * 3 * n * n * cnt) != 0);
    free(x), free(y), free(z);
    t2s_matlib_destroy(a), t2s_matlib_destroy(b), t2s_matlib_destroy(c);
}

static void test_brick_reference(void **state)
{
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 5, &lib), T2S_OK);
    const uint32_t n = 128;
    /* every brick variant untinted, and variant 0 in every tint */
    for (uint32_t k = 0; k < T2S_MAT_VARIANTS + T2S_MAT_TINTS; k++) {
        uint32_t i = k < T2S_MAT_VARIANTS ? k * S_PROC + T2S_MAT_BRICK
                                          : (k - T2S_MAT_VARIANTS) * T2S_MAT_VARIANTS * S_PROC + T2S_MAT_BRICK;
        float *got = render_batch(lib, i, 1, n), *ref = malloc(sizeof(float) * 3 * n * n);
        assert_int_equal(t2s_matlib_ref(t2s_matlib_params(lib, i), n, ref), T2S_OK);
        char what[160];
        t2s_matlib_name(lib, i, what, sizeof what);
        tu_assert_nmse(what, got, ref, (size_t)3 * n * n, TU_NMSE_TOL);
        free(got), free(ref);
    }
    assert_int_equal(t2s_matlib_ref(t2s_matlib_params(lib, T2S_MAT_MARBLE), n, NULL), T2S_E_USAGE);
    t2s_matlib_destroy(lib);
}

static void write_solid(const char *dir, const char *file, uint32_t w, uint32_t h, const float rgb[3])
{
    t2s_image img;
    char path[512];
    assert_int_equal(t2s_image_alloc(&img, w, h, 1), T2S_OK);
    for (size_t p = 0; p < (size_t)w * h; p++) {
        for (int c = 0; c < 3; c++) img.px[4 * p + c] = rgb[c];
        img.px[4 * p + 3] = 1;
    }
    t2s_path_join(path, sizeof path, dir, file);
    assert_int_equal(t2s_image_write_png(path, &img, 0), T2S_OK);
    t2s_image_free(&img);
}

static void test_user_folder(void **state)
{
    char dir[256], path[512];
    tu_tmpdir(dir, sizeof dir);
    const float red[3] = { 0.8f, 0.2f, 0.1f }, blue[3] = { 0.1f, 0.3f, 0.9f };
    write_solid(dir, "b_red.png", 48, 32, red);  /* non-square: centre-cropped */
    write_solid(dir, "a_blue_0.5m.png", 20, 20, blue);
    t2s_path_join(path, sizeof path, dir, "notes.txt");
    assert_int_equal(t2s_write_file_atomic(path, "not an image", 12), T2S_OK);
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, dir, 1, &lib), T2S_OK);
    assert_int_equal(t2s_matlib_user_count(lib), 2);
    uint32_t S = S_PROC + 2;
    assert_int_equal(t2s_matlib_count(lib), S * T2S_MAT_VARIANTS * T2S_MAT_TINTS);
    char name[160];
    t2s_mat_info in;
    /* sorted by name: a_blue first; its size comes from the "_0.5m" suffix */
    assert_int_equal(t2s_matlib_name(lib, S_PROC, name, sizeof name), T2S_OK);
    assert_string_equal(name, "a_blue_0.5m (user) 1");
    assert_int_equal(t2s_matlib_info(lib, S_PROC, &in), T2S_OK);
    assert_int_equal(in.family, T2S_MAT_FAMILY_USER);
    assert_true(fabsf(in.tile_m - 0.5f) < 1e-6f);
    assert_int_equal(t2s_matlib_info(lib, 2 * S + S_PROC + 1, &in), T2S_OK);
    assert_true(fabsf(in.tile_m - 2.0f) < 1e-6f); /* b_red: 1 m default, variant 2 doubles */
    /* untinted: the texel is the file's colour (8-bit sRGB) in linear light */
    for (uint32_t u = 0; u < 2; u++) {
        t2s_image img;
        assert_int_equal(t2s_matlib_render(lib, S_PROC + u, 32, &img, NULL), T2S_OK);
        const float *src = u == 0 ? blue : red;
        for (size_t p = 0; p < 32 * 32; p++)
            for (int c = 0; c < 3; c++) {
                float want = t2s_srgb_to_linear(roundf(src[c] * 255.0f) / 255.0f);
                if (fabsf(img.px[4 * p + c] - want) > 2e-3f) fail_msg("user %u texel %zu channel %d: %f != %f", u, p, c, img.px[4 * p + c], want);
            }
        t2s_image_free(&img);
    }
    /* a warm tint raises red against blue */
    t2s_image a, b;
    assert_int_equal(t2s_matlib_render(lib, S_PROC + 1, 16, &a, NULL), T2S_OK);
    assert_int_equal(t2s_matlib_render(lib, T2S_MAT_VARIANTS * S + S_PROC + 1, 16, &b, NULL), T2S_OK);
    assert_true(b.px[0] / b.px[2] > 1.2f * a.px[0] / a.px[2]);
    t2s_image_free(&a), t2s_image_free(&b);
    t2s_matlib_destroy(lib);
    tu_assert_no_validation_messages();
}

static void test_user_errors(void **state)
{
    char dir[256], path[512];
    t2s_matlib *lib = NULL;
    tu_tmpdir(dir, sizeof dir);
    /* empty folder */
    assert_int_equal(t2s_matlib_create(tu_gpu, dir, 1, &lib), T2S_E_INPUT);
    assert_null(lib);
    assert_non_null(strstr(t2s_last_error(), "no texture images"));
    /* a corrupt image is named */
    const float grey[3] = { 0.5f, 0.5f, 0.5f };
    write_solid(dir, "good.png", 16, 16, grey);
    t2s_path_join(path, sizeof path, dir, "broken.png");
    assert_int_equal(t2s_write_file_atomic(path, "\x89PNG\r\n\x1a\ngarbage", 16), T2S_OK);
    assert_int_equal(t2s_matlib_create(tu_gpu, dir, 1, &lib), T2S_E_INPUT);
    assert_null(lib);
    if (!strstr(t2s_last_error(), "broken.png")) fail_msg("error does not name the file: %s", t2s_last_error());
    /* missing folder */
    t2s_path_join(path, sizeof path, dir, "nope");
    assert_int_equal(t2s_matlib_create(tu_gpu, path, 1, &lib), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "nope"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_enumeration), cmocka_unit_test(test_tileable),
        cmocka_unit_test(test_deterministic), cmocka_unit_test(test_brick_reference),
        cmocka_unit_test(test_user_folder), cmocka_unit_test(test_user_errors),
    };
    return cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown);
}

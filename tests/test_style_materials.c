/* Structure material library (src/style/materials/materials.h): enumeration, tileability, determinism,
 * the brick family against its C reference (src/style/materials/materials_ref.c), user folders.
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
 *   - Deterministic: two renders are bit-identical.
 *   - PBR (the pbr variant): brick's relief against its C reference (same tolerance); every
 *     family's relief planes in range and seamless; normal maps unit length, tilted where the
 *     table gives relief; joints rougher than faces; the normal map's axes against an analytic
 *     height field.
 * Surfaces: the family table is checked against the list written out here (what a person would
 * put on a floor, a wall, a ceiling), every candidate inherits its family's surfaces, the
 * candidate sets of each class hold only suitable candidates (and all of them without a limit),
 * user images take their surfaces from the sidecar or the file name, a bad sidecar is one line
 * naming the file and the key, and the folder hash follows every file the library reads. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/image.h"
#include "style/materials/materials.h"
#include "style/services/room.h"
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

/* Matched candidates (t2s_matlib_add_matched): the base's pattern times a per-channel gain,
 * clamped as every tint is, suiting the one surface asked for, named after their base; the
 * enumerated candidates stay as they were; bad bases and surfaces are refused. */
static void test_matched(void **state)
{
    (void)state;
    enum { SIZE = 32 };
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 7, &lib), T2S_OK);
    const uint32_t n0 = t2s_matlib_count(lib), plaster = T2S_MAT_PLASTER, brick = 2 * S_PROC + T2S_MAT_BRICK;
    t2s_image before, base, m0, m1;
    assert_int_equal(t2s_matlib_render(lib, brick, SIZE, &before, NULL), T2S_OK);
    const uint32_t bases[2] = { plaster, brick }, surf[2] = { T2S_SURF_CEILING, T2S_SURF_WALL };
    const float gain[2][3] = { { 0.5f, 1.0f, 2.0f }, { 1.5f, 0.25f, 1.0f } };
    assert_int_equal(t2s_matlib_add_matched(lib, 2, bases, gain, surf), T2S_OK);
    assert_int_equal(t2s_matlib_count(lib), n0 + 2);
    t2s_mat_info in;
    assert_int_equal(t2s_matlib_info(lib, n0 + 1, &in), T2S_OK);
    assert_int_equal(in.matched, T2S_SURF_WALL);
    assert_int_equal(in.base, brick);
    assert_int_equal(in.family, T2S_MAT_BRICK);
    assert_int_equal(in.variant, 2);
    assert_int_equal(t2s_matlib_surfaces(lib, n0), T2S_SURF_CEILING); /* plaster suits walls too: only the one asked */
    assert_int_equal(t2s_matlib_surfaces(lib, n0 + 1), T2S_SURF_WALL);
    assert_int_equal(t2s_matlib_info(lib, brick, &in), T2S_OK);
    assert_int_equal(in.matched, 0);
    char name[128];
    assert_int_equal(t2s_matlib_name(lib, n0, name, sizeof name), T2S_OK);
    assert_string_equal(name, "plaster 1, matched to the ceiling");
    assert_int_equal(t2s_matlib_name(lib, n0 + 1, name, sizeof name), T2S_OK);
    assert_string_equal(name, "brick 3, matched to the walls");
    /* texels: the untinted base's times the gain, clamped to [0, 1] */
    float tile_b, tile_m;
    assert_int_equal(t2s_matlib_render(lib, plaster, SIZE, &base, &tile_b), T2S_OK);
    assert_int_equal(t2s_matlib_render(lib, n0, SIZE, &m0, &tile_m), T2S_OK);
    assert_true(tile_b == tile_m);
    double worst = 0;
    for (uint32_t p = 0; p < SIZE * SIZE; p++)
        for (int c = 0; c < 3; c++) {
            float want = fminf(1.0f, fmaxf(0.0f, base.px[4 * p + c] * gain[0][c]));
            worst = fmax(worst, fabs(m0.px[4 * p + c] - want));
        }
    assert_true(worst < 1e-5);
    /* the enumerated candidates render as before the matched ones were added */
    assert_int_equal(t2s_matlib_render(lib, brick, SIZE, &m1, NULL), T2S_OK);
    assert_memory_equal(m1.px, before.px, sizeof(float) * 4 * SIZE * SIZE);
    /* refused: a matched candidate as a base, a base that does not suit, more than one surface */
    const uint32_t bad_base[1] = { n0 }, floor_only[1] = { T2S_MAT_CARPET }, two[1] = { T2S_SURF_WALL | T2S_SURF_CEILING };
    assert_int_equal(t2s_matlib_add_matched(lib, 1, bad_base, gain, surf), T2S_E_USAGE);
    assert_int_equal(t2s_matlib_add_matched(lib, 1, floor_only, gain, surf + 1), T2S_E_USAGE);
    assert_int_equal(t2s_matlib_add_matched(lib, 1, bases, gain, two), T2S_E_USAGE);
    assert_int_equal(t2s_matlib_count(lib), n0 + 2);
    t2s_image_free(&before), t2s_image_free(&base), t2s_image_free(&m0), t2s_image_free(&m1);
    t2s_matlib_destroy(lib);
}

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* The matched candidates of a plain cream wall (stz_add_matched, as a stylize run makes them)
 * keep their family's look: every plaster and concrete variant stays free of dark specks (on the
 * demo's walls a concrete's pores and tie holes at 45 % of the wall's lightness read as dirt):
 * at most 0.1 % of its texels are below 75 % of its median luminance; and none is offered that
 * its gain could not bring to the wall's colour (a navy paint came out teal). */
static void test_matched_keep_their_look(void **state)
{
    (void)state;
    enum { SIZE = 256 };
    t2s_image target;
    assert_int_equal(t2s_image_alloc(&target, 64, 64, 1), T2S_OK);
    for (size_t p = 0; p < 64 * 64; p++)
        target.px[4 * p] = 0.93f, target.px[4 * p + 1] = 0.87f, target.px[4 * p + 2] = 0.74f, target.px[4 * p + 3] = 1;
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 0, &lib), T2S_OK);
    const uint32_t n0 = t2s_matlib_count(lib);
    assert_int_equal(stz_add_matched(tu_gpu, &target, lib), T2S_OK);
    const uint32_t n = t2s_matlib_count(lib);
    assert_true(n > n0);
    float *lum = malloc(sizeof(float) * SIZE * SIZE);
    uint32_t plain = 0;
    for (uint32_t i = n0; i < n; i++) {
        t2s_mat_info in;
        assert_int_equal(t2s_matlib_info(lib, i, &in), T2S_OK);
        t2s_image img;
        assert_int_equal(t2s_matlib_render(lib, i, in.family == T2S_MAT_PLASTER || in.family == T2S_MAT_CONCRETE ? SIZE : 32,
                                           &img, NULL), T2S_OK);
        const uint32_t np = img.w * img.h;
        double mean[3] = { 0, 0, 0 };
        for (uint32_t p = 0; p < np; p++)
            for (int c = 0; c < 3; c++) mean[c] += img.px[4 * p + c] / np;
        /* in the wall's colour: the chromaticity of the target's linear colour (a plain band's own) */
        const double want[3] = { 0.8632, 0.7305, 0.5089 }, sw = want[0] + want[1] + want[2], sm = mean[0] + mean[1] + mean[2];
        char name[160];
        t2s_matlib_name(lib, i, name, sizeof name);
        for (int c = 0; c < 3; c++)
            if (fabs(mean[c] / sm - want[c] / sw) > 0.025)
                fail_msg("%s: mean colour %.3f %.3f %.3f is not the wall's", name, mean[0], mean[1], mean[2]);
        if (img.w == SIZE) {
            plain++;
            for (uint32_t p = 0; p < np; p++)
                lum[p] = 0.2126f * img.px[4 * p] + 0.7152f * img.px[4 * p + 1] + 0.0722f * img.px[4 * p + 2];
            qsort(lum, np, sizeof *lum, cmp_float);
            const float median = lum[np / 2];
            uint32_t dark = 0;
            for (uint32_t p = 0; p < np && lum[p] < 0.75f * median; p++) dark++;
            if (dark > np / 1000) fail_msg("%s: %u of %u texels below 75 %% of the median: specks", name, dark, np);
        }
        t2s_image_free(&img);
    }
    assert_true(plain >= 18); /* 6 plasters and 6 concretes for walls, and for the ceiling */
    free(lum);
    t2s_image_free(&target);
    t2s_matlib_destroy(lib);
    tu_assert_no_validation_messages();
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

static float *render_relief(t2s_matlib *lib, uint32_t i, uint32_t size)
{
    float *r = malloc(sizeof(float) * 3 * size * size);
    assert_non_null(r);
    assert_int_equal(t2s_matlib_render_relief(lib, i, size, r), T2S_OK);
    tu_assert_no_validation_messages();
    return r;
}

/* The pbr variant: brick's relief against its C reference (every variant); every family's planes
 * in range, seamless (the tileable criterion above), with relief where its table says so; the
 * maps: joints rougher than faces where the table says so, glazed tiles glossier than brick, the
 * normal map of a family without relief (user images) flat. */
static void test_pbr_relief(void **state)
{
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 5, &lib), T2S_OK);
    const uint32_t n = 128;
    for (uint32_t v = 0; v < T2S_MAT_VARIANTS; v++) {
        uint32_t i = v * S_PROC + T2S_MAT_BRICK;
        float *got = render_relief(lib, i, n), *ref = malloc(sizeof(float) * 3 * n * n);
        assert_int_equal(t2s_matlib_relief_ref(t2s_matlib_params(lib, i), n, ref), T2S_OK);
        char what[160];
        t2s_matlib_name(lib, i, what, sizeof what);
        tu_assert_nmse(what, got, ref, (size_t)3 * n * n, TU_NMSE_TOL);
        free(got), free(ref);
    }
    assert_int_equal(t2s_matlib_relief_ref(t2s_matlib_params(lib, T2S_MAT_MARBLE), n, NULL), T2S_E_USAGE);
    /* the families at 256 texels: at 128 a fabric of 64 threads is two texels a thread, every
       texel at the same place on its thread */
    const uint32_t m = 256;
    const size_t plane = (size_t)m * m;
    for (uint32_t k = 0; k < 2 * S_PROC; k++) {
        const uint32_t fam = k % S_PROC;
        const t2s_mat_pbr p = t2s_mat_family_pbr(fam);
        char name[128];
        t2s_matlib_name(lib, k, name, sizeof name);
        float *r = render_relief(lib, k, m);
        float lo = 1, hi = 0;
        for (size_t t = 0; t < plane; t++) {
            if (!(r[t] >= 0 && r[t] <= 1 && r[plane + t] >= 0 && r[plane + t] <= 1 && fabsf(r[2 * plane + t]) <= 1))
                fail_msg("%s: relief planes out of range at texel %zu", name, t);
            lo = fminf(lo, r[t]), hi = fmaxf(hi, r[t]);
        }
        if (p.relief_mm >= 0.5f && hi - lo < 0.2f) fail_msg("%s: %.1f mm of relief but heights span only %.3f", name, p.relief_mm, hi - lo);
        for (int rows = 0; rows < 2; rows++) {
            double w, in;
            if (!tiles(r, m, m, rows, &w, &in)) fail_msg("%s relief: %s wrap difference %.4f > largest inner %.4f", name, rows ? "row" : "column", w, in);
        }
        t2s_image nrm, mr;
        assert_int_equal(t2s_matlib_render_pbr(lib, k, m, &nrm, &mr), T2S_OK);
        assert_int_equal(nrm.srgb, 1), assert_int_equal(mr.srgb, 1);
        double joint_r = 0, face_r = 0, nj = 0, nf = 0, tilt = 0;
        for (size_t t = 0; t < plane; t++) {
            const float *q = nrm.px + 4 * t;
            double x = 2 * q[0] - 1, y = 2 * q[1] - 1, z = 2 * q[2] - 1;
            assert_true(fabs(x * x + y * y + z * z - 1) < 1e-4 && z > 0);
            tilt = fmax(tilt, sqrt(x * x + y * y));
            assert_true(mr.px[4 * t + 2] == 0.0f); /* metallic */
            if (r[plane + t] > 0.9f) joint_r += mr.px[4 * t + 1], nj++;
            if (r[plane + t] < 0.1f) face_r += mr.px[4 * t + 1], nf++;
        }
        if (p.rough_joint > p.rough + 0.2f && nj > 0 && nf > 0 && !(joint_r / nj > face_r / nf + 0.1))
            fail_msg("%s: joints (roughness %.2f) not rougher than faces (%.2f)", name, joint_r / nj, face_r / nf);
        /* a joint as narrow as a few texels tilts the normal by about depth / (4 texels) */
        t2s_mat_info info;
        assert_int_equal(t2s_matlib_info(lib, k, &info), T2S_OK);
        const double want = 0.5 * fmin(0.4, p.relief_mm * 1e-3 / (4.0 * info.tile_m / m));
        if (p.relief_mm >= 0.5f && tilt < want)
            fail_msg("%s: normal map nearly flat (largest tilt %.3f < %.3f)", name, tilt, want);
        t2s_image_free(&nrm), t2s_image_free(&mr);
        free(r);
    }
    assert_true(t2s_mat_family_pbr(T2S_MAT_TILES).rough < 0.3f && t2s_mat_family_pbr(T2S_MAT_BRICK).rough > 0.7f);
    assert_true(t2s_mat_family_pbr(T2S_MAT_FAMILY_USER).relief_mm == 0.0f);
    t2s_matlib_destroy(lib);
}

/* The normal map of a periodic height field against its analytic normal: h = 0.5 + 0.5 sin(2 pi
 * (x + 2y) / size): +x along u, +y up the image (against the rows), z toward the viewer. */
static void test_normal_from_height(void **state)
{
    enum { N = 64 };
    const float texel = 0.002f, depth = 0.003f;
    float *h = malloc(sizeof(float) * N * N);
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++) h[y * N + x] = 0.5f + 0.5f * sinf(6.2831853f * (x + 2 * y) / N);
    t2s_image nrm;
    assert_int_equal(t2s_image_alloc(&nrm, N, N, 1), T2S_OK);
    t2s_mat_normal_from_height(h, N, texel, depth, &nrm);
    double worst = 0;
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++) {
            double a = 6.2831853 * (x + 2 * y) / N, g = 0.5 * cos(a) * 6.2831853 / N * depth / texel;
            double n[3] = { -g, 2 * g, 1 }, l = sqrt(n[0] * n[0] + n[1] * n[1] + 1);
            for (int c = 0; c < 3; c++) worst = fmax(worst, fabs(nrm.px[4 * (y * N + x) + c] - (0.5 + 0.5 * n[c] / l)));
        }
    /* the central difference of a sine: cos * sin(d)/d, d = 2 pi * 2 / 64: 1.3% of the slope */
    if (worst > 0.01) fail_msg("normal map off by %.4f", worst);
    t2s_image_free(&nrm);
    free(h);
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

enum { F = T2S_SURF_FLOOR, W = T2S_SURF_WALL, C = T2S_SURF_CEILING };

/* Written out again here rather than read from materials.def, so a change of the table fails. */
static const uint32_t WANT_SURFACES[T2S_MAT_FAMILIES] = {
    [T2S_MAT_PLANKS] = F | W | C, [T2S_MAT_PARQUET] = F, [T2S_MAT_TILES] = F | W,     [T2S_MAT_MARBLE] = F,
    [T2S_MAT_PLASTER] = W | C,    [T2S_MAT_STRIPES] = W, [T2S_MAT_DAMASK] = W,        [T2S_MAT_BRICK] = W,
    [T2S_MAT_CONCRETE] = F | W | C, [T2S_MAT_CARPET] = F, [T2S_MAT_FABRIC] = W,      [T2S_MAT_STONE] = F,
    [T2S_MAT_TERRAZZO] = F,
};

static void test_surface_table(void **state)
{
    for (uint32_t f = 0; f < T2S_MAT_FAMILIES; f++)
        if (t2s_mat_family_surfaces(f) != WANT_SURFACES[f])
            fail_msg("%s suits %#x, want %#x", t2s_matlib_family_name(f), t2s_mat_family_surfaces(f), WANT_SURFACES[f]);
    assert_int_equal(t2s_mat_family_surfaces(T2S_MAT_FAMILY_USER), T2S_SURF_ALL);
    assert_string_equal(t2s_mat_surface_name(T2S_SURF_WALL), "wall");
    assert_null(t2s_mat_surface_name(T2S_SURF_ALL));
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 7, &lib), T2S_OK);
    uint32_t per_class[3] = { 0 };
    for (uint32_t i = 0; i < t2s_matlib_count(lib); i++) {
        t2s_mat_info in;
        assert_int_equal(t2s_matlib_info(lib, i, &in), T2S_OK);
        assert_int_equal(t2s_matlib_surfaces(lib, i), WANT_SURFACES[in.family]);
        for (int k = 0; k < 3; k++) per_class[k] += t2s_matlib_suits(lib, i, 1u << k);
        /* a floor-and-wall group takes only what suits both */
        assert_int_equal(t2s_matlib_suits(lib, i, F | W), in.family == T2S_MAT_PLANKS || in.family == T2S_MAT_TILES ||
                                                            in.family == T2S_MAT_CONCRETE);
    }
    const uint32_t per_family = T2S_MAT_VARIANTS * T2S_MAT_TINTS;
    assert_int_equal(per_class[0], 8 * per_family); /* planks parquet tiles marble concrete carpet stone terrazzo */
    assert_int_equal(per_class[1], 8 * per_family); /* planks tiles plaster stripes damask brick concrete fabric */
    assert_int_equal(per_class[2], 3 * per_family); /* planks plaster concrete */
    assert_int_equal(t2s_matlib_surfaces(lib, t2s_matlib_count(lib)), 0);
    assert_false(t2s_matlib_suits(lib, t2s_matlib_count(lib), F));
    t2s_matlib_destroy(lib);
}

/* The rooms column, written out again here (per family: floor, wall, ceiling), so a change of
 * the table fails: what a person furnishing the room would put there. */
#define ANY T2S_ROOMS_ALL
#define BUT(m) (T2S_ROOMS_ALL & ~(uint32_t)(m))
#define R(id) T2S_ROOM_BIT(id)
static const uint32_t WANT_ROOMS[T2S_MAT_FAMILIES][3] = {
    [T2S_MAT_PLANKS] = { ANY, ANY, ANY },  [T2S_MAT_PARQUET] = { BUT(R(BATHROOM)), ANY, ANY },
    [T2S_MAT_TILES] = { ANY, R(KITCHEN) | R(BATHROOM), ANY },
    [T2S_MAT_MARBLE] = { ANY, ANY, ANY },  [T2S_MAT_PLASTER] = { ANY, ANY, ANY },
    [T2S_MAT_STRIPES] = { ANY, BUT(R(KITCHEN) | R(BATHROOM)), ANY },
    [T2S_MAT_DAMASK] = { ANY, BUT(R(KITCHEN) | R(BATHROOM)), ANY },
    [T2S_MAT_BRICK] = { ANY, ANY, ANY },   [T2S_MAT_CONCRETE] = { ANY, ANY, ANY },
    [T2S_MAT_CARPET] = { BUT(R(KITCHEN) | R(BATHROOM)), ANY, ANY },
    [T2S_MAT_FABRIC] = { ANY, BUT(R(KITCHEN) | R(BATHROOM)), ANY },
    [T2S_MAT_STONE] = { ANY, ANY, ANY },   [T2S_MAT_TERRAZZO] = { ANY, ANY, ANY },
};

static void test_room_table(void **state)
{
    for (uint32_t f = 0; f < T2S_MAT_FAMILIES; f++)
        for (int k = 0; k < 3; k++)
            if (t2s_mat_family_rooms(f, 1u << k) != WANT_ROOMS[f][k])
                fail_msg("%s on %s: rooms %#x, want %#x", t2s_matlib_family_name(f), t2s_mat_surface_name(1u << k),
                         t2s_mat_family_rooms(f, 1u << k), WANT_ROOMS[f][k]);
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 7, &lib), T2S_OK);
    const uint32_t total = t2s_matlib_count(lib);
    uint32_t *a = malloc(sizeof(uint32_t) * total);
    /* every room type has something for every surface, and each candidate set is the class set
     * less what the room rules out */
    for (int room = 0; room < T2S_N_ROOM_TYPES; room++)
        for (uint32_t surf = F; surf <= C; surf <<= 1) {
            uint32_t n = t2s_matlib_candidates_in_room(lib, surf, room, 0, 1, a), want = 0;
            for (uint32_t i = 0; i < total; i++) {
                t2s_mat_info in;
                t2s_matlib_info(lib, i, &in);
                want += t2s_matlib_suits(lib, i, surf) && (WANT_ROOMS[in.family][surf >> 1] >> room & 1);
            }
            assert_int_equal(n, want);
            assert_true(n > 0);
            for (uint32_t k = 0; k < n; k++) assert_true(t2s_matlib_suits_room(lib, a[k], surf, room));
        }
    /* a living room's walls never take tiles (the seeded subsets neither), a bathroom's do */
    for (int limit = 0; limit <= 64; limit += 64) {
        uint32_t n = t2s_matlib_candidates_in_room(lib, W, T2S_ROOM_LIVING, limit, 1, a), tiles = 0;
        for (uint32_t k = 0; k < n; k++) {
            t2s_mat_info in;
            t2s_matlib_info(lib, a[k], &in);
            tiles += in.family == T2S_MAT_TILES;
        }
        assert_int_equal(tiles, 0);
    }
    assert_true(t2s_matlib_suits_room(lib, T2S_MAT_TILES, W, T2S_ROOM_BATHROOM));
    assert_false(t2s_matlib_suits_room(lib, T2S_MAT_TILES, W, T2S_ROOM_LIVING));
    assert_true(t2s_matlib_suits_room(lib, T2S_MAT_TILES, F, T2S_ROOM_LIVING));
    assert_false(t2s_matlib_suits_room(lib, T2S_MAT_CARPET, F, T2S_ROOM_KITCHEN));
    /* a floor-and-wall group in a living room: tiles suit both surfaces but not its walls */
    assert_false(t2s_matlib_suits_room(lib, T2S_MAT_TILES, F | W, T2S_ROOM_LIVING));
    /* an unknown room type: the class rules alone, the same draw as before */
    uint32_t *b = malloc(sizeof(uint32_t) * total);
    uint32_t na = t2s_matlib_candidates_in_room(lib, W, T2S_ROOM_UNKNOWN, 64, 1, a), nb = t2s_matlib_candidates(lib, W, 64, 1, b);
    assert_int_equal(na, nb);
    assert_memory_equal(a, b, na * sizeof(uint32_t));
    assert_int_equal(t2s_matlib_rooms(lib, total, W), 0);
    free(a), free(b);
    t2s_matlib_destroy(lib);
}
#undef ANY
#undef BUT
#undef R

/* Every entry of a candidate set suits `surfaces`, and no index repeats. */
static void check_candidates(const t2s_matlib *lib, const uint32_t *cand, uint32_t n, uint32_t surfaces)
{
    uint8_t *seen = calloc(t2s_matlib_count(lib), 1);
    for (uint32_t k = 0; k < n; k++) {
        char name[160];
        t2s_matlib_name(lib, cand[k], name, sizeof name);
        if (surfaces && !t2s_matlib_suits(lib, cand[k], surfaces)) fail_msg("candidate %s does not suit %#x", name, surfaces);
        if (seen[cand[k]]++) fail_msg("candidate %s drawn twice", name);
    }
    free(seen);
}

static void test_candidates_by_surface(void **state)
{
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, NULL, 3, &lib), T2S_OK);
    const uint32_t total = t2s_matlib_count(lib);
    uint32_t *a = malloc(sizeof(uint32_t) * total), *b = malloc(sizeof(uint32_t) * total);
    for (uint32_t surf = F; surf <= C; surf <<= 1) {
        /* no limit: every suitable index, in order */
        uint32_t n = t2s_matlib_candidates(lib, surf, 0, 1, a), want = 0;
        for (uint32_t i = 0; i < total; i++) want += t2s_matlib_suits(lib, i, surf);
        assert_int_equal(n, want);
        check_candidates(lib, a, n, surf);
        for (uint32_t k = 1; k < n; k++) assert_true(a[k] > a[k - 1]);
        /* the fast preset's 64: a seeded subset of them, the same for the same seed */
        assert_int_equal(t2s_matlib_candidates(lib, surf, 64, 1, a), 64);
        check_candidates(lib, a, 64, surf);
        assert_int_equal(t2s_matlib_candidates(lib, surf, 64, 1, b), 64);
        assert_memory_equal(a, b, 64 * sizeof(uint32_t));
        assert_int_equal(t2s_matlib_candidates(lib, surf, 64, 2, b), 64);
        assert_true(memcmp(a, b, 64 * sizeof(uint32_t)) != 0);
        /* a limit above the suitable count gives them all */
        assert_int_equal(t2s_matlib_candidates(lib, surf, (int)want + 5, 1, a), want);
    }
    /* the floor and wall subsets are their own draws, not one subset filtered */
    uint32_t nf = t2s_matlib_candidates(lib, F, 64, 1, a), nw = t2s_matlib_candidates(lib, W, 64, 1, b), both = 0;
    for (uint32_t i = 0; i < nf; i++)
        for (uint32_t j = 0; j < nw; j++) both += a[i] == b[j];
    assert_true(both < 32);
    /* unrestricted (structure.any_surface): the whole library, every family present */
    assert_int_equal(t2s_matlib_candidates(lib, 0, 0, 1, a), total);
    uint32_t n = t2s_matlib_candidates(lib, 0, 200, 1, a), fam_seen = 0;
    check_candidates(lib, a, n, 0);
    for (uint32_t k = 0; k < n; k++) {
        t2s_mat_info in;
        t2s_matlib_info(lib, a[k], &in);
        fam_seen |= 1u << in.family;
    }
    assert_int_equal(fam_seen, (1u << T2S_MAT_FAMILIES) - 1);
    free(a), free(b);
    t2s_matlib_destroy(lib);
}

/* The surfaces of user image `stem` in lib. */
static uint32_t user_surfaces(const t2s_matlib *lib, const char *stem)
{
    for (uint32_t u = 0; u < t2s_matlib_user_count(lib); u++) {
        char name[200], want[200];
        t2s_matlib_name(lib, T2S_MAT_FAMILIES + u, name, sizeof name);
        snprintf(want, sizeof want, "%s (user) 1", stem);
        if (!strcmp(name, want)) return t2s_matlib_surfaces(lib, T2S_MAT_FAMILIES + u);
    }
    fail_msg("no user image '%s'", stem);
    return 0;
}

static void test_user_surfaces(void **state)
{
    char dir[256], path[512];
    tu_tmpdir(dir, sizeof dir);
    const float grey[3] = { 0.5f, 0.5f, 0.5f };
    static const char *files[] = { "floor_oak_1.5m.png", "wall-ceiling_lime.png", "Walls.big.png", "wallpaper_roses.png",
                                   "plain.png", "floor_tile.png" };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) write_solid(dir, files[i], 8, 8, grey);
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, "{\"plain.png\": {\"surfaces\": [\"ceiling\"]},\n"
                        " \"floor_tile.png\": {\"surfaces\": [\"Wall\", \"floor\"], \"rooms\": [\"kitchen\", \"WC\"]},\n"
                        " \"floor_oak_1.5m.png\": {\"rooms\": [\"living room\", \"bedroom\"]}}\n");
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, dir, 1, &lib), T2S_OK);
    assert_int_equal(t2s_matlib_user_count(lib), 6);
    assert_int_equal(user_surfaces(lib, "floor_oak_1.5m"), F);      /* name token; the size still read */
    assert_int_equal(user_surfaces(lib, "wall-ceiling_lime"), W | C);
    assert_int_equal(user_surfaces(lib, "Walls.big"), W);           /* plural, any case, '.' splits */
    assert_int_equal(user_surfaces(lib, "wallpaper_roses"), T2S_SURF_ALL); /* "wallpaper" is no token */
    assert_int_equal(user_surfaces(lib, "plain"), C);               /* the sidecar */
    assert_int_equal(user_surfaces(lib, "floor_tile"), F | W);      /* the sidecar wins over the name */
    /* "rooms": those room types on every surface of the image (its variants and tints too); none given: every room */
    for (uint32_t i = 0; i < t2s_matlib_count(lib); i++) {
        t2s_mat_info in2;
        t2s_matlib_info(lib, i, &in2);
        if (in2.source < T2S_MAT_FAMILIES) continue;
        char name[200];
        t2s_matlib_name(lib, in2.source, name, sizeof name);
        uint32_t want = !strncmp(name, "floor_tile ", 11) ? T2S_ROOM_BIT(KITCHEN) | T2S_ROOM_BIT(BATHROOM)
                        : !strncmp(name, "floor_oak_1.5m ", 15) ? T2S_ROOM_BIT(LIVING) | T2S_ROOM_BIT(BEDROOM)
                                                                : T2S_ROOMS_ALL;
        assert_int_equal(t2s_matlib_rooms(lib, i, F), want);
        assert_int_equal(t2s_matlib_rooms(lib, i, W), want);
    }
    t2s_mat_info in;
    for (uint32_t i = 0; i < t2s_matlib_count(lib); i++) {
        assert_int_equal(t2s_matlib_info(lib, i, &in), T2S_OK);
        if (in.source == T2S_MAT_FAMILIES + 1 && in.variant == 0) assert_true(fabsf(in.tile_m - 1.5f) < 1e-6f);
        /* every variant and tint of an image keeps its surfaces */
        if (in.source >= T2S_MAT_FAMILIES)
            assert_int_equal(t2s_matlib_surfaces(lib, i), t2s_matlib_surfaces(lib, in.source));
    }
    /* the ceiling set takes the ceiling images and no floor-only one */
    uint32_t *cand = malloc(sizeof(uint32_t) * t2s_matlib_count(lib)), users = 0;
    uint32_t n = t2s_matlib_candidates(lib, C, 0, 1, cand);
    check_candidates(lib, cand, n, C);
    for (uint32_t k = 0; k < n; k++) users += cand[k] % (T2S_MAT_FAMILIES + 6) >= T2S_MAT_FAMILIES;
    assert_int_equal(users, 3 * T2S_MAT_VARIANTS * T2S_MAT_TINTS); /* lime, wallpaper_roses, plain */
    free(cand);
    t2s_matlib_destroy(lib);
    tu_assert_no_validation_messages();
}

/* A sidecar that must fail: T2S_E_INPUT, one line, naming the sidecar and containing `want`. */
static void expect_sidecar_error(const char *dir, const char *json, const char *want)
{
    char path[512];
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, json);
    t2s_matlib *lib = NULL;
    t2s_clear_error();
    if (t2s_matlib_create(tu_gpu, dir, 1, &lib) != T2S_E_INPUT) fail_msg("accepted: %s", json);
    assert_null(lib);
    const char *e = t2s_last_error();
    if (strncmp(e, path, strlen(path)) || !strstr(e, want) || strchr(e, '\n'))
        fail_msg("sidecar %s: message '%s' should start with the file, be one line and contain '%s'", json, e, want);
}

static void test_sidecar_errors(void **state)
{
    char dir[256];
    tu_tmpdir(dir, sizeof dir);
    const float grey[3] = { 0.5f, 0.5f, 0.5f };
    write_solid(dir, "a.png", 8, 8, grey);
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": [\"floor\"]},,}", "invalid JSON near line 1");
    expect_sidecar_error(dir, "[\"a.png\"]", "must be a JSON object keyed by texture file name");
    expect_sidecar_error(dir, "{\"b.png\": {\"surfaces\": [\"floor\"]}}", "\"b.png\": no such texture image in the folder");
    expect_sidecar_error(dir, "{\"a.png\": [\"floor\"]}", "\"a.png\": must be an object");
    expect_sidecar_error(dir, "{\"a.png\": {\"surface\": [\"floor\"]}}", "\"a.png\": unknown key \"surface\"");
    expect_sidecar_error(dir, "{\"a.png\": {}}", "\"a.png\": missing \"surfaces\" (or \"rooms\", or a map");
    expect_sidecar_error(dir, "{\"a.png\": {\"rooms\": []}}", "\"a.png\": \"rooms\" must be a non-empty array of room types");
    expect_sidecar_error(dir, "{\"a.png\": {\"rooms\": [\"kitchen\", \"garage\"]}}",
                         "\"a.png\": rooms[1]: must be one of \"bedroom\", \"living room\"");
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": []}}", "\"a.png\": \"surfaces\" must be a non-empty array");
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": \"floor\"}}", "\"a.png\": \"surfaces\" must be a non-empty array");
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": [\"wall\", \"roof\"]}}",
                         "\"a.png\": surfaces[1]: must be \"floor\", \"wall\" or \"ceiling\", not \"roof\"");
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": [3]}}", "\"a.png\": surfaces[0]: must be");
    expect_sidecar_error(dir, "{\"a.png\": {\"surfaces\": [\"wall\"]}, \"a.png\": {\"surfaces\": [\"floor\"]}}",
                         "\"a.png\": given twice");
    /* and a good one loads */
    char path[512];
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, "{\"a.png\": {\"surfaces\": [\"wall\"]}}");
    t2s_matlib *lib;
    assert_int_equal(t2s_matlib_create(tu_gpu, dir, 1, &lib), T2S_OK);
    assert_int_equal(t2s_matlib_surfaces(lib, T2S_MAT_FAMILIES), W);
    t2s_matlib_destroy(lib);
}

static uint64_t folder_hash(const char *dir)
{
    uint64_t h = 5;
    assert_int_equal(t2s_mat_user_hash(dir, &h), T2S_OK);
    return h;
}

static void test_user_hash(void **state)
{
    char dir[256], path[512];
    tu_tmpdir(dir, sizeof dir);
    const float grey[3] = { 0.5f, 0.5f, 0.5f }, red[3] = { 0.8f, 0.1f, 0.1f };
    write_solid(dir, "a.png", 8, 8, grey);
    uint64_t h0 = folder_hash(dir);
    assert_true(h0 != 5);
    assert_true(folder_hash(dir) == h0);
    t2s_path_join(path, sizeof path, dir, "notes.txt"); /* the library ignores it: so does the hash */
    tu_write_text(path, "hello");
    assert_true(folder_hash(dir) == h0);
    write_solid(dir, "b.png", 8, 8, grey); /* a new texture */
    uint64_t h1 = folder_hash(dir);
    assert_true(h1 != h0);
    write_solid(dir, "b.png", 8, 8, red); /* the same name, other pixels */
    uint64_t h2 = folder_hash(dir);
    assert_true(h2 != h1);
    char to[512];
    t2s_path_join(path, sizeof path, dir, "b.png");
    t2s_path_join(to, sizeof to, dir, "c.png"); /* renamed: other indices, other names */
    assert_int_equal(rename(path, to), 0);
    uint64_t h3 = folder_hash(dir);
    assert_true(h3 != h2);
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, "{\"a.png\": {\"surfaces\": [\"wall\"]}}");
    uint64_t h4 = folder_hash(dir);
    assert_true(h4 != h3);
    tu_write_text(path, "{\"a.png\": {\"surfaces\": [\"floor\"]}}");
    assert_true(folder_hash(dir) != h4);
    uint64_t h = 5;
    t2s_path_join(path, sizeof path, dir, "nope");
    assert_int_equal(t2s_mat_user_hash(path, &h), T2S_E_INPUT);
    assert_true(h == 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_enumeration), cmocka_unit_test(test_tileable),
        cmocka_unit_test(test_deterministic), cmocka_unit_test(test_brick_reference),
        cmocka_unit_test(test_user_folder), cmocka_unit_test(test_user_errors),
        cmocka_unit_test(test_surface_table), cmocka_unit_test(test_room_table),
        cmocka_unit_test(test_candidates_by_surface),
        cmocka_unit_test(test_user_surfaces), cmocka_unit_test(test_sidecar_errors),
        cmocka_unit_test(test_user_hash), cmocka_unit_test(test_matched), cmocka_unit_test(test_matched_keep_their_look),
        cmocka_unit_test(test_pbr_relief), cmocka_unit_test(test_normal_from_height),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

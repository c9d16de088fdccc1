/* Images: PNG 8/16-bit, grey/alpha/palette (hand-encoded here with zlib so expected values are
 * exact), the shared palette PNGs and JPEGs, a hand-written TIFF, exact sRGB transfer, PNG
 * writing, bicubic resize and CLIP preprocessing, and undecodable input. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "core/fs.h"
#include "io/image.h"

static char g_dir[512];
static int setup(void **state) { tu_tmpdir(g_dir, sizeof g_dir); return 0; }
static int teardown(void **state)
{
    tu_rmtree(g_dir);
    return 0;
}

static void be32(uint8_t *p, uint32_t v) { p[0] = v >> 24; p[1] = v >> 16; p[2] = v >> 8; p[3] = v; }

static void chunk(FILE *f, const char *type, const uint8_t *data, uint32_t n)
{
    uint8_t h[8];
    be32(h, n);
    memcpy(h + 4, type, 4);
    fwrite(h, 1, 8, f);
    if (n) fwrite(data, 1, n, f);
    uLong crc = crc32(0, (const Bytef *)type, 4);
    crc = crc32(crc, data, n);
    be32(h, (uint32_t)crc);
    fwrite(h, 1, 4, f);
}

/* PNG with filter 0 rows; raw = h rows of row_bytes. */
static const char *write_png(const char *name, uint32_t w, uint32_t h, int depth, int ctype, const uint8_t *raw,
                             size_t row_bytes, const uint8_t *plte, int nplte, const uint8_t *trns, int ntrns)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite("\x89PNG\r\n\x1a\n", 1, 8, f);
    uint8_t ihdr[13];
    be32(ihdr, w); be32(ihdr + 4, h);
    ihdr[8] = (uint8_t)depth; ihdr[9] = (uint8_t)ctype; ihdr[10] = ihdr[11] = ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    if (plte) chunk(f, "PLTE", plte, (uint32_t)(3 * nplte));
    if (trns) chunk(f, "tRNS", trns, (uint32_t)ntrns);
    size_t n = h * (row_bytes + 1);
    uint8_t *filt = malloc(n);
    for (uint32_t y = 0; y < h; y++) { filt[y * (row_bytes + 1)] = 0; memcpy(filt + y * (row_bytes + 1) + 1, raw + y * row_bytes, row_bytes); }
    uLongf zn = compressBound(n);
    uint8_t *z = malloc(zn);
    assert_int_equal(compress(z, &zn, filt, n), Z_OK);
    chunk(f, "IDAT", z, (uint32_t)zn);
    chunk(f, "IEND", NULL, 0);
    fclose(f);
    free(filt);
    free(z);
    return path;
}

static void near(double got, double want, double tol, const char *what)
{
    if (!(fabs(got - want) <= tol)) fail_msg("%s: got %.9g want %.9g", what, got, want);
}

static void test_png_16bit_and_palette(void **state)
{
    /* 16-bit RGB 2x1 */
    const uint16_t v[6] = {0, 1000, 65535, 32768, 12345, 7};
    uint8_t raw[12];
    for (int i = 0; i < 6; i++) { raw[2 * i] = v[i] >> 8; raw[2 * i + 1] = v[i] & 255; }
    t2s_image im;
    if (t2s_image_load(write_png("rgb16.png", 2, 1, 16, 2, raw, 12, NULL, 0, NULL, 0), &im)) fail_msg("%s", t2s_last_error());
    assert_int_equal(im.w, 2); assert_int_equal(im.h, 1); assert_int_equal(im.srgb, 1);
    for (int p = 0; p < 2; p++) {
        for (int c = 0; c < 3; c++) near(im.px[4 * p + c], v[3 * p + c] / 65535.0, 1e-7, "16-bit value");
        near(im.px[4 * p + 3], 1, 0, "opaque");
    }
    t2s_image_free(&im);
    /* 16-bit grey + alpha 1x2 */
    const uint16_t ga[4] = {40000, 65535, 100, 0};
    uint8_t raw2[8];
    for (int i = 0; i < 4; i++) { raw2[2 * i] = ga[i] >> 8; raw2[2 * i + 1] = ga[i] & 255; }
    if (t2s_image_load(write_png("ga16.png", 1, 2, 16, 4, raw2, 4, NULL, 0, NULL, 0), &im)) fail_msg("%s", t2s_last_error());
    near(im.px[0], 40000 / 65535.0, 1e-7, "grey"); near(im.px[1], im.px[0], 0, "grey replicated");
    near(im.px[2], im.px[0], 0, "grey replicated");
    near(im.px[3], 1, 1e-7, "alpha"); near(im.px[4], 100 / 65535.0, 1e-7, "grey2"); near(im.px[7], 0, 0, "alpha2");
    t2s_image_free(&im);
    /* palette 3x1 with transparency on entry 1 */
    const uint8_t plte[9] = {255, 0, 0, 0, 128, 255, 10, 20, 30}, trns[2] = {255, 64}, idx[3] = {2, 0, 1};
    if (t2s_image_load(write_png("pal.png", 3, 1, 8, 3, idx, 3, plte, 3, trns, 2), &im)) fail_msg("%s", t2s_last_error());
    near(im.px[0], 10 / 255.0, 1e-7, "pal r"); near(im.px[2], 30 / 255.0, 1e-7, "pal b"); near(im.px[3], 1, 0, "pal a");
    near(im.px[4], 1, 1e-7, "pal r0"); near(im.px[9], 128 / 255.0, 1e-7, "pal g1"); near(im.px[11], 64 / 255.0, 1e-7, "pal a1");
    t2s_image_free(&im);
}

static void test_shared_textures(void **state)
{
    const char *grey[] = {"aluminium", "brick", "cobblestone", "concrete", "fabric", "granite", "marble", "metal",
                          "slate", "wood", "woodplanks"};
    int n = 0;
    for (int i = 0; i < 11; i++) {
        char rel[128], buf[1024];
        snprintf(rel, sizeof rel, "textures/grayscale/%s.png", grey[i]);
        const char *p = tu_shared_data(rel, buf, sizeof buf);
        if (!p) continue;
        t2s_image im;
        if (t2s_image_load(p, &im)) fail_msg("%s", t2s_last_error());
        assert_true(im.w >= 512 && im.h >= 512);
        assert_int_equal(im.srgb, 1);
        double mean = 0, dev = 0;
        for (size_t k = 0; k < (size_t)im.w * im.h; k++) {
            const float *q = im.px + 4 * k;
            assert_true(q[0] >= 0 && q[0] <= 1 && q[3] == 1);
            /* grey maps, palette or not: R = G = B */
            dev = fmax(dev, fmax(fabsf(q[0] - q[1]), fabsf(q[0] - q[2])));
            mean += q[0];
        }
        mean /= (double)im.w * im.h;
        /* grey maps (palette or RGB): R = G = B up to a few codes of the RGB ones' encoding */
        if (dev > 8.0 / 255) fail_msg("%s: not grey (channels differ by %g)", p, dev);
        assert_true(mean > 0.02 && mean < 0.98); /* a real texture, not blank */
        t2s_image_free(&im);
        n++;
    }
    char buf[1024];
    const char *j = tu_shared_data("textures/albedo/rock_albedo.jpg", buf, sizeof buf);
    if (j) {
        t2s_image im;
        if (t2s_image_load(j, &im)) fail_msg("%s", t2s_last_error());
        assert_true(im.w > 0 && im.srgb == 1 && im.px[3] == 1);
        t2s_image_free(&im);
        n++;
    }
    const char *e = tu_shared_data("images/lebombo/lebombo.png", buf, sizeof buf);
    if (e) {
        t2s_image im, c;
        if (t2s_image_load(e, &im)) fail_msg("%s", t2s_last_error());
        assert_int_equal(im.w, 2 * im.h); /* equirectangular */
        assert_int_equal(t2s_image_clip_preprocess(&im, 224, &c), T2S_OK);
        assert_int_equal(c.w, 224); assert_int_equal(c.h, 224); assert_int_equal(c.srgb, 1);
        t2s_image_free(&c);
        t2s_image_free(&im);
        n++;
    }
    if (!n) skip();
}

static void test_tiff(void **state)
{
    /* baseline little-endian TIFF, 2x1 RGB 8-bit, uncompressed, one strip */
    uint8_t t[256] = {0};
    memcpy(t, "II*\0", 4);
    uint32_t ifd = 8; memcpy(t + 4, &ifd, 4);
    struct { uint16_t tag, type; uint32_t count, value; } e[9] = {
        {256, 3, 1, 2}, {257, 3, 1, 1}, {258, 3, 3, 200}, {259, 3, 1, 1}, {262, 3, 1, 2},
        {273, 4, 1, 210}, {277, 3, 1, 3}, {278, 3, 1, 1}, {279, 4, 1, 6}};
    uint16_t ne = 9; memcpy(t + 8, &ne, 2);
    for (int i = 0; i < 9; i++) {
        uint8_t *p = t + 10 + 12 * i;
        memcpy(p, &e[i].tag, 2); memcpy(p + 2, &e[i].type, 2); memcpy(p + 4, &e[i].count, 4);
        if (e[i].type == 3 && e[i].count == 1) { uint16_t s = (uint16_t)e[i].value; memcpy(p + 8, &s, 2); }
        else memcpy(p + 8, &e[i].value, 4);
    }
    uint16_t bps[3] = {8, 8, 8}; memcpy(t + 200, bps, 6);
    const uint8_t px[6] = {255, 128, 0, 1, 2, 3}; memcpy(t + 210, px, 6);
    char path[1024];
    snprintf(path, sizeof path, "%s/x.tif", g_dir);
    assert_int_equal(t2s_write_file_atomic(path, t, 216), T2S_OK);
    t2s_image im;
#ifdef T2S_IMAGE_IO_MINIMAL
    /* the bundle's image I/O reads PNG and JPEG only, and says so by the file's format */
    assert_int_equal(t2s_image_load(path, &im), T2S_E_INPUT);
    if (!strstr(t2s_last_error(), "x.tif: TIFF images are not read by this build"))
        fail_msg("refusal does not name the format: %s", t2s_last_error());
    return;
#endif
    if (t2s_image_load(path, &im)) fail_msg("%s", t2s_last_error());
    assert_int_equal(im.w, 2);
    for (int i = 0; i < 3; i++) { near(im.px[i], px[i] / 255.0, 1e-7, "tiff p0"); near(im.px[4 + i], px[3 + i] / 255.0, 1e-7, "tiff p1"); }
    t2s_image_free(&im);
}

static void test_srgb(void **state)
{
    /* exact IEC 61966-2-1 values */
    near(t2s_srgb_to_linear(0.5f), 0.214041140, 1e-7, "0.5");
    near(t2s_srgb_to_linear(0.04045f), 0.04045 / 12.92, 1e-9, "toe");
    near(t2s_linear_to_srgb(0.0031308f), 0.0031308 * 12.92, 1e-7, "toe inverse");
    near(t2s_linear_to_srgb(0.18f), 0.461356129, 1e-7, "mid grey");
    near(t2s_srgb_to_linear(1), 1, 0, "one"); near(t2s_srgb_to_linear(0), 0, 0, "zero");
    near(t2s_srgb_to_linear(2), 1, 0, "clamp");
    double worst = 0;
    for (int i = 0; i <= 10000; i++) {
        float x = i / 10000.0f;
        worst = fmax(worst, fabs(t2s_linear_to_srgb(t2s_srgb_to_linear(x)) - x));
    }
    if (worst > 2e-6) fail_msg("sRGB round trip error %g > 2e-6", worst);
    /* write a linear image as PNG: encoded on the way out, exact to 8-bit rounding */
    t2s_image im, back;
    assert_int_equal(t2s_image_alloc(&im, 16, 1, 0), T2S_OK);
    for (int i = 0; i < 16; i++) { im.px[4 * i] = im.px[4 * i + 1] = im.px[4 * i + 2] = i / 15.0f; im.px[4 * i + 3] = 1 - i / 30.0f; }
    char path[1024];
    snprintf(path, sizeof path, "%s/lin.png", g_dir);
    assert_int_equal(t2s_image_write_png(path, &im, 1), T2S_OK);
    if (t2s_image_load(path, &back)) fail_msg("%s", t2s_last_error());
    assert_int_equal(back.srgb, 1);
    for (int i = 0; i < 16; i++) {
        near(back.px[4 * i], roundf(t2s_linear_to_srgb(i / 15.0f) * 255) / 255.0, 1e-7, "encoded");
        near(back.px[4 * i + 3], roundf((1 - i / 30.0f) * 255) / 255.0, 1e-7, "alpha");
    }
    t2s_image_to_linear(&back);
    for (int i = 0; i < 16; i++) near(back.px[4 * i], i / 15.0, 0.004, "round trip linear");
    t2s_image_free(&back);
    t2s_image_free(&im);
}

static void test_resize(void **state)
{
    t2s_image a, b;
    /* a constant image stays constant (weights normalised, edges included) */
    assert_int_equal(t2s_image_alloc(&a, 37, 23, 1), T2S_OK);
    for (size_t i = 0; i < 4 * 37 * 23; i++) a.px[i] = 0.3f;
    assert_int_equal(t2s_image_resize(&a, 224, 101, &b), T2S_OK);
    for (size_t i = 0; i < 4 * 224 * 101; i++) near(b.px[i], 0.3, 1e-6, "constant");
    t2s_image_free(&b);
    /* a horizontal ramp stays a ramp in the interior when upscaling (cubic reproduces linears) */
    for (uint32_t y = 0; y < 23; y++)
        for (uint32_t x = 0; x < 37; x++) a.px[4 * (y * 37 + x)] = (float)x;
    assert_int_equal(t2s_image_resize(&a, 74, 23, &b), T2S_OK);
    for (uint32_t x = 6; x < 68; x++) near(b.px[4 * (5 * 74 + x)], (x + 0.5) / 2 - 0.5, 1e-4, "ramp");
    t2s_image_free(&b);
    /* shrinking a one-pixel checkerboard 4x antialiases to grey (the kernel widens) */
    t2s_image_free(&a);
    assert_int_equal(t2s_image_alloc(&a, 64, 64, 1), T2S_OK);
    for (uint32_t y = 0; y < 64; y++)
        for (uint32_t x = 0; x < 64; x++) a.px[4 * (y * 64 + x)] = (float)((x + y) & 1);
    assert_int_equal(t2s_image_resize(&a, 16, 16, &b), T2S_OK);
    for (uint32_t y = 2; y < 14; y++)
        for (uint32_t x = 2; x < 14; x++) near(b.px[4 * (y * 16 + x)], 0.5, 0.02, "antialiased");
    t2s_image_free(&b);
    /* CLIP preprocessing: 300x200 -> short side 224 (336x224), centre crop */
    t2s_image_free(&a);
    assert_int_equal(t2s_image_alloc(&a, 300, 200, 1), T2S_OK);
    for (uint32_t y = 0; y < 200; y++)
        for (uint32_t x = 0; x < 300; x++) { a.px[4 * (y * 300 + x)] = x / 299.0f; a.px[4 * (y * 300 + x) + 3] = 1; }
    t2s_image full, c;
    assert_int_equal(t2s_image_resize(&a, 336, 224, &full), T2S_OK);
    assert_int_equal(t2s_image_clip_preprocess(&a, 224, &c), T2S_OK);
    assert_int_equal(c.w, 224); assert_int_equal(c.h, 224);
    for (uint32_t y = 0; y < 224; y += 37)
        for (uint32_t x = 0; x < 224; x += 13) near(c.px[4 * (y * 224 + x)], full.px[4 * (y * 336 + x + 56)], 0, "crop");
    t2s_image_free(&c);
    /* linear input is encoded to sRGB first */
    a.srgb = 0;
    assert_int_equal(t2s_image_clip_preprocess(&a, 224, &c), T2S_OK);
    assert_int_equal(c.srgb, 1);
    assert_true(c.px[4 * (112 * 224 + 112)] > full.px[4 * (112 * 336 + 168)] + 0.1);
    t2s_image_free(&c);
    t2s_image_free(&full);
    t2s_image_free(&a);
}

static void expect_bad(const char *path, const char *needle)
{
    t2s_image im;
    assert_int_equal(t2s_image_load(path, &im), T2S_E_INPUT);
    const char *e = t2s_last_error();
    if (!strstr(e, path) || !strstr(e, needle) || strchr(e, '\n')) fail_msg("bad error line: %s", e);
    assert_null(im.px);
}

static void test_bad_images(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/missing.png", g_dir);
    expect_bad(path, "cannot open");
    snprintf(path, sizeof path, "%s/garbage.png", g_dir);
    assert_int_equal(t2s_write_file_atomic(path, "this is not an image at all", 27), T2S_OK);
    expect_bad(path, "decode");
    /* a PNG cut short inside its pixel data */
    uint8_t raw[64 * 64 * 3];
    for (size_t i = 0; i < sizeof raw; i++) raw[i] = (uint8_t)(i * 7919u >> 3);
    const char *p = write_png("cut.png", 64, 64, 8, 2, raw, 64 * 3, NULL, 0, NULL, 0);
    char *data; size_t size;
    assert_int_equal(t2s_read_file(p, &data, &size), T2S_OK);
    snprintf(path, sizeof path, "%s/truncated.png", g_dir);
    assert_int_equal(t2s_write_file_atomic(path, data, size / 2), T2S_OK);
    free(data);
#ifdef T2S_IMAGE_IO_MINIMAL
    expect_bad(path, "PNG chunk 'IDAT' claims"); /* files too go through the chunk check here */
#else
    expect_bad(path, "decode");
#endif
    t2s_image im;
    assert_int_equal(t2s_image_load_memory("\x89PNG\r\n\x1a\nxxxx", 12, "embedded thing", &im), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "embedded thing"));
}

/* A chunk claiming 2 GB in a 60-byte PNG is refused by name before libpng allocates it (the fuzz
 * regressions png_chunk_claims_2gb.*): from memory in every build; from a file in the minimal
 * image I/O, which decodes files from memory too (OpenImageIO reads files itself). */
static void test_png_chunk_claims_too_much(void **state)
{
    uint8_t png[64] = "\x89PNG\r\n\x1a\n";
    size_t n = 8;
    be32(png + n, 13), memcpy(png + n + 4, "IHDR", 4);
    be32(png + n + 8, 2), be32(png + n + 12, 2);
    png[n + 16] = 8, png[n + 17] = 2; /* 8-bit RGB */
    n += 8 + 13 + 4;
    be32(png + n, 0x7ffffff0u), memcpy(png + n + 4, "tEXt", 4), memcpy(png + n + 8, "Comment", 8);
    n += 8 + 8 + 4;
    t2s_image im;
    assert_int_equal(t2s_image_load_memory(png, n, "big.png", &im), T2S_E_INPUT);
    if (!strstr(t2s_last_error(), "big.png: PNG chunk 'tEXt' claims 2147483632 bytes"))
        fail_msg("refusal does not name the chunk: %s", t2s_last_error());
#ifdef T2S_IMAGE_IO_MINIMAL
    char path[1024];
    snprintf(path, sizeof path, "%s/big.png", g_dir);
    assert_int_equal(t2s_write_file_atomic(path, png, n), T2S_OK);
    expect_bad(path, "big.png: PNG chunk 'tEXt' claims 2147483632 bytes");
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_16bit_and_palette),
        cmocka_unit_test(test_shared_textures),
        cmocka_unit_test(test_tiff),
        cmocka_unit_test(test_srgb),
        cmocka_unit_test(test_resize),
        cmocka_unit_test(test_bad_images),
        cmocka_unit_test(test_png_chunk_claims_too_much),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

/* style/materials: a user texture's own PBR maps in materials.json ("normal", "normal_format",
 * "roughness", "metallic", "metallic_roughness"): good folders load (the maps are no textures of
 * their own, any resolution of the colour's aspect ratio, DirectX normals flipped), the maps of a
 * candidate as the export writes them (the rotated variants turn the normals too), the folder's
 * hash covers the map files, and every bad entry or map is refused with one line naming the file
 * and the problem (the tool then exits 1: test_e2e_stylize_user_maps). No device: the user folder
 * is read on the host. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/image.h"
#include "style/materials/materials_internal.h"
#include "testutil.h"

typedef void (*pixel_fn)(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float rgb[3]);

static void write_image(const char *dir, const char *file, uint32_t w, uint32_t h, pixel_fn fn)
{
    t2s_image img;
    char path[512];
    assert_int_equal(t2s_image_alloc(&img, w, h, 1), T2S_OK);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            float *p = img.px + 4 * ((size_t)y * w + x);
            fn(x, y, w, h, p);
            p[3] = 1;
        }
    t2s_path_join(path, sizeof path, dir, file);
    assert_int_equal(t2s_image_write_png(path, &img, 0), T2S_OK);
    t2s_image_free(&img);
}

/* n = (0.3, -0.2, 0.933), normalised */
static const float TILT[3] = { 0.3f, -0.2f, 0.93273791f };
static void px_tilted(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)x, (void)y, (void)w, (void)h;
    for (int k = 0; k < 3; k++) c[k] = 0.5f + 0.5f * TILT[k];
}
static void px_brick(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)w, (void)h;
    c[0] = 0.6f, c[1] = ((x / 8 + y / 4) & 1) ? 0.3f : 0.2f, c[2] = 0.15f;
}
static void px_rough_ramp(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)y, (void)h;
    c[0] = c[1] = c[2] = 0.1f + 0.8f * (float)x / (float)(w - 1);
}
static void px_grey25(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)x, (void)y, (void)w, (void)h;
    c[0] = c[1] = c[2] = 0.25f;
}
static void px_dark(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)x, (void)y, (void)w, (void)h;
    c[0] = c[1] = c[2] = 0.1f;
}
static void px_mr(uint32_t x, uint32_t y, uint32_t w, uint32_t h, float c[3])
{
    (void)x, (void)y, (void)w, (void)h;
    c[0] = 1.0f, c[1] = 0.4f, c[2] = 1.0f; /* glTF packing: g roughness, b metallic */
}

static void channels(uint32_t t, float out[3])
{
    for (int c = 0; c < 3; c++) out[c] = (float)((t >> (8 * c)) & 255u) / 255.0f;
}

/* A folder: brick.png (64x64) with its normal map at another resolution, a roughness ramp and
 * a metallic value; plain.png (48x32) with values only; tiles.png with glTF's packed map. */
static void make_good_folder(const char *dir)
{
    write_image(dir, "brick.png", 64, 64, px_brick);
    write_image(dir, "brick_normal.png", 32, 32, px_tilted);
    write_image(dir, "brick_rough.png", 64, 64, px_rough_ramp);
    write_image(dir, "plain.png", 48, 32, px_brick);
    write_image(dir, "tiles.png", 16, 16, px_brick);
    write_image(dir, "tiles_dx.png", 16, 16, px_tilted);
    write_image(dir, "tiles_mr.png", 16, 16, px_mr);
    char path[512];
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, "{\"brick.png\": {\"surfaces\": [\"wall\"], \"normal\": \"brick_normal.png\",\n"
                        "                \"roughness\": \"brick_rough.png\", \"metallic\": 0},\n"
                        " \"plain.png\": {\"roughness\": 0.3, \"metallic\": 1},\n"
                        " \"tiles.png\": {\"normal\": \"tiles_dx.png\", \"normal_format\": \"DirectX\",\n"
                        "               \"metallic_roughness\": \"tiles_mr.png\"}}\n");
}

static void test_good_folder(void **state)
{
    (void)state;
    char dir[256];
    tu_tmpdir(dir, sizeof dir);
    make_good_folder(dir);
    t2s_mat_user u;
    if (t2s_mat_load_user(dir, &u) != T2S_OK) fail_msg("%s", t2s_last_error());
    /* the maps are no textures of their own */
    assert_int_equal(u.n, 3);
    assert_string_equal(u.names[0], "brick");
    assert_string_equal(u.names[1], "plain");
    assert_string_equal(u.names[2], "tiles");
    assert_int_equal(u.surfaces[0], T2S_SURF_WALL);
    const size_t N = (size_t)T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE;
    float c[3];
    /* brick: the normal map resampled from 32 px, the ramp's roughness, metallic 0 */
    assert_non_null(u.maps[0].normal);
    assert_non_null(u.maps[0].rough_metal);
    assert_int_equal(u.maps[0].metal, 0);
    channels(u.maps[0].normal[N / 2 + 7], c);
    for (int k = 0; k < 3; k++)
        if (fabsf(2 * c[k] - 1 - TILT[k]) > 0.02f) fail_msg("brick normal[%d] %f, want %f", k, 2 * c[k] - 1, TILT[k]);
    float left[3], right[3];
    channels(u.maps[0].rough_metal[N / 2], left);
    channels(u.maps[0].rough_metal[N / 2 + T2S_MAT_USER_SIZE - 1], right);
    assert_true(left[1] < 0.15f && right[1] > 0.85f); /* the ramp, left to right */
    assert_true(left[2] == 0 && right[2] == 0);
    /* plain: values only */
    assert_null(u.maps[1].normal);
    assert_null(u.maps[1].rough_metal);
    assert_true(fabsf(u.maps[1].roughness - 0.3f) < 1e-6f);
    assert_true(u.maps[1].metallic == 1.0f && u.maps[1].metal == 1);
    /* tiles: DirectX green flipped to glTF's; the packed map as it is */
    channels(u.maps[2].normal[123], c);
    assert_true(fabsf(2 * c[1] - 1 + TILT[1]) < 0.02f);
    channels(u.maps[2].rough_metal[77], c);
    assert_true(fabsf(c[1] - 0.4f) < 0.01f && c[2] == 1.0f && u.maps[2].metal == 1);
    t2s_mat_user_free(&u);
}

/* The maps as t2s_matlib_render_pbr writes them: a quarter turn of the candidate turns the
 * texels (the ramp runs down the image instead of across) and the vectors (+x onto the source's
 * +y, +y onto its -x: what the normals of the turned height field are). */
static void test_render_rotated(void **state)
{
    (void)state;
    char dir[256];
    tu_tmpdir(dir, sizeof dir);
    make_good_folder(dir);
    t2s_mat_user u;
    assert_int_equal(t2s_mat_load_user(dir, &u), T2S_OK);
    enum { S = 64 };
    for (int rot = 0; rot < 2; rot++) {
        t2s_image n, rm;
        assert_int_equal(t2s_mat_user_maps_render(&u.maps[0], rot, S, &n, &rm), T2S_OK);
        const float want[3] = { rot ? TILT[1] : TILT[0], rot ? -TILT[0] : TILT[1], TILT[2] };
        for (int k = 0; k < 3; k++) {
            float got = 2 * n.px[4 * (S * 10 + 20) + k] - 1;
            if (fabsf(got - want[k]) > 0.02f) fail_msg("rotated %d: normal[%d] %f, want %f", rot, k, got, want[k]);
        }
        float a = rm.px[4 * (S * 10 + 2) + 1], b = rm.px[4 * (S * 10 + S - 3) + 1], d = rm.px[4 * (S * (S - 3) + 2) + 1];
        if (!rot) assert_true(b - a > 0.6f && fabsf(d - a) < 0.02f);
        else assert_true(d - a > 0.6f && fabsf(b - a) < 0.02f); /* the source's u is the output's v */
        assert_true(rm.px[0] == 1.0f && rm.px[2] == 0.0f);
        t2s_image_free(&n), t2s_image_free(&rm);
    }
    /* no maps: flat, T2S_MAT_USER_ROUGHNESS, as before the maps existed */
    t2s_image n, rm;
    assert_int_equal(t2s_mat_user_maps_render(NULL, 1, 16, &n, &rm), T2S_OK);
    assert_true(n.px[0] == 0.5f && n.px[1] == 0.5f && n.px[2] == 1.0f);
    assert_true(fabsf(rm.px[1] - T2S_MAT_USER_ROUGHNESS) < 1e-6f);
    t2s_image_free(&n), t2s_image_free(&rm);
    t2s_mat_user_free(&u);
}

static uint64_t folder_hash(const char *dir)
{
    uint64_t h = 5;
    assert_int_equal(t2s_mat_user_hash(dir, &h), T2S_OK);
    return h;
}

/* The resume key covers the maps: other pixels in a map are another folder. */
static void test_hash_covers_maps(void **state)
{
    (void)state;
    char dir[256];
    tu_tmpdir(dir, sizeof dir);
    make_good_folder(dir);
    uint64_t h0 = folder_hash(dir);
    write_image(dir, "brick_normal.png", 32, 32, px_brick);
    uint64_t h1 = folder_hash(dir);
    assert_true(h1 != h0);
    write_image(dir, "tiles_mr.png", 16, 16, px_grey25);
    assert_true(folder_hash(dir) != h1);
}

/* materials.json `json` over the folder must fail: T2S_E_INPUT, one line, starting with the
 * file `file` names (the sidecar, or a map) and containing `want`. */
static void expect_error(const char *dir, const char *file, const char *json, const char *want)
{
    char path[512], named[512];
    t2s_path_join(path, sizeof path, dir, "materials.json");
    t2s_path_join(named, sizeof named, dir, file);
    tu_write_text(path, json);
    t2s_mat_user u;
    t2s_clear_error();
    if (t2s_mat_load_user(dir, &u) != T2S_E_INPUT) fail_msg("accepted: %s", json);
    assert_int_equal(u.n, 0);
    const char *e = t2s_last_error();
    if (strncmp(e, named, strlen(named)) || !strstr(e, want) || strchr(e, '\n'))
        fail_msg("%s: message '%s' should start with %s, be one line and contain '%s'", json, e, named, want);
}

static void test_bad_entries(void **state)
{
    (void)state;
    char dir[256], path[512];
    tu_tmpdir(dir, sizeof dir);
    write_image(dir, "a.png", 64, 64, px_brick);
    write_image(dir, "a_n.png", 32, 32, px_tilted);
    write_image(dir, "wide_n.png", 64, 32, px_tilted);
    write_image(dir, "dark.png", 16, 16, px_dark);
    write_image(dir, "colour.png", 64, 64, px_brick);
    write_image(dir, "grey.png", 64, 64, px_grey25);
    t2s_path_join(path, sizeof path, dir, "notes.txt");
    tu_write_text(path, "not an image");
    t2s_path_join(path, sizeof path, dir, "broken.png");
    tu_write_file(path, "\x89PNG\r\n\x1a\ngarbage", 16);
    const char *J = "materials.json";
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"nope.png\"}}", "\"a.png\": no such file \"nope.png\" in the folder");
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"notes.txt\"}}", "\"notes.txt\" is not an image file");
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"../a_n.png\"}}", "must be the name of a file in the materials folder");
    expect_error(dir, J, "{\"a.png\": {\"normal\": 3}}", "\"normal\" must be an image file name");
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"a.png\"}}", "the colour texture itself cannot be its map");
    expect_error(dir, J, "{\"a.png\": {\"normals\": \"a_n.png\"}}", "\"a.png\": unknown key \"normals\"");
    expect_error(dir, J, "{\"a.png\": {\"normal_format\": \"directx\"}}", "\"normal_format\" without a \"normal\" map");
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"a_n.png\", \"normal_format\": \"vulkan\"}}",
                 "\"normal_format\" must be \"opengl\"");
    expect_error(dir, J, "{\"a.png\": {\"roughness\": 1.5}}", "\"roughness\" must be 0..1, not 1.5");
    expect_error(dir, J, "{\"a.png\": {\"metallic\": -0.1}}", "\"metallic\" must be 0..1, not -0.1");
    expect_error(dir, J, "{\"a.png\": {\"roughness\": true}}", "\"roughness\" must be a number 0..1 or an image file name");
    expect_error(dir, J, "{\"a.png\": {\"metallic_roughness\": \"grey.png\", \"roughness\": 0.5}}", "not both");
    expect_error(dir, J, "{\"a.png\": {\"normal\": \"a_n.png\"}, \"a_n.png\": {\"surfaces\": [\"wall\"]}}",
                 "\"a_n.png\": is a map of \"a.png\"");
    expect_error(dir, J, "{\"a.png\": {}}", "\"a.png\": missing \"surfaces\"");
    /* problems of the map images themselves name the map */
    expect_error(dir, "wide_n.png", "{\"a.png\": {\"normal\": \"wide_n.png\"}}", "64x32, but the colour texture a.png is 64x64");
    expect_error(dir, "dark.png", "{\"a.png\": {\"normal\": \"dark.png\"}}", "not a tangent-space normal map");
    expect_error(dir, "colour.png", "{\"a.png\": {\"roughness\": \"colour.png\"}}",
                 "a colour image: a roughness map is greyscale");
    expect_error(dir, "colour.png", "{\"a.png\": {\"metallic\": \"colour.png\"}}", "a metallic map is greyscale");
    expect_error(dir, "broken.png", "{\"a.png\": {\"normal\": \"broken.png\"}}", "");
    /* and the good one loads, the map not counted as a texture */
    t2s_path_join(path, sizeof path, dir, "materials.json");
    tu_write_text(path, "{\"a.png\": {\"normal\": \"a_n.png\", \"roughness\": \"grey.png\"}}");
    t2s_path_join(path, sizeof path, dir, "broken.png");
    remove(path);
    t2s_mat_user u;
    if (t2s_mat_load_user(dir, &u) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(u.n, 4); /* a, colour, dark, wide_n */
    assert_non_null(u.maps[0].normal);
    t2s_mat_user_free(&u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_folder),
        cmocka_unit_test(test_render_rotated),
        cmocka_unit_test(test_hash_covers_maps),
        cmocka_unit_test(test_bad_entries),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* text2scene materials: render the structure material library (Material library: see
 * src/style/materials/materials.h) as individual PNGs, a contact sheet and an index. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "core/fs.h"
#include "core/json_alloc.h"
#include "io/image.h"
#include "style/materials/materials.h"
#include "style/services/room.h"

static const char *usage_text =
    "usage: text2scene materials --out DIR [--count N] [--size PX] [--materials DIR] [--seed N]\n"
    "                            [--thumb PX] [--matched-to IMG]\n"
    "  Renders the first N candidates of the structure material library (every procedural family x\n"
    "  6 variants x 8 tints, plus the images of --materials DIR, each x 6 variants x 8 tints).\n"
    "  The order shows one of each family first, then further variants, then the tints.\n"
    "  Writes DIR/mat_<index>.png (sRGB), DIR/contact.png (a grid of thumbnails, row-major in\n"
    "  index order) and DIR/index.json (index, file, name, family, variant, tint, tile_m, matched_to,\n"
    "  sheet_row, sheet_column, surfaces).\n"
    "  --count N      candidates to render (default: every untinted one; at most the library)\n"
    "  --size PX      texture size, 16..4096 (default 512)\n"
    "  --materials D  add the texture images of folder D (png, jpg, tif, bmp, tga, exr);\n"
    "                 `name_<x>m.png` covers x metres, others 1 m; `floor_`/`wall_`/`ceiling_` in\n"
    "                 the name or D/materials.json say which surfaces it suits (materials.h)\n"
    "  --seed N       library seed (default 0): the same seed gives the same textures\n"
    "  --thumb PX     contact-sheet cell size (default 128)\n"
    "  --matched-to IMG  render instead the matched candidates a stylize run with target IMG adds\n"
    "                 (every untinted wall and ceiling material white-balanced to IMG's wall and\n"
    "                 ceiling colours): contact.png has one row per surface and family, a column\n"
    "                 per variant (--count, when given, renders only the first N of them)\n";

static int parse_u32(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
    uint64_t v;
    if (!app_parse_u64(s, hi, &v) || v < lo) return 0;
    *out = (uint32_t)v;
    return 1;
}

/* Copy a thumbnail into cell (cx, cy) of the sheet. */
static void blit(t2s_image *sheet, const t2s_image *th, uint32_t x0, uint32_t y0)
{
    for (uint32_t y = 0; y < th->h; y++)
        memcpy(sheet->px + 4 * ((size_t)(y0 + y) * sheet->w + x0), th->px + 4 * (size_t)y * th->w,
               sizeof(float) * 4 * th->w);
}

/* Candidate i's index.json entry; cell: its place on contact.png (row-major, cols a row). */
static t2s_status add_entry(cJSON *arr, const t2s_matlib *lib, uint32_t i, const char *file, uint32_t cell, uint32_t cols)
{
    t2s_mat_info in;
    char name[256];
    T2S_TRY(t2s_matlib_info(lib, i, &in));
    T2S_TRY(t2s_matlib_name(lib, i, name, sizeof name));
    cJSON *o = cJSON_CreateObject();
    if (!o) return T2S_NOMEM("allocation");
    cJSON_AddNumberToObject(o, "index", i);
    cJSON_AddStringToObject(o, "file", file);
    cJSON_AddStringToObject(o, "name", name);
    cJSON_AddStringToObject(o, "family", t2s_matlib_family_name(in.family));
    cJSON_AddNumberToObject(o, "variant", in.variant);
    cJSON_AddNumberToObject(o, "tint", in.tint);
    cJSON_AddNumberToObject(o, "tile_m", in.tile_m);
    if (in.matched) cJSON_AddStringToObject(o, "matched_to", t2s_mat_surface_name(in.matched));
    cJSON_AddNumberToObject(o, "sheet_row", cell / cols);
    cJSON_AddNumberToObject(o, "sheet_column", cell % cols);
    cJSON *surf = cJSON_AddArrayToObject(o, "surfaces");
    for (uint32_t b = T2S_SURF_FLOOR; b <= T2S_SURF_CEILING; b <<= 1)
        if (t2s_matlib_surfaces(lib, i) & b) t2s_json_append(surf, cJSON_CreateString(t2s_mat_surface_name(b)));
    t2s_json_append(arr, o);
    return T2S_OK;
}

/* The sheet cells of the matched candidates first..first+count-1: one row per (surface, family
 * or user image) that has any, walls first, in source order; a column per variant. *rows: the
 * rows used. */
static t2s_status matched_cells(const t2s_matlib *lib, uint32_t first, uint32_t count, uint32_t *cell, uint32_t *rows)
{
    enum { PER_SURFACE = T2S_MAT_FAMILIES + T2S_MAT_MAX_USER, KEYS = 2 * PER_SURFACE };
    static uint32_t row_of[KEYS];
    memset(row_of, 0, sizeof row_of);
    for (uint32_t k = 0; k < count; k++) { /* the keys in use: cell[k] holds candidate k's key meanwhile */
        t2s_mat_info in;
        T2S_TRY(t2s_matlib_info(lib, first + k, &in));
        cell[k] = (in.matched == T2S_SURF_WALL ? 0 : PER_SURFACE) + in.source;
        row_of[cell[k]] = 1;
        cell[k] = cell[k] * T2S_MAT_VARIANTS + in.variant;
    }
    uint32_t n = 0;
    for (uint32_t key = 0; key < KEYS; key++)
        if (row_of[key]) row_of[key] = n++;
    for (uint32_t k = 0; k < count; k++)
        cell[k] = row_of[cell[k] / T2S_MAT_VARIANTS] * T2S_MAT_VARIANTS + cell[k] % T2S_MAT_VARIANTS;
    *rows = n;
    return T2S_OK;
}

static t2s_status run(gpu_ctx *g, const char *out, const char *user, uint64_t seed, const char *matched_to,
                      uint32_t count, uint32_t size, uint32_t thumb, uint32_t *written)
{
    t2s_matlib *lib;
    T2S_TRY(t2s_matlib_create(g, user, seed, &lib));
    uint32_t total = t2s_matlib_count(lib), first = 0, cols = 1, rows, gap = 4, *cell = NULL;
    if (matched_to) {
        t2s_image target = { 0 };
        t2s_status s = t2s_image_load(matched_to, &target);
        if (s == T2S_OK) t2s_image_to_srgb(&target);
        if (s == T2S_OK) s = stz_add_matched(g, &target, lib);
        t2s_image_free(&target);
        if (s != T2S_OK) { t2s_matlib_destroy(lib); return s; }
        first = total, total = t2s_matlib_count(lib) - total;
        if (count == 0 || count > total) count = total;
        if (!(cell = malloc(sizeof(uint32_t) * (count ? count : 1)))) s = T2S_NOMEM("allocation");
        if (s == T2S_OK) s = matched_cells(lib, first, count, cell, &rows);
        if (s != T2S_OK) { free(cell); t2s_matlib_destroy(lib); return s; }
        cols = T2S_MAT_VARIANTS;
    } else {
        if (count == 0) count = total / T2S_MAT_TINTS;
        if (count > total) count = total;
        while (cols * cols < count) cols++;
        rows = (count + cols - 1) / cols;
    }
    t2s_image sheet = { 0 }, tex = { 0 }, th = { 0 };
    cJSON *arr = cJSON_CreateArray();
    float *host = NULL;
    gpu_buf b = { 0 };
    /* batches of at most 64 MiB: big enough to keep the device busy, small enough to fit */
    uint32_t batch = (uint32_t)((64ull << 20) / (12ull * size * size));
    if (batch < 1) batch = 1;
    uint32_t mb = t2s_matlib_max_batch(lib, size);
    if (batch > mb) batch = mb ? mb : 1; /* 0: one texture is too large, which the render call says */
    if (batch > count) batch = count;
    size_t plane = (size_t)size * size;
    t2s_status s = arr ? t2s_mkdir_p(out) : T2S_NOMEM("allocation");
    if (s == T2S_OK) s = t2s_image_alloc(&sheet, cols * (thumb + gap) + gap, rows * (thumb + gap) + gap, 0);
    if (s == T2S_OK) s = t2s_image_alloc(&tex, size, size, 0);
    if (s == T2S_OK) s = gpu_alloc(g, sizeof(float) * 3 * plane * batch, &b);
    if (s == T2S_OK && !(host = malloc(sizeof(float) * 3 * plane * batch))) s = T2S_NOMEM("allocation");
    if (s == T2S_OK)
        for (size_t p = 0; p < (size_t)sheet.w * sheet.h; p++) /* mid-grey grid lines between cells */
            sheet.px[4 * p] = sheet.px[4 * p + 1] = sheet.px[4 * p + 2] = 0.18f, sheet.px[4 * p + 3] = 1;
    const uint32_t first0 = first;
    for (first = 0; s == T2S_OK && first < count; first += batch) {
        uint32_t n = count - first < batch ? count - first : batch;
        s = t2s_matlib_render_batch(lib, first0 + first, n, size, b);
        if (s == T2S_OK) s = gpu_download(g, b, 0, host, sizeof(float) * 3 * plane * n);
        for (uint32_t k = 0; s == T2S_OK && k < n; k++) {
            const uint32_t i = first0 + first + k, at = cell ? cell[first + k] : i;
            const float *src = host + (size_t)k * 3 * plane;
            for (size_t p = 0; p < plane; p++) {
                for (int c = 0; c < 3; c++) tex.px[4 * p + c] = src[c * plane + p];
                tex.px[4 * p + 3] = 1;
            }
            char file[64], path[4096];
            snprintf(file, sizeof file, "mat_%04u.png", i);
            t2s_path_join(path, sizeof path, out, file);
            s = t2s_image_write_png(path, &tex, 0);
            if (s == T2S_OK) s = add_entry(arr, lib, i, file, at, cols);
            if (s == T2S_OK) s = t2s_image_resize(&tex, thumb, thumb, &th);
            if (s == T2S_OK) blit(&sheet, &th, gap + (at % cols) * (thumb + gap), gap + (at / cols) * (thumb + gap));
            t2s_image_free(&th);
            if (s == T2S_OK) (*written)++;
        }
    }
    /* the sheet and index come last: they mark the folder as complete */
    char path[4096];
    if (s == T2S_OK) {
        t2s_path_join(path, sizeof path, out, "contact.png");
        s = t2s_image_write_png(path, &sheet, 0);
    }
    if (s == T2S_OK) {
        char *txt = t2s_json_check(0, "cJSON (index.json)") == T2S_OK ? cJSON_Print(arr) : NULL;
        t2s_path_join(path, sizeof path, out, "index.json");
        s = txt ? t2s_write_file_atomic(path, txt, strlen(txt)) : T2S_NOMEM("cJSON_Print(index.json)");
        free(txt);
    }
    cJSON_Delete(arr);
    free(host);
    gpu_free(g, &b);
    t2s_image_free(&sheet);
    t2s_image_free(&tex);
    t2s_matlib_destroy(lib);
    free(cell);
    return s;
}

int cmd_materials(int argc, char **argv)
{
    const char *out = NULL, *count_s = NULL, *size_s = NULL, *user = NULL, *seed_s = NULL, *thumb_s = NULL,
               *matched_to = NULL;
    app_opt opts[] = { { "out", 1, &out, NULL }, { "count", 1, &count_s, NULL }, { "size", 1, &size_s, NULL },
                       { "materials", 1, &user, NULL }, { "seed", 1, &seed_s, NULL }, { "thumb", 1, &thumb_s, NULL },
                       { "matched-to", 1, &matched_to, NULL } };
    const char *pos[1];
    int npos;
    int rc = app_parse("materials", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), pos, &npos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (npos) return app_usage_error("materials", "unexpected argument '%s'", pos[0]);
    if (!out) return app_usage_error("materials", "--out DIR is required");
    uint32_t count = 0, size = 512, thumb = 128;
    if (count_s && !parse_u32(count_s, 1, 1u << 30, &count))
        return app_usage_error("materials", "--count must be a positive integer, got '%s'", count_s);
    if (size_s && !parse_u32(size_s, 16, 4096, &size))
        return app_usage_error("materials", "--size must be 16..4096, got '%s'", size_s);
    if (thumb_s && !parse_u32(thumb_s, 16, 1024, &thumb))
        return app_usage_error("materials", "--thumb must be 16..1024, got '%s'", thumb_s);
    uint64_t seed = 0;
    if (seed_s) {
        if (!app_parse_u64(seed_s, UINT64_MAX, &seed)) return app_usage_error("materials", "--seed must be a non-negative integer, got '%s'", seed_s);
    }
    gpu_ctx *g = NULL;
    uint32_t written = 0;
    t2s_status s = gpu_create(NULL, &g);
    if (s == T2S_OK) s = run(g, out, user, seed, matched_to, count, size, thumb, &written);
    gpu_destroy(g);
    if (s != T2S_OK) return app_fail("materials", s);
    printf("%s: %u textures at %u px, contact.png, index.json\n", out, written, size);
    return EXIT_OK;
}

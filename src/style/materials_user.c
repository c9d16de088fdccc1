/* The user's texture folder for the material library (Material library: see
 * src/style/materials.h): every image file in it, sorted by name so indices are stable,
 * centre-cropped to square, resampled to T2S_MAT_USER_SIZE^2 in linear light and packed as
 * RGBA8 sRGB (8-bit sRGB keeps the file's own precision at a quarter of float's memory). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "io/image.h"
#include "style/materials_internal.h"

static int is_texture_ext(const char *name)
{
    static const char *ext[] = { "png", "jpg", "jpeg", "tif", "tiff", "bmp", "tga", "exr" };
    char buf[16];
    const char *e = t2s_path_ext(name, buf, sizeof buf);
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++)
        if (!strcmp(e, ext[i])) return 1;
    return 0;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* "oak_1.5m.jpg" -> stem "oak_1.5m", 1.5 m; no "_<x>m" suffix -> 1 m. */
static float size_from_name(const char *stem)
{
    const char *u = strrchr(stem, '_');
    size_t l = strlen(stem);
    if (!u || l < 3 || stem[l - 1] != 'm') return 1.0f;
    char *end;
    float v = strtof(u + 1, &end);
    return (end == stem + l - 1 && v > 0.01f && v < 100.0f) ? v : 1.0f;
}

static t2s_status load_one(const char *path, uint32_t *texels)
{
    t2s_image img = { 0 }, sq = { 0 }, rs = { 0 };
    T2S_TRY(t2s_image_load(path, &img));
    uint32_t side = img.w < img.h ? img.w : img.h, x0 = (img.w - side) / 2, y0 = (img.h - side) / 2;
    t2s_status s = side < 4 ? t2s_fail(T2S_E_INPUT, "%s: image too small for a texture (%ux%u)", path, img.w, img.h)
                            : t2s_image_alloc(&sq, side, side, img.srgb);
    if (s == T2S_OK) {
        for (uint32_t y = 0; y < side; y++)
            memcpy(sq.px + (size_t)4 * y * side, img.px + 4 * ((size_t)(y + y0) * img.w + x0), sizeof(float) * 4 * side);
        t2s_image_to_linear(&sq);
        s = t2s_image_resize(&sq, T2S_MAT_USER_SIZE, T2S_MAT_USER_SIZE, &rs);
    }
    if (s == T2S_OK) {
        t2s_image_to_srgb(&rs);
        for (size_t i = 0; i < (size_t)T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE; i++) {
            uint32_t v = 0;
            for (int c = 0; c < 3; c++) {
                float f = rs.px[4 * i + c];
                f = f < 0 ? 0 : (f > 1 ? 1 : f);
                v |= (uint32_t)(f * 255.0f + 0.5f) << (8 * c);
            }
            texels[i] = v | 0xFF000000u;
        }
    }
    t2s_image_free(&img);
    t2s_image_free(&sq);
    t2s_image_free(&rs);
    return s;
}

t2s_status t2s_mat_load_user(const char *dir, uint32_t *n_out, char (**names_out)[128], float **tile_out,
                             uint32_t **texels_out)
{
    DIR *d = opendir(dir);
    if (!d) return t2s_fail(T2S_E_INPUT, "%s: cannot open the materials folder", dir);
    char **files = NULL;
    uint32_t n = 0, cap = 0;
    t2s_status s = T2S_OK;
    struct dirent *e;
    while (s == T2S_OK && (e = readdir(d))) {
        if (e->d_name[0] == '.' || !is_texture_ext(e->d_name)) continue;
        char path[4096];
        struct stat st;
        t2s_path_join(path, sizeof path, dir, e->d_name);
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 16;
            char **nf = realloc(files, cap * sizeof *nf);
            if (!nf) { s = t2s_fail(T2S_E_RUNTIME, "out of memory"); break; }
            files = nf;
        }
        if (!(files[n] = strdup(e->d_name))) { s = t2s_fail(T2S_E_RUNTIME, "out of memory"); break; }
        n++;
    }
    closedir(d);
    if (s == T2S_OK && n == 0) s = t2s_fail(T2S_E_INPUT, "%s: no texture images (png, jpg, tif, bmp, tga, exr)", dir);
    if (s == T2S_OK && n > T2S_MAT_MAX_USER)
        s = t2s_fail(T2S_E_INPUT, "%s: %u texture images, at most %d are supported", dir, n, T2S_MAT_MAX_USER);
    char (*names)[128] = NULL;
    float *tile = NULL;
    uint32_t *tex = NULL;
    if (s == T2S_OK) {
        qsort(files, n, sizeof *files, cmp_str);
        names = calloc(n, sizeof *names);
        tile = calloc(n, sizeof *tile);
        tex = malloc(sizeof(uint32_t) * T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE * n);
        if (!names || !tile || !tex) s = t2s_fail(T2S_E_RUNTIME, "out of memory");
    }
    for (uint32_t i = 0; s == T2S_OK && i < n; i++) {
        char path[4096];
        t2s_path_join(path, sizeof path, dir, files[i]);
        snprintf(names[i], sizeof names[i], "%s", files[i]);
        char *dot = strrchr(names[i], '.');
        if (dot) *dot = 0;
        tile[i] = size_from_name(names[i]);
        s = load_one(path, tex + (size_t)i * T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE);
    }
    for (uint32_t i = 0; i < n; i++) free(files[i]);
    free(files);
    if (s != T2S_OK) {
        free(names), free(tile), free(tex);
        return s;
    }
    *n_out = n, *names_out = names, *tile_out = tile, *texels_out = tex;
    return T2S_OK;
}

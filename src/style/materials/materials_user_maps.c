/* A user texture's own PBR maps (Material library: see src/style/materials/materials.h): the
 * materials.json keys "normal", "normal_format", "roughness", "metallic" and
 * "metallic_roughness" of one entry, checked before any image is decoded; the map images
 * decoded, checked against their colour texture (same aspect ratio, any resolution: every image
 * is centre-cropped and resampled to T2S_MAT_USER_SIZE^2 like the colour, so they stay aligned)
 * and packed as RGBA8; and the maps of a user candidate as t2s_matlib_render_pbr writes them.
 * Calls only materials_user.c's loader below it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/fs.h"
#include "style/materials/materials_internal.h"

static const char *const MAP_KEYS[] = { "normal", "normal_format", "roughness", "metallic", "metallic_roughness" };

int t2s_mat_user_map_key(const char *key)
{
    for (size_t i = 0; i < sizeof MAP_KEYS / sizeof MAP_KEYS[0]; i++)
        if (!strcmp(key, MAP_KEYS[i])) return 1;
    return 0;
}

/* field's value: an image file of the folder, by its plain name. */
static t2s_status map_file(const char *path, const char *key, const char *field, const cJSON *v, char out[256])
{
    const char *f = cJSON_IsString(v) ? v->valuestring : NULL;
    if (!f || !f[0])
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\" must be an image file name in the folder", path, key, field);
    if (strchr(f, '/') || f[0] == '.' || strlen(f) >= 256)
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\": \"%s\" must be the name of a file in the materials folder (no path)",
                        path, key, field, f);
    if (!t2s_mat_is_texture_name(f))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\": \"%s\" is not an image file (png, jpg, jpeg, tif, tiff, bmp, tga, exr)",
                        path, key, field, f);
    if (!strcmp(f, key))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\": the colour texture itself cannot be its map", path, key, field);
    snprintf(out, 256, "%s", f);
    return T2S_OK;
}

/* field's value: a number 0..1 (the whole texture) or a greyscale map file. */
static t2s_status scalar_or_file(const char *path, const char *key, const char *field, const cJSON *v, float *value,
                                 char file[256])
{
    if (cJSON_IsString(v)) return map_file(path, key, field, v, file);
    if (!cJSON_IsNumber(v))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\" must be a number 0..1 or an image file name", path, key, field);
    if (!(v->valuedouble >= 0 && v->valuedouble <= 1))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"%s\" must be 0..1, not %g", path, key, field, v->valuedouble);
    *value = (float)v->valuedouble;
    return T2S_OK;
}

t2s_status t2s_mat_user_map_parse(const char *path, const char *key, const cJSON *e, t2s_mat_user_map_spec *spec)
{
    *spec = (t2s_mat_user_map_spec){ .roughness = -1, .metallic = -1 };
    const cJSON *n = cJSON_GetObjectItemCaseSensitive(e, "normal"), *fmt = cJSON_GetObjectItemCaseSensitive(e, "normal_format");
    const cJSON *r = cJSON_GetObjectItemCaseSensitive(e, "roughness"), *m = cJSON_GetObjectItemCaseSensitive(e, "metallic");
    const cJSON *mr = cJSON_GetObjectItemCaseSensitive(e, "metallic_roughness");
    if (n) T2S_TRY(map_file(path, key, "normal", n, spec->normal));
    if (fmt) {
        if (!n) return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"normal_format\" without a \"normal\" map", path, key);
        const char *f = cJSON_IsString(fmt) ? fmt->valuestring : "";
        if (strcasecmp(f, "opengl") && strcasecmp(f, "directx"))
            return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"normal_format\" must be \"opengl\" (glTF's, green up) or \"directx\" "
                            "(green down)", path, key);
        spec->normal_directx = !strcasecmp(f, "directx");
    }
    if (mr && (r || m))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": give either \"metallic_roughness\" (glTF's packed map: green roughness, blue "
                        "metallic) or \"roughness\" / \"metallic\", not both", path, key);
    if (mr) T2S_TRY(map_file(path, key, "metallic_roughness", mr, spec->mr));
    if (r) T2S_TRY(scalar_or_file(path, key, "roughness", r, &spec->roughness, spec->rough));
    if (m) T2S_TRY(scalar_or_file(path, key, "metallic", m, &spec->metallic, spec->metal));
    return T2S_OK;
}

uint32_t t2s_mat_user_map_files(const t2s_mat_user_map_spec *spec, const char *files[3])
{
    uint32_t n = 0;
    const char *all[4] = { spec->normal, spec->mr, spec->rough, spec->metal };
    for (int i = 0; i < 4; i++)
        if (all[i][0] && n < 3) files[n++] = all[i];
    return n;
}

void t2s_mat_user_maps_free(t2s_mat_user_maps *m)
{
    free(m->normal), free(m->rough_metal);
    m->normal = m->rough_metal = NULL;
}

static uint8_t to_u8(float f) { return (uint8_t)(f < 0 ? 0 : (f > 1 ? 255 : f * 255.0f + 0.5f)); }

/* Map `file` of dir, resampled; errors name the map's path and the problem. */
static t2s_status load_map(const char *dir, const char *file, const char *colour, uint32_t cw, uint32_t ch, t2s_image *sq,
                           char *path, size_t path_size)
{
    t2s_path_join(path, path_size, dir, file);
    uint32_t w, h;
    T2S_TRY(t2s_mat_load_square(path, 0, &w, &h, sq));
    t2s_status s = T2S_OK;
    if (fabs((double)w * ch - (double)h * cw) > 0.01 * (double)h * cw)
        s = t2s_fail(T2S_E_INPUT, "%s: %ux%u, but the colour texture %s is %ux%u: a map needs the colour's aspect ratio (any "
                     "resolution)", path, w, h, colour, cw, ch);
    float lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; s == T2S_OK && i < (size_t)sq->w * sq->h; i++)
        for (int c = 0; c < 3; c++) lo = fminf(lo, sq->px[4 * i + c]), hi = fmaxf(hi, sq->px[4 * i + c]);
    /* the resampling's overshoot stays within a few percent; a float file with other units does not */
    if (s == T2S_OK && !(lo >= -0.05f && hi <= 1.05f))
        s = t2s_fail(T2S_E_INPUT, "%s: values %.3g..%.3g: a map holds values 0..1", path, lo, hi);
    if (s != T2S_OK) t2s_image_free(sq);
    return s;
}

/* Tangent-space normals from the map's texels (0.5 + 0.5 n), renormalised; fails on an image
 * that is not one (a height, bump or roughness map given as "normal"). */
static t2s_status pack_normals(const t2s_image *sq, int directx, const char *path, uint32_t *out)
{
    const size_t n = (size_t)sq->w * sq->h;
    double zsum = 0;
    for (size_t i = 0; i < n; i++) {
        const float *p = sq->px + 4 * i;
        float v[3] = { 2 * p[0] - 1, 2 * p[1] - 1, 2 * p[2] - 1 };
        if (directx) v[1] = -v[1];
        float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (l < 1e-3f) v[0] = v[1] = 0, v[2] = 1, l = 1;
        for (int c = 0; c < 3; c++) v[c] /= l;
        zsum += v[2];
        out[i] = to_u8(0.5f + 0.5f * v[0]) | (uint32_t)to_u8(0.5f + 0.5f * v[1]) << 8 |
                 (uint32_t)to_u8(0.5f + 0.5f * v[2]) << 16 | 0xFF000000u;
    }
    if (zsum / n < 0.5)
        return t2s_fail(T2S_E_INPUT, "%s: not a tangent-space normal map (its normals' mean z is %.2f, a normal map's is near "
                        "1: mostly blue)", path, zsum / n);
    return T2S_OK;
}

/* Channel 0 of a greyscale map; fails on a colour image. */
static t2s_status grey_channel(const t2s_image *sq, const char *path, const char *what, float *out)
{
    const size_t n = (size_t)sq->w * sq->h;
    double spread = 0;
    for (size_t i = 0; i < n; i++) {
        const float *p = sq->px + 4 * i;
        spread += fabsf(p[0] - p[1]) + fabsf(p[1] - p[2]);
        out[i] = p[0];
    }
    if (spread / n > 0.02)
        return t2s_fail(T2S_E_INPUT, "%s: a colour image: a %s map is greyscale (glTF's packed map, green roughness and blue "
                        "metallic, goes under \"metallic_roughness\")", path, what);
    return T2S_OK;
}

t2s_status t2s_mat_user_maps_load(const char *dir, const t2s_mat_user_map_spec *spec, const char *colour,
                                  uint32_t colour_w, uint32_t colour_h, t2s_mat_user_maps *out)
{
    const size_t n = (size_t)T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE;
    *out = (t2s_mat_user_maps){ .roughness = spec->roughness >= 0 ? spec->roughness : T2S_MAT_USER_ROUGHNESS,
                                .metallic = spec->metallic >= 0 ? spec->metallic : 0.0f };
    out->metal = out->metallic > 0;
    char path[4096];
    t2s_image sq = { 0 };
    t2s_status s = T2S_OK;
    if (spec->normal[0]) {
        if (!(out->normal = malloc(sizeof(uint32_t) * n))) return T2S_NOMEM("malloc(user normal map)");
        s = load_map(dir, spec->normal, colour, colour_w, colour_h, &sq, path, sizeof path);
        if (s == T2S_OK) s = pack_normals(&sq, spec->normal_directx, path, out->normal);
        t2s_image_free(&sq);
    }
    float *rough = NULL, *metal = NULL;
    if (s == T2S_OK && (spec->mr[0] || spec->rough[0] || spec->metal[0])) {
        rough = malloc(sizeof(float) * n), metal = malloc(sizeof(float) * n);
        out->rough_metal = malloc(sizeof(uint32_t) * n);
        if (!rough || !metal || !out->rough_metal) s = T2S_NOMEM("malloc(user roughness map)");
        for (size_t i = 0; s == T2S_OK && i < n; i++) rough[i] = out->roughness, metal[i] = out->metallic;
    }
    /* the packed map, or either greyscale one over its value */
    const char *files[3] = { spec->mr, spec->rough, spec->metal };
    for (int k = 0; k < 3 && s == T2S_OK; k++) {
        if (!files[k][0] || (s = load_map(dir, files[k], colour, colour_w, colour_h, &sq, path, sizeof path)) != T2S_OK) continue;
        if (k == 0)
            for (size_t i = 0; i < n; i++) rough[i] = sq.px[4 * i + 1], metal[i] = sq.px[4 * i + 2];
        else s = grey_channel(&sq, path, k == 1 ? "roughness" : "metallic", k == 1 ? rough : metal);
        t2s_image_free(&sq);
    }
    for (size_t i = 0; s == T2S_OK && out->rough_metal && i < n; i++) {
        uint8_t m = to_u8(metal[i]);
        out->metal |= m > 0;
        out->rough_metal[i] = 0xFFu | (uint32_t)to_u8(rough[i]) << 8 | (uint32_t)m << 16 | 0xFF000000u;
    }
    free(rough), free(metal);
    if (s != T2S_OK) t2s_mat_user_maps_free(out);
    return s;
}

static int wrap(int i, int n) { return ((i % n) + n) % n; }

/* Channels 0..2 of an RGBA8 map at uv (repeating), bilinear as material.comp samples the colour. */
static void sample_rgba8(const uint32_t *map, float u, float v, float out[3])
{
    const int n = T2S_MAT_USER_SIZE;
    float px = u * n - 0.5f, py = v * n - 0.5f, fx = px - floorf(px), fy = py - floorf(py);
    int x = (int)floorf(px), y = (int)floorf(py);
    out[0] = out[1] = out[2] = 0;
    for (int k = 0; k < 4; k++) {
        int dx = k & 1, dy = k >> 1;
        float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
        uint32_t t = map[(size_t)wrap(y + dy, n) * n + wrap(x + dx, n)];
        for (int c = 0; c < 3; c++) out[c] += w * (float)((t >> (8 * c)) & 255u) / 255.0f;
    }
}

t2s_status t2s_mat_user_maps_render(const t2s_mat_user_maps *m, int rotated, uint32_t size, t2s_image *normal,
                                    t2s_image *rough_metal)
{
    /* data, not colour: marked sRGB so the PNG encoder writes the values as they are */
    T2S_TRY(t2s_image_alloc(normal, size, size, 1));
    t2s_status s = t2s_image_alloc(rough_metal, size, size, 1);
    if (s != T2S_OK) { t2s_image_free(normal); return s; }
    const float rough = m ? m->roughness : T2S_MAT_USER_ROUGHNESS, metal = m ? m->metallic : 0.0f;
    for (uint32_t y = 0; y < size; y++)
        for (uint32_t x = 0; x < size; x++) {
            float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
            if (rotated) { float t = u; u = v, v = 1.0f - t; } /* as material.comp's fam_user */
            float *np = normal->px + 4 * ((size_t)y * size + x), *rp = rough_metal->px + 4 * ((size_t)y * size + x);
            float nv[3] = { 0, 0, 1 }, rm[3] = { 1, rough, metal };
            if (m && m->normal) {
                float t[3];
                sample_rgba8(m->normal, u, v, t);
                for (int c = 0; c < 3; c++) t[c] = 2 * t[c] - 1;
                /* the quarter turn maps the image's +x onto the source's +y and +y onto -x */
                nv[0] = rotated ? t[1] : t[0], nv[1] = rotated ? -t[0] : t[1], nv[2] = t[2];
                float l = sqrtf(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
                for (int c = 0; c < 3 && l > 1e-6f; c++) nv[c] /= l;
            }
            if (m && m->rough_metal) sample_rgba8(m->rough_metal, u, v, rm);
            for (int c = 0; c < 3; c++) np[c] = 0.5f + 0.5f * nv[c];
            np[3] = 1.0f;
            rp[0] = 1.0f, rp[1] = fminf(1.0f, fmaxf(0.02f, rm[1])), rp[2] = rm[2], rp[3] = 1.0f;
        }
    return T2S_OK;
}

/* PBR maps of the structure candidates (Material library: see src/style/materials/materials.h):
 * the pbr variant of material.comp gives, from the pattern that makes each family's colour, a
 * relief height, a joint mask and a variation signal; here they become a tangent-space normal
 * map and a glTF metallic-roughness map with the family's materials.def columns. */
#include <math.h>
#include <stdlib.h>

#include "style/materials/materials_internal.h"

static const t2s_mat_pbr FAMILY_PBR[T2S_MAT_FAMILIES] = {
#define T2S_MAT_FAMILY(id, name, surfaces, sampler, what, rough, rough_joint, rough_var, relief_mm, ...) \
    [T2S_MAT_##id] = { rough, rough_joint, rough_var, relief_mm },
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
};

t2s_mat_pbr t2s_mat_family_pbr(uint32_t family)
{
    if (family < T2S_MAT_FAMILIES) return FAMILY_PBR[family];
    return (t2s_mat_pbr){ T2S_MAT_USER_ROUGHNESS, T2S_MAT_USER_ROUGHNESS, 0.0f, 0.0f };
}

static float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

void t2s_mat_normal_from_height(const float *h, uint32_t size, float texel_m, float depth_m, t2s_image *normal)
{
    const float k = depth_m / (2.0f * texel_m);
    for (uint32_t y = 0; y < size; y++)
        for (uint32_t x = 0; x < size; x++) {
            uint32_t xl = (x + size - 1) % size, xr = (x + 1) % size, yu = (y + size - 1) % size, yd = (y + 1) % size;
            float dx = (h[(size_t)y * size + xr] - h[(size_t)y * size + xl]) * k;
            float dy = (h[(size_t)yd * size + x] - h[(size_t)yu * size + x]) * k;
            /* glTF: +x right (u), +y up in the image (against v, which runs down the rows) */
            float n[3] = { -dx, dy, 1.0f }, l = sqrtf(n[0] * n[0] + n[1] * n[1] + 1.0f);
            float *px = normal->px + 4 * ((size_t)y * size + x);
            for (int c = 0; c < 3; c++) px[c] = 0.5f + 0.5f * n[c] / l;
            px[3] = 1.0f;
        }
}

t2s_status t2s_matlib_render_relief(t2s_matlib *lib, uint32_t i, uint32_t size, float *out)
{
    if (i >= lib->count) return t2s_fail(T2S_E_USAGE, "material %u: the library has %u candidates", i, lib->count);
    if (size < 16 || size > 4096) return t2s_fail(T2S_E_USAGE, "material size %u: must be 16..4096", size);
    size_t bytes = sizeof(float) * 3 * (size_t)size * size;
    gpu_buf b;
    T2S_TRY(gpu_alloc(lib->gpu, bytes, &b));
    gpu_seq *seq;
    t2s_status s = gpu_seq_create(lib->gpu, &seq);
    if (s == T2S_OK) {
        t2s_mat_record_op(lib, seq, GPU_OP_material_pbr, i, 1, size, b);
        s = gpu_seq_run(seq);
        gpu_seq_destroy(seq);
    }
    if (s == T2S_OK) s = gpu_download(lib->gpu, b, 0, out, bytes);
    gpu_free(lib->gpu, &b);
    return s;
}

/* The maps of user candidate i's image (NULL: it has none), and whether the candidate is turned. */
static const t2s_mat_user_maps *user_maps(const t2s_matlib *lib, uint32_t i, int *rotated)
{
    const uint32_t *w = t2s_matlib_params(lib, i);
    *rotated = (w[MATW_FLAGS] & 1u) != 0;
    return lib->user_maps && w[MATW_SLOT] < lib->n_user ? &lib->user_maps[w[MATW_SLOT]] : NULL;
}

float t2s_matlib_metallic_factor(const t2s_matlib *lib, uint32_t i)
{
    t2s_mat_info info;
    int rotated;
    if (t2s_matlib_info(lib, i, &info) != T2S_OK || info.family != T2S_MAT_FAMILY_USER) return 0.0f;
    const t2s_mat_user_maps *m = user_maps(lib, i, &rotated);
    return m && m->metal ? 1.0f : 0.0f;
}

t2s_status t2s_matlib_render_pbr(t2s_matlib *lib, uint32_t i, uint32_t size, t2s_image *normal, t2s_image *rough_metal)
{
    t2s_mat_info info;
    T2S_TRY(t2s_matlib_info(lib, i, &info));
    if (size < 16 || size > 4096) return t2s_fail(T2S_E_USAGE, "material size %u: must be 16..4096", size);
    if (info.family == T2S_MAT_FAMILY_USER) { /* the image's own maps, or flat: nothing for the device to do */
        int rotated;
        const t2s_mat_user_maps *m = user_maps(lib, i, &rotated);
        return t2s_mat_user_maps_render(m, rotated, size, normal, rough_metal);
    }
    size_t plane = (size_t)size * size;
    float *r = malloc(sizeof(float) * 3 * plane);
    if (!r) return T2S_NOMEM("malloc(relief planes)");
    t2s_status s = t2s_matlib_render_relief(lib, i, size, r);
    /* data, not colour: marked sRGB so the PNG encoder writes the values as they are */
    if (s == T2S_OK) s = t2s_image_alloc(normal, size, size, 1);
    if (s == T2S_OK && (s = t2s_image_alloc(rough_metal, size, size, 1)) != T2S_OK) t2s_image_free(normal);
    if (s == T2S_OK) {
        const t2s_mat_pbr p = t2s_mat_family_pbr(info.family);
        t2s_mat_normal_from_height(r, size, info.tile_m / (float)size, p.relief_mm * 1e-3f, normal);
        for (size_t t = 0; t < plane; t++) {
            float *px = rough_metal->px + 4 * t;
            float joint = r[plane + t], var = r[2 * plane + t];
            /* glTF metallicRoughness: G roughness, B metallic (0: no family is a metal); R unused */
            px[0] = 1.0f;
            px[1] = clampf(p.rough + (p.rough_joint - p.rough) * joint + p.rough_var * var, 0.02f, 1.0f);
            px[2] = 0.0f;
            px[3] = 1.0f;
        }
    }
    free(r);
    return s;
}

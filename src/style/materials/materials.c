/* The material library: enumeration, names, device parameter table, rendering (Material
 * library: see src/style/materials/materials.h for the families, variants, tints and index order).
 * It uses the files below it: materials_families.c (the family table), materials_params.c (the
 * parameters), materials_user.c (the user folder, loaded into a t2s_mat_user it merges). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "style/materials/materials_internal.h"

/* user variants: size factor; odd variants are rotated 90 degrees */
static const float USER_SCALE[T2S_MAT_VARIANTS] = { 1, 1, 2, 2, 0.5f, 0.5f };

uint32_t t2s_matlib_count(const t2s_matlib *lib) { return lib->count; }
uint32_t t2s_matlib_user_count(const t2s_matlib *lib) { return lib->n_user; }

static uint32_t n_sources(const t2s_matlib *lib) { return T2S_MAT_FAMILIES + lib->n_user; }

t2s_status t2s_matlib_info(const t2s_matlib *lib, uint32_t i, t2s_mat_info *out)
{
    if (i >= lib->count) return t2s_fail(T2S_E_USAGE, "material %u: the library has %u candidates", i, lib->count);
    const uint32_t self = i, matched = i >= lib->n_enum ? lib->matched_surface[i - lib->n_enum] : 0;
    if (matched) i = lib->matched_base[i - lib->n_enum];
    out->matched = matched;
    out->base = i;
    uint32_t S = n_sources(lib), rest = i / S;
    out->source = i % S;
    out->family = out->source < T2S_MAT_FAMILIES ? out->source : T2S_MAT_FAMILY_USER;
    out->variant = rest % T2S_MAT_VARIANTS;
    out->tint = rest / T2S_MAT_VARIANTS;
    out->tile_m = lib->tile_m[self];
    return T2S_OK;
}

uint32_t t2s_matlib_surfaces(const t2s_matlib *lib, uint32_t i)
{
    if (i >= lib->count) return 0;
    if (i >= lib->n_enum) return lib->matched_surface[i - lib->n_enum];
    uint32_t src = i % n_sources(lib);
    return src < T2S_MAT_FAMILIES ? t2s_mat_family_surfaces(src) : lib->user_surfaces[src - T2S_MAT_FAMILIES];
}

int t2s_matlib_suits(const t2s_matlib *lib, uint32_t i, uint32_t surfaces)
{
    uint32_t have = t2s_matlib_surfaces(lib, i);
    return have && (have & surfaces) == surfaces;
}

uint32_t t2s_matlib_rooms(const t2s_matlib *lib, uint32_t i, uint32_t surface)
{
    if (i >= lib->count) return 0;
    if (i >= lib->n_enum) i = lib->matched_base[i - lib->n_enum];
    uint32_t src = i % n_sources(lib);
    return src < T2S_MAT_FAMILIES ? t2s_mat_family_rooms(src, surface) : lib->user_rooms[src - T2S_MAT_FAMILIES];
}

int t2s_matlib_suits_room(const t2s_matlib *lib, uint32_t i, uint32_t surfaces, int room)
{
    if (surfaces && !t2s_matlib_suits(lib, i, surfaces)) return 0;
    if (room < 0 || room >= T2S_N_ROOM_TYPES) return i < lib->count;
    for (uint32_t b = 1; b <= T2S_SURF_CEILING; b <<= 1)
        if ((surfaces & b) && !(t2s_matlib_rooms(lib, i, b) & (1u << room))) return 0;
    return i < lib->count;
}

uint32_t t2s_matlib_candidates(const t2s_matlib *lib, uint32_t surfaces, int limit, uint64_t seed, uint32_t *out)
{
    return t2s_matlib_candidates_in_room(lib, surfaces, T2S_ROOM_UNKNOWN, limit, seed, out);
}

uint32_t t2s_matlib_candidates_in_room(const t2s_matlib *lib, uint32_t surfaces, int room, int limit, uint64_t seed,
                                       uint32_t *out)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < lib->count; i++)
        if (t2s_matlib_suits_room(lib, i, surfaces, room)) out[n++] = i;
    uint32_t k = limit > 0 && (uint32_t)limit < n ? (uint32_t)limit : n;
    /* the stream is keyed by the surfaces, so each class draws its own subset, the same for
     * every group of that class; surfaces 0 gives the subset the unrestricted search drew */
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 1, surfaces ? 0x53555246u + surfaces : 0));
    for (uint32_t i = 0; i < k && k < n; i++) { /* partial Fisher-Yates */
        uint32_t j = i + t2s_rng_below(&r, n - i);
        uint32_t t = out[i];
        out[i] = out[j], out[j] = t;
    }
    return k;
}

t2s_status t2s_matlib_name(const t2s_matlib *lib, uint32_t i, char *buf, size_t n)
{
    t2s_mat_info in = { 0 };
    T2S_TRY(t2s_matlib_info(lib, i, &in));
    char base[200];
    if (in.family == T2S_MAT_FAMILY_USER)
        snprintf(base, sizeof base, "%s (user) %u%s", lib->user_name[in.source - T2S_MAT_FAMILIES], in.variant + 1,
                 (in.variant & 1) ? ", rotated" : "");
    else
        snprintf(base, sizeof base, "%s %u", t2s_matlib_family_name(in.family), in.variant + 1);
    if (in.matched) {
        const char *surf = t2s_mat_surface_name(in.matched);
        snprintf(buf, n, "%s, matched to the %s%s", base, surf, in.matched == T2S_SURF_CEILING ? "" : "s");
    } else if (in.tint) snprintf(buf, n, "%s, %s tint", base, t2s_mat_tint_name(in.tint));
    else snprintf(buf, n, "%s", base);
    return T2S_OK;
}

const uint32_t *t2s_matlib_params(const t2s_matlib *lib, uint32_t i)
{
    GPU_ASSERT(i < lib->count, "material %u of %u", i, lib->count);
    return lib->params + (size_t)i * T2S_MAT_PARAM_WORDS;
}

/* Fill the parameter table: the procedural/user part of a candidate does not depend on its
 * tint, so it is sampled once per (source, variant) and copied into every tint. */
static void build_table(t2s_matlib *lib)
{
    uint32_t S = n_sources(lib);
    for (uint32_t v = 0; v < T2S_MAT_VARIANTS; v++)
        for (uint32_t src = 0; src < S; src++) {
            uint32_t w[T2S_MAT_PARAM_WORDS] = { 0 };
            float tile;
            if (src < T2S_MAT_FAMILIES) {
                t2s_mat_sample(src, v, lib->seed, w, &tile);
            } else {
                uint32_t u = src - T2S_MAT_FAMILIES;
                w[MATW_FAMILY] = T2S_MAT_FAMILY_USER;
                w[MATW_SLOT] = u;
                w[MATW_FLAGS] = v & 1;
                tile = lib->user_tile_m[u] * USER_SCALE[v];
            }
            for (uint32_t t = 0; t < T2S_MAT_TINTS; t++) {
                uint32_t i = (t * T2S_MAT_VARIANTS + v) * S + src;
                uint32_t *dst = lib->params + (size_t)i * T2S_MAT_PARAM_WORDS;
                memcpy(dst, w, sizeof w);
                float m[9];
                t2s_mat_tint_matrix(t, m);
                for (int k = 0; k < 9; k++) dst[MATW_TINT + k] = t2s_mat_f2u(m[k]);
                lib->tile_m[i] = tile;
            }
        }
}

t2s_status t2s_matlib_create(gpu_ctx *gpu, const char *user_dir, uint64_t seed, t2s_matlib **out)
{
    *out = NULL;
    t2s_matlib *lib = calloc(1, sizeof *lib);
    if (!lib) return T2S_NOMEM("allocation");
    lib->gpu = gpu;
    lib->seed = seed;
    t2s_mat_user u = { 0 };
    t2s_status s = T2S_OK;
    if (user_dir) s = t2s_mat_load_user(user_dir, &u);
    /* the library keeps names, sizes and surfaces; the texels only go to the device */
    lib->n_user = u.n, lib->user_name = u.names, lib->user_tile_m = u.tile_m, lib->user_surfaces = u.surfaces;
    lib->user_rooms = u.rooms, lib->user_maps = u.maps;
    u.names = NULL, u.tile_m = NULL, u.surfaces = NULL, u.rooms = NULL, u.maps = NULL;
    if (s == T2S_OK) {
        lib->count = lib->n_enum = n_sources(lib) * T2S_MAT_VARIANTS * T2S_MAT_TINTS;
        lib->params = malloc(sizeof(uint32_t) * T2S_MAT_PARAM_WORDS * lib->count);
        lib->tile_m = malloc(sizeof(float) * lib->count);
        if (!lib->params || !lib->tile_m) s = T2S_NOMEM("allocation");
    }
    if (s == T2S_OK) {
        build_table(lib);
        uint64_t pbytes = sizeof(uint32_t) * T2S_MAT_PARAM_WORDS * (uint64_t)lib->count;
        s = gpu_alloc(gpu, pbytes, &lib->dparams);
        if (s == T2S_OK) s = gpu_upload(gpu, lib->dparams, 0, lib->params, pbytes);
    }
    if (s == T2S_OK) {
        /* a bound buffer is needed even without user images: one texel */
        uint64_t ubytes = lib->n_user ? sizeof(uint32_t) * T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE * (uint64_t)lib->n_user : 16;
        s = gpu_alloc(gpu, ubytes, &lib->duser);
        if (s == T2S_OK) s = lib->n_user ? gpu_upload(gpu, lib->duser, 0, u.texels, ubytes) : gpu_fill(gpu, lib->duser, 0);
    }
    t2s_mat_user_free(&u);
    if (s != T2S_OK) {
        t2s_matlib_destroy(lib);
        return s;
    }
    *out = lib;
    return T2S_OK;
}

t2s_status t2s_matlib_add_matched(t2s_matlib *lib, uint32_t n, const uint32_t *base, const float (*gain)[3],
                                  const uint32_t *surface)
{
    for (uint32_t k = 0; k < n; k++) {
        if (base[k] >= lib->n_enum) return t2s_fail(T2S_E_USAGE, "matched material: base %u is not enumerated", base[k]);
        if (!surface[k] || (surface[k] & (surface[k] - 1)) || !t2s_matlib_suits(lib, base[k], surface[k]))
            return t2s_fail(T2S_E_USAGE, "matched material: base %u does not suit surfaces %u", base[k], surface[k]);
    }
    const uint32_t count = lib->count + n, m = count - lib->n_enum;
    uint32_t *params = realloc(lib->params, sizeof(uint32_t) * T2S_MAT_PARAM_WORDS * count);
    if (params) lib->params = params;
    float *tile = realloc(lib->tile_m, sizeof(float) * count);
    if (tile) lib->tile_m = tile;
    uint32_t *mb = realloc(lib->matched_base, sizeof(uint32_t) * m);
    if (mb) lib->matched_base = mb;
    uint32_t *ms = realloc(lib->matched_surface, sizeof(uint32_t) * m);
    if (ms) lib->matched_surface = ms;
    if (!params || !tile || !mb || !ms) return T2S_NOMEM("realloc(matched materials)");
    for (uint32_t k = 0; k < n; k++) {
        const uint32_t i = lib->count + k;
        uint32_t *dst = lib->params + (size_t)i * T2S_MAT_PARAM_WORDS;
        memcpy(dst, lib->params + (size_t)base[k] * T2S_MAT_PARAM_WORDS, sizeof(uint32_t) * T2S_MAT_PARAM_WORDS);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) dst[MATW_TINT + 3 * r + c] = t2s_mat_f2u(r == c ? gain[k][r] : 0.0f);
        lib->tile_m[i] = lib->tile_m[base[k]];
        lib->matched_base[i - lib->n_enum] = base[k];
        lib->matched_surface[i - lib->n_enum] = surface[k];
    }
    gpu_buf d = { 0 };
    uint64_t pbytes = sizeof(uint32_t) * T2S_MAT_PARAM_WORDS * (uint64_t)count;
    T2S_TRY(gpu_alloc(lib->gpu, pbytes, &d));
    t2s_status s = gpu_upload(lib->gpu, d, 0, lib->params, pbytes);
    if (s != T2S_OK) {
        gpu_free(lib->gpu, &d);
        return s;
    }
    gpu_free(lib->gpu, &lib->dparams);
    lib->dparams = d;
    lib->count = count;
    return T2S_OK;
}

void t2s_matlib_destroy(t2s_matlib *lib)
{
    if (!lib) return;
    gpu_free(lib->gpu, &lib->dparams);
    gpu_free(lib->gpu, &lib->duser);
    free(lib->user_name);
    free(lib->user_tile_m);
    free(lib->user_surfaces);
    free(lib->user_rooms);
    for (uint32_t i = 0; lib->user_maps && i < lib->n_user; i++) t2s_mat_user_maps_free(&lib->user_maps[i]);
    free(lib->user_maps);
    free(lib->params);
    free(lib->tile_m);
    free(lib->matched_base);
    free(lib->matched_surface);
    free(lib);
}

uint32_t t2s_matlib_max_batch(const t2s_matlib *lib, uint32_t size)
{
    const gpu_profile *prof = gpu_get_profile(lib->gpu);
    uint64_t per = sizeof(float) * 3ull * size * size, lim = prof->max_storage_range / per;
    return (uint32_t)(lim > prof->max_workgroup_count[2] ? prof->max_workgroup_count[2] : lim); /* candidates in z */
}

void t2s_matlib_record(t2s_matlib *lib, gpu_seq *seq, uint32_t first, uint32_t n, uint32_t size, gpu_buf out)
{
    t2s_mat_record_op(lib, seq, GPU_OP_material, first, n, size, out);
}

void t2s_mat_record_op(t2s_matlib *lib, gpu_seq *seq, gpu_op op, uint32_t first, uint32_t n, uint32_t size, gpu_buf out)
{
    GPU_ASSERT(size >= 16 && size <= 4096, "material size %u (16..4096)", size);
    GPU_ASSERT(n >= 1 && first + n <= lib->count, "materials %u+%u of %u", first, n, lib->count);
    GPU_ASSERT(n <= t2s_matlib_max_batch(lib, size), "batch of %u at %u^2 exceeds one binding", n, size);
    uint64_t bytes = sizeof(float) * 3ull * size * size * n;
    GPU_ASSERT(out.size >= bytes, "material output %llu bytes < %llu", (unsigned long long)out.size,
               (unsigned long long)bytes);
    gpu_buf b[3] = { lib->dparams, gpu_view(out, 0, bytes), lib->duser };
    uint32_t push[4] = { first, n, size, T2S_MAT_USER_SIZE };
    gpu_cmd_dispatch(seq, op, b, 3, push, sizeof push, size, size, n);
}

t2s_status t2s_matlib_render_batch(t2s_matlib *lib, uint32_t first, uint32_t n, uint32_t size, gpu_buf out)
{
    if (n > t2s_matlib_max_batch(lib, size))
        return t2s_fail(T2S_E_RUNTIME, "materials: %u textures of %ux%u (%llu MiB) exceed the device's maxStorageBufferRange "
                        "%llu MiB: a smaller --size fits", n, size, size,
                        (unsigned long long)((sizeof(float) * 3ull * size * size * n) >> 20),
                        (unsigned long long)(gpu_get_profile(lib->gpu)->max_storage_range >> 20));
    gpu_seq *seq;
    T2S_TRY(gpu_seq_create(lib->gpu, &seq));
    t2s_matlib_record(lib, seq, first, n, size, out);
    t2s_status s = gpu_seq_run(seq);
    gpu_seq_destroy(seq);
    return s;
}

t2s_status t2s_matlib_render(t2s_matlib *lib, uint32_t i, uint32_t size, t2s_image *out, float *tile_m)
{
    if (i >= lib->count) return t2s_fail(T2S_E_USAGE, "material %u: the library has %u candidates", i, lib->count);
    if (size < 16 || size > 4096) return t2s_fail(T2S_E_USAGE, "material size %u: must be 16..4096", size);
    size_t plane = (size_t)size * size;
    gpu_buf b;
    T2S_TRY(gpu_alloc(lib->gpu, sizeof(float) * 3 * plane, &b));
    float *host = malloc(sizeof(float) * 3 * plane);
    t2s_status s = host ? t2s_matlib_render_batch(lib, i, 1, size, b) : T2S_NOMEM("allocation");
    if (s == T2S_OK) s = gpu_download(lib->gpu, b, 0, host, sizeof(float) * 3 * plane);
    gpu_free(lib->gpu, &b);
    if (s == T2S_OK) s = t2s_image_alloc(out, size, size, 0);
    if (s == T2S_OK) {
        for (size_t p = 0; p < plane; p++) {
            for (int c = 0; c < 3; c++) out->px[4 * p + c] = host[c * plane + p];
            out->px[4 * p + 3] = 1.0f;
        }
        if (tile_m) *tile_m = lib->tile_m[i];
    }
    free(host);
    return s;
}

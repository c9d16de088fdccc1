/* Internals of the material library shared by materials*.c (Material library: see
 * src/style/materials/materials.h). */
#ifndef T2S_STYLE_MATERIALS_MATERIALS_INTERNAL_H
#define T2S_STYLE_MATERIALS_MATERIALS_INTERNAL_H

#include <cjson/cJSON.h>

#include "style/materials/materials.h"

/* Parameter words of one candidate (T2S_MAT_PARAM_WORDS = 48), as material.comp reads them:
 *   0 family, 1 noise seed, 2 user slot, 3 flags (bit 0: rotate / horizontal)
 *   4..12 tint matrix, row-major 3x3 (linear RGB)
 *   16..27 colours C0..C3 (linear RGB, 3 floats each)
 *   28..43 shape parameters P0..P15 (floats; counts are stored as whole floats) */
enum { MATW_FAMILY = 0, MATW_SEED = 1, MATW_SLOT = 2, MATW_FLAGS = 3, MATW_TINT = 4, MATW_COLOUR = 16,
       MATW_PARAM = 28 };

typedef struct t2s_mat_user_maps t2s_mat_user_maps;

struct t2s_matlib {
    gpu_ctx *gpu;
    uint64_t seed;
    uint32_t n_user, count;
    char (*user_name)[128]; /* file stems */
    float *user_tile_m;     /* metres per user image (from "_<x>m" or 1) */
    uint32_t *user_surfaces; /* T2S_SURF_* per user image (sidecar, file name, or all) */
    uint32_t *user_rooms;    /* room mask per user image (sidecar "rooms", or all) */
    t2s_mat_user_maps *user_maps; /* per user image: its own normal / roughness / metallic (host only) */
    uint32_t *params;       /* count x T2S_MAT_PARAM_WORDS */
    uint32_t n_enum;        /* the enumerated candidates (S x V x T); matched ones follow */
    uint32_t *matched_base, *matched_surface; /* per matched candidate: its base index, T2S_SURF_* bit */
    float *tile_m;          /* count */
    gpu_buf dparams, duser;
};

/* t2s_matlib_record with op GPU_OP_material (colour) or GPU_OP_material_pbr (relief planes). */
void t2s_mat_record_op(t2s_matlib *lib, gpu_seq *seq, gpu_op op, uint32_t first, uint32_t n, uint32_t size, gpu_buf out);
/* Parameters of procedural family f, variant v: fills words 0..3 and 16..47 and the size. */
void t2s_mat_sample(uint32_t family, uint32_t variant, uint64_t seed, uint32_t *w, float *tile_m);
void t2s_mat_tint_matrix(uint32_t tint, float m[9]);
const char *t2s_mat_tint_name(uint32_t tint);
/* A user image's own PBR maps (materials.json "normal", "roughness", "metallic",
 * "metallic_roughness"; materials_user_maps.c), resampled like its colour to T2S_MAT_USER_SIZE^2. */
struct t2s_mat_user_maps {
    uint32_t *normal;          /* RGBA8 rgb = 0.5 + 0.5 n (glTF: +x along u, +y up the image); NULL: flat */
    uint32_t *rough_metal;     /* RGBA8 g roughness, b metallic (glTF); NULL: the two scalars */
    float roughness, metallic; /* without a map: T2S_MAT_USER_ROUGHNESS and 0 unless the entry gives them */
    int metal;                 /* 1 when some texel (or the scalar) has metallic > 0 */
};
/* What one materials.json entry names, read before any image is decoded. */
typedef struct t2s_mat_user_map_spec {
    char normal[256], rough[256], metal[256], mr[256]; /* file names in the folder; "" none */
    int normal_directx;                                /* "normal_format": "directx": green points down */
    float roughness, metallic;                         /* -1: not given */
} t2s_mat_user_map_spec;
/* 1 when `key` is one of the map keys of an entry. */
int t2s_mat_user_map_key(const char *key);
/* Parse the map keys of entry e (named key) of the sidecar at path into *spec (no images read). */
t2s_status t2s_mat_user_map_parse(const char *path, const char *key, const cJSON *e, t2s_mat_user_map_spec *spec);
/* The file names spec refers to, in a fixed order; returns how many (0..3). */
uint32_t t2s_mat_user_map_files(const t2s_mat_user_map_spec *spec, const char *files[3]);
/* Decode, check against the colour texture (colour_w x colour_h, named colour in errors) and
 * resample the maps of spec from dir. */
t2s_status t2s_mat_user_maps_load(const char *dir, const t2s_mat_user_map_spec *spec, const char *colour,
                                  uint32_t colour_w, uint32_t colour_h, t2s_mat_user_maps *out);
void t2s_mat_user_maps_free(t2s_mat_user_maps *m);
/* The maps of a user candidate at size x size as t2s_matlib_render_pbr writes them (rotated:
 * the odd variants' quarter turn, which turns the normals too); m NULL: flat, T2S_MAT_USER_ROUGHNESS. */
t2s_status t2s_mat_user_maps_render(const t2s_mat_user_maps *m, int rotated, uint32_t size, t2s_image *normal,
                                    t2s_image *rough_metal);
/* The image decoded from path, centre-cropped to square and resampled to T2S_MAT_USER_SIZE^2
 * (colour: in linear light, else the values as stored); *w, *h: the file's size. */
t2s_status t2s_mat_load_square(const char *path, int colour, uint32_t *w, uint32_t *h, t2s_image *out);
/* 1 when the file name has a texture image extension (png, jpg, jpeg, tif, tiff, bmp, tga, exr). */
int t2s_mat_is_texture_name(const char *name);

/* What the user folder gives the library. */
typedef struct t2s_mat_user {
    uint32_t n;
    char (*names)[128]; /* file stems */
    float *tile_m;
    uint32_t *surfaces; /* T2S_SURF_* */
    uint32_t *rooms;    /* room masks (io/room_type.h) */
    uint32_t *texels;   /* RGBA8 sRGB, n x T2S_MAT_USER_SIZE^2 words */
    t2s_mat_user_maps *maps; /* n */
} t2s_mat_user;
/* Load the user folder (materials_user.c); on failure *out is left empty. */
t2s_status t2s_mat_load_user(const char *dir, t2s_mat_user *out);
void t2s_mat_user_free(t2s_mat_user *u);

static inline uint32_t t2s_mat_f2u(float f)
{
    union { float f; uint32_t u; } c = { f };
    return c.u;
}
static inline float t2s_mat_u2f(uint32_t u)
{
    union { uint32_t u; float f; } c = { u };
    return c.f;
}

#endif

/* The structure material library (Text2Scene stage 1): a deterministic list of candidate
 * textures for walls, floors and ceilings, rendered on the device by shaders/style/material.comp.
 *
 * Sources. The procedural families of materials.def (T2S_MAT_FAMILIES of them, one row each: id,
 *   name, surfaces, parameter sampler; names from t2s_matlib_family_name)
 * plus, with a user folder, every texture image in it (png, jpg/jpeg, tif/tiff, bmp, tga, exr;
 * other files are ignored; sorted by name; centre-cropped to square and resampled to
 * T2S_MAT_USER_SIZE^2). A user image covers 1 m unless its file name ends in `_<size>m`
 * (e.g. `oak_1.5m.jpg`: 1.5 m). User images are used as they are: give tileable textures.
 *
 * Surfaces. Every candidate says which structure surfaces it suits (T2S_SURF_* bits,
 * t2s_matlib_surfaces / t2s_matlib_suits), so a floor is not papered with damask: a procedural
 * family suits the surfaces of its materials.def row (docs/stylize.md has them as a table; wood
 * planks on a wall or ceiling are panelling / boarding; every surface combination has at least
 * one family, wood planks and concrete suit all three). A user image says it in
 *  - the sidecar DIR/materials.json, one object keyed by file name (exactly as in the folder):
 *      {"oak_1.5m.jpg": {"surfaces": ["floor"]}, "linen.png": {"surfaces": ["wall", "ceiling"]}}
 *    "surfaces" is a non-empty array of "floor", "wall", "ceiling"; "rooms" a non-empty array of
 *    room types (io/room_types.def: "kitchen", "bathroom", ...) where the image goes (without
 *    it: every room type); an entry has one or both and no other key.
 *    A key naming no texture image of the folder, another key, a wrong type or a wrong word is
 *    an error, one line naming the file and the key
 *    ("DIR/materials.json: "oak.jpg": no such texture image in the folder");
 *  - else its file name: the stem's tokens (split at `_`, `-`, `.`, space; case-insensitive)
 *    `floor`, `wall`, `ceiling` (or plural) each add that surface: `floor_oak_1.5m.jpg` is a
 *    floor texture, `wall-ceiling_lime.png` suits walls and ceilings;
 *  - an image that says nothing suits every surface.
 * The sidecar wins over the file name.
 *
 * Rooms. A procedural family says per surface in which room types a person would put it there
 * (materials.def's rooms column: tiles on walls only in kitchens and bathrooms, carpet not in
 * kitchens or bathrooms, ...); t2s_matlib_candidates_in_room narrows a group's candidates by it.
 *
 * Enumeration. S = T2S_MAT_FAMILIES + U sources, V = 6 variants, T = 8 tints; count = S * V * T:
 *   index = (tint * V + variant) * S + source
 * so the first S*V candidates are the untinted ones and the first S show one of each source.
 * Procedural variant v of family f draws its parameters (layout, counts, palette colours,
 * physical size) from Philox with key t2s_rng_key(seed, 'MAT', f * 64 + v). User variant v:
 * size x {1, 1, 2, 2, 0.5, 0.5}, rotated 90 degrees when v is odd.
 * Tints (applied to linear RGB as one 3x3 matrix M = value * Sat(s) * Hue(h) * diag(gain),
 * Sat(s) = s I + (1-s) 1 w^T with Rec.709 luma weights w, Hue(h) the rotation by h about the
 * grey axis; results clamped to [0,1]):
 *   0 original   1 warm (gain 1.10 1.00 0.84)   2 cool (gain 0.88 0.97 1.12)
 *   3 light (value 1.30, s 0.85)   4 dark (value 0.62, s 1.05)   5 muted (s 0.45)
 *   6 hue +25 degrees   7 hue -25 degrees
 *
 * Matched candidates (t2s_matlib_add_matched) follow the S*V*T enumerated ones: an enumerated
 * base candidate with its tint replaced by a per-channel gain (a von Kries white balance, so its
 * pattern and contrast stay and its mean colour moves to a given one), suiting one surface. The
 * structure search adds them to offer every material in the target's colour of that surface.
 *
 * Tiling. Every texture is periodic over its square: noise lattices and cell layouts wrap
 * modulo integer counts per tile, so texel columns 0 and size-1 (and rows) are neighbours.
 * Each candidate covers tile_m x tile_m metres (planar UVs in metres / tile_m). Textures are
 * linear RGB; the same index, seed and user folder give the same pixels on every run on a
 * device. */
#ifndef T2S_STYLE_MATERIALS_MATERIALS_H
#define T2S_STYLE_MATERIALS_MATERIALS_H

#include <stddef.h>
#include <stdint.h>

#include "gpu/gpu.h"
#include "io/image.h"
#include "io/room_type.h"

#define T2S_MAT_VARIANTS 6
#define T2S_MAT_TINTS 8
#define T2S_MAT_FAMILY_USER 255u     /* family word of a user image */
#define T2S_MAT_PARAM_WORDS 48       /* words per candidate in the device parameter table */
#define T2S_MAT_USER_SIZE 512        /* user images are resampled to this square */
#define T2S_MAT_MAX_USER 128         /* 1 MiB each: the whole set stays one storage binding */

/* Structure surfaces a candidate suits (bit mask). */
enum { T2S_SURF_FLOOR = 1u << 0, T2S_SURF_WALL = 1u << 1, T2S_SURF_CEILING = 1u << 2, T2S_SURF_ALL = 7u };
#define T2S_MAT_SIDECAR "materials.json" /* the user folder's surface sidecar */

/* The procedural families (style/materials/materials.def): T2S_MAT_<ID> the row's index (the
 * family word of the parameters, the shader's T2S_MAT_<ID>), T2S_MAT_FAMILIES their count. */
enum {
#define T2S_MAT_FAMILY(id, ...) T2S_MAT_##id,
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
    T2S_MAT_FAMILIES
};

typedef struct t2s_matlib t2s_matlib;

/* What candidate i is. */
typedef struct t2s_mat_info {
    uint32_t source;  /* < T2S_MAT_FAMILIES: a procedural family; else user image source - T2S_MAT_FAMILIES */
    uint32_t family;  /* procedural family, or T2S_MAT_FAMILY_USER */
    uint32_t variant; /* 0..T2S_MAT_VARIANTS-1 */
    uint32_t tint;    /* 0..T2S_MAT_TINTS-1 (a matched candidate: its base's) */
    uint32_t matched; /* 0, or the T2S_SURF_* bit a matched candidate was matched for */
    uint32_t base;    /* a matched candidate's base index (else the candidate itself) */
    float tile_m;     /* metres covered by the square texture */
} t2s_mat_info;

/* Build the library: sample every candidate's parameters and upload them, load the user folder
 * (NULL: procedural only). Errors: the folder cannot be read, has no texture images, has more
 * than T2S_MAT_MAX_USER, an image fails to decode, or the sidecar is wrong ("path: problem",
 * T2S_E_INPUT). */
t2s_status t2s_matlib_create(gpu_ctx *gpu, const char *user_dir, uint64_t seed, t2s_matlib **out);
void t2s_matlib_destroy(t2s_matlib *lib); /* NULL-safe */

uint32_t t2s_matlib_count(const t2s_matlib *lib);
uint32_t t2s_matlib_user_count(const t2s_matlib *lib);
const char *t2s_matlib_family_name(uint32_t family); /* "brick", ...; "user" for user images */
t2s_status t2s_matlib_info(const t2s_matlib *lib, uint32_t i, t2s_mat_info *out);
/* The surfaces candidate i suits (T2S_SURF_* bits; 0 for an index outside the library). */
uint32_t t2s_matlib_surfaces(const t2s_matlib *lib, uint32_t i);
/* 1 when candidate i suits every surface in `surfaces` (T2S_SURF_* bits), else 0. */
int t2s_matlib_suits(const t2s_matlib *lib, uint32_t i, uint32_t surfaces);
/* The candidates a structure group tries: every index that suits `surfaces` (0: every index),
 * in index order; or, when 0 < limit < that count, a seeded subset of `limit` of them (a partial
 * Fisher-Yates shuffle with Philox key t2s_rng_key(seed, 1, surfaces ? 0x53555246 + surfaces : 0),
 * so each surface combination draws its own subset). out holds t2s_matlib_count entries;
 * returns how many were written (0: nothing suits). */
uint32_t t2s_matlib_candidates(const t2s_matlib *lib, uint32_t surfaces, int limit, uint64_t seed, uint32_t *out);
/* The surfaces of procedural family f (materials.def); T2S_SURF_ALL for anything else. */
uint32_t t2s_mat_family_surfaces(uint32_t family);
/* The room types (room mask, io/room_type.h) where family f goes on surface (one T2S_SURF_* bit):
 * materials.def's rooms column; T2S_ROOMS_ALL for anything else. */
uint32_t t2s_mat_family_rooms(uint32_t family, uint32_t surface);
/* The room types where candidate i goes on surface (one T2S_SURF_* bit): its family's rooms
 * column, a user image's materials.json "rooms" (every room type without one), a matched
 * candidate's base's; 0 for an index outside the library. */
uint32_t t2s_matlib_rooms(const t2s_matlib *lib, uint32_t i, uint32_t surface);
/* 1 when candidate i suits every surface of `surfaces` and, unless room is T2S_ROOM_UNKNOWN, goes
 * on each of them in that room type. */
int t2s_matlib_suits_room(const t2s_matlib *lib, uint32_t i, uint32_t surfaces, int room);
/* t2s_matlib_candidates of what suits `surfaces` in room type `room` (T2S_ROOM_UNKNOWN: the
 * surfaces alone, t2s_matlib_candidates itself); the seeded subset's key is the same. */
uint32_t t2s_matlib_candidates_in_room(const t2s_matlib *lib, uint32_t surfaces, int room, int limit, uint64_t seed,
                                       uint32_t *out);
/* "floor", "wall", "ceiling" for one T2S_SURF_* bit, NULL for anything else. */
const char *t2s_mat_surface_name(uint32_t surface);
/* Mix what a user folder gives the library into *h (t2s_hash64): the sorted names of its image
 * files (the textures and the maps materials.json names), every image's bytes and the sidecar's
 * bytes, so adding, changing or renaming a texture or a map changes the hash (files the library
 * ignores do not). Errors: the folder cannot be read. */
t2s_status t2s_mat_user_hash(const char *dir, uint64_t *h);
/* Append n matched candidates: candidate k is enumerated candidate base[k] (< the enumerated
 * count) with the tint matrix diag(gain[k]) instead of its own, suiting surface[k] (one
 * T2S_SURF_* bit) only; re-uploads the parameter table. Their indices are the count before the
 * call and up. Errors: a base that is not enumerated, a surface that is not one bit the base
 * suits (T2S_E_USAGE). */
t2s_status t2s_matlib_add_matched(t2s_matlib *lib, uint32_t n, const uint32_t *base, const float (*gain)[3],
                                  const uint32_t *surface);
/* Display name, e.g. "brick 3, warm tint", "oak_1.5m (user) 2, rotated" or
 * "plaster 3, matched to the walls". */
t2s_status t2s_matlib_name(const t2s_matlib *lib, uint32_t i, char *buf, size_t n);
/* The 48 parameter words of candidate i (layout in materials_params.c), for C references. */
const uint32_t *t2s_matlib_params(const t2s_matlib *lib, uint32_t i);

/* Render candidate i at size x size into a fresh linear image (srgb = 0, alpha 1); tile_m
 * (may be NULL) receives the metres it covers. size: 16..4096. */
t2s_status t2s_matlib_render(t2s_matlib *lib, uint32_t i, uint32_t size, t2s_image *out, float *tile_m);

/* Batched rendering for scoring many candidates: record candidates first..first+n-1 at
 * size x size into out (n * 3 * size * size floats, planar per candidate: index
 * ((k*3 + c)*size + y)*size + x, linear RGB), one dispatch. The library must outlive the
 * sequence. n may not exceed t2s_matlib_max_batch (out must fit one storage binding). */
void t2s_matlib_record(t2s_matlib *lib, gpu_seq *seq, uint32_t first, uint32_t n, uint32_t size, gpu_buf out);
/* The largest n for one binding and the workgroup count in z; 0 when one texture of size x size
 * is over the device's maxStorageBufferRange. */
uint32_t t2s_matlib_max_batch(const t2s_matlib *lib, uint32_t size);
/* Record + run in one submission; n over t2s_matlib_max_batch is a runtime error naming the limit. */
t2s_status t2s_matlib_render_batch(t2s_matlib *lib, uint32_t first, uint32_t n, uint32_t size, gpu_buf out);

/* PBR maps (materials_pbr.c). Per family, the materials.def columns: glTF roughness of the faces
 * and of the joints, the weight of the shader's variation signal, and the relief depth in mm;
 * user images: their own maps and values from materials.json ("normal", "roughness",
 * "metallic", "metallic_roughness"), else T2S_MAT_USER_ROUGHNESS, flat. Metallic is 0 for every
 * family; only a user image's materials.json can give one. */
#define T2S_MAT_USER_ROUGHNESS 0.6f
typedef struct t2s_mat_pbr { float rough, rough_joint, rough_var, relief_mm; } t2s_mat_pbr;
t2s_mat_pbr t2s_mat_family_pbr(uint32_t family);
/* The pbr variant of candidate i at size x size: 3 planar planes into out (3 * size^2 floats):
 * relief height 0..1 (0 the bottom of a joint), joint mask 0..1, variation -1..1. */
t2s_status t2s_matlib_render_relief(t2s_matlib *lib, uint32_t i, uint32_t size, float *out);
/* Candidate i's maps at size x size, both marked srgb = 1 (data written as they are): normal, the
 * tangent-space normal map of glTF (rgb = 0.5 + 0.5 n, +x along u, +y against v: up the image)
 * from the relief with wrapped central differences; rough_metal, glTF's metallicRoughness
 * (g = roughness, b = metallic, r = 1). User images: t2s_mat_user_maps_render on the host. */
t2s_status t2s_matlib_render_pbr(t2s_matlib *lib, uint32_t i, uint32_t size, t2s_image *normal, t2s_image *rough_metal);
/* glTF metallicFactor for candidate i's rough_metal map: 1 for a user image whose map (or value)
 * has some metallic, else 0 (the map's blue is 0 then anyway). */
float t2s_matlib_metallic_factor(const t2s_matlib *lib, uint32_t i);
/* The normal map of a periodic height field h (size^2, 0..1, times depth_m metres) whose texels
 * are texel_m metres apart, into normal (size x size, allocated). */
void t2s_mat_normal_from_height(const float *h, uint32_t size, float texel_m, float depth_m, t2s_image *normal);

/* Plain C reference of the shader for the brick family and the tint (materials_ref.c):
 * out = 3 * size * size planar floats. Other families: T2S_E_USAGE. */
t2s_status t2s_matlib_ref(const uint32_t *params, uint32_t size, float *out);
/* The same for the pbr variant's planes (brick only; t2s_matlib_render_relief's layout). */
t2s_status t2s_matlib_relief_ref(const uint32_t *params, uint32_t size, float *out);

#endif

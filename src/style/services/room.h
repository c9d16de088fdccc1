/* The room service: the structure elements' look and the material library, for every stage
 * and the export. It knows nothing of the stages: stage 1 (stage_structure*.c) fills
 * c->structure[j] (material index, score, name) and calls stz_structure_reset after a change;
 * the others read the look through these calls.
 *  - The library (style/materials/materials.h) is opened on first use (c->matlib) and closed with the
 *    context (stz_room_free).
 *  - Groups: the elements sharing one material (stz_structure_group).
 *  - Baking: an element with planar UVs in metres, subdivided so its texture can be baked into
 *    vertex colours for the renderer (the exported scene carries the real texture); the chosen
 *    texture and bake of each element are made on first use and kept in c->structure[j]. */
#ifndef T2S_STYLE_SERVICES_ROOM_H
#define T2S_STYLE_SERVICES_ROOM_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "io/image.h"
#include "io/mesh.h"
#include "style/materials/materials.h"

struct stz_ctx;

/* The material library of the job (opened on first use). */
t2s_status stz_room_library(struct stz_ctx *c, t2s_matlib **out);
/* Append the matched candidates of the target (sRGB) to lib: every untinted candidate that suits
 * a wall or a ceiling, white-balanced to the dominant colour of that surface's band, when a
 * per-channel gain within 1/8..8 reaches it (room.c);
 * `text2scene materials --matched-to IMG` shows them. */
t2s_status stz_add_matched(gpu_ctx *gpu, const t2s_image *target, t2s_matlib *lib);
/* Texture (full size, as the library renders it) and tile size in metres of library material
 * `index`, and its name. */
t2s_status stz_material_texture(struct stz_ctx *c, int index, t2s_image *img, float *tile_m);
t2s_status stz_material_name(struct stz_ctx *c, int index, char *name, size_t size);
/* The family of material `index`: t2s_matlib_family_name ("brick", "user"); "default" for -1,
 * "?" while the library is not open. */
const char *stz_material_family(const struct stz_ctx *c, int index);

/* The name of the group structure element j belongs to (its elements share one material): the
 * element's own name with structure.per_element, else its manifest "group", else its class. */
const char *stz_structure_group(const struct stz_ctx *c, uint32_t j);

/* Element j with planar UVs in metres, subdivided for baking (material independent). */
t2s_status stz_structure_bake_mesh(struct stz_ctx *c, uint32_t j, t2s_mesh *out);
/* The faces that bake mesh gets for a structure element m (its area at the bake density, at most
 * 200000, at least its own faces): what the renders of the room cost, and what the plan counts. */
uint32_t stz_structure_bake_faces(const t2s_mesh *m, int structure_size);
/* Vertex colours (nv*3 linear) of a bake mesh for a linear texture with tiles of tile_m metres. */
void stz_bake_colors(const t2s_mesh *bm, const t2s_image *tex, float tile_m, float *col);
/* Element j subdivided with its chosen material (c->structure[j].material; -1: the neutral
 * plaster) baked into vertex colours (linear, nv*3, malloc'd) for the renderer. */
t2s_status stz_structure_baked(struct stz_ctx *c, uint32_t j, t2s_mesh *mesh, float **colors);
/* The texture chosen for element j (linear, malloc'd) and the size of one tile in metres. */
t2s_status stz_structure_texture(struct stz_ctx *c, uint32_t j, t2s_image *img, float *tile_m);
/* The PBR maps of element j's chosen material as PNGs for the export (t2s_matlib_render_pbr at
 * the texture's size; the neutral plaster of material -1: its value noise as a faint relief). */
typedef struct stz_pbr_pngs {
    void *normal, *mr;
    size_t normal_size, mr_size;
    float roughness; /* the roughnessFactor: 1 (the map holds the roughness) */
    float metallic;  /* the metallicFactor: 1 where the map holds some metallic (a user image's), else 0 */
} stz_pbr_pngs;
t2s_status stz_structure_pbr(struct stz_ctx *c, uint32_t j, stz_pbr_pngs *out);
/* The same maps as images (normal: rgb = 0.5 + 0.5 n; metallic-roughness: green = roughness). */
t2s_status stz_structure_pbr_maps(struct stz_ctx *c, uint32_t j, t2s_image *nrm, t2s_image *mr);
void stz_pbr_pngs_free(stz_pbr_pngs *p);
/* Forget the texture and bake of element j (after its choice changed). */
void stz_structure_reset(struct stz_ctx *c, uint32_t j);

/* Every element's texture and bake, and the library. */
void stz_room_free(struct stz_ctx *c);

#endif

/* Textures from vertex colours: the compute rasterizer run in a mesh's own UV space.
 *
 * t2s_uv_rasterize draws the mesh with its uv as screen positions (orthographic, one view per
 * tile of at most T2S_UV_TILE² texels so a 4096² texture stays within the per-sample buffer
 * limits) and gives, for every texel centre, the triangle covering it and its barycentrics.
 * Ties on shared edges go to the lower triangle id (the visibility keys' atomicMin), so the
 * result is the same on every run. Texture convention as glTF: uv (0,0) is the top-left corner
 * of the image, v grows downwards, texel (x, y) has its centre at ((x+0.5)/size, (y+0.5)/size).
 *
 * t2s_uv_bake_colors fills every covered texel with the mesh's vertex colour interpolated at
 * its centre (exactly the colour the vertex-colour render shows at that surface point), then
 * dilates the colours outwards across the empty texels around the charts, so that bilinear
 * filtering and mipmaps never blend a chart with the empty background (no seams). */
#ifndef T2S_RENDER_UV_BAKE_H
#define T2S_RENDER_UV_BAKE_H

#include <stdint.h>

#include "core/status.h"
#include "gpu/gpu.h"
#include "io/image.h"
#include "io/mesh.h"
#include "render/render.h"

#define T2S_UV_TILE 1024u

typedef struct t2s_uv_texels {
    uint32_t size;     /* texels per side */
    uint32_t *tri;     /* size*size: covering triangle, UINT32_MAX where none */
    float *bary;       /* size*size*2: lambda0, lambda1 of that triangle (lambda2 = 1 - both) */
    uint32_t covered;  /* texels with a triangle */
} t2s_uv_texels;

/* m->uv required (values outside [0,1] are simply not drawn). */
t2s_status t2s_uv_rasterize(gpu_ctx *g, const t2s_mesh *m, uint32_t size, t2s_uv_texels *out);
void t2s_uv_texels_free(t2s_uv_texels *t);

/* m->uv and m->col required. out: linear RGBA image size×size, alpha 1 everywhere; texels
 * farther than dilate_px from every chart take the mean colour. covered_share (may be NULL):
 * the share of texels a triangle covers. */
t2s_status t2s_uv_bake_colors(gpu_ctx *g, const t2s_mesh *m, uint32_t size, uint32_t dilate_px, t2s_image *out,
                              float *covered_share);

/* Per-triangle planar maps that make the renderer's texture lookup (t2s_render_material,
 * mode 0) read a uv-mapped texture: on triangle f, u = dot(p, axis_u) + w is exactly the
 * interpolated uv (the plane through its three corners, constant along the normal), for a w×h
 * texture at tex_off (uv 1 = the texture's width; the lookup repeats, as glTF's default
 * sampler does). glTF's v-down convention matches the texel buffer's row 0 = v 0.
 * mats: m->nf entries. */
void t2s_render_materials_from_uv(const t2s_mesh *m, uint32_t tex_off, uint32_t tex_w, uint32_t tex_h,
                                  t2s_render_material *mats);

#endif

/* Plain C reference of the rasterizer and shading (same math as the shaders, one thread):
 * the tests' oracle and the bench's CPU baseline. */
#ifndef T2S_RENDER_RENDER_REF_H
#define T2S_RENDER_RENDER_REF_H

#include <stdint.h>

#include "core/status.h"
#include "render/render.h"

typedef struct t2s_ref_geom {
    uint32_t nv, nf;
    const float *pos, *nrm, *col; /* nv*3 each; col linear */
    const uint32_t *tri;          /* nf*3 */
    /* PBR shading (t2s_render_record_pbr), all NULL for the plain one: material per triangle
     * (UINT32_MAX: none), the materials, their 4-float texel maps */
    const uint32_t *tri_pbr;
    const t2s_render_material *pbr_mats;
    const float *pbr_texels;
} t2s_ref_geom;

/* Visibility: per sample (n_view x h*ss x w*ss) the triangle (UINT32_MAX: none) and lambda
 * (3 floats per sample). lambda may be NULL. */
t2s_status t2s_render_ref_visibility(const t2s_ref_geom *g, const t2s_render_view *views, uint32_t n_view,
                                     uint32_t w, uint32_t h, uint32_t ss, const t2s_render_opts *o,
                                     uint32_t *tri_out, float *lambda_out);
/* Full render: img n_view*3*h*w sRGB planar, mask n_view*h*w (may be NULL). bgimg may be NULL. */
t2s_status t2s_render_ref(const t2s_ref_geom *g, const t2s_render_view *views, uint32_t n_view, uint32_t w,
                          uint32_t h, uint32_t ss, const t2s_render_opts *o, const float *bgimg, float *img,
                          float *mask);

#endif

/* One call that renders a mesh from a few views into host images, with vertex colours or with
 * a uv-mapped base-colour texture and, where given, its normal and roughness maps (for tools,
 * tests and the output stills, not a training loop). The texture goes through the renderer's own texture lookup (t2s_render_materials_from_uv:
 * bilinear, repeating, like glTF's default sampler without mipmaps). */
#ifndef T2S_RENDER_RENDER_SIMPLE_H
#define T2S_RENDER_RENDER_SIMPLE_H

#include "core/status.h"
#include "gpu/gpu.h"
#include "io/image.h"
#include "io/mesh.h"
#include "render/render.h"

/* The look of a mesh: vertex colours and/or textures. Face f reads textures[face_texture[f]]
 * at its uv (m->uv required), or, where face_texture is NULL or says -1, the vertex colours col3
 * (nv*3 linear; NULL: grey 0.7). Textures may be linear or sRGB. */
typedef struct t2s_render_look {
    const float *col3;
    const t2s_image *const *textures;
    uint32_t n_textures;
    const int32_t *face_texture;   /* nf entries, or NULL: every face textures[0] when there is one */
    /* PBR shading (t2s_render_record_pbr): per texture its tangent-space normal map (glTF's
     * encoding, rgb = 0.5 + 0.5 n) and metallic-roughness map (green = roughness), parallel to
     * textures. NULL arrays or entries: none; a texture with either map is shaded with both (the
     * missing one flat, or roughness 1, glTF's defaults), one without with the plain shading. */
    const t2s_image *const *normal_maps;
    const t2s_image *const *mr_maps;
} t2s_render_look;

/* out: n_view*3*size*size floats (sRGB, the layout of render.h); mask (may be NULL):
 * n_view*size*size coverage. */
t2s_status t2s_render_mesh_images(gpu_ctx *g, const t2s_mesh *m, const t2s_render_look *look,
                                  const t2s_render_view *views, uint32_t n_view, uint32_t size, uint32_t ss,
                                  float *out, float *mask);

#endif

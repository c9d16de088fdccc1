/* Differentiable compute rasterizer (GLSL compute, not the graphics pipeline).
 *
 * Data flow for one view set (B views of fixed geometry, W x H output, ss x ss samples/pixel):
 *   t2s_render_record_visibility   fill keys; raster (per triangle x view; small boxes inline,
 *                                  big ones split into row chunks); raster_chunks; vis_bary.
 *                                  Result per sample: triangle id, perspective-correct
 *                                  barycentrics and the light factor (ambient + diffuse *
 *                                  max(0, n.l): fixed for fixed geometry, so the lighting
 *                                  options are taken here and the per-step passes only gather
 *                                  colours). Record once per view set (or per step when the
 *                                  positions change, e.g. the displacement branch).
 *   t2s_render_record_shade        per output pixel: interpolate colour and normal, shade
 *                                  (Text2Mesh: colour * (ambient + diffuse * max(0, n.l)),
 *                                  clamped), background, box-filter resolve, sRGB encode.
 *   t2s_render_record_pbr          (optional, output renders) normal and roughness maps: the
 *                                  bent normal's light factor and a specular highlight.
 *   t2s_render_record_backward     dL/d(sRGB image) -> dL/d(vertex colour) (N x 3) and, when
 *                                  asked, dL/d(vertex offset along the normal) (N).
 *
 * Images: B x 3 x H x W planar float32, row 0 at the top, sRGB-encoded values in [0,1]
 * (index ((b*3 + c)*H + y)*W + x). Colours are linear everywhere inside: vertex colours,
 * background colours and images, the shading and the ss x ss box filter all work in linear
 * RGB; the sRGB transfer function is applied exactly once, in shaders/render/shade.comp, to
 * the resolved pixel (and its derivative at that value in shade_bwd.comp).
 * The coverage mask is B x H x W: fraction of the pixel's samples that hit the mesh.
 *
 * Determinism: the visibility keys use 64-bit atomicMin (order-independent); every gradient
 * scatter is a fixed-point int64 atomicAdd of round(g * scale) (integer addition is
 * associative), converted to float afterwards. Default scale 2^32: resolution 2.3e-10 per
 * contribution, accumulated magnitudes up to 2^31 (2.1e9) per entry.
 *
 * Displacement gradient: positions are p = p0 + d * dir. dL/dd is taken through the
 * barycentrics with the visibility held fixed (each sample keeps its triangle; vertex motion
 * in screen space changes lambda, as in nvdiffrast's interpolate backward). There are no
 * silhouette/visibility gradients, and shading normals are the given vertex normals (they
 * are not recomputed from displaced positions).
 *
 * Views are in world space; geometry is uploaded in world space (one merged mesh per scene).
 * Large view sets are split into groups whose per-sample buffers fit maxStorageBufferRange.
 */
#ifndef T2S_RENDER_RENDER_H
#define T2S_RENDER_RENDER_H

#include <stdint.h>

#include "core/status.h"
#include "gpu/gpu.h"
#include "io/mesh.h"

/* One view, as the shaders read it (std430, 176 bytes; struct View in render_common.glsl). */
typedef struct t2s_render_view {
    float mvp[16];    /* column-major world -> clip, OpenGL conventions (clip.w = view depth) */
    float view[16];   /* column-major world -> camera (rigid) */
    float bg_a[4];    /* solid/checker colour A (linear); noise: mean (sRGB) */
    float bg_b[4];    /* checker colour B (linear); noise: x = sigma (sRGB units) */
    uint32_t bg_i[4]; /* x: t2s_bg_kind, y: noise seed, z: checker cell (output px) / image index */
} t2s_render_view;

typedef enum t2s_bg_kind {
    T2S_BG_SOLID = 0,   /* white, black, any colour */
    T2S_BG_CHECKER = 1,
    T2S_BG_NOISE = 2,   /* Gaussian per pixel and channel, drawn in sRGB, clamped */
    T2S_BG_IMAGE = 3    /* image bg_i.z of the background-image buffer (3 x H x W linear each) */
} t2s_bg_kind;

void t2s_render_view_bg_solid(t2s_render_view *v, float r, float g, float b);
void t2s_render_view_bg_checker(t2s_render_view *v, const float a[3], const float b[3], uint32_t cell_px);
void t2s_render_view_bg_noise(t2s_render_view *v, float mean_srgb, float sigma_srgb, uint32_t seed);
void t2s_render_view_bg_image(t2s_render_view *v, uint32_t index);

/* Geometry on the device. */
typedef struct t2s_render_geom {
    uint32_t nv, nf;
    gpu_buf pos;   /* nv*3 float, world space */
    gpu_buf nrm;   /* nv*3 float, unit vertex normals (shading, displacement direction) */
    gpu_buf tri;   /* nf*3 uint32 */
} t2s_render_geom;

/* Upload a mesh; vertex normals are the mesh's own, or area-weighted face normals when absent. */
t2s_status t2s_render_geom_upload(gpu_ctx *g, const t2s_mesh *m, t2s_render_geom *out);
void t2s_render_geom_free(gpu_ctx *g, t2s_render_geom *geom);
/* Area-weighted vertex normals on the host (nrm: nv*3). */
void t2s_mesh_vertex_normals(const t2s_mesh *m, float *nrm);

typedef struct t2s_render_opts {
    float near;            /* per-sample near plane on view depth (default 0.01) */
    int cull_backfaces;    /* default 0: both sides are drawn (rooms are seen from inside) */
    float ambient, diffuse;/* default 0.45, 0.6 */
    float light[3];        /* camera-space direction towards the light, default (0.2, 0.4, 1) */
    float grad_scale;      /* fixed-point scale of the gradient scatters, default 2^32 */
    float spec_f0;         /* PBR highlight: reflectance at normal incidence, default 0.04 (dielectrics) */
    float rough_min;       /* PBR highlight: roughness floor, default 0.3 (docs/pbr.md, "In our renders") */
} t2s_render_opts;
void t2s_render_opts_default(t2s_render_opts *o);

/* The per-view-set state: view records and per-sample buffers. */
typedef struct t2s_viewset {
    gpu_ctx *gpu;
    uint32_t n_view, w, h, ss;
    gpu_buf views;            /* n_view t2s_render_view */
    uint32_t group_views, n_groups;
    gpu_buf *vis, *bary;      /* per group: uint64 keys / uvec4 (tri, lambda0, lambda1, light) per sample */
    gpu_buf *chunks, *counter;/* per group: big-triangle row chunks and their counter */
    uint32_t chunk_cap;       /* chunks per group */
    gpu_buf dummy;            /* bound where an optional buffer is absent */
    gpu_buf mask_scratch;     /* coverage written here when the caller wants none */
    gpu_buf *albedo;          /* per group, per sample texture colour (t2s_viewset_enable_textures) */
    int use_albedo;           /* set once t2s_render_record_textures has been recorded */
    gpu_buf *spec;            /* per group, per sample PBR highlight (t2s_viewset_enable_pbr) */
    int use_spec;             /* set once t2s_render_record_pbr has been recorded */
} t2s_viewset;

t2s_status t2s_viewset_create(gpu_ctx *g, uint32_t n_view, uint32_t w, uint32_t h, uint32_t ss, t2s_viewset *out);
/* Same with at most max_group views per group (0: as many as fit; tests use small groups). */
t2s_status t2s_viewset_create_grouped(gpu_ctx *g, uint32_t n_view, uint32_t w, uint32_t h, uint32_t ss,
                                      uint32_t max_group, t2s_viewset *out);
void t2s_viewset_destroy(t2s_viewset *vs);
t2s_status t2s_viewset_set_views(t2s_viewset *vs, const t2s_render_view *views);

/* Record the visibility pass (keys cleared inside). */
void t2s_render_record_visibility(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom,
                                  const t2s_render_opts *o);
/* Run the visibility pass now; when big triangles overflowed the chunk list the capacity grows
 * and it runs again (so sequences recorded afterwards are large enough). */
t2s_status t2s_render_visibility(t2s_viewset *vs, const t2s_render_geom *geom, const t2s_render_opts *o);
/* 0 when the last visibility run fitted; otherwise the chunk capacity it needed. */
t2s_status t2s_render_chunk_overflow(const t2s_viewset *vs, uint32_t *needed);

/* Record shading. col: nv*3 linear float; bgimg: background images or a null gpu_buf;
 * img: n_view*3*h*w floats (sRGB out); mask: n_view*h*w floats or a null gpu_buf. */
void t2s_render_record_shade(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf col,
                             gpu_buf bgimg, gpu_buf img, gpu_buf mask, const t2s_render_opts *o);

/* Scratch for the backward pass: fixed-point accumulators. */
typedef struct t2s_render_grad {
    uint32_t nv;
    int disp;
    gpu_buf gcol_fixed; /* nv*3 int64 */
    gpu_buf gpos_fixed; /* nv*3 int64 when disp */
} t2s_render_grad;
t2s_status t2s_render_grad_alloc(gpu_ctx *g, uint32_t nv, int disp, t2s_render_grad *out);
void t2s_render_grad_free(gpu_ctx *g, t2s_render_grad *gr);

/* Record the backward pass: clears the accumulators, scatters, converts. gimg: dL/d(img) in
 * the layout of img. gcol: nv*3 floats (written). goff: nv floats (written) when gr->disp,
 * else ignored (dL/d offset along geom->nrm). */
void t2s_render_record_backward(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf col,
                                gpu_buf bgimg, gpu_buf gimg, const t2s_render_grad *gr, gpu_buf gcol, gpu_buf goff,
                                const t2s_render_opts *o);

/* Structure materials: textured triangles take their colour from a texture at planar or
 * triplanar UVs of the world position (bilinear, repeating) instead of vertex colours; they get
 * no colour gradient. std430, 48 bytes (Material in shaders/render/texture_samples.comp). */
typedef struct t2s_render_material {
    uint32_t tex_off;   /* first float of the texture in the texel buffer (RGB linear, row-major) */
    uint32_t tex_w, tex_h;
    uint32_t mode;      /* 0 planar: u = dot(p, axis_u.xyz) + axis_u.w, v likewise;
                           1 triplanar: axis_u[0] = tiles per world unit, blend by |n|^4 */
    float axis_u[4], axis_v[4];
} t2s_render_material;
/* Allocate the per-sample texture colours of a view set (16 bytes per sample). */
t2s_status t2s_viewset_enable_textures(t2s_viewset *vs);
/* Record the texture lookup (after the visibility pass; once per view set and texture choice).
 * tri_mat: nf uint32 material index per triangle (UINT32_MAX: vertex colour); materials:
 * t2s_render_material array; texels: float RGB. Shading recorded afterwards uses it. */
void t2s_render_record_textures(gpu_seq *s, t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf tri_mat,
                                gpu_buf materials, gpu_buf texels);

/* PBR shading (docs/pbr.md, "In our renders"): triangles with a normal and roughness map get
 * the normal bent by the tangent-space normal map (tangent frame from the planar map's u and v
 * axes, glTF's convention) in the light factor, and a white normalised Blinn-Phong highlight
 * with the map's roughness added to the shaded value: clamp(c * L' + S, 0, 1). The pass
 * overwrites the light factors the visibility pass stored, so it is recorded after every
 * visibility pass it should apply to. The colour gradient goes through L' and the clamp; the
 * maps are constants (no gradient), and the displacement backward refuses a PBR view set.
 * tri_pbr: nf uint32 material index per triangle (UINT32_MAX: plain shading); materials:
 * t2s_render_material whose tex_off is the first float of a map of 4 floats per texel
 * (tangent-space normal x, y, z in -1..1, roughness 0..1) in texels. */
t2s_status t2s_viewset_enable_pbr(t2s_viewset *vs);
void t2s_render_record_pbr(gpu_seq *s, t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf tri_pbr,
                           gpu_buf materials, gpu_buf texels, const t2s_render_opts *o);

/* Displacement forward: pos = p0 + off * dir (all on the device, nv vertices). */
void t2s_render_record_displace(gpu_seq *s, uint32_t nv, gpu_buf p0, gpu_buf dir, gpu_buf off, gpu_buf pos);

/* A range [byte_off, byte_off+bytes) of b that can be bound: starts at the aligned offset
 * at or below it; *elem_base = the 4-byte words between that start and byte_off. */
gpu_buf t2s_render_bind_range(const gpu_ctx *g, gpu_buf b, uint64_t byte_off, uint64_t bytes, uint32_t *elem_base);

#endif

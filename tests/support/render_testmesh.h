/* Small meshes and view helpers for the render tests (header-only, static). */
#ifndef T2S_RENDER_TESTMESH_H
#define T2S_RENDER_TESTMESH_H

#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdlib.h>
#include <string.h>

#include "io/mesh.h"
#include "render/camera.h"
#include "render/render.h"
#include "render/render_ref.h"
#include "io/image.h"

static inline void tm_alloc(t2s_mesh *m, uint32_t nv, uint32_t nf)
{
    memset(m, 0, sizeof *m);
    m->nv = nv;
    m->nf = nf;
    m->pos = calloc((size_t)nv * 3, sizeof(float));
    m->col = calloc((size_t)nv * 4, sizeof(float));
    m->tri = calloc((size_t)nf * 3, sizeof(uint32_t));
}

/* quad [-s,s]^2 in the plane z = z0, facing +z */
static inline void tm_quad(t2s_mesh *m, float s, float z0)
{
    tm_alloc(m, 4, 2);
    float p[12] = {-s, -s, z0, s, -s, z0, s, s, z0, -s, s, z0};
    uint32_t t[6] = {0, 1, 2, 0, 2, 3};
    memcpy(m->pos, p, sizeof p);
    memcpy(m->tri, t, sizeof t);
}

/* axis-aligned cube [-s,s]^3, 8 shared vertices, 12 triangles wound outwards */
static inline void tm_cube(t2s_mesh *m, float s)
{
    tm_alloc(m, 8, 12);
    for (uint32_t i = 0; i < 8; i++) {
        m->pos[3 * i] = (i & 1) ? s : -s;
        m->pos[3 * i + 1] = (i & 2) ? s : -s;
        m->pos[3 * i + 2] = (i & 4) ? s : -s;
    }
    static const uint32_t t[36] = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                   2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    memcpy(m->tri, t, sizeof t);
}

/* UV sphere of radius r: (rings-1)*segs+2 vertices */
static inline void tm_sphere(t2s_mesh *m, float r, uint32_t rings, uint32_t segs)
{
    uint32_t nv = (rings - 1) * segs + 2, nf = 2 * segs * (rings - 1);
    tm_alloc(m, nv, nf);
    m->pos[1] = r;
    for (uint32_t i = 1; i < rings; i++)
        for (uint32_t j = 0; j < segs; j++) {
            float th = (float)M_PI * i / rings, ph = 2.0f * (float)M_PI * j / segs;
            float *p = m->pos + 3 * (1 + (i - 1) * segs + j);
            p[0] = r * sinf(th) * sinf(ph);
            p[1] = r * cosf(th);
            p[2] = r * sinf(th) * cosf(ph);
        }
    m->pos[3 * (nv - 1) + 1] = -r;
    uint32_t f = 0;
    for (uint32_t j = 0; j < segs; j++) {
        uint32_t a = 1 + j, b = 1 + (j + 1) % segs;
        m->tri[3 * f] = 0; m->tri[3 * f + 1] = a; m->tri[3 * f + 2] = b; f++;
        uint32_t c = 1 + (rings - 2) * segs + j, d = 1 + (rings - 2) * segs + (j + 1) % segs;
        m->tri[3 * f] = nv - 1; m->tri[3 * f + 1] = d; m->tri[3 * f + 2] = c; f++;
    }
    for (uint32_t i = 1; i + 1 < rings; i++)
        for (uint32_t j = 0; j < segs; j++) {
            uint32_t a = 1 + (i - 1) * segs + j, b = 1 + (i - 1) * segs + (j + 1) % segs;
            uint32_t c = a + segs, d = b + segs;
            m->tri[3 * f] = a; m->tri[3 * f + 1] = c; m->tri[3 * f + 2] = b; f++;
            m->tri[3 * f] = b; m->tri[3 * f + 1] = c; m->tri[3 * f + 2] = d; f++;
        }
}

static inline void tm_view(t2s_render_view *v, float ex, float ey, float ez, float fov_deg, float near)
{
    t2s_camera c;
    memset(&c, 0, sizeof c);
    c.eye[0] = ex; c.eye[1] = ey; c.eye[2] = ez;
    c.up[1] = 1;
    c.fov_y = fov_deg * (float)M_PI / 180.0f;
    t2s_render_view_from_camera(&c, 1.0f, near, 100.0f, v);
}

/* World-space ray through the centre of sample pixel (sx, sy) of an sw x sh grid. */
static inline void tm_ray(const float eye[3], float fov_deg, const float fwd_target[3], uint32_t sx, uint32_t sy, uint32_t sw,
                   uint32_t sh, float dir[3], float fwd_out[3])
{
    float f[3] = {fwd_target[0] - eye[0], fwd_target[1] - eye[1], fwd_target[2] - eye[2]};
    float fl = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; i++) f[i] /= fl;
    float up[3] = {0, 1, 0}, r[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
    float rl = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int i = 0; i < 3; i++) r[i] /= rl;
    float u[3] = {r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
    float t = tanf(fov_deg * (float)M_PI / 360.0f);
    float px = (2.0f * sx + 1.0f) / sw - 1.0f, py = 1.0f - (2.0f * sy + 1.0f) / sh;
    for (int i = 0; i < 3; i++) dir[i] = f[i] + px * t * r[i] + py * t * u[i];
    memcpy(fwd_out, f, sizeof f);
}

static inline t2s_ref_geom tm_ref_geom(const t2s_mesh *m, const float *nrm, const float *col3)
{
    t2s_ref_geom g = {m->nv, m->nf, m->pos, nrm, col3, m->tri, NULL, NULL, NULL};
    return g;
}

/* PBR maps for the shading tests: two materials of TM_PBR_W x TM_PBR_H texels (tangent-space
 * normals tilted up to ~30 degrees, roughness in rough_lo..rough_hi), 0 planar (u along x, v
 * against y, 2 tiles per unit), 1 triplanar; triangle f gets material f % 3 (2: none). */
enum { TM_PBR_W = 7, TM_PBR_H = 5 };
typedef struct tm_pbr {
    uint32_t *tri_pbr;
    t2s_render_material mats[2];
    float texels[2 * 4 * TM_PBR_W * TM_PBR_H];
} tm_pbr;

static inline void tm_pbr_make(tm_pbr *p, uint32_t nf, float rough_lo, float rough_hi, uint32_t seed)
{
    uint32_t x = seed * 2654435761u + 1u;
    for (int i = 0; i < 2 * TM_PBR_W * TM_PBR_H; i++) {
        float r[3];
        for (int k = 0; k < 3; k++) x = x * 1664525u + 1013904223u, r[k] = (float)(x >> 8) / 16777216.0f;
        float nx = r[0] - 0.5f, ny = r[1] - 0.5f, len = sqrtf(nx * nx + ny * ny + 1.0f);
        float *t = p->texels + 4 * i;
        t[0] = nx / len, t[1] = ny / len, t[2] = 1.0f / len, t[3] = rough_lo + (rough_hi - rough_lo) * r[2];
    }
    const uint32_t n1 = 4 * TM_PBR_W * TM_PBR_H;
    p->mats[0] = (t2s_render_material){0, TM_PBR_W, TM_PBR_H, 0, {2, 0, 0.3f, 0.1f}, {0, -2, 0, 0.4f}};
    p->mats[1] = (t2s_render_material){n1, TM_PBR_W, TM_PBR_H, 1, {1.5f, 0, 0, 0}, {0, 0, 0, 0}};
    p->tri_pbr = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    for (uint32_t f = 0; f < nf; f++) p->tri_pbr[f] = f % 3 == 2 ? UINT32_MAX : f % 3;
}

#endif

/* The detail stage's learned displacement as a tangent-space normal map on the object's own
 * topology: the textured export keeps the object's faces and atlas and bakes, per texel, the
 * normal of the displaced subdivided surface relative to the undisplaced one, in the frame the
 * glb exporter writes (io/mesh.h: t2s_mesh_unit_normals, t2s_mesh_unit_tangents).
 *
 * The displaced surface is p + d n (d the offset along the unit normal, linear over each small
 * triangle of the subdivision); its normal is n - grad d to first order (the height-field bump,
 * the curvature term d dn dropped: offsets are a few millimetres on objects of metres). grad d is
 * taken per small triangle, area-averaged at its vertices so the map is smooth, and projected on
 * the export frame: tangent-space normal normalize(-grad d . t, -grad d . b, 1) with
 * b = cross(n, t) w (glTF: +y up the image). Where d is constant (0 in particular) it is exactly
 * (0, 0, 1). */
#ifndef T2S_STYLE_SERVICES_RELIEF_H
#define T2S_STYLE_SERVICES_RELIEF_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

/* Barycentric coordinates of q (on the plane of a, b, c) in triangle abc. */
void stz_barycentric(const float *a, const float *b, const float *c, const float *q, double l[3]);

/* atlas: the exported mesh (pos, uv, nrm as written; face f is the input face f).
 * sub: its subdivision, undisplaced (same frame as atlas->pos), face_map: sub face -> atlas face.
 * offset: sub->nv offsets along the normal (atlas units). rgba: 4 floats per corner of every
 * sub triangle in order (corner k of triangle t at 3t + k): 0.5 + 0.5 n_tangent, alpha 1, the
 * vertex colours of the soup that t2s_uv_bake_colors turns into the map. */
t2s_status stz_relief_corner_normals(const t2s_mesh *atlas, const t2s_mesh *sub, const uint32_t *face_map,
                                     const float *offset, float *rgba);

/* Offsets of a displaced copy of sub (same vertices in the same order, every vertex moved along
 * its normal): the signed distance of each displaced vertex from its undisplaced one, the sign
 * from the vertex normal of sub (n: sub->nv*3, any length). */
void stz_relief_offsets(const t2s_mesh *sub, const float *n, const t2s_mesh *displaced, float *offset);

#endif

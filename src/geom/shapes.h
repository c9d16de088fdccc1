/* Small procedural meshes with known geometry, for tests and benchmarks. All outward-oriented,
 * malloc'd t2s_mesh (free with t2s_mesh_free). */
#ifndef T2S_GEOM_SHAPES_H
#define T2S_GEOM_SHAPES_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

/* Unit-radius icosphere: 20 * 4^level faces, 10 * 4^level + 2 vertices. */
t2s_status t2s_shape_icosphere(uint32_t level, t2s_mesh *out);
/* Flat square [0,w] x [0,w] in z = 0, n x n cells, each split into 2 triangles along
 * alternating diagonals. */
t2s_status t2s_shape_grid(uint32_t n, float w, t2s_mesh *out);
/* Rectangle p0 + s·u + t·v (s, t in [0, 1]), nu x nv cells split along the same diagonal. */
t2s_status t2s_shape_rect(const float p0[3], const float u[3], const float v[3], uint32_t nu, uint32_t nv, t2s_mesh *out);
/* Torus with major radius R, minor r, nu x nv quads (2 nu nv faces, nu nv vertices). */
t2s_status t2s_shape_torus(uint32_t nu, uint32_t nv, float R, float r, t2s_mesh *out);
/* Closed axis-aligned box [lo, hi], each face an n x n grid (welded). */
t2s_status t2s_shape_box(const float lo[3], const float hi[3], uint32_t n, t2s_mesh *out);
/* Append b to a (vertex indices shifted). */
t2s_status t2s_shape_append(t2s_mesh *a, const t2s_mesh *b);

#endif

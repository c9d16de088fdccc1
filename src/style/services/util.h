/* Small pieces the stages share: meshes split by group (so a per-group colour is a per-vertex
 * colour), scene and object framing. */
#ifndef T2S_STYLE_SERVICES_UTIL_H
#define T2S_STYLE_SERVICES_UTIL_H

#include <stdint.h>

#include "core/status.h"
#include "geom/subdivide.h"
#include "io/mesh.h"

/* Copy of m whose vertices are duplicated wherever faces of different groups meet: every
 * vertex belongs to exactly one group (group_of_vertex, nv entries, malloc'd). Face order and
 * count are kept; out->face_group = group_of_face. */
t2s_status stz_split_by_group(const t2s_mesh *m, const uint32_t *group_of_face, t2s_mesh *out,
                              uint32_t **group_of_vertex);
/* The detail stage's mesh of an object: split by part, then subdivided to at least `faces`
 * faces (face_map: small face -> face of m). Deterministic, so the export can make it again. */
t2s_status stz_subdivide_by_part(const t2s_mesh *m, const uint32_t *part_of_face, uint32_t faces, t2s_subdiv *out);
/* Centre and radius (half the bounding-box diagonal) of a mesh. */
void stz_mesh_frame(const t2s_mesh *m, float center[3], float *radius);

/* Per-face planar UVs (each face projected along its dominant axis), one texture tile per
 * tile_m metres; every face gets its own three vertices (with the face normal). */
t2s_status stz_planar_uv_mesh(const t2s_mesh *in, float tile_m, t2s_mesh *out);

#endif

/* Subdivision for detail stylization: split the longest edge at its midpoint (every triangle
 * around it splits in two), again and again, until the mesh has at least target_faces faces.
 * The shape does not change (new vertices lie on old edges), large flat triangles get interior
 * vertices first, and the triangle quality never drops below that of a longest-edge bisection.
 * Vertex attributes (normal, uv, colour) are interpolated; face_group is inherited. */
#ifndef T2S_GEOM_SUBDIVIDE_H
#define T2S_GEOM_SUBDIVIDE_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

#define T2S_SUBDIVIDE_DEFAULT_FACES 120000u

typedef struct t2s_subdiv {
    t2s_mesh mesh;
    uint32_t *face_map;   /* mesh.nf: new face -> face of the input mesh */
    uint32_t splits;      /* edges split */
    float max_edge_before, max_edge_after;
} t2s_subdiv;

/* A mesh that already has target_faces or more comes back as a copy with an identity map. */
t2s_status t2s_geom_subdivide(const t2s_mesh *in, uint32_t target_faces, t2s_subdiv *out);
void t2s_subdiv_free(t2s_subdiv *s);

#endif

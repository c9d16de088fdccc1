/* A triangle mesh on the host, as loaded (face order of the input file preserved).
 * All attribute arrays are malloc'd; optional ones are NULL when absent. */
#ifndef T2S_IO_MESH_H
#define T2S_IO_MESH_H

#include <stdint.h>

#include "core/status.h"

typedef struct t2s_mesh {
    uint32_t nv;       /* vertices */
    uint32_t nf;       /* triangles */
    float *pos;        /* nv*3, world or model units as loaded */
    float *nrm;        /* nv*3 or NULL */
    float *uv;         /* nv*2 or NULL */
    float *col;        /* nv*4 linear RGBA in [0,1], or NULL */
    uint32_t *tri;     /* nf*3 vertex indices */
    uint32_t *face_group; /* nf entries or NULL: which input primitive/group a face came from */
} t2s_mesh;

void t2s_mesh_free(t2s_mesh *m);
/* Deep copy. */
t2s_status t2s_mesh_copy(const t2s_mesh *src, t2s_mesh *dst);
/* Check indices in range, positions finite, at least one triangle; error names `what`. */
t2s_status t2s_mesh_validate(const t2s_mesh *m, const char *what);
/* Axis-aligned bounds. */
void t2s_mesh_bounds(const t2s_mesh *m, float lo[3], float hi[3]);

/* The frame the glb exporter writes (src/io/mesh_frame.c), malloc'd, NULL when out of memory.
 * Normals nv*3: the mesh's own where usable, else area-weighted face normals, else +z.
 * Tangents nv*4 (needs uv): per-triangle dP/du summed per vertex, Gram-Schmidt against the unit
 * normals n, w = +-1 so that cross(n, t) * w runs against dP/dv (glTF's bitangent points up the
 * image); a vertex without a usable direction gets any unit vector perpendicular to n. */
float *t2s_mesh_unit_normals(const t2s_mesh *m);
float *t2s_mesh_unit_tangents(const t2s_mesh *m, const float *n);

/* Load OFF, OBJ, glTF/GLB as one mesh (glTF: every triangle primitive of the default scene with
 * its world transform, in node/primitive order). Implemented in src/io/mesh_load.c. */
t2s_status t2s_mesh_load(const char *path, t2s_mesh *out);

#endif

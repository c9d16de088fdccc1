/* The face dual graph used by segmentation: one node per triangle, one arc per pair of faces
 * sharing an edge (every pair around a non-manifold edge). Per arc: the geodesic distance
 * between the face centroids unfolded across the shared edge, the dihedral term 1 - cos(alpha)
 * of the face normals, whether the crease is concave, and the shared edge length. */
#ifndef T2S_GEOM_DUAL_H
#define T2S_GEOM_DUAL_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef struct t2s_dual {
    uint32_t nf, narc;
    uint32_t *arc_f;     /* 2 per arc: faces (a < b) */
    float *geod;         /* per arc */
    float *omc;          /* per arc: 1 - cos(angle between face normals), in [0, 2] */
    uint8_t *concave;    /* per arc */
    float *len;          /* per arc: shared edge length */
    uint32_t *off;       /* nf+1: CSR over faces */
    uint32_t *nbr;       /* neighbour face per CSR slot */
    uint32_t *arc;       /* arc id per CSR slot */
    float *normal;       /* 3 per face, unit */
    float *centroid;     /* 3 per face */
    float *area;         /* per face */
} t2s_dual;

t2s_status t2s_dual_build(const t2s_mesh *m, t2s_dual *d);
void t2s_dual_free(t2s_dual *d);

#endif

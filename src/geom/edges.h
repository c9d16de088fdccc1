/* Unique undirected edges of a triangle list and the faces around each (any number: boundary
 * edges have one, manifold edges two, non-manifold edges more). Built by sorting, so the edge
 * order is deterministic (by smaller then larger vertex index). */
#ifndef T2S_GEOM_EDGES_H
#define T2S_GEOM_EDGES_H

#include <stdint.h>

#include "core/status.h"

typedef struct t2s_edges {
    uint32_t n;       /* edges */
    uint32_t *v;      /* 2 per edge, v[2e] < v[2e+1] */
    uint32_t *off;    /* n+1: faces of edge e are face[off[e] .. off[e+1]) in increasing order */
    uint32_t *face;
    uint32_t *fe;     /* 3 per triangle: edge of side k (vertices k, k+1 mod 3) */
} t2s_edges;

t2s_status t2s_edges_build(const uint32_t *tri, uint32_t nf, t2s_edges *out);
void t2s_edges_free(t2s_edges *e);
/* +1 when triangle t walks a->b (cyclically), -1 when it walks b->a, 0 when it lacks the edge. */
int t2s_tri_edge_dir(const uint32_t *t, uint32_t a, uint32_t b);

#define T2S_NONE 0xffffffffu

#endif

/* Minimum s-t cut by Dinic's algorithm (BFS level graph + blocking flow with an explicit stack,
 * so long augmenting paths cannot overflow the C stack). Used for the fuzzy-band refinement of
 * Katz–Tal segment boundaries; graphs there have up to ~1e5 nodes and are near-planar. */
#ifndef T2S_GEOM_MAXFLOW_H
#define T2S_GEOM_MAXFLOW_H

#include <stdint.h>

#include "core/status.h"

typedef struct t2s_flow_edge { uint32_t a, b; double cap; } t2s_flow_edge; /* undirected, cap both ways */

/* Nodes 0..n-1; s and t among them. On return side[v] = 1 for nodes on the source side of a
 * minimum cut (reachable from s in the residual graph), else 0. *flow gets the cut value. */
t2s_status t2s_min_cut(uint32_t n, const t2s_flow_edge *e, uint32_t ne, uint32_t s, uint32_t t, uint8_t *side,
                       double *flow);

#endif

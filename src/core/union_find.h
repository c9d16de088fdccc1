/* Union-find (disjoint sets) over 0..n-1 in a caller-owned array: parent[i] == i for a root.
 * Finding halves the path as it walks (every node visited points to its grandparent after).
 * A union keeps the smaller root index as the root: roots are the first member of their set in
 * index order, so callers may number sets by their first element and results do not depend on
 * the order merges were made in. No ranks or sizes: with this rule and path halving a find is
 * O(log n) amortised, and every caller's labels are these roots. */
#ifndef T2S_CORE_UNION_FIND_H
#define T2S_CORE_UNION_FIND_H

#include <stdint.h>

/* parent[i] = i for every i < n: n singleton sets. */
void t2s_uf_init(uint32_t *parent, uint32_t n);
/* The root of x's set. */
uint32_t t2s_uf_find(uint32_t *parent, uint32_t x);
/* Join the sets of a and b; returns the root of the joined set (the smaller of the two roots). */
uint32_t t2s_uf_union(uint32_t *parent, uint32_t a, uint32_t b);
/* Hang root `child` under root `root` (both must be roots; the caller decides which survives,
 * e.g. the region a greedy merge keeps). */
static inline void t2s_uf_link(uint32_t *parent, uint32_t root, uint32_t child) { parent[child] = root; }

#endif

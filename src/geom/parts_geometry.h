/* Part discovery without CLIP (stage 2, colour-only mode): merge the super-segments of an object
 * by geometry and by the groups the file names, instead of by optimised colours (the histogram
 * term gives every fragment about the same colour, so ΔE merging left hundreds of fragments).
 *
 * A region adjacency graph over the segments of the welded mesh (t2s_clean): two segments of one
 * named group are linked when they share an edge (boundary length, concavity along it), when
 * they lie against each other without being welded (contact within contact_tol of the object's
 * diagonal), or by proximity (a minimum spanning tree plus the knn nearest by bounding-box gap
 * inside each group, rebuilt as each phase begins, so every group can always be merged down to
 * one part). Segments of two different named groups are never linked: the designer's part
 * boundaries stay. Merging is greedy, lowest key first from a binary heap, the keys of the merged
 * segment's links recomputed after every merge:
 *   tier 0  tiny segments (below tiny_area of the object's area), smallest first, each into its
 *           best neighbour (the weakest boundary; one it touches before one it lies against
 *           before one nearby);
 *   tier 1  weak boundaries (strength below `weak`: neither a concave crease nor a neck), and
 *           copies (alike disjoint pieces attached to nothing else: legs, doors), weakest first;
 *   tier 2  the rest, only while the count is above the budget (2 × the named groups, 16 when
 *           the file names at most one), by strength plus a size term (small segments first).
 * So it stops within the budget with no tiny segment and no weak boundary left (tiny segments
 * alone in their group stay). See parts_geometry.c for the strengths and why they are so. */
#ifndef T2S_GEOM_PARTS_GEOMETRY_H
#define T2S_GEOM_PARTS_GEOMETRY_H

#include <stdint.h>

#include "core/status.h"
#include "geom/clean.h"
#include "io/mesh.h"

typedef struct t2s_parts_geo_opts {
    uint32_t budget;       /* most parts; 0 = 2 × the named groups present, 16 when ≤ 1 */
    double tiny_area;      /* tier 0 below this fraction of the object's area (0.01) */
    double weak;           /* tier 1 below this boundary strength, in [0, 1] (0.3) */
    double crease_scale;   /* AngDist at which an arc is half a boundary: 1 - cos 30° (0.134) */
    double eta_convex;     /* AngDist weight of convex arcs, as Katz–Tal's eta (0.03) */
    double neck_ratio;     /* boundary length / the wider side's width below which it is a neck (0.5) */
    double size_weight;    /* tier 2: key = strength + size_weight * sqrt(smaller area fraction) (0.5) */
    double similarity;     /* disjoint pieces: weight of how unlike they are, next to their gap (1) */
    double contact_tol;    /* disjoint pieces closer than this fraction of the diagonal touch (0.005) */
    double contact_weight; /* how much full contact lowers a disjoint pair's strength (0.5) */
    double twin;           /* pieces unlike by less than this (mean |log| of area and principal
                              spreads) are copies: a weak boundary unless attached elsewhere (0.1) */
    uint32_t knn;          /* nearest same-group segments linked besides the spanning tree (3) */
} t2s_parts_geo_opts;

typedef struct t2s_parts_geo_stats {
    uint32_t before, after;        /* segments in (after the group intersection), parts out */
    uint32_t budget, groups;       /* the budget used; named groups present */
    uint32_t merged_tiny, merged_weak, merged_budget; /* merges per tier */
    double seconds;
} t2s_parts_geo_stats;

void t2s_parts_geo_opts_default(t2s_parts_geo_opts *o);

/* Intersect per-face labels (dense, n_in) with per-face groups (may be NULL = one group) so no
 * label spans two groups; relabels densely in order of first face and returns the count. */
uint32_t t2s_parts_intersect_groups(uint32_t nf, uint32_t *label, uint32_t n_in, const uint32_t *group);

/* Merge the segments `label` (in->nf entries, dense 0..*n-1, per input face) of the object mesh
 * `in` (face_group may be NULL) whose cleaned mesh is `cl` (t2s_geom_clean of `in`). Labels are
 * first intersected with the groups (a no-op when already done). On return label holds dense
 * labels 0..*n-1 numbered by first face and *n the part count. opts and stats may be NULL.
 * Deterministic: the same inputs give the same labels. */
t2s_status t2s_parts_merge_geometry(const t2s_mesh *in, const t2s_clean *cl, const t2s_parts_geo_opts *opts,
                                    uint32_t *label, uint32_t *n, t2s_parts_geo_stats *stats);

#endif

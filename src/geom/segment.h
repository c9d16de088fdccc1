/* Over-segmentation of a (cleaned, consistently oriented) mesh into super-segments, for the
 * colour-based merging of part discovery (which merges, never splits).
 *
 * katz:  Katz & Tal 2003, "Hierarchical mesh decomposition using fuzzy clustering and cuts".
 *        Per connected component: dual-graph distances with arc weight
 *        delta * Geod/avg(Geod) + (1 - delta) * AngDist/avg(AngDist), AngDist = eta (1 - cos a),
 *        eta = eta_concave or eta_convex; distances computed on a proxy of the patch (faces
 *        greedily clustered to <= proxy_faces clusters, never across creases when avoidable);
 *        k-way representatives (first minimises the summed distance, later ones maximise the
 *        minimum distance), k chosen by the largest drop of G(k); fuzzy memberships P ~ 1/d,
 *        representatives re-chosen as medoids of the faces they own (crisp weights: with the
 *        soft weights a small part's representative drifts into the big part); a fuzzy band
 *        (|P_i - P_j| < 2 eps, plus the proxy clusters along each crisp boundary) refined at full
 *        resolution by a minimum cut with capacity len/avg(len) / (1 + AngDist/avg(AngDist));
 *        then (weak_cut < 1, top weak_levels only) patches whose boundary is neither concave nor a neck are merged
 *        again, weakest first (the merge stands only when a boundary below strong_cut
 *        survives it; else the joints are smooth and the plain partition is kept), retrying
 *        with a larger k when everything merged (when no k leaves a boundary, the root keeps
 *        the plain partition and a deeper patch becomes a leaf); recursion into every
 *        patch up to `levels` deep, stopping early on patches that are small, have no crease
 *        at all or whose representatives are close (all thresholds relative); components below
 *        stop_area of the mesh stay whole. The phases live in seg_katz_*.c (see seg_katz.h).
 * graph: Felzenszwalb & Huttenlocher 2004 on the face dual graph, arc weight 1 - n_a.n_b
 *        (squared on convex arcs, so convex bends rarely cut), component size measured in area;
 *        fast for very large or messy meshes.
 * Both work per component (edge-connected faces; with respect_groups, of one named group,
 * m->face_group, so no segment crosses a part boundary the file states) and finish by splitting disconnected segments and
 * merging fragments smaller than min_segment_area (fraction of the component's area) into their
 * longest-bordering neighbour of the same component.
 * Labels are numbered in order of each segment's first face. */
#ifndef T2S_GEOM_SEGMENT_H
#define T2S_GEOM_SEGMENT_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef enum t2s_seg_method { T2S_SEG_KATZ = 0, T2S_SEG_GRAPH = 1 } t2s_seg_method;

typedef struct t2s_seg_opts {
    t2s_seg_method method;
    uint32_t levels;          /* katz: recursion depth (1 = one k-way split per component);
                                 graph: scale multiplied by 4 for every level below 3 */
    /* katz */
    double delta;             /* 0.8 */
    double eta_concave;       /* 1.0 */
    double eta_convex;        /* 0.2 */
    double eps;               /* fuzzy band half-width; default 0.25 (on the Princeton subset at
                                 levels 3: 0.15 gave 28.8 segments, accuracy 0.956, boundary recall
                                 0.558, oracle recovery 0.864; 0.25 31.2 / 0.963 / 0.616 / 0.900;
                                 0.35 28.0 / 0.963 / 0.630 / 0.884: a wider band lets the cut find
                                 the crease or neck the representatives' split missed) */
    uint32_t proxy_faces;     /* proxy size for the root patch, default 2000 */
    uint32_t kmax;            /* most patches per split, default 10 */
    double stop_area;         /* do not split patches below this fraction of the component area,
                                 nor components below this fraction of the mesh area (0.02) */
    double stop_angle;        /* ... or whose largest AngDist is below this (0.02) */
    double stop_dist;         /* ... or whose two farthest representatives are closer than this
                                 fraction of the component's bounding-box diagonal (0.05) */
    double weak_cut;          /* after each cut, merge two patches whose boundary's mean
                                 capacity 1/(1 + AngDist_concave/avg) (per unit length, concave
                                 arcs only) exceeds this (a cut through smooth or convex surface
                                 scores ~1, a concave crease ~0.05); default 0.3; 1 = never */
    uint32_t weak_levels;     /* ... only in the top weak_levels of the hierarchy (default 1, the
                                 root split): there the merges find the parts, a cup's handle
                                 rather than its body cut in half; below, every cut stays, as
                                 part discovery only merges (merging at every level gave 10
                                 segments per Princeton mesh with achievable accuracy 0.92) */
    double neck_cut;          /* ... unless the boundary is a neck: its length below this times
                                 the square root of the smaller patch's area (default 0.35) */
    double strong_cut;        /* the merge stands only when a boundary with mean capacity below
                                 this survives it (a clear crease, default 0.2); otherwise the
                                 joints are smooth and the plain partition is kept */
    uint32_t k_attempts;      /* when every boundary of the chosen k was weak, retry with k+1 this
                                 many times in all (default 4) */
    /* graph */
    double graph_scale;       /* FH constant k (area-fraction units), default 2e-5 at levels 3 */
    /* both */
    double min_segment_area;  /* default 0.002 */
    int threads;              /* 0 = 2 */
    int respect_groups;       /* 1: m->face_group bounds the components (set it where the groups are
                                 named parts: glTF primitives, materials, OBJ groups; an OFF file's
                                 groups are its polygons). Default 0 */
} t2s_seg_opts;

typedef struct t2s_seg {
    uint32_t nf;
    uint32_t *label;          /* per face */
    uint32_t nseg;
    uint32_t ncomp;           /* components segmented apart: edge-connected faces (of one named
                                 group with respect_groups) */
    double seconds;
} t2s_seg;

void t2s_seg_opts_default(t2s_seg_opts *o, t2s_seg_method method);
t2s_status t2s_segment(const t2s_mesh *m, const t2s_seg_opts *o, t2s_seg *out);
/* Through the on-disk cache (keyed by mesh hash and options). */
t2s_status t2s_segment_cached(const t2s_mesh *m, const t2s_seg_opts *o, t2s_seg *out, int *from_cache);
void t2s_seg_free(t2s_seg *s);

/* ---- internal, shared by the segmenters (src/geom/seg_*.c) ---- */
struct t2s_dual;
/* Connected pieces of each label, fragments below min_area (fraction of their component's
 * area) merged into the neighbour with the longest shared edge; relabel by first face. */
t2s_status t2s_seg_finish(const struct t2s_dual *d, const uint32_t *comp, uint32_t *label, double min_area,
                          uint32_t *nseg);
t2s_status t2s_seg_graph_run(const struct t2s_dual *d, const uint32_t *comp, const t2s_seg_opts *o, uint32_t *label);
t2s_status t2s_seg_katz_run(const t2s_mesh *m, const struct t2s_dual *d, const uint32_t *comp, uint32_t ncomp,
                            const t2s_seg_opts *o, uint32_t *label);

#endif

/* Katz–Tal decomposition, private to its files (src/geom/seg_katz*.c). One decomposition step
 * of a patch runs these phases in order; seg_katz.c drives them and recurses into the pieces:
 *   proxy            seg_katz_proxy.c   the patch's faces clustered to at most a proxy size
 *   distances        seg_katz_graph.c   dual graph of the proxy, arc weight
 *                                       delta Geod/avg + (1 - delta) AngDist/avg, all pairs
 *   representatives  seg_katz_reps.c    first by least summed distance, then max-min; k from
 *                                       the largest drop of the max-min distance
 *   fuzzy clustering seg_katz_fuzzy.c   memberships P ~ 1/d, medoid re-choice, the fuzzy band
 *   refinement       seg_katz_cut.c     minimum cut of each band at full resolution
 *   weak boundaries  seg_katz_weak.c    merge patches whose boundary is no crease and no neck */
#ifndef T2S_GEOM_SEG_KATZ_H
#define T2S_GEOM_SEG_KATZ_H

#include <stdint.h>

#include "core/status.h"
#include "geom/dual.h"
#include "geom/edges.h"
#include "geom/segment.h"
#include "io/mesh.h"

/* per split at most this many patches (weak-boundary tables are fixed-size) */
#define KATZ_MAX_K 64

typedef struct katz_ctx {
    const t2s_mesh *m;
    const t2s_dual *d;
    const t2s_seg_opts *o;
    float *ang;          /* per arc: eta * (1 - cos) */
    float *perim;        /* per face */
    uint32_t *label;
    uint32_t next_label;
    uint32_t *local;     /* face -> index in the current patch, or T2S_NONE */
    uint32_t root_nf;
    double comp_area, comp_diag;  /* of the component being decomposed */
    double mesh_area;
    int threads;
} katz_ctx;

/* distances between the proxy nodes of one patch */
typedef struct katz_graph {
    uint32_t n;
    uint32_t *off, *nbr; /* CSR */
    float *w;
    float *dist;         /* n * n */
    int threads;
} katz_graph;

/* One patch being split: its faces, the averages over its inner arcs, its proxy. */
typedef struct katz_patch {
    const uint32_t *F;
    uint32_t n, depth;
    size_t n_arcs;                  /* inner arcs (each once) */
    double avg_len, avg_ang, avg_str; /* their mean length, AngDist and concave AngDist */
    uint32_t np;                    /* proxy nodes */
    uint32_t *cl;                   /* n: proxy node of each face */
    int identity;                   /* proxy node i = face i */
    double *parea, *pcen, *pnrm;    /* per proxy node: area, centroid (3), unit normal (3) */
    katz_graph g;
} katz_patch;

/* the representatives' candidates of a patch */
typedef struct katz_reps {
    uint32_t nr;         /* candidates found (k can grow up to nr) */
    uint32_t *cand;      /* nr: in order of choice */
    float *G;            /* G[i]: the max-min distance at which candidate i was chosen */
    uint32_t k;          /* the chosen count */
} katz_reps;

/* AngDist that makes a boundary strong: concave arcs only. A convex edge (a table's rim, the
 * lip of a cup) bounds a face of a part, not a part; with AngDist relative to the patch's
 * average even a mild convex bend would otherwise pass for a crease. */
static inline double katz_strength_ang(const katz_ctx *k, uint32_t a)
{
    return k->d->concave[a] ? k->ang[a] : 0.0;
}

/* Cluster the n faces of F (k->local maps them to 0..n-1) into at most P clusters; cl[i] gets
 * the cluster of F[i], numbered by first face. Returns the count, or 0 on out-of-memory. */
uint32_t katz_cluster_faces(const katz_ctx *k, const uint32_t *F, uint32_t n, uint32_t P, uint32_t *cl);
/* p->cl, np, identity, parea, pcen, pnrm (the proxy), sized from the options. */
t2s_status katz_proxy_build(const katz_ctx *k, katz_patch *p);
/* p->g: the proxy's dual graph and every pairwise distance. */
t2s_status katz_distances(const katz_ctx *k, katz_patch *p);
/* Candidates and k. *leaf = 1 when the patch is one part (no two distinct candidates, or the
 * two farthest close together). */
t2s_status katz_representatives(const katz_ctx *k, const katz_patch *p, katz_reps *r, int *leaf);
void katz_reps_free(katz_reps *r);
/* Fuzzy k-way clustering from the first kk candidates: lab[i] the patch of face i, band[i] the
 * pair a * kk + b (a < b) of the fuzzy band face i lies in, or T2S_NONE. */
t2s_status katz_fuzzy_cluster(const katz_ctx *k, const katz_patch *p, const katz_reps *r, uint32_t kk,
                              uint32_t *lab, uint32_t *band);
/* Each band's faces relabelled by a minimum cut between the two patches around it. */
t2s_status katz_refine_cuts(const katz_ctx *k, const katz_patch *p, uint32_t kk, const uint32_t *band,
                            uint32_t *lab);
/* Weak boundaries merged (unless nomerge); lab relabelled to the merged patches' roots;
 * *nroots the patches left. */
t2s_status katz_merge_weak(const katz_ctx *k, const katz_patch *p, uint32_t kk, int nomerge, uint32_t *lab,
                           uint32_t *nroots);

#endif

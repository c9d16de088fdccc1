/* How good an over-segmentation is for part discovery, against one human segmentation (labels
 * per input face, as in the Princeton benchmark's .seg files). Part discovery only merges, so
 * the super-segments must cut every human boundary; extra cuts cost nothing until the merge.
 * - achievable segmentation accuracy (ASA): share of faces labelled right if every segment took
 *   its majority human label (1 = no segment crosses a human boundary);
 * - boundary recall: share of the human boundary (edges between faces of different human
 *   labels, by length) that lies within one edge ring of a segment boundary: both ends of the
 *   edge are on, or one edge away from, a vertex where two segments meet;
 * - part recovery (Text2Scene §4): share of human parts matched by one part with IoU >= 0.5
 *   (faces counted);
 * - oracle part recovery: the part recovery after the real colour merge (geom/part_merge.h)
 *   with every segment given the mean colour (by area) of a colour-coded human segmentation
 *   instead of a CLIP-optimised one; rounds (colours recomputed per merged segment) until the
 *   count stops falling. It measures the over-segmentation and the merge rule without CLIP. */
#ifndef T2S_GEOM_SEG_METRICS_H
#define T2S_GEOM_SEG_METRICS_H

#include <stdint.h>

#include "core/status.h"
#include "geom/clean.h"
#include "io/mesh.h"

/* w = per-face weights or NULL (each face counts once) */
t2s_status t2s_seg_asa(const uint32_t *seg, const uint32_t *human, uint32_t n, const double *w, double *asa);
/* Labels per input face of the mesh cl was cleaned from; edges are those of the welded mesh.
 * A human labelling without an inner boundary scores 1. */
t2s_status t2s_seg_boundary_recall(const t2s_clean *cl, const uint32_t *seg, const uint32_t *human, double *recall);
t2s_status t2s_part_recovery(const uint32_t *parts, const uint32_t *human, uint32_t n, double *recovery);

typedef struct t2s_oracle_opts {
    float delta_e;      /* merge threshold, 3.0 as in part discovery */
    int max_rounds;     /* 3 as in part discovery's settings */
} t2s_oracle_opts;
void t2s_oracle_opts_default(t2s_oracle_opts *o);
/* parts_out (optional, n faces of in) receives the merged labelling; *nparts its count. */
t2s_status t2s_oracle_merge(const t2s_mesh *in, const t2s_clean *cl, const uint32_t *seg, const uint32_t *human,
                            const t2s_oracle_opts *o, uint32_t *parts_out, uint32_t *nparts, double *recovery);

#endif

/* The colour merge of part discovery (Text2Scene §3.2), without the colours' source: every
 * super-segment carries one colour; neighbours whose colours are closer than a CIE76 ΔE are
 * merged (union-find over adjacent label pairs), the merged colour is the plain mean of its
 * segments' colours. The style layer calls one round per CLIP optimisation; the oracle mode of
 * segeval calls it with the mean colours of a colour-coded human segmentation. */
#ifndef T2S_GEOM_PART_MERGE_H
#define T2S_GEOM_PART_MERGE_H

#include <stdint.h>

#include "core/status.h"
#include "geom/clean.h"

typedef struct t2s_label_adj { uint32_t *a, *b; uint32_t n; } t2s_label_adj;

/* Label pairs (one entry per shared edge; pairs repeat) of label_in (per INPUT face of the
 * mesh cl was made from) that meet at an edge of the welded, cleaned mesh. */
t2s_status t2s_label_adjacency(const t2s_clean *cl, const uint32_t *label_in, t2s_label_adj *adj);
void t2s_label_adj_free(t2s_label_adj *adj);

/* One round: labels 0..*n-1 of nf faces, colours[3 * *n] (linear RGB). Adjacent labels with
 * ΔE76 < delta_e are merged; labels are renumbered densely by first face, the adjacency is
 * remapped (pairs inside one label dropped) and *colours replaced by the merged means
 * (reallocated). *n becomes the new count. */
t2s_status t2s_merge_round(uint32_t nf, uint32_t *label, uint32_t *n, t2s_label_adj *adj, float **colours,
                           float delta_e);

#endif

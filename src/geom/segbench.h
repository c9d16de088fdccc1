/* The segmentation benchmark over a Princeton-benchmark folder (DIR/off/<id>.off with the human
 * segmentations in DIR/seg/<id>/<id>_<k>.seg): per mesh, clean, over-segment (no cache, timed) and
 * score with every metric of segeval.h. Meshes in numeric order of their ids. */
#ifndef T2S_GEOM_SEGBENCH_H
#define T2S_GEOM_SEGBENCH_H

#include <stdint.h>

#include "core/status.h"
#include "geom/segeval.h"
#include "geom/segment.h"

typedef struct t2s_segbench_row {
    char id[64];
    uint32_t faces;
    double seconds;             /* t2s_segment alone */
    t2s_seg_scores s;
    t2s_seg_scores humans;      /* with_humans: the humans against each other (reference) */
} t2s_segbench_row;

/* rows: malloc'd, *nrows of them. Fails when DIR/off holds no .off file or a mesh has no human
 * segmentation folder. */
t2s_status t2s_segbench_run(const char *dir, const t2s_seg_opts *so, const t2s_oracle_opts *oo, int with_humans,
                            t2s_segbench_row **rows, uint32_t *nrows);

#endif

/* Rand-index error of a segmentation against human segmentations (Chen, Golovinskiy,
 * Funkhouser 2009, "A Benchmark for 3D Mesh Segmentation"): 1 - RI over all pairs of faces,
 * each face counting once (or weighted by area); per mesh the mean over its human
 * segmentations; per category the mean over meshes. */
#ifndef T2S_GEOM_SEGEVAL_H
#define T2S_GEOM_SEGEVAL_H

#include <stdint.h>

#include "core/status.h"

/* 1 - RI between two labelings of n faces; w = per-face weights or NULL (uniform). */
t2s_status t2s_rand_index_error(const uint32_t *a, const uint32_t *b, uint32_t n, const double *w, double *err);
/* Read a label file: one non-negative integer per line (".seg" files, labels.txt); exactly n. */
t2s_status t2s_read_labels(const char *path, uint32_t n, uint32_t **labels);
t2s_status t2s_write_labels(const char *path, const uint32_t *labels, uint32_t n);

typedef struct t2s_segeval_result {
    uint32_t n_human;
    double mean_error;   /* mean over the human segmentations */
    double min_error, max_error;
} t2s_segeval_result;
/* Compare against every "*.seg" in dir (sorted by name). Fails when dir has none. */
t2s_status t2s_segeval_dir(const uint32_t *labels, uint32_t n, const double *w, const char *dir,
                           t2s_segeval_result *out);

#endif

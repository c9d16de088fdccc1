/* Scores of a segmentation against human segmentations (Chen, Golovinskiy, Funkhouser 2009,
 * "A Benchmark for 3D Mesh Segmentation"). Rand-index error: 1 - RI over all pairs of faces,
 * each face counting once (or weighted by area); per mesh the mean over its human
 * segmentations; per category the mean over meshes. For an over-segmentation the Rand index
 * punishes the extra cuts it is meant to make; the metrics of seg_metrics.h measure what part
 * discovery needs. */
#ifndef T2S_GEOM_SEGEVAL_H
#define T2S_GEOM_SEGEVAL_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "geom/clean.h"
#include "geom/seg_metrics.h"
#include "io/mesh.h"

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

/* Names of the "*.seg" files in dir, sorted (malloc'd array of malloc'd strings); fails when
 * there are none. */
t2s_status t2s_seg_list_dir(const char *dir, char ***names, size_t *count);
void t2s_seg_list_free(char **names, size_t count);

/* Every metric of seg_metrics.h plus the Rand-index error, each the mean over the human
 * segmentations in dir. labels: per face of in (cl = its cleanup); w: weights for the Rand
 * index and the accuracy, or NULL. */
typedef struct t2s_seg_scores {
    uint32_t n_human;
    uint32_t segments;          /* distinct labels */
    double rand_error, rand_min, rand_max;
    double asa, boundary_recall;
    double oracle_recovery;     /* part recovery after the oracle-colour merge */
    double oracle_parts;        /* parts left by it (mean) */
} t2s_seg_scores;
t2s_status t2s_seg_score_dir(const t2s_mesh *in, const t2s_clean *cl, const uint32_t *labels, const double *w,
                             const char *dir, const t2s_oracle_opts *o, t2s_seg_scores *out);
/* The humans' own scores, for reference: every human segmentation of dir against each of the
 * others (segments: their mean count, rounded). Needs two or more. */
t2s_status t2s_seg_score_humans(const t2s_mesh *in, const t2s_clean *cl, const char *dir, const t2s_oracle_opts *o,
                                t2s_seg_scores *out);

#endif

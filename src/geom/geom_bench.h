/* Geometry benchmark figures for `text2scene bench` (the caller prints them). */
#ifndef T2S_GEOM_BENCH_H
#define T2S_GEOM_BENCH_H

#include <stdint.h>

#include "core/status.h"

typedef struct t2s_geom_bench {
    /* Laplace–Beltrami: 128 eigenpairs of a ~60k-vertex mesh (target <= 10 s on 2 cores) */
    uint32_t lb_vertices, lb_nev;
    double lb_seconds, lb_factor_seconds;
    int lb_solves;
    double lb_max_residual;      /* max_j ||L phi - lambda M phi|| / (|lambda| ||M phi|| + ||L phi||) */
    /* Katz–Tal on a ~40k-face object (target <= 5 s) */
    uint32_t katz_faces, katz_segments;
    double katz_seconds;
    /* graph initialiser on the same object (target <= 1 s) */
    uint32_t graph_segments;
    double graph_seconds;
    /* subdivision of that object to 120k faces */
    uint32_t subdiv_faces, subdiv_vertices;
    double subdiv_seconds, clean_seconds;
    const char *source;          /* "segbench 101 (subdivided)" or "procedural torus" */
} t2s_geom_bench;

/* shared_data: the ../shared/data folder, or NULL to use procedural meshes only.
 * quick: no subdivision beyond the object's own size (the chair as loaded: 31k faces, 16k
 * vertices; the torus at 10k / 30k faces), seconds instead of a minute; the figures then do
 * not measure the targets above. */
t2s_status t2s_geom_bench_run(const char *shared_data, int quick, t2s_geom_bench *out);

#endif

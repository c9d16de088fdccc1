/* Geometry preprocessing on the host: cleanup, subdivision to the detail-stylization size,
 * Katz–Tal and graph super-segments of a 40k-face object, 128 Laplace–Beltrami eigenpairs of a
 * ~60k-vertex mesh (targets on the 2-core CI machine: eigenpairs <= 10 s, Katz–Tal <= 5 s,
 * graph <= 1 s). One run each: these take seconds, repetitions would only add minutes.
 * The object is segbench chair 102 from the shared data folder (T2S_SHARED_DATA, else
 * T2S_SOURCE_DIR/../shared/data), else a procedural torus; --quick skips the subdivision. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "app/bench.h"
#include "geom/geom_bench.h"

int bench_geom(bench_ctx *b)
{
    char buf[4096], shape[96];
    t2s_geom_bench g;
    if (t2s_geom_bench_run(bench_shared_dir(buf, sizeof buf), b->quick, &g) != T2S_OK) return 1;
    bench_result *r;
    snprintf(shape, sizeof shape, "%s", g.source);
    r = bench_add(b, "clean", shape, 1e3 * g.clean_seconds, 0, "", -1, -1);
    snprintf(shape, sizeof shape, "to %u faces / %u vertices", g.subdiv_faces, g.subdiv_vertices);
    r = bench_add(b, "subdivide", shape, 1e3 * g.subdiv_seconds, 0, "", -1, -1);
    snprintf(shape, sizeof shape, "%u faces -> %u segments", g.katz_faces, g.katz_segments);
    r = bench_add(b, "katz-tal", shape, 1e3 * g.katz_seconds, 0, "", -1, -1);
    if (r) snprintf(r->note, sizeof r->note, "target <= 5 s at 40k faces");
    snprintf(shape, sizeof shape, "%u faces -> %u segments", g.katz_faces, g.graph_segments);
    r = bench_add(b, "graph", shape, 1e3 * g.graph_seconds, 0, "", -1, -1);
    if (r) snprintf(r->note, sizeof r->note, "target <= 1 s at 40k faces");
    snprintf(shape, sizeof shape, "%u eigenpairs, %u vertices", g.lb_nev, g.lb_vertices);
    r = bench_add(b, "laplace-beltrami", shape, 1e3 * g.lb_seconds, 0, "", -1, -1);
    if (r)
        snprintf(r->note, sizeof r->note, "factor %.2f s, %d solves, max rel. residual %.1e; target <= 10 s at 60k",
                 g.lb_factor_seconds, g.lb_solves, g.lb_max_residual);
    return 0;
}

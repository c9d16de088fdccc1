#define _POSIX_C_SOURCE 200809L
#include "geom/geom_bench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/clock.h"
#include "geom/clean.h"
#include "geom/laplace.h"
#include "geom/segment.h"
#include "geom/shapes.h"
#include "geom/subdivide.h"
#include "io/off.h"

t2s_status t2s_geom_bench_run(const char *shared, int quick, t2s_geom_bench *b)
{
    const uint32_t seg_faces = quick ? 10000 : 40000, lb_faces = quick ? 30000 : 120000;
    memset(b, 0, sizeof *b);
    t2s_mesh obj = { 0 };
    t2s_status st = T2S_E_INPUT;
    if (shared) {
        char path[4096];
        snprintf(path, sizeof path, "%s/segbench/off/102.off", shared); /* a 31k-face chair */
        st = t2s_off_load(path, &obj);
        b->source = "segbench chair 102";
    }
    if (st != T2S_OK) {
        /* 40k faces (10k when quick) */
        T2S_TRY(t2s_shape_torus(quick ? 100 : 200, quick ? 50 : 100, 1.0f, 0.3f, &obj));
        b->source = "procedural torus";
    }
    double t = t2s_now_s();
    t2s_clean c;
    st = t2s_geom_clean(&obj, NULL, &c);
    t2s_mesh_free(&obj);
    if (st != T2S_OK) return st;
    b->clean_seconds = t2s_now_s() - t;
    /* the segmentation object: subdivided to 40k faces (the LB mesh to 120k faces, ~60k vertices) */
    t2s_subdiv s40, s120;
    if ((st = t2s_geom_subdivide(&c.mesh, seg_faces, &s40)) != T2S_OK) { t2s_clean_free(&c); return st; }
    t = t2s_now_s();
    if ((st = t2s_geom_subdivide(&c.mesh, lb_faces, &s120)) != T2S_OK) { t2s_subdiv_free(&s40); t2s_clean_free(&c); return st; }
    b->subdiv_seconds = t2s_now_s() - t;
    b->subdiv_faces = s120.mesh.nf;
    b->subdiv_vertices = s120.mesh.nv;
    t2s_clean_free(&c);

    t2s_seg_opts so;
    t2s_seg seg;
    t2s_seg_opts_default(&so, T2S_SEG_KATZ);
    b->katz_faces = s40.mesh.nf;
    if ((st = t2s_segment(&s40.mesh, &so, &seg)) != T2S_OK) goto out;
    b->katz_seconds = seg.seconds;
    b->katz_segments = seg.nseg;
    t2s_seg_free(&seg);
    t2s_seg_opts_default(&so, T2S_SEG_GRAPH);
    if ((st = t2s_segment(&s40.mesh, &so, &seg)) != T2S_OK) goto out;
    b->graph_seconds = seg.seconds;
    b->graph_segments = seg.nseg;
    t2s_seg_free(&seg);

    t2s_lb_opts lo;
    t2s_lb_opts_default(&lo);
    t2s_lb lb;
    if ((st = t2s_lb_compute(&s120.mesh, &lo, &lb)) != T2S_OK) goto out;
    b->lb_vertices = s120.mesh.nv;
    b->lb_nev = lb.nev;
    b->lb_seconds = lb.seconds_total;
    b->lb_factor_seconds = lb.seconds_factor;
    b->lb_solves = lb.arpack_solves;
    {
        t2s_lb_ops ops;
        if ((st = t2s_lb_ops_build(&s120.mesh, &ops)) == T2S_OK) {
            uint32_t n = ops.n;
            double *x = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * n);
            if (x && y)
                for (uint32_t j = 1; j < lb.nev; j++) {
                    const float *phi = lb.evecs + (size_t)j * n;
                    for (uint32_t i = 0; i < n; i++) x[i] = phi[i];
                    t2s_lb_ops_apply_L(&ops, x, y);
                    double r = 0, nl = 0, nm = 0;
                    for (uint32_t i = 0; i < n; i++) {
                        double mi = ops.mass[i] * x[i];
                        r += (y[i] - lb.evals[j] * mi) * (y[i] - lb.evals[j] * mi);
                        nl += y[i] * y[i];
                        nm += mi * mi;
                    }
                    double rel = sqrt(r) / (fabs(lb.evals[j]) * sqrt(nm) + sqrt(nl));
                    if (rel > b->lb_max_residual) b->lb_max_residual = rel;
                }
            free(x); free(y);
            t2s_lb_ops_free(&ops);
        }
    }
    t2s_lb_free(&lb);
out:
    t2s_subdiv_free(&s40);
    t2s_subdiv_free(&s120);
    return st;
}

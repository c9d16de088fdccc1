/* Laplace–Beltrami eigenfunctions of a triangle mesh: the smallest eigenpairs of L phi = lambda M phi
 * with L the cotangent stiffness matrix (cotangents clamped to +-T2S_LB_COT_MAX so needle and
 * degenerate triangles cannot blow it up; non-manifold edges simply sum every incident
 * triangle) and M the lumped (barycentric) mass matrix. Solved by shift-invert Lanczos (ARPACK
 * dsaupd/dseupd mode 3) around a slightly negative shift with a CHOLMOD Cholesky factorisation
 * of L - sigma M, which is positive definite. Eigenvectors are M-orthonormal; each connected
 * component's constant mode is the area-normalised component indicator; signs are fixed
 * deterministically (positive third moment, else positive first moment along (1,2,3)). */
#ifndef T2S_GEOM_LAPLACE_H
#define T2S_GEOM_LAPLACE_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

#define T2S_LB_COT_MAX 1e3

typedef struct t2s_lb_opts {
    uint32_t nev;       /* eigenpairs wanted (default 128; fewer when the mesh has fewer vertices) */
    double tol;         /* ARPACK relative tolerance (default 1e-10) */
    double shift_rel;   /* sigma = -shift_rel / (total area) (default 1e-2): slightly negative */
    uint32_t ncv;       /* Lanczos basis size; 0 = automatic */
} t2s_lb_opts;

typedef struct t2s_lb {
    uint32_t nv;        /* vertices of the mesh */
    uint32_t nev;       /* eigenpairs computed */
    uint32_t ncomp;     /* vertex-connected components (unreferenced vertices excluded) */
    double *evals;      /* nev, ascending */
    float *evecs;       /* nev * nv: eigenfunction j at evecs[j*nv + i]; M-orthonormal;
                           unreferenced vertices hold 0 */
    /* diagnostics */
    int from_cache;
    int arpack_iterations, arpack_solves;
    double seconds_factor, seconds_total;
} t2s_lb;

void t2s_lb_opts_default(t2s_lb_opts *o);
t2s_status t2s_lb_compute(const t2s_mesh *m, const t2s_lb_opts *o, t2s_lb *out);
/* Same, through the on-disk cache (t2s_cache_dir("geom")) keyed by a hash of the positions,
 * triangles and options: a second call is a file read. Cache failures only warn. */
t2s_status t2s_lb_compute_cached(const t2s_mesh *m, const t2s_lb_opts *o, t2s_lb *out);
void t2s_lb_free(t2s_lb *lb);

/* Network input: nv rows of `width` floats, row i = eigenfunctions at vertex i, each divided by
 * its largest absolute value (so in [-1, 1]); columns beyond lb->nev are 0. */
void t2s_lb_features(const t2s_lb *lb, uint32_t width, float *out);

/* The operators themselves, for checks: y = L x and y = M x (double, nv entries). */
typedef struct t2s_lb_ops {
    uint32_t n;
    uint32_t *colptr, *row; /* full symmetric CSC of L */
    double *val;
    double *mass;           /* lumped diagonal */
} t2s_lb_ops;
t2s_status t2s_lb_ops_build(const t2s_mesh *m, t2s_lb_ops *ops);
void t2s_lb_ops_apply_L(const t2s_lb_ops *ops, const double *x, double *y);
void t2s_lb_ops_free(t2s_lb_ops *ops);

#endif

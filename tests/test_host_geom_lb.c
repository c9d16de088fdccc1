/* Laplace–Beltrami eigenpairs: analytic spectra (unit sphere: l(l+1) with multiplicity 2l+1;
 * unit square with free boundary: pi^2 (a^2 + b^2)), residuals, M-orthonormality, several
 * components, features in [-1, 1], the on-disk cache. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "geom/laplace.h"
#include "geom/shapes.h"

static void check_residual_orthonormal(const t2s_mesh *m, const t2s_lb *lb, double res_tol, double orth_tol)
{
    t2s_lb_ops ops;
    assert_int_equal(t2s_lb_ops_build(m, &ops), T2S_OK);
    uint32_t n = ops.n;
    double *x = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * n);
    double worst_res = 0, worst_orth = 0;
    for (uint32_t j = 0; j < lb->nev; j++) {
        const float *phi = lb->evecs + (size_t)j * n;
        for (uint32_t i = 0; i < n; i++) x[i] = phi[i];
        t2s_lb_ops_apply_L(&ops, x, y);
        double r = 0, nm = 0;
        for (uint32_t i = 0; i < n; i++) {
            double mi = ops.mass[i] * x[i];
            r += (y[i] - lb->evals[j] * mi) * (y[i] - lb->evals[j] * mi);
            nm += mi * mi;
        }
        /* relative to the spectrum scale (largest computed eigenvalue) so null modes count too; the
         * eigenvectors are stored as float, which bounds this near 1e-6 */
        double rel = sqrt(r) / (lb->evals[lb->nev - 1] * sqrt(nm));
        if (rel > worst_res) worst_res = rel;
        for (uint32_t k = 0; k <= j; k++) {
            const float *psi = lb->evecs + (size_t)k * n;
            double dot = 0;
            for (uint32_t i = 0; i < n; i++) dot += ops.mass[i] * x[i] * psi[i];
            double e = fabs(dot - (k == j ? 1.0 : 0.0));
            if (e > worst_orth) worst_orth = e;
        }
    }
    printf("residual %.2e (tol %.0e), M-orthonormality error %.2e (tol %.0e)\n", worst_res, res_tol, worst_orth, orth_tol);
    assert_true(worst_res < res_tol);
    assert_true(worst_orth < orth_tol);
    free(x); free(y);
    t2s_lb_ops_free(&ops);
}

static void test_sphere_spectrum(void **state)
{
    (void)state;
    t2s_mesh m;
    assert_int_equal(t2s_shape_icosphere(4, &m), T2S_OK); /* 2562 vertices */
    t2s_lb_opts o;
    t2s_lb_opts_default(&o);
    o.nev = 36; /* l = 0..5 */
    t2s_lb lb;
    assert_int_equal(t2s_lb_compute(&m, &o, &lb), T2S_OK);
    assert_int_equal(lb.nev, 36);
    assert_int_equal(lb.ncomp, 1);
    uint32_t j = 0;
    for (int l = 0; l <= 5; l++)
        for (int k = 0; k < 2 * l + 1; k++, j++) {
            double want = l * (l + 1.0), got = lb.evals[j];
            /* tolerance: 1.5% of the analytic value (discretisation error of a 2562-vertex sphere) */
            if (l == 0) assert_true(fabs(got) < 1e-6);
            else if (fabs(got - want) > 0.015 * want) fail_msg("sphere eigenvalue %u: %g, want %g", j, got, want);
        }
    check_residual_orthonormal(&m, &lb, 1e-5, 1e-5);
    t2s_lb_free(&lb);
    t2s_mesh_free(&m);
}

static int dcmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void test_square_spectrum(void **state)
{
    (void)state;
    t2s_mesh m;
    assert_int_equal(t2s_shape_grid(48, 1.0f, &m), T2S_OK);
    t2s_lb_opts o;
    t2s_lb_opts_default(&o);
    o.nev = 20;
    t2s_lb lb;
    assert_int_equal(t2s_lb_compute(&m, &o, &lb), T2S_OK);
    double want[64];
    int nw = 0;
    for (int a = 0; a < 8; a++)
        for (int b = 0; b < 8; b++) want[nw++] = M_PI * M_PI * (a * a + b * b);
    qsort(want, nw, sizeof(double), dcmp);
    for (uint32_t j = 1; j < lb.nev; j++)
        if (fabs(lb.evals[j] - want[j]) > 0.02 * want[j]) /* 2%: 48x48 grid */
            fail_msg("square eigenvalue %u: %g, want %g", j, lb.evals[j], want[j]);
    check_residual_orthonormal(&m, &lb, 1e-5, 1e-5);
    t2s_lb_free(&lb);
    t2s_mesh_free(&m);
}

static void test_components_and_features(void **state)
{
    (void)state;
    t2s_mesh a, b;
    assert_int_equal(t2s_shape_icosphere(3, &a), T2S_OK);
    assert_int_equal(t2s_shape_icosphere(2, &b), T2S_OK);
    for (uint32_t i = 0; i < b.nv; i++) { b.pos[3 * i] = 0.5f * b.pos[3 * i] + 4; b.pos[3 * i + 1] *= 0.5f; b.pos[3 * i + 2] *= 0.5f; }
    assert_int_equal(t2s_shape_append(&a, &b), T2S_OK);
    t2s_lb_opts o;
    t2s_lb_opts_default(&o);
    o.nev = 16;
    t2s_lb lb;
    assert_int_equal(t2s_lb_compute(&a, &o, &lb), T2S_OK);
    assert_int_equal(lb.ncomp, 2);
    /* the first two are area-normalised indicators: constant on one sphere, zero on the other */
    uint32_t na = a.nv - b.nv;
    float v0 = lb.evecs[0], v1 = lb.evecs[(size_t)lb.nv + na];
    assert_true(v0 > 0 && v1 > 0);
    for (uint32_t i = 0; i < a.nv; i++) {
        assert_float_equal(lb.evecs[i], i < na ? v0 : 0.0f, 1e-6);
        assert_float_equal(lb.evecs[(size_t)lb.nv + i], i < na ? 0.0f : v1, 1e-6);
    }
    /* areas 4 pi and pi (approx.): indicator^2 * area = 1 */
    assert_true(fabs(v0 * v0 * 4 * M_PI - 1) < 0.05 && fabs(v1 * v1 * M_PI - 1) < 0.05);
    /* sphere 1's l=1 modes (eigenvalue 2) come before sphere 2's (eigenvalue 8) */
    assert_true(fabs(lb.evals[2] - 2.0) < 0.06);
    check_residual_orthonormal(&a, &lb, 1e-5, 1e-5);
    float *feat = malloc(sizeof(float) * a.nv * 24);
    t2s_lb_features(&lb, 24, feat);
    for (uint32_t j = 0; j < 16; j++) {
        float mx = 0;
        for (uint32_t i = 0; i < a.nv; i++) { float v = fabsf(feat[(size_t)i * 24 + j]); assert_true(v <= 1.0f); if (v > mx) mx = v; }
        assert_float_equal(mx, 1.0f, 1e-6);
    }
    for (uint32_t i = 0; i < a.nv; i++) assert_true(feat[(size_t)i * 24 + 20] == 0.0f); /* padding */
    free(feat);
    t2s_lb_free(&lb);
    t2s_mesh_free(&a);
    t2s_mesh_free(&b);
}

static void test_determinism_and_cache(void **state)
{
    (void)state;
    char dir[512];
    tu_tmpdir(dir, sizeof dir);
    setenv("XDG_CACHE_HOME", dir, 1);
    t2s_mesh m;
    assert_int_equal(t2s_shape_torus(40, 20, 1.0f, 0.4f, &m), T2S_OK);
    t2s_lb_opts o;
    t2s_lb_opts_default(&o);
    o.nev = 24;
    t2s_lb a, b, c;
    assert_int_equal(t2s_lb_compute_cached(&m, &o, &a), T2S_OK);
    assert_false(a.from_cache);
    assert_int_equal(t2s_lb_compute_cached(&m, &o, &b), T2S_OK);
    assert_true(b.from_cache);
    assert_int_equal(t2s_lb_compute(&m, &o, &c), T2S_OK);
    assert_memory_equal(a.evecs, b.evecs, sizeof(float) * a.nv * a.nev);
    /* same input, same signs and values, run to run */
    assert_memory_equal(a.evecs, c.evecs, sizeof(float) * a.nv * a.nev);
    t2s_lb_free(&a); t2s_lb_free(&b); t2s_lb_free(&c);
    t2s_mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_spectrum),
        cmocka_unit_test(test_square_spectrum),
        cmocka_unit_test(test_components_and_features),
        cmocka_unit_test(test_determinism_and_cache),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* Helpers shared by the tests/test_nn_ops_*.c files (header-only: each test is one executable).
 * Backward passes are checked against 4-point central differences of a scalar loss
 * L = sum_i w_i * y_i(x) evaluated with the plain C reference forward in double precision
 * (h = 1e-3, truncation error O(h^4) ~ 1e-12), so the comparison measures the GPU's fp32 error. */
#ifndef T2S_NN_OPS_COMMON_H
#define T2S_NN_OPS_COMMON_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nn/ops.h"
#include "testutil.h"

/* Tolerance for GPU backward vs finite differences (normalised MSE). */
#define NN_FD_TOL 1e-6

static inline nn_tensor nt_upload(const float *x, int ndim, const uint32_t *shape)
{
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host(tu_gpu, ndim, shape, x, &t), T2S_OK);
    return t;
}
static inline nn_tensor nt_upload2(const float *x, uint32_t r, uint32_t c)
{
    return nt_upload(x, 2, (uint32_t[]){r, c});
}
static inline nn_tensor nt_alloc2(uint32_t r, uint32_t c)
{
    nn_tensor t;
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, r, c, &t), T2S_OK);
    return t;
}
static inline float *nt_download(const nn_tensor *t)
{
    float *x = malloc(nn_numel(t) * sizeof(float) + 4);
    assert_int_equal(nn_tensor_download(tu_gpu, t, x), T2S_OK);
    return x;
}
static inline float *nt_rand(size_t n, float lo, float hi, uint64_t seed)
{
    float *x = malloc(n * sizeof(float) + 4);
    tu_fill_uniform(x, n, lo, hi, seed);
    return x;
}
static inline gpu_seq *nt_seq(void)
{
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    return s;
}
static inline void nt_run(gpu_seq *s)
{
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    tu_assert_no_validation_messages();
}

/* A forward function of the C reference: y = f(x) (double), closure in ctx. */
typedef void (*nt_fwd_fn)(void *ctx, const double *x, double *y);

/* d/dx_i of L = sum_j w_j y_j by 4-point central differences, for all n inputs. */
static inline void nt_fd_grad(nt_fwd_fn f, void *ctx, const float *x0, size_t n, const float *w, size_t ny,
                              double h, float *grad)
{
    double *x = malloc(n * sizeof *x), *y = malloc(ny * sizeof *y);
    for (size_t i = 0; i < n; i++) x[i] = x0[i];
    for (size_t i = 0; i < n; i++) {
        double l[4], off[4] = {-2 * h, -h, h, 2 * h};
        for (int k = 0; k < 4; k++) {
            x[i] = x0[i] + off[k];
            f(ctx, x, y);
            double s = 0;
            for (size_t j = 0; j < ny; j++) s += w[j] * y[j];
            l[k] = s;
        }
        x[i] = x0[i];
        grad[i] = (float)((l[0] - 8 * l[1] + 8 * l[2] - l[3]) / (12 * h));
    }
    free(x);
    free(y);
}

/* Run the reference forward once in double and round to float. */
static inline void nt_ref(nt_fwd_fn f, void *ctx, const float *x0, size_t n, float *y0, size_t ny)
{
    double *x = malloc(n * sizeof *x), *y = malloc(ny * sizeof *y);
    for (size_t i = 0; i < n; i++) x[i] = x0[i];
    f(ctx, x, y);
    for (size_t j = 0; j < ny; j++) y0[j] = (float)y[j];
    free(x);
    free(y);
}

#endif

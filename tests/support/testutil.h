/* Shared test helpers: cmocka includes, GPU fixture (validation on, any message fails),
 * numeric comparisons with stated tolerances, finite differences, shared-data lookup. */
#ifndef T2S_TESTUTIL_H
#define T2S_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
/* cmocka needs the four headers above first */
#include <cmocka.h>

#include "core/rng.h"
#include "gpu/gpu.h"

/* The device every GPU test uses (created once per test binary by tu_gpu_setup). */
extern gpu_ctx *tu_gpu;
/* cmocka group fixtures: create the context with validation on / destroy it and fail when the
 * validation layer said anything. */
int tu_gpu_setup(void **state);
int tu_gpu_teardown(void **state);
/* Per-test check: no new validation messages since the last call. */
void tu_assert_no_validation_messages(void);

/* Normalised MSE: sum (a-b)^2 / max(sum b^2, tiny). The op tolerance is 1e-7 (fp32). */
double tu_nmse(const float *a, const float *ref, size_t n);
#define TU_NMSE_TOL 1e-7
/* Fail with a message naming what, showing nmse and the worst element, when nmse > tol. */
void tu_assert_nmse(const char *what, const float *got, const float *ref, size_t n, double tol);
/* Relative L2 error ||a-b|| / ||b||. */
double tu_rel_l2(const float *a, const float *ref, size_t n);

void tu_fill_uniform(float *x, size_t n, float lo, float hi, uint64_t seed);
void tu_fill_normal(float *x, size_t n, float stddev, uint64_t seed);

/* Upload host data to a fresh gpu buffer / download into a malloc'd array. */
gpu_buf tu_upload(const float *x, size_t n);
gpu_buf tu_alloc(size_t n_floats);
float *tu_download(gpu_buf b, size_t n);

/* Path of a file under ../shared/data (T2S_SHARED_DATA), or NULL (and a printed
 * "SKIP: ... (shared data absent)") when the folder or file is missing. */
const char *tu_shared_data(const char *rel, char *buf, size_t size);
/* A fresh empty temporary directory for this test. */
const char *tu_tmpdir(char *buf, size_t size);

#endif

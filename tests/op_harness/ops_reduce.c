/* Descriptors of the reductions: sum, mean, column sums, row L2 norm, cosine similarity
 * (tests/op_harness/op_harness.h). */
#include <math.h>

#include "op_harness.h"

static const oh_case red_cases[] = {{1, 1}, {7, 7}, {33, 50}, {2, 257}, {257, 3}};
#define N_RED (int)(sizeof red_cases / sizeof red_cases[0])

static size_t n_of(const oh_case *c) { return (size_t)c->rows * c->cols; }

static void scalar_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, c->cols};
    out[0] = (oh_shape){1, 1};
}
static void sum_ref(const oh_case *c, const double *const *in, double *y)
{
    double s = 0;
    for (size_t i = 0; i < n_of(c); i++) s += in[0][i];
    y[0] = s;
}
static void mean_ref(const oh_case *c, const double *const *in, double *y)
{
    sum_ref(c, in, y);
    y[0] /= (double)n_of(c);
}
static void sum_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_reduce_fwd(s, NN_SUM, &in[0], &out[0]); }
static void mean_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_reduce_fwd(s, NN_MEAN, &in[0], &out[0]); }
static void sum_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                    nn_tensor *din)
{
    nn_reduce_bwd(s, NN_SUM, dout, &din[0], 0);
}
static void mean_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                     nn_tensor *din)
{
    nn_reduce_bwd(s, NN_MEAN, dout, &din[0], 0);
}

static void sum_rows_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, c->cols};
    out[0] = (oh_shape){1, c->cols};
}
static void sum_rows_ref(const oh_case *c, const double *const *in, double *y)
{
    for (uint32_t j = 0; j < c->cols; j++) {
        double s = 0;
        for (uint32_t r = 0; r < c->rows; r++) s += in[0][(size_t)r * c->cols + j];
        y[j] = s;
    }
}
static void sum_rows_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_sum_rows(s, &in[0], &out[0], 0); }

static void l2_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, c->cols};
    out[0] = (oh_shape){1, c->rows};
}
static void l2_ref(const oh_case *c, const double *const *in, double *y)
{
    for (uint32_t r = 0; r < c->rows; r++) {
        double s = 0;
        for (uint32_t j = 0; j < c->cols; j++) s += in[0][(size_t)r * c->cols + j] * in[0][(size_t)r * c->cols + j];
        y[r] = sqrt(s);
    }
}
static void l2_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_l2norm_fwd(s, &in[0], &out[0]); }
static void l2_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                   nn_tensor *din)
{
    nn_l2norm_bwd(s, &in[0], &out[0], dout, &din[0]);
}

/* cosine of the rows of a (rows x cols) with those of b (extra rows: 1 = one row for all) */
static const oh_case cos_cases[] = {{1, 7, 1}, {7, 33, 7}, {33, 50, 1}, {3, 257, 3}};
static void cos_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, c->cols};
    in[1] = (oh_shape){c->extra, c->cols};
    out[0] = (oh_shape){1, c->rows};
}
static void cos_ref(const oh_case *c, const double *const *in, double *y)
{
    for (uint32_t r = 0; r < c->rows; r++) {
        const double *a = in[0] + (size_t)r * c->cols, *b = in[1] + (size_t)(c->extra == 1 ? 0 : r) * c->cols;
        double ab = 0, aa = 0, bb = 0;
        for (uint32_t j = 0; j < c->cols; j++) ab += a[j] * b[j], aa += a[j] * a[j], bb += b[j] * b[j];
        y[r] = ab / (fmax(sqrt(aa), 1e-8) * fmax(sqrt(bb), 1e-8));
    }
}
static void cos_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_cosine_fwd(s, &in[0], &in[1], &out[0]); }
static void cos_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                    nn_tensor *din)
{
    nn_cosine_bwd(s, &in[0], &in[1], dout, &din[0], &din[1]);
}

const oh_desc oh_ops_reduce[] = {
    {"sum", 1, {-1}, {2}, 1, 0x1, red_cases, N_RED, scalar_shapes, NULL, sum_ref, sum_fwd, sum_bwd},
    {"mean", 1, {-1}, {2}, 1, 0x1, red_cases, N_RED, scalar_shapes, NULL, mean_ref, mean_fwd, mean_bwd},
    {"sum_rows", 1, {-1}, {2}, 1, 0, red_cases, N_RED, sum_rows_shapes, NULL, sum_rows_ref, sum_rows_fwd, NULL},
    {"l2norm", 1, {-1}, {2}, 1, 0x1, red_cases, N_RED, l2_shapes, NULL, l2_ref, l2_fwd, l2_bwd},
    {"cosine", 2, {-1, -1}, {1, 1}, 1, 0x3, cos_cases, 4, cos_shapes, NULL, cos_ref, cos_fwd, cos_bwd},
    {NULL},
};

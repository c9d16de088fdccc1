/* Descriptors of the elementwise ops, copies and activations (tests/op_harness/op_harness.h). */
#include <math.h>

#include "op_harness.h"

/* The main case: rows x cols; a broadcast operand is one row (cols elements). */
static const oh_case eltwise_cases[] = {{3, 1}, {3, 7}, {3, 33}, {3, 50}, {3, 257}};
#define N_ELTWISE (int)(sizeof eltwise_cases / sizeof eltwise_cases[0])

static size_t n_of(const oh_case *c) { return (size_t)c->rows * c->cols; }

static void same_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = in[1] = out[0] = (oh_shape){c->rows, c->cols};
}
static void row_broadcast_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = out[0] = (oh_shape){c->rows, c->cols};
    in[1] = (oh_shape){1, c->cols};
}

static void add_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = in[0][i] + in[1][i];
}
static void add_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_add(s, &in[0], &in[1], &out[0]); }

static void mul_bcast_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = in[0][i] * in[1][i % c->cols];
}
static void mul_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_mul(s, &in[0], &in[1], &out[0]); }

static void add_bcast_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = in[0][i] + in[1][i % c->cols];
}
/* in place: out = a, then out += b (broadcast) */
static void add_bcast_inplace_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_copy(s, &in[0], &out[0]);
    nn_add(s, &out[0], &in[1], &out[0]);
}

static void scale_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = (double)-0.7f * in[0][i];
}
static void scale_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_scale(s, &in[0], -0.7f, &out[0]); }

/* y += 0.3 x on a copy of in[1] */
static void axpy_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = in[1][i] + (double)0.3f * in[0][i];
}
static void axpy_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_copy(s, &in[1], &out[0]);
    nn_axpy(s, 0.3f, &in[0], &out[0]);
}

static void copy_ref(const oh_case *c, const double *const *in, double *y)
{
    for (size_t i = 0; i < n_of(c); i++) y[i] = in[0][i];
}
static void copy_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out) { nn_copy(s, &in[0], &out[0]); }

/* copy_2d: columns [7, 7 + extra) of a rows x cols matrix (a strided view) into a dense one */
static const oh_case copy_2d_cases[] = {{33, 50, 20}, {5, 9, 2}, {1, 8, 1}};
static void copy_2d_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, c->cols};
    out[0] = (oh_shape){c->rows, c->extra};
}
static void copy_2d_ref(const oh_case *c, const double *const *in, double *y)
{
    for (uint32_t r = 0; r < c->rows; r++)
        for (uint32_t k = 0; k < c->extra; k++) y[(size_t)r * c->extra + k] = in[0][(size_t)r * c->cols + 7 + k];
}
static void copy_2d_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_tensor src = nn_view_cols(&in[0], 7, c->extra);
    nn_copy_2d(s, &src, &out[0]);
}

/* activations: forward and backward, one descriptor each */
static const oh_case act_cases[] = {{1, 1}, {1, 7}, {1, 33}, {1, 50}, {1, 257}};
static void act_shapes(const oh_case *c, oh_shape *in, oh_shape *out) { in[0] = out[0] = (oh_shape){c->rows, c->cols}; }
static double act_d(nn_act a, double x)
{
    if (a == NN_ACT_RELU) return x > 0 ? x : 0;
    if (a == NN_ACT_TANH) return tanh(x);
    return x / (1 + exp(-1.702 * x)); /* NN_ACT_QUICKGELU */
}
/* keep relu's kink out of the finite differences' reach */
static void act_prepare(const oh_case *c, float *const *in)
{
    for (size_t i = 0; i < n_of(c); i++)
        if (fabsf(in[0][i]) < 0.01f) in[0][i] = 0.5f;
}
#define ACT_DESC(ACT, lower)                                                                                           \
    static void lower##_ref(const oh_case *c, const double *const *in, double *y)                                     \
    {                                                                                                                  \
        for (size_t i = 0; i < n_of(c); i++) y[i] = act_d(ACT, in[0][i]);                                            \
    }                                                                                                                  \
    static void lower##_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)                        \
    {                                                                                                                  \
        nn_act_fwd(s, ACT, &in[0], &out[0]);                                                                           \
    }                                                                                                                  \
    static void lower##_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out,                  \
                            const nn_tensor *dout, nn_tensor *din)                                                     \
    {                                                                                                                  \
        nn_act_bwd(s, ACT, ACT == NN_ACT_QUICKGELU ? &in[0] : &out[0], dout, &din[0], 0);                             \
    }
ACT_DESC(NN_ACT_RELU, relu)
ACT_DESC(NN_ACT_TANH, tanh_act)
ACT_DESC(NN_ACT_QUICKGELU, quickgelu)

const oh_desc oh_ops_eltwise[] = {
    {"add", 2, {-2, -2}, {2, 2}, 1, 0, eltwise_cases, N_ELTWISE, same_shapes, NULL, add_ref, add_fwd, NULL},
    {"mul (row broadcast)", 2, {-2, -2}, {2, 2}, 1, 0, eltwise_cases, N_ELTWISE, row_broadcast_shapes, NULL,
     mul_bcast_ref, mul_fwd, NULL},
    {"add in place (row broadcast)", 2, {-2, -2}, {2, 2}, 1, 0, eltwise_cases, N_ELTWISE, row_broadcast_shapes, NULL,
     add_bcast_ref, add_bcast_inplace_fwd, NULL},
    {"scale", 1, {-2}, {2}, 1, 0, eltwise_cases, N_ELTWISE, same_shapes, NULL, scale_ref, scale_fwd, NULL},
    {"axpy", 2, {-2, -2}, {2, 2}, 1, 0, eltwise_cases, N_ELTWISE, same_shapes, NULL, axpy_ref, axpy_fwd, NULL},
    {"copy", 1, {-2}, {2}, 1, 0, eltwise_cases, N_ELTWISE, same_shapes, NULL, copy_ref, copy_fwd, NULL},
    {"copy_2d (strided view)", 1, {-1}, {1}, 1, 0, copy_2d_cases, 3, copy_2d_shapes, NULL, copy_2d_ref, copy_2d_fwd,
     NULL},
    {"act relu", 1, {-3}, {3}, 1, 0x1, act_cases, 5, act_shapes, act_prepare, relu_ref, relu_fwd, relu_bwd},
    {"act tanh", 1, {-3}, {3}, 1, 0x1, act_cases, 5, act_shapes, NULL, tanh_act_ref, tanh_act_fwd, tanh_act_bwd},
    {"act quickgelu", 1, {-3}, {3}, 1, 0x1, act_cases, 5, act_shapes, NULL, quickgelu_ref, quickgelu_fwd,
     quickgelu_bwd},
    {NULL},
};

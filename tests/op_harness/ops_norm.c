/* Descriptors of LayerNorm and the row softmax (tests/op_harness/op_harness.h). */
#include <math.h>

#include "op_harness.h"

/* LayerNorm over rows x cols: in x, gamma [cols], beta [cols]; out y, then mean and rstd [rows]
 * for the backward. Over a single column y = beta whatever x: dx and dgamma are exactly zero,
 * so that case checks the forward only. */
static const oh_case ln_cases[] = {{1, 7}, {7, 33}, {33, 50}, {3, 257}, {50, 1, 0, 1}};
static void ln_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = out[0] = (oh_shape){c->rows, c->cols};
    in[1] = in[2] = (oh_shape){1, c->cols};
    out[1] = out[2] = (oh_shape){1, c->rows};
}
static void ln_ref(const oh_case *c, const double *const *in, double *y)
{
    const double *x = in[0], *g = in[1], *b = in[2];
    for (uint32_t r = 0; r < c->rows; r++) {
        const double *xr = x + (size_t)r * c->cols;
        double mu = 0, v = 0;
        for (uint32_t i = 0; i < c->cols; i++) mu += xr[i];
        mu /= c->cols;
        for (uint32_t i = 0; i < c->cols; i++) v += (xr[i] - mu) * (xr[i] - mu);
        double rs = 1 / sqrt(v / c->cols + (double)NN_LAYERNORM_EPS);
        for (uint32_t i = 0; i < c->cols; i++) y[(size_t)r * c->cols + i] = (xr[i] - mu) * rs * g[i] + b[i];
    }
}
static void ln_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_layernorm_fwd(s, &in[0], &in[1], &in[2], &out[0], &out[1], &out[2]);
}
static void ln_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                   nn_tensor *din)
{
    nn_layernorm_bwd(s, &in[0], &in[1], &out[1], &out[2], dout, &din[0], &din[1], &din[2], 0);
}

/* softmax(0.8 x) per row; extra > 0: causal window (row r sees columns <= r % extra). A single
 * column is constant 1: zero gradient, forward only. */
static const oh_case sm_cases[] = {{1, 1, 0, 1}, {7, 7, 7}, {33, 50, 0}, {2 * 50, 50, 50}, {3, 257, 0}};
static const float sm_scale = 0.8f;
static void sm_shapes(const oh_case *c, oh_shape *in, oh_shape *out) { in[0] = out[0] = (oh_shape){c->rows, c->cols}; }
static void sm_ref(const oh_case *c, const double *const *in, double *y)
{
    const double *x = in[0], scale = sm_scale;
    for (uint32_t r = 0; r < c->rows; r++) {
        uint32_t lim = c->extra ? (r % c->extra) + 1 : c->cols;
        if (lim > c->cols) lim = c->cols;
        double mx = -1e300, s = 0;
        for (uint32_t i = 0; i < lim; i++) mx = fmax(mx, scale * x[r * c->cols + i]);
        for (uint32_t i = 0; i < lim; i++) s += exp(scale * x[r * c->cols + i] - mx);
        for (uint32_t i = 0; i < c->cols; i++) y[r * c->cols + i] = i < lim ? exp(scale * x[r * c->cols + i] - mx) / s : 0;
    }
}
static void sm_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_softmax_fwd(s, &in[0], sm_scale, c->extra, &out[0]);
}
static void sm_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                   nn_tensor *din)
{
    nn_softmax_bwd(s, &out[0], dout, sm_scale, &din[0]);
}

const oh_desc oh_ops_norm[] = {
    {"layernorm", 3, {-2, 0.5f, -1}, {3, 1.5f, 1}, 3, 0x7, ln_cases, 5, ln_shapes, NULL, ln_ref, ln_fwd, ln_bwd},
    {"softmax", 1, {-4}, {4}, 1, 0x1, sm_cases, 5, sm_shapes, NULL, sm_ref, sm_fwd, sm_bwd},
    {NULL},
};

/* Descriptors of multi-head attention (tests/op_harness/op_harness.h) on a fused QKV activation
 * (strided column views), causal and not, through both implementations: "attention fused" lets
 * nn_attention pick the fused kernels wherever they fit (head dim 64 on an 8-lane shuffle
 * device such as llvmpipe, where they must take those shapes), "attention gemm" always takes the
 * batched gemms + row softmax. Forward vs the C reference, dq, dk and dv each vs finite
 * differences. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "nn/ops_internal.h" /* nn_profile, nn_attention_impl, nn_texel_reads */
#include "op_harness.h"
#include "testutil.h"

/* rows = T (sequence), cols = D (head dim), extra = H (heads), mode = causal, batch = B.
 * in: q, k, v [B*T, H*D]; out: the attention output [B*T, H*D], the probabilities and the
 * backward's dprobs [B*H*T, T], and the fused QKV and dQKV [B*T, 3*H*D] the op reads and writes
 * through column views (in and din are copied to and from them). */
static const oh_case at_cases[] = {
    {1, 4, 1, 0, 0, 1},  /* one token */
    {7, 8, 2, 0, 1, 2},  /* text-tower style causal */
    {50, 4, 2, 0, 0, 1}, /* image tower sequence length */
    {9, 5, 3, 0, 0, 2},  /* odd head dim */
    {20, 64, 2, 0, 0, 1}, /* CLIP's head dim: the fused kernels, 3 row blocks, edge lanes */
    {9, 64, 1, 0, 1, 2}, /* fused, causal */
};
static const int impl_fused = NN_ATTN_FUSED, impl_gemm = NN_ATTN_GEMM; /* fused forced: also under T2S_PROFILE_KIND=gpu */

static nn_attn_shape at_shape(const oh_case *c)
{
    return (nn_attn_shape){c->batch, c->rows, c->extra, c->cols, (int)c->mode};
}

static void at_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    uint32_t n = c->batch * c->rows, w = c->extra * c->cols;
    in[0] = in[1] = in[2] = out[0] = (oh_shape){n, w};
    out[1] = out[2] = (oh_shape){c->batch * c->extra * c->rows, c->rows};
    out[3] = out[4] = (oh_shape){n, 3 * w};
}

static void at_ref(const oh_case *c, const double *const *in, double *y)
{
    uint32_t B = c->batch, T = c->rows, H = c->extra, D = c->cols, W = H * D;
    const double *q = in[0], *k = in[1], *v = in[2];
    double sc = 1 / sqrt((double)D), *p = malloc(sizeof(double) * T);
    for (uint32_t b = 0; b < B; b++)
        for (uint32_t h = 0; h < H; h++)
            for (uint32_t i = 0; i < T; i++) {
                uint32_t lim = c->mode ? i + 1 : T;
                double mx = -1e300, s = 0;
                for (uint32_t j = 0; j < lim; j++) {
                    double d = 0;
                    const double *qi = q + (size_t)(b * T + i) * W + h * D, *kj = k + (size_t)(b * T + j) * W + h * D;
                    for (uint32_t e = 0; e < D; e++) d += qi[e] * kj[e];
                    p[j] = d * sc;
                    mx = fmax(mx, p[j]);
                }
                for (uint32_t j = 0; j < lim; j++) s += (p[j] = exp(p[j] - mx));
                for (uint32_t e = 0; e < D; e++) {
                    double o = 0;
                    for (uint32_t j = 0; j < lim; j++) o += p[j] / s * v[(size_t)(b * T + j) * W + h * D + e];
                    y[(size_t)(b * T + i) * W + h * D + e] = o;
                }
            }
    free(p);
}

/* the three column views of a fused [B*T, 3W] tensor */
static void views3(const nn_tensor *fused, uint32_t w, nn_tensor *v)
{
    for (uint32_t i = 0; i < 3; i++) v[i] = nn_view_cols(fused, i * w, w);
}

static void at_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_attn_shape sh = at_shape(c);
    uint32_t w = c->extra * c->cols;
    nn_tensor qkv[3];
    views3(&out[3], w, qkv);
    for (int i = 0; i < 3; i++) nn_copy_2d(s, &in[i], &qkv[i]);
    nn_attention_impl = *(const int *)c->param;
    if (nn_attention_impl == NN_ATTN_FUSED) { /* the fused kernels must take head dim 64 on an 8-lane shuffle device */
        const gpu_profile *prof = nn_profile(s);
        int expect = c->cols == 64 && prof->subgroup_shuffle && prof->subgroup_size == 8 && nn_texel_reads;
        gpu_seq *probe;
        assert_int_equal(gpu_seq_create(tu_gpu, &probe), T2S_OK);
        assert_int_equal(nn_attention_fused_fwd(probe, &sh, &qkv[0], &qkv[1], &qkv[2], &out[1], &out[0]), expect);
        gpu_seq_destroy(probe);
        if (c->cols == 64 && !expect)
            fprintf(stderr, "note: fused attention does not run here (head dim %u, subgroup %u)\n", c->cols,
                    prof->subgroup_size);
    }
    nn_attention_fwd(s, &sh, &qkv[0], &qkv[1], &qkv[2], &out[1], &out[0]);
    nn_attention_impl = NN_ATTN_AUTO;
}

static void at_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                   nn_tensor *din)
{
    nn_attn_shape sh = at_shape(c);
    uint32_t w = c->extra * c->cols;
    nn_tensor qkv[3], dqkv[3], dprobs = out[2];
    views3(&out[3], w, qkv);
    views3(&out[4], w, dqkv);
    nn_attention_impl = *(const int *)c->param;
    nn_attention_bwd(s, &sh, &qkv[0], &qkv[1], &qkv[2], &out[1], dout, &dprobs, &dqkv[0], &dqkv[1], &dqkv[2]);
    nn_attention_impl = NN_ATTN_AUTO;
    for (int i = 0; i < 3; i++) nn_copy_2d(s, &dqkv[i], &din[i]);
}

/* The softmax inside the gemm path reads through nn_texel_reads, but softmax has its own
 * descriptor for both read paths, and the fused kernels need texel reads: one run. */
const oh_desc oh_ops_attention[] = {
    {"attention fused", 3, {-1, -1, -1}, {1, 1, 1}, 5, 0x7, at_cases, 6, at_shapes, NULL, at_ref, at_fwd, at_bwd,
     &impl_fused, NULL, NULL, 1},
    {"attention gemm", 3, {-1, -1, -1}, {1, 1, 1}, 5, 0x7, at_cases, 6, at_shapes, NULL, at_ref, at_fwd, at_bwd,
     &impl_gemm, NULL, NULL, 1},
    {NULL},
};

/* The nn op library: fp32 forward and backward ops recorded into a gpu_seq.
 *
 * Every function here only RECORDS dispatches (nothing runs until gpu_seq_submit/run), so a whole
 * training step is recorded once and resubmitted. Shapes are read from the tensors at record time
 * and go into push constants; anything that changes between submissions (learning rate, step
 * count) lives in a buffer. Barriers between ops come from the runtime (op-table write masks).
 * Shape mismatches are programming errors: GPU_ASSERT aborts with a message.
 *
 * Conventions: outputs are written whole (no read-modify-write) unless NN_ACCUMULATE is given.
 * An output must not alias an input unless the op says so. All tensors contiguous unless the op
 * says it takes strided views (see tensor.h). Results are deterministic: no op's result depends on
 * the order in which invocations run (reductions have a fixed tree; scatters use fixed point).
 *
 * Backward naming: nn_<op>_bwd takes the upstream gradient dy (d loss / d output) and writes the
 * gradient(s) w.r.t. the inputs (dx...). Pass NULL for gradients you do not need where allowed. */
#ifndef T2S_NN_OPS_H
#define T2S_NN_OPS_H

#include "gpu/gpu.h"
#include "nn/tensor.h"

/* ---- activations ---- */
typedef enum nn_act {
    NN_ACT_NONE = 0,
    NN_ACT_RELU = 1,
    NN_ACT_TANH = 2,
    NN_ACT_QUICKGELU = 3, /* x * sigmoid(1.702 x) (CLIP) */
} nn_act;

/* ---- matmul ---- */
enum {
    NN_TRANS_A = 1,    /* A is stored K x M (use Aᵀ) */
    NN_TRANS_B = 2,    /* B is stored N x K (use Bᵀ): x·Wᵀ with PyTorch/HF [out, in] weights */
    NN_ACCUMULATE = 4, /* C += result (gradient accumulation); act must be NN_ACT_NONE */
};

/* C[M,N] = act(A·B + bias), with A [M,K] (or [K,M] with NN_TRANS_A), B [K,N] (or [N,K] with
 * NN_TRANS_B), bias [N] (broadcast over rows) or NULL. A, B, C may be strided 2-D views. Tensors
 * with more than 2 dims are read as 2-D (rows x cols). */
void nn_matmul(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, const nn_tensor *bias_or_null, nn_tensor *c,
               int flags, nn_act act);

/* General batched matmul, for attention heads and other strided batches. Batch item
 * z = zo * batch_inner + zi (0 <= z < batch, zi < batch_inner) uses, for each operand X in
 * {A, B, C}, the matrix at element X.off + zo*X.stride_outer + zi*X.stride_inner of X.t with
 * row stride X.ld. C = alpha * op(A)·op(B) (+ bias) (+ C with NN_ACCUMULATE), then act. */
typedef struct nn_gemm_operand {
    const nn_tensor *t;     /* buffer (and base off) */
    uint32_t ld;            /* row stride of one matrix, elements */
    uint32_t stride_outer;  /* elements between consecutive zo */
    uint32_t stride_inner;  /* elements between consecutive zi */
} nn_gemm_operand;
typedef struct nn_gemm_desc {
    uint32_t m, n, k;
    uint32_t batch, batch_inner;  /* batch_inner >= 1 divides batch */
    nn_gemm_operand a, b, c;
    const nn_tensor *bias;        /* [N] or NULL, same for every batch item */
    float alpha;                  /* 1 for a plain product */
    int flags;                    /* NN_TRANS_A | NN_TRANS_B | NN_ACCUMULATE */
    nn_act act;
} nn_gemm_desc;
void nn_gemm(gpu_seq *s, const nn_gemm_desc *d);
/* B may be an NN_F16 tensor (fp16 weight storage; A, C, bias stay fp32, arithmetic is fp32) where
 * this holds: the CPU kernels read halves through R16 texel views, the GPU kernel through
 * 16-bit storage. */
int nn_gemm_f16_supported(const gpu_profile *prof);
/* NULL where nn_gemm_f16_supported holds, else what the device lacks for it, named as Vulkan
 * names it (for one-line refusals of fp16 weights). */
const char *nn_gemm_f16_missing(const gpu_profile *prof);

/* ---- elementwise (contiguous, any shape; n = numel) ---- */
/* out = a + b. b may be smaller than a when numel(a) is a multiple of numel(b): b then repeats
 * (row-vector bias, positional embedding over a batch). out may alias a. */
void nn_add(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out);
/* out = a * b (same repeat rule as nn_add). out may alias a. */
void nn_mul(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out);
/* out = alpha * x. out may alias x. */
void nn_scale(gpu_seq *s, const nn_tensor *x, float alpha, nn_tensor *out);
/* y += alpha * x. */
void nn_axpy(gpu_seq *s, float alpha, const nn_tensor *x, nn_tensor *y);
/* dst = src (same numel; both contiguous). Strided copies: nn_copy_2d. */
void nn_copy(gpu_seq *s, const nn_tensor *src, nn_tensor *dst);
/* dst = src for 2-D views with any row strides (same rows x cols). */
void nn_copy_2d(gpu_seq *s, const nn_tensor *src, nn_tensor *dst);

/* y = act(x); y may alias x. */
void nn_act_fwd(gpu_seq *s, nn_act act, const nn_tensor *x, nn_tensor *y);
/* dx = dy * act'(.). RELU and TANH need the forward OUTPUT y; QUICKGELU needs the INPUT x: pass
 * that one as `saved` (so fused matmul+relu/tanh can be differentiated without the pre-activation).
 * dx may alias dy. With NN_ACCUMULATE in flags dx += ... */
void nn_act_bwd(gpu_seq *s, nn_act act, const nn_tensor *saved, const nn_tensor *dy, nn_tensor *dx, int flags);

/* ---- LayerNorm over the last dim (two-pass, stable variance, eps 1e-5), affine ---- */
#define NN_LAYERNORM_EPS 1e-5f
/* y = (x - mean) * rstd * gamma + beta per row; gamma/beta [C] (NULL: 1 / 0). mean and rstd
 * [rows] are written for the backward pass (may be NULL when no backward is needed). */
void nn_layernorm_fwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *gamma, const nn_tensor *beta, nn_tensor *y,
                      nn_tensor *mean_or_null, nn_tensor *rstd_or_null);
/* dx (may be NULL), dgamma/dbeta [C] (optional; dbeta only together with dgamma), overwritten or
 * accumulated with NN_ACCUMULATE,
 * from x, the saved mean/rstd and gamma. With NN_ACCUMULATE dx is accumulated too. */
void nn_layernorm_bwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *gamma, const nn_tensor *mean,
                      const nn_tensor *rstd, const nn_tensor *dy, nn_tensor *dx, nn_tensor *dgamma_or_null,
                      nn_tensor *dbeta_or_null, int flags);

/* ---- row softmax: y = softmax(scale * x) over the last dim ---- */
/* causal_t > 0: the tensor is a stack of [causal_t x C] score matrices and row r may only see
 * columns <= r % causal_t (masked entries give y = 0). 0: no mask. y may alias x. */
void nn_softmax_fwd(gpu_seq *s, const nn_tensor *x, float scale, uint32_t causal_t, nn_tensor *y);
/* dx = scale * y * (dy - sum(dy * y)) per row. dx may alias dy. */
void nn_softmax_bwd(gpu_seq *s, const nn_tensor *y, const nn_tensor *dy, float scale, nn_tensor *dx);

/* ---- scaled dot-product multi-head attention ---- */
/* q, k, v, out: [B*T, H*Dh] 2-D, possibly strided column views of one fused QKV activation
 * (nn_view_cols). probs: scratch [B*H, T, T] that keeps the softmax probabilities for the
 * backward pass. out = concat_h softmax(Q_h K_hᵀ / sqrt(Dh) (+ causal mask)) V_h. */
typedef struct nn_attn_shape {
    uint32_t batch, seq, heads, head_dim;
    int causal; /* CLIP text tower: 1 */
} nn_attn_shape;
void nn_attention_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                      const nn_tensor *v, nn_tensor *probs, nn_tensor *out);
/* dq, dk, dv: same layout as q, k, v (may be strided views of one fused dQKV). dprobs: scratch
 * [B*H, T, T] (may be the same as nothing else live). Overwrites dq/dk/dv. */
void nn_attention_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                      const nn_tensor *v, const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs,
                      nn_tensor *dq, nn_tensor *dk, nn_tensor *dv);
/* The fused kernels behind nn_attention_fwd/bwd (shaders/nn/attention.comp): head dim 64 on
 * 8-lane subgroups (llvmpipe at 256 bits), any T, causal or not, operands readable as vec4
 * texels. probs / dprobs may be larger than B*H*T*T (the first B*H*T*T elements are used).
 * Record and return 1, or record nothing and return 0 where the shape or device does not fit,
 * under the GPU profile (is_cpu 0: the gemm path), or where nn_attention_impl in ops_internal.h
 * says otherwise. */
int nn_attention_fused_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                           const nn_tensor *v, nn_tensor *probs, nn_tensor *out);
int nn_attention_fused_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                           const nn_tensor *v, const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs,
                           nn_tensor *dq, nn_tensor *dk, nn_tensor *dv);

/* ---- reductions (fixed-order trees: deterministic) ---- */
/* out[0] = sum(x) (NN_SUM) or mean(x) (NN_MEAN) over all elements. */
typedef enum nn_reduce { NN_SUM = 0, NN_MEAN = 1 } nn_reduce;
void nn_reduce_fwd(gpu_seq *s, nn_reduce r, const nn_tensor *x, nn_tensor *out);
/* dx[i] = dout[0] (x 1/n for the mean); dx has x's shape. With NN_ACCUMULATE dx += ... */
void nn_reduce_bwd(gpu_seq *s, nn_reduce r, const nn_tensor *dout, nn_tensor *dx, int flags);
/* out[c] = sum over rows of x[r, c] (bias gradients). NN_ACCUMULATE: out += ... */
void nn_sum_rows(gpu_seq *s, const nn_tensor *x, nn_tensor *out, int flags);
/* out[r] = ||x[r, :]||_2. */
void nn_l2norm_fwd(gpu_seq *s, const nn_tensor *x, nn_tensor *out);
/* dx[r, :] = dout[r] * x[r, :] / max(||x[r]||, 1e-12) (0 for a zero row). */
void nn_l2norm_bwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *norm, const nn_tensor *dout, nn_tensor *dx);
/* out[r] = <a[r], b[r]> / (max(|a[r]|, eps) max(|b[r]|, eps)), eps = 1e-8 (as torch). b may have a
 * single row, then it is compared with every row of a (text embedding vs many views). */
void nn_cosine_fwd(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out);
/* da [rows(a), C], db [rows(b), C] (either may be NULL). With a single-row b, db sums over rows. */
void nn_cosine_bwd(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, const nn_tensor *dout, nn_tensor *da,
                   nn_tensor *db);

/* ---- embedding ---- */
/* out[i, :] = table[idx[i], :]; idx: int32 tensor of n entries, table [V, C], out [n, C].
 * Indices out of [0, V) give a zero row (never a read outside the table). */
void nn_embedding_fwd(gpu_seq *s, const nn_tensor *table, const nn_tensor *idx, nn_tensor *out);
/* dtable[idx[i], :] += dout[i, :], deterministically (fixed point, see below). acc: int64
 * scratch of dtable's shape (nn_tensor_alloc_i64). dtable is overwritten (or accumulated with
 * NN_ACCUMULATE). */
void nn_embedding_bwd(gpu_seq *s, const nn_tensor *idx, const nn_tensor *dout, nn_tensor *acc, nn_tensor *dtable,
                      int flags);

/* ---- deterministic fixed-point scatter-add (gradients gathered through index lists) ----
 * Values are added as round(v * scale) into int64 accumulators with 64-bit atomics: integer
 * addition is associative, so the sum is bit-identical whatever order the atomics run in.
 * With the default scale 2^32: resolution 2.3e-10, range |sum| < 2^31 (~2.1e9); a single term
 * is clamped to |v| <= 2^30. Pick a smaller scale for larger sums. */
#define NN_FIXED_SCALE 4294967296.0f /* any scale must be a power of two (exact products) */
/* acc := 0 */
void nn_fixed_zero(gpu_seq *s, nn_tensor *acc);
/* acc[idx[i] * C + c] += round(src[i, c] * scale) for i < n = rows(src), c < C = cols(src); acc is
 * [V, C] int64, indices outside [0, V) are skipped. */
void nn_fixed_scatter_add(gpu_seq *s, const nn_tensor *idx, const nn_tensor *src, nn_tensor *acc, float scale);
/* out = acc / scale (float), or out += with NN_ACCUMULATE. */
void nn_fixed_to_float(gpu_seq *s, const nn_tensor *acc, float scale, nn_tensor *out, int flags);

/* ---- Adam ---- */
/* hyper: a 4-float tensor read at run time, so one recorded step serves every iteration:
 *   [0] base learning rate, [1] step t (1-based: the step being taken, a float holding an integer),
 *   [2] lr decay factor, [3] decay period in steps (0: constant lr).
 *   lr_t = base * decay^floor((t-1)/period); m = b1 m + (1-b1) g; v = b2 v + (1-b2) g^2;
 *   p -= lr_t * (m / (1-b1^t)) / (sqrt(v / (1-b2^t)) + eps).
 * m and v start at zero (the caller fills them). */
typedef struct nn_adam_cfg {
    float beta1, beta2, eps; /* 0.9, 0.999, 1e-8 */
} nn_adam_cfg;
#define NN_ADAM_DEFAULT ((nn_adam_cfg){0.9f, 0.999f, 1e-8f})
void nn_adam_step(gpu_seq *s, const nn_adam_cfg *cfg, const nn_tensor *hyper, nn_tensor *param,
                  const nn_tensor *grad, nn_tensor *m, nn_tensor *v);
/* hyper[1] += 1: record once after all nn_adam_step calls of a training step. */
void nn_adam_advance(gpu_seq *s, nn_tensor *hyper);

#endif

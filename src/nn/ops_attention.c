/* Multi-head scaled dot-product attention from batched gemms and the row softmax. Heads are
 * strided batches (z = b * H + h): Q_bh starts at row b*T, column h*Dh of q, so the fused QKV
 * activation is used in place, without head split/merge copies. */
#include <math.h>

#include "nn/ops.h"
#include "nn/ops_internal.h"

static void check(const nn_attn_shape *sh, const char *what, const nn_tensor *t)
{
    GPU_ASSERT(nn_rows(t) == sh->batch * sh->seq && nn_cols(t) == sh->heads * sh->head_dim,
               "attention: %s is %u x %u, want %u x %u", what, nn_rows(t), nn_cols(t), sh->batch * sh->seq,
               sh->heads * sh->head_dim);
}

/* The per-head view of a [B*T, H*Dh] tensor. */
static nn_gemm_operand heads(const nn_attn_shape *sh, const nn_tensor *t)
{
    return (nn_gemm_operand){t, t->ld, sh->seq * t->ld, sh->head_dim};
}

/* The [B*H, T, T] score / probability stack. */
static nn_gemm_operand scores(const nn_attn_shape *sh, const nn_tensor *t)
{
    uint32_t tt = sh->seq * sh->seq;
    return (nn_gemm_operand){t, sh->seq, sh->heads * tt, tt};
}

static void gemm(gpu_seq *s, const nn_attn_shape *sh, uint32_t m, uint32_t n, uint32_t k, nn_gemm_operand a,
                 nn_gemm_operand b, nn_gemm_operand c, float alpha, int flags)
{
    nn_gemm_desc d = {.m = m, .n = n, .k = k, .batch = sh->batch * sh->heads, .batch_inner = sh->heads,
                      .a = a, .b = b, .c = c, .bias = NULL, .alpha = alpha, .flags = flags, .act = NN_ACT_NONE};
    nn_gemm(s, &d);
}

void nn_attention_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                      const nn_tensor *v, nn_tensor *probs, nn_tensor *out)
{
    check(sh, "q", q);
    check(sh, "k", k);
    check(sh, "v", v);
    check(sh, "out", out);
    uint32_t T = sh->seq, D = sh->head_dim;
    GPU_ASSERT(nn_numel(probs) == (uint64_t)sh->batch * sh->heads * T * T && nn_is_contiguous(probs),
               "attention: probs needs %u x %u x %u contiguous", sh->batch * sh->heads, T, T);
    float scale = 1.0f / sqrtf((float)D);
    gemm(s, sh, T, T, D, heads(sh, q), heads(sh, k), scores(sh, probs), scale, NN_TRANS_B);
    nn_softmax_fwd(s, probs, 1.0f, sh->causal ? T : 0, probs);
    gemm(s, sh, T, D, T, scores(sh, probs), heads(sh, v), heads(sh, out), 1.0f, 0);
}

void nn_attention_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                      const nn_tensor *v, const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs,
                      nn_tensor *dq, nn_tensor *dk, nn_tensor *dv)
{
    check(sh, "dout", dout);
    check(sh, "dq", dq);
    check(sh, "dk", dk);
    check(sh, "dv", dv);
    uint32_t T = sh->seq, D = sh->head_dim;
    GPU_ASSERT(nn_numel(dprobs) == nn_numel(probs) && nn_is_contiguous(dprobs), "attention_bwd: dprobs shape");
    float scale = 1.0f / sqrtf((float)D);
    /* dP = dO · Vᵀ; dV = Pᵀ · dO */
    gemm(s, sh, T, T, D, heads(sh, dout), heads(sh, v), scores(sh, dprobs), 1.0f, NN_TRANS_B);
    gemm(s, sh, T, D, T, scores(sh, probs), heads(sh, dout), heads(sh, dv), 1.0f, NN_TRANS_A);
    /* dS = softmax'(P) dP (masked entries have P = 0, so their gradient is 0) */
    nn_softmax_bwd(s, probs, dprobs, 1.0f, dprobs);
    /* dQ = scale dS · K; dK = scale dSᵀ · Q */
    gemm(s, sh, T, D, T, scores(sh, dprobs), heads(sh, k), heads(sh, dq), scale, 0);
    gemm(s, sh, T, D, T, scores(sh, dprobs), heads(sh, q), heads(sh, dk), scale, NN_TRANS_A);
}

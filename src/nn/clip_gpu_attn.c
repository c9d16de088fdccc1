/* Multi-head attention for the CLIP towers: the op library's fused kernels where they fit the
 * shape and device (nn_attention_fused_fwd/bwd), else composed of the strided batched gemm and
 * row softmax (same contract as nn_attention_fwd/bwd in ops.h: q, k, v, out are [B*T][H*Dh]
 * possibly strided column views, probs [B*H][T][T]). One gemm covers every (image, head) pair:
 * batch item z = b*H + h, so the head offset is the inner stride and the image the outer one. */
#include <math.h>

#include "nn/clip_gpu_internal.h"

/* A [T][Dh] head slice of a [B*T][H*Dh] activation. */
static nn_gemm_operand head_op(const nn_tensor *t, const nn_attn_shape *sh)
{
    return (nn_gemm_operand){t, t->ld, sh->seq * t->ld, sh->head_dim};
}

/* A [T][T] matrix of a [B*H][T][T] stack. */
static nn_gemm_operand score_op(const nn_tensor *t, const nn_attn_shape *sh)
{
    uint32_t tt = sh->seq * sh->seq;
    return (nn_gemm_operand){t, sh->seq, sh->heads * tt, tt};
}

static void gemm(gpu_seq *s, uint32_t m, uint32_t n, uint32_t k, const nn_attn_shape *sh, nn_gemm_operand a,
                 nn_gemm_operand b, nn_gemm_operand c, float alpha, int flags)
{
    nn_gemm_desc d = {.m = m, .n = n, .k = k, .batch = sh->batch * sh->heads, .batch_inner = sh->heads,
                      .a = a, .b = b, .c = c, .bias = NULL, .alpha = alpha, .flags = flags, .act = NN_ACT_NONE};
    nn_gemm(s, &d);
}

void clip_attn_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k, const nn_tensor *v,
                   nn_tensor *probs, nn_tensor *out)
{
    uint32_t T = sh->seq, D = sh->head_dim;
    float scale = 1.0f / sqrtf((float)D);
    GPU_ASSERT(nn_numel(probs) >= (uint64_t)sh->batch * sh->heads * T * T, "attention: probs too small");
    if (nn_attention_fused_fwd(s, sh, q, k, v, probs, out)) return;
    /* S = Q Kᵀ / sqrt(Dh), P = softmax(S) (causal: row r sees columns <= r) */
    gemm(s, T, T, D, sh, head_op(q, sh), head_op(k, sh), score_op(probs, sh), scale, NN_TRANS_B);
    nn_tensor p = nn_reshape_2d(probs, sh->batch * sh->heads * T, T);
    nn_softmax_fwd(s, &p, 1.0f, sh->causal ? T : 0, &p);
    /* O = P V */
    gemm(s, T, D, T, sh, score_op(probs, sh), head_op(v, sh), head_op(out, sh), 1.0f, 0);
}

void clip_attn_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k, const nn_tensor *v,
                   const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs, nn_tensor *dq, nn_tensor *dk,
                   nn_tensor *dv)
{
    if (nn_attention_fused_bwd(s, sh, q, k, v, probs, dout, dprobs, dq, dk, dv)) return;
    uint32_t T = sh->seq, D = sh->head_dim;
    float scale = 1.0f / sqrtf((float)D);
    /* dV = Pᵀ dO; dP = dO Vᵀ; dS = P * (dP - rowsum(dP * P)) (masked entries have P = 0, so dS = 0
     * there); dQ = dS K / sqrt(Dh); dK = dSᵀ Q / sqrt(Dh) */
    gemm(s, T, D, T, sh, score_op(probs, sh), head_op(dout, sh), head_op(dv, sh), 1.0f, NN_TRANS_A);
    gemm(s, T, T, D, sh, head_op(dout, sh), head_op(v, sh), score_op(dprobs, sh), 1.0f, NN_TRANS_B);
    nn_tensor p = nn_reshape_2d(probs, sh->batch * sh->heads * T, T);
    nn_tensor dp = nn_reshape_2d(dprobs, sh->batch * sh->heads * T, T);
    nn_softmax_bwd(s, &p, &dp, 1.0f, &dp);
    gemm(s, T, D, T, sh, score_op(dprobs, sh), head_op(k, sh), head_op(dq, sh), scale, 0);
    gemm(s, T, D, T, sh, score_op(dprobs, sh), head_op(q, sh), head_op(dk, sh), scale, NN_TRANS_A);
}

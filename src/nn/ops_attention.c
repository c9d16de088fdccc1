/* Multi-head scaled dot-product attention: the fused kernels (shaders/nn/attention.comp, head
 * dim 64 on 8-lane subgroups: one dispatch forward, two backward) or else batched gemms and the
 * row softmax. Heads are strided batches (z = b * H + h): Q_bh starts at row b*T, column h*Dh of q,
 * so the fused QKV activation is used in place, without head split/merge copies. */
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

int nn_attention_impl = NN_ATTN_AUTO;

typedef struct attn_push {
    uint32_t t, heads, causal;
    uint32_t in0_off, in0_ld, in1_off, in1_ld, in2_off, in2_ld;
    uint32_t p_off, s_off;
    uint32_t out0_off, out0_ld, out1_off, out1_ld;
    float scale;
} attn_push;

/* The fused kernels are the CPU profile's (register tiles; GPUs take the gemm path): they need
 * head dim 64, 8-lane subgroups with shuffles (llvmpipe at 256 bits), and the [B*T][H*64]
 * operands (the first n_tex of ops) readable as vec4 texels. */
static int fused_ok(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *const *ops, uint32_t n, uint32_t n_tex)
{
    const gpu_profile *prof = nn_profile(s);
    if (nn_attention_impl == NN_ATTN_GEMM || (nn_attention_impl == NN_ATTN_AUTO && !prof->is_cpu) ||
        sh->head_dim != 64 || !prof->subgroup_shuffle || prof->subgroup_size != 8)
        return 0;
    gpu_buf tex[4];
    for (uint32_t i = 0; i < n; i++) {
        if (ops[i]->dtype != NN_F32 || ops[i]->slab32 || ((ops[i]->off | ops[i]->ld) & 3)) return 0;
        if (i < n_tex) tex[i] = ops[i]->buf;
    }
    return nn_texel_bindable(prof, tex, n_tex, 4);
}

static void check_stack(const nn_attn_shape *sh, const char *what, const nn_tensor *t)
{
    GPU_ASSERT(nn_is_contiguous(t) && nn_numel(t) >= (uint64_t)sh->batch * sh->heads * sh->seq * sh->seq,
               "attention: %s needs %u x %u x %u contiguous elements", what, sh->batch * sh->heads, sh->seq, sh->seq);
}

int nn_attention_fused_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                           const nn_tensor *v, nn_tensor *probs, nn_tensor *out)
{
    const nn_tensor *ops[4] = {q, k, v, out};
    if (!fused_ok(s, sh, ops, 4, 3)) return 0;
    check_stack(sh, "probs", probs);
    attn_push pc = {sh->seq, sh->heads, sh->causal != 0, q->off, q->ld, k->off, k->ld, v->off, v->ld,
                    probs->off, 0, out->off, out->ld, 0, 0, 1.0f / sqrtf((float)sh->head_dim)};
    gpu_buf bind[5] = {q->buf, k->buf, v->buf, probs->buf, out->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_attention_fwd, bind, 5, &pc, sizeof pc, sh->seq, sh->batch * sh->heads, 1);
    return 1;
}

int nn_attention_fused_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k,
                           const nn_tensor *v, const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs,
                           nn_tensor *dq, nn_tensor *dk, nn_tensor *dv)
{
    const nn_tensor *rows_ops[7] = {dout, v, k, q, dq, dk, dv}, *cols_ops[2] = {dout, q};
    if (!fused_ok(s, sh, rows_ops, 7, 3) || !fused_ok(s, sh, cols_ops, 2, 2)) return 0;
    check_stack(sh, "probs", probs);
    check_stack(sh, "dprobs", dprobs);
    float scale = 1.0f / sqrtf((float)sh->head_dim);
    /* rows: dS (over dprobs) and dQ; then columns: dK, dV from P and dS */
    attn_push rows = {sh->seq, sh->heads, sh->causal != 0, dout->off, dout->ld, v->off, v->ld, k->off, k->ld,
                      probs->off, dprobs->off, dq->off, dq->ld, 0, 0, scale};
    gpu_buf rb[6] = {dout->buf, v->buf, k->buf, probs->buf, dprobs->buf, dq->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_attention_bwd_rows, rb, 6, &rows, sizeof rows, sh->seq, sh->batch * sh->heads, 1);
    attn_push cols = {sh->seq, sh->heads, sh->causal != 0, dout->off, dout->ld, q->off, q->ld, 0, 0,
                      probs->off, dprobs->off, dk->off, dk->ld, dv->off, dv->ld, scale};
    gpu_buf cb[6] = {dout->buf, q->buf, probs->buf, dprobs->buf, dk->buf, dv->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_attention_bwd_cols, cb, 6, &cols, sizeof cols, sh->seq, sh->batch * sh->heads, 1);
    return 1;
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
    if (nn_attention_fused_fwd(s, sh, q, k, v, probs, out)) return;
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
    if (nn_attention_fused_bwd(s, sh, q, k, v, probs, dout, dprobs, dq, dk, dv)) return;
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

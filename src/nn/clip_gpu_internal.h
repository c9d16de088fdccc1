/* Private state shared by clip_gpu.c (weights), clip_gpu_text.c and clip_gpu_image.c. */
#ifndef T2S_NN_CLIP_GPU_INTERNAL_H
#define T2S_NN_CLIP_GPU_INTERNAL_H

#include "nn/clip_gpu.h"
#include "nn/ops.h"

/* One transformer block's weights on the device ([out][in] linear weights, as on the host). */
typedef struct clip_gpu_layer {
    nn_tensor ln1_w, ln1_b, qkv_w, qkv_b, out_w, out_b, ln2_w, ln2_b, fc1_w, fc1_b, fc2_w, fc2_b;
} clip_gpu_layer;

typedef struct clip_gpu_text_entry {
    int n;          /* ids used: 0..eot */
    int32_t *ids;
    float *emb;     /* proj_dim */
} clip_gpu_text_entry;

/* Scratch of the text tower, sized for the full context and viewed per prompt. */
typedef struct clip_gpu_text_ws {
    int ready;
    nn_tensor ids, x, h, qkv, probs, attn, u, pooled, emb;
    gpu_seq *seq;
} clip_gpu_text_ws;

struct clip_gpu {
    gpu_ctx *g;
    clip_config cfg;
    uint64_t hash, weight_bytes;
    int fp16;  /* linear weights stored as fp16 */
    int slab;  /* linear weights stored in 32-column slabs (nn_tensor_from_host_slab) */
    /* text tower */
    nn_tensor tok_emb, text_pos, final_ln_w, final_ln_b, text_proj;
    clip_gpu_layer *text_layers;
    /* image tower; clspos = positional embedding with the class embedding added to row 0 */
    nn_tensor patch_w, clspos, pre_ln_w, pre_ln_b, post_ln_w, post_ln_b, vis_proj;
    clip_gpu_layer *vis_layers;
    /* every weight tensor, for freeing */
    nn_tensor *owned;
    int n_owned, cap_owned;
    /* text cache */
    clip_gpu_text_entry *cache;
    uint32_t n_cache, cap_cache, hits, misses;
    clip_gpu_text_ws tw;
};

void clip_gpu_text_free(clip_gpu *c);

/* Multi-head attention from strided batched gemm + row softmax (clip_gpu_attn.c); the contract
 * of nn_attention_fwd / nn_attention_bwd in ops.h. */
void clip_attn_fwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k, const nn_tensor *v,
                   nn_tensor *probs, nn_tensor *out);
void clip_attn_bwd(gpu_seq *s, const nn_attn_shape *sh, const nn_tensor *q, const nn_tensor *k, const nn_tensor *v,
                   const nn_tensor *probs, const nn_tensor *dout, nn_tensor *dprobs, nn_tensor *dq, nn_tensor *dk,
                   nn_tensor *dv);

#endif

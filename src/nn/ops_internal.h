/* Helpers shared by the op implementations (not part of the public API). */
#ifndef T2S_NN_OPS_INTERNAL_H
#define T2S_NN_OPS_INTERNAL_H

#include "gpu/gpu.h"
#include "nn/tensor.h"

/* The profile of the device a sequence records for. */
const gpu_profile *nn_profile(gpu_seq *s);
/* Assert a tensor is contiguous and return its element count (what = op name for the message). */
uint32_t nn_check_contig(const char *what, const nn_tensor *t);
/* Assert two tensors have the same element count. */
void nn_check_same(const char *what, const nn_tensor *a, const nn_tensor *b);

/* Dispatch n elements along x for a shader that computes i = gid.x + gid.y * gl_NumWorkGroups.x * den_x
 * (more workgroups than the device allows in x spill into y: gpu_cmd_dispatch_wide). */
void nn_dispatch_1d(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec, const gpu_buf *bind,
                    uint32_t n_bind, const void *push, uint32_t push_bytes, uint64_t n);
/* Whether every range in bind[0..n) can be bound as a uniform texel buffer of texel_floats
 * (1 or 4) floats per texel on this device (offset alignment, whole texels, element limit), and
 * nn_texel_reads allows it. */
int nn_texel_bindable(const gpu_profile *prof, const gpu_buf *bind, uint32_t n, uint32_t texel_floats);
/* Tests and benchmarks: 0 makes the row ops (layernorm, activations, fused attention) read
 * through storage buffers (attention: its gemm path) even where texel views would do; default 1. */
extern int nn_texel_reads;
/* Tests and benchmarks: which attention nn_attention_fwd/bwd and the CLIP towers record, to
 * compare the two side by side: NN_ATTN_AUTO (default) the fused kernels wherever they fit under
 * the CPU profile (is_cpu), the gemms on GPUs; NN_ATTN_GEMM always the batched gemms + row
 * softmax; NN_ATTN_FUSED the fused kernels wherever they fit, whatever the profile. */
enum { NN_ATTN_AUTO = 0, NN_ATTN_GEMM = 1, NN_ATTN_FUSED = 2 };
extern int nn_attention_impl;
/* Benchmarks only: force a matmul kernel (a gpu_op), -1 = let the profile choose. */
extern int nn_gemm_force_op;

#endif

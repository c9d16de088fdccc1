/* nn tensors: an fp32 array on the device with a row-major shape of up to 4 dims.
 *
 * A tensor is a bound buffer range (gpu_buf, whose offset keeps the device's storage alignment)
 * plus an element offset `off` into it, so a view can start at any element (a row of a batch, a
 * head's columns) without copying. 2-D views of a wider matrix (e.g. the Q columns of a fused
 * QKV activation) keep a row stride `ld`; only matmul and attention accept such strided views,
 * every other op asserts that its tensors are contiguous (nn_is_contiguous).
 *
 * Shapes: shape[0] is the slowest dim; shape[ndim-1] is the row length. "rows" of a tensor =
 * product of all dims but the last, "cols" = the last dim.
 *
 * Integer tensors (embedding indices) use the same struct with 32-bit elements (int32/uint32).
 * Fixed-point gradient accumulators are 64-bit (see nn_fixed_* in ops.h): nn_tensor_alloc_i64.
 *
 * fp16 storage (dtype NN_F16, from nn_tensor_from_host_f16): IEEE half elements, off/ld counted
 * in halves. Only matmul's B operand reads them (frozen weights: half the memory and bandwidth,
 * fp32 arithmetic); every other op takes fp32 tensors. The same holds for weights stored in
 * 32-column slabs (slab32, from nn_tensor_from_host_slab): matmul's B only, no views. */
#ifndef T2S_NN_TENSOR_H
#define T2S_NN_TENSOR_H

#include <stdint.h>

#include "core/status.h"
#include "gpu/gpu.h"

#define NN_MAX_DIMS 4

typedef enum nn_dtype { NN_F32 = 0, NN_F16 = 1 } nn_dtype;

typedef struct nn_tensor {
    gpu_buf buf;                  /* bound range; the elements live at buf + off*4 ... */
    uint32_t off;                 /* first element inside buf (elements of 4 bytes) */
    uint32_t ld;                  /* row stride in elements (>= cols); == cols when contiguous */
    int ndim;                     /* 1..4 */
    uint32_t shape[NN_MAX_DIMS];  /* unused dims are 1 */
    nn_dtype dtype;               /* NN_F32 unless made by nn_tensor_from_host_f16 */
    int slab32;                   /* 2-D weights in 32-column slabs (nn_tensor_from_host_slab) */
} nn_tensor;

/* Shape helpers. nn_shape(2, (uint32_t[]){M, N}) etc. */
uint64_t nn_numel(const nn_tensor *t);           /* product of the shape */
uint32_t nn_cols(const nn_tensor *t);            /* shape[ndim-1] */
uint32_t nn_rows(const nn_tensor *t);            /* numel / cols */
int nn_is_contiguous(const nn_tensor *t);        /* ld == cols (or a single row) */
/* Describe existing memory (b must be large enough: asserted). */
nn_tensor nn_tensor_of(gpu_buf b, int ndim, const uint32_t *shape);
nn_tensor nn_tensor_2d(gpu_buf b, uint32_t rows, uint32_t cols);

/* Allocation: a fresh range of the right size (contents undefined). Free with nn_tensor_free. */
t2s_status nn_tensor_alloc(gpu_ctx *g, int ndim, const uint32_t *shape, nn_tensor *out);
t2s_status nn_tensor_alloc_2d(gpu_ctx *g, uint32_t rows, uint32_t cols, nn_tensor *out);
/* 64-bit elements (fixed-point accumulators): same shape rules, 8 bytes per element. The
 * tensor's off/ld then count 8-byte elements. */
t2s_status nn_tensor_alloc_i64(gpu_ctx *g, int ndim, const uint32_t *shape, nn_tensor *out);
void nn_tensor_free(gpu_ctx *g, nn_tensor *t); /* only for tensors from nn_tensor_alloc* */

/* Host transfers of a contiguous tensor (numel floats). Strided views: row by row. */
t2s_status nn_tensor_upload(gpu_ctx *g, const nn_tensor *t, const float *src);
t2s_status nn_tensor_download(gpu_ctx *g, const nn_tensor *t, float *dst);
/* Allocate + upload in one call. */
t2s_status nn_tensor_from_host(gpu_ctx *g, int ndim, const uint32_t *shape, const float *src, nn_tensor *out);
/* The same as an NN_F16 tensor: src rounded to nearest-even halves (the range is padded to 16
 * bytes so it can be a vec4 texel view). Free with nn_tensor_free. */
t2s_status nn_tensor_from_host_f16(gpu_ctx *g, int ndim, const uint32_t *shape, const float *src, nn_tensor *out);
uint32_t nn_elem_bytes(const nn_tensor *t); /* 2 for NN_F16, else 4 */
/* A 2-D weight matrix (rows x cols, row-major in src) stored in slabs of 32 columns: element
 * (r, c) at (c / 32) * ld + r * 32 + c % 32, ld = rows * 32 (the slab stride), the last slab
 * zero-padded. Why: a matmul reading B = W or B = Wᵀ then walks one contiguous 128-byte row per
 * k (or 32 contiguous rows per 32 k) instead of one row per page, which the CPU's prefetchers and
 * TLB follow. Only nn_gemm's B operand reads it (slab32 set); fp32 or fp16 (half = 1). */
t2s_status nn_tensor_from_host_slab(gpu_ctx *g, uint32_t rows, uint32_t cols, const float *src, int half,
                                    nn_tensor *out);

/* Views (no copy; the parent must outlive them). The bound range is shrunk to what the view
 * touches (so views of big buffers respect maxStorageBufferRange), aligned down as needed. */
/* Rows [first, first+n) of the tensor seen as 2-D (rows x cols); keeps ld. */
nn_tensor nn_view_rows(const nn_tensor *t, uint32_t first, uint32_t n);
/* Columns [first, first+n) of the tensor seen as 2-D: a strided view (ld = parent's ld). */
nn_tensor nn_view_cols(const nn_tensor *t, uint32_t first, uint32_t n);
/* Same elements, another shape (numel must match; contiguous tensors only). */
nn_tensor nn_reshape(const nn_tensor *t, int ndim, const uint32_t *shape);
nn_tensor nn_reshape_2d(const nn_tensor *t, uint32_t rows, uint32_t cols);

#endif

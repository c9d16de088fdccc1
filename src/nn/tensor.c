/* nn tensors: shapes, allocation, host transfers and views over gpu_buf ranges. */
#include "nn/tensor.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/half.h"

static nn_tensor make(gpu_buf b, int ndim, const uint32_t *shape)
{
    GPU_ASSERT(ndim >= 1 && ndim <= NN_MAX_DIMS, "tensor: %d dims (1..%d allowed)", ndim, NN_MAX_DIMS);
    nn_tensor t = {.buf = b, .off = 0, .ndim = ndim};
    for (int i = 0; i < NN_MAX_DIMS; i++) t.shape[i] = i < ndim ? shape[i] : 1;
    t.ld = t.shape[ndim - 1];
    return t;
}

uint64_t nn_numel(const nn_tensor *t)
{
    uint64_t n = 1;
    for (int i = 0; i < t->ndim; i++) n *= t->shape[i];
    return n;
}

uint32_t nn_cols(const nn_tensor *t) { return t->shape[t->ndim - 1]; }
uint32_t nn_rows(const nn_tensor *t) { return (uint32_t)(nn_numel(t) / (nn_cols(t) ? nn_cols(t) : 1)); }
int nn_is_contiguous(const nn_tensor *t) { return t->ld == nn_cols(t) || nn_rows(t) <= 1; }

/* Elements a (possibly strided) tensor spans from its first element. */
static uint64_t span(const nn_tensor *t)
{
    uint64_t rows = nn_rows(t), cols = nn_cols(t);
    return rows == 0 || cols == 0 ? 0 : (rows - 1) * t->ld + cols;
}

nn_tensor nn_tensor_of(gpu_buf b, int ndim, const uint32_t *shape)
{
    nn_tensor t = make(b, ndim, shape);
    GPU_ASSERT(nn_numel(&t) * 4 <= b.size, "tensor of %llu floats does not fit a %llu-byte buffer",
               (unsigned long long)nn_numel(&t), (unsigned long long)b.size);
    return t;
}

nn_tensor nn_tensor_2d(gpu_buf b, uint32_t rows, uint32_t cols)
{
    return nn_tensor_of(b, 2, (uint32_t[]){rows, cols});
}

static t2s_status alloc_elems(gpu_ctx *g, int ndim, const uint32_t *shape, uint64_t elem_bytes, nn_tensor *out)
{
    nn_tensor t = make((gpu_buf){0}, ndim, shape);
    uint64_t bytes = nn_numel(&t) * elem_bytes;
    T2S_TRY(gpu_alloc(g, bytes ? bytes : elem_bytes, &t.buf));
    *out = t;
    return T2S_OK;
}

t2s_status nn_tensor_alloc(gpu_ctx *g, int ndim, const uint32_t *shape, nn_tensor *out)
{
    return alloc_elems(g, ndim, shape, 4, out);
}

t2s_status nn_tensor_alloc_2d(gpu_ctx *g, uint32_t rows, uint32_t cols, nn_tensor *out)
{
    return alloc_elems(g, 2, (uint32_t[]){rows, cols}, 4, out);
}

t2s_status nn_tensor_alloc_i64(gpu_ctx *g, int ndim, const uint32_t *shape, nn_tensor *out)
{
    return alloc_elems(g, ndim, shape, 8, out);
}

uint32_t nn_elem_bytes(const nn_tensor *t) { return t->dtype == NN_F16 ? 2 : 4; }

/* An error naming the first of n floats beyond the fp16 range (it would become infinity). */
static t2s_status check_f16_range(const float *src, uint64_t n)
{
    for (uint64_t i = 0; i < n; i++)
        if (fabsf(src[i]) > 65504.0f && isfinite(src[i]))
            return t2s_fail(T2S_E_INPUT, "element %llu is %g, outside the fp16 range (|x| <= 65504)", (unsigned long long)i,
                            (double)src[i]);
    return T2S_OK;
}

/* n floats (range-checked) as halves in a new zero-padded array of *bytes (a multiple of 16). */
static t2s_status to_halves(const float *src, uint64_t n, uint16_t **out, uint64_t *bytes)
{
    *bytes = (n * 2 + 15) & ~(uint64_t)15;
    uint16_t *h = calloc(*bytes / 2 ? *bytes / 2 : 8, 2);
    if (!h) return t2s_fail(T2S_E_RUNTIME, "tensor: out of memory converting %llu weights to fp16", (unsigned long long)n);
    for (uint64_t i = 0; i < n; i++) h[i] = t2s_f32_to_f16(src[i]);
    *out = h;
    return T2S_OK;
}

static t2s_status upload_new(gpu_ctx *g, const void *data, uint64_t bytes, nn_tensor *t)
{
    t2s_status s = gpu_alloc(g, bytes ? bytes : 16, &t->buf);
    if (s == T2S_OK && bytes) s = gpu_upload(g, t->buf, 0, data, bytes);
    if (s != T2S_OK) gpu_free(g, &t->buf);
    return s;
}

t2s_status nn_tensor_from_host_f16(gpu_ctx *g, int ndim, const uint32_t *shape, const float *src, nn_tensor *out)
{
    nn_tensor t = make((gpu_buf){0}, ndim, shape);
    t.dtype = NN_F16;
    uint64_t bytes;
    uint16_t *h;
    T2S_TRY(check_f16_range(src, nn_numel(&t)));
    T2S_TRY(to_halves(src, nn_numel(&t), &h, &bytes));
    t2s_status s = upload_new(g, h, bytes, &t);
    free(h);
    t.buf.elem = GPU_ELEM_F16; /* texel views of it read halves */
    if (s == T2S_OK) *out = t;
    return s;
}

t2s_status nn_tensor_from_host_slab(gpu_ctx *g, uint32_t rows, uint32_t cols, const float *src, int half,
                                    nn_tensor *out)
{
    nn_tensor t = make((gpu_buf){0}, 2, (uint32_t[]){rows, cols});
    t.slab32 = 1;
    t.ld = rows * 32;
    t.dtype = half ? NN_F16 : NN_F32;
    uint64_t slabs = (cols + 31) / 32, n = slabs * t.ld;
    if (half) T2S_TRY(check_f16_range(src, (uint64_t)rows * cols)); /* indices as the caller knows them */
    float *packed = calloc(n ? n : 1, sizeof *packed);
    if (!packed) return t2s_fail(T2S_E_RUNTIME, "tensor: out of memory packing a %u x %u weight", rows, cols);
    for (uint32_t r = 0; r < rows; r++)
        for (uint32_t c = 0; c < cols; c++) packed[(uint64_t)(c / 32) * t.ld + (uint64_t)r * 32 + c % 32] = src[(uint64_t)r * cols + c];
    t2s_status s;
    if (half) {
        uint64_t bytes;
        uint16_t *h = NULL;
        s = to_halves(packed, n, &h, &bytes);
        if (s == T2S_OK) s = upload_new(g, h, bytes, &t);
        free(h);
    } else {
        s = upload_new(g, packed, n * 4, &t);
    }
    free(packed);
    if (half) t.buf.elem = GPU_ELEM_F16;
    if (s == T2S_OK) *out = t;
    return s;
}

void nn_tensor_free(gpu_ctx *g, nn_tensor *t)
{
    gpu_free(g, &t->buf);
    memset(t, 0, sizeof *t);
}

t2s_status nn_tensor_upload(gpu_ctx *g, const nn_tensor *t, const float *src)
{
    uint32_t rows = nn_rows(t), cols = nn_cols(t);
    if (nn_is_contiguous(t)) return gpu_upload(g, t->buf, (uint64_t)t->off * 4, src, nn_numel(t) * 4);
    for (uint32_t r = 0; r < rows; r++)
        T2S_TRY(gpu_upload(g, t->buf, ((uint64_t)t->off + (uint64_t)r * t->ld) * 4, src + (uint64_t)r * cols,
                           (uint64_t)cols * 4));
    return T2S_OK;
}

t2s_status nn_tensor_download(gpu_ctx *g, const nn_tensor *t, float *dst)
{
    uint32_t rows = nn_rows(t), cols = nn_cols(t);
    if (nn_is_contiguous(t)) return gpu_download(g, t->buf, (uint64_t)t->off * 4, dst, nn_numel(t) * 4);
    for (uint32_t r = 0; r < rows; r++)
        T2S_TRY(gpu_download(g, t->buf, ((uint64_t)t->off + (uint64_t)r * t->ld) * 4, dst + (uint64_t)r * cols,
                             (uint64_t)cols * 4));
    return T2S_OK;
}

t2s_status nn_tensor_from_host(gpu_ctx *g, int ndim, const uint32_t *shape, const float *src, nn_tensor *out)
{
    T2S_TRY(nn_tensor_alloc(g, ndim, shape, out));
    return nn_tensor_upload(g, out, src);
}

/* Re-base a view so its bound range covers exactly [first element, first + span) rounded out to
 * 256 bytes (a multiple of every device's minStorageBufferOffsetAlignment, which Vulkan caps at
 * 256): views of big buffers then bind small ranges. */
static nn_tensor rebase(nn_tensor t)
{
    GPU_ASSERT(t.dtype == NN_F32, "view of an fp16 tensor (weights are used whole)");
    const uint64_t align = 256;
    uint64_t first = t.buf.offset + (uint64_t)t.off * 4;
    uint64_t start = first / align * align;
    if (start < t.buf.offset) start = t.buf.offset; /* the parent's own offset is aligned */
    uint64_t end = first + span(&t) * 4;
    uint64_t buf_end = t.buf.offset + t.buf.size;
    GPU_ASSERT(end <= buf_end, "view outside its tensor");
    t.off = (uint32_t)((first - start) / 4);
    t.buf = gpu_view(t.buf, start - t.buf.offset, (end > start ? end : start + 4) - start);
    if (t.buf.offset + t.buf.size > buf_end) t.buf.size = buf_end - t.buf.offset;
    return t;
}

nn_tensor nn_view_rows(const nn_tensor *t, uint32_t first, uint32_t n)
{
    uint32_t rows = nn_rows(t), cols = nn_cols(t);
    GPU_ASSERT(!t->slab32, "view_rows of a slab-stored weight");
    GPU_ASSERT(first + n <= rows, "view_rows: rows [%u, %u) of %u", first, first + n, rows);
    nn_tensor v = *t;
    v.ndim = 2;
    v.shape[0] = n;
    v.shape[1] = cols;
    v.shape[2] = v.shape[3] = 1;
    v.off = t->off + first * t->ld;
    return rebase(v);
}

nn_tensor nn_view_cols(const nn_tensor *t, uint32_t first, uint32_t n)
{
    uint32_t rows = nn_rows(t), cols = nn_cols(t);
    GPU_ASSERT(!t->slab32, "view_cols of a slab-stored weight");
    GPU_ASSERT(first + n <= cols, "view_cols: cols [%u, %u) of %u", first, first + n, cols);
    nn_tensor v = *t;
    v.ndim = 2;
    v.shape[0] = rows;
    v.shape[1] = n;
    v.shape[2] = v.shape[3] = 1;
    v.off = t->off + first;
    return rebase(v);
}

nn_tensor nn_reshape(const nn_tensor *t, int ndim, const uint32_t *shape)
{
    GPU_ASSERT(nn_is_contiguous(t) && !t->slab32, "reshape of a strided view or a slab-stored weight");
    nn_tensor v = make(t->buf, ndim, shape);
    v.off = t->off;
    v.dtype = t->dtype;
    GPU_ASSERT(nn_numel(&v) == nn_numel(t), "reshape: %llu elements into %llu", (unsigned long long)nn_numel(t),
               (unsigned long long)nn_numel(&v));
    return v;
}

nn_tensor nn_reshape_2d(const nn_tensor *t, uint32_t rows, uint32_t cols)
{
    return nn_reshape(t, 2, (uint32_t[]){rows, cols});
}

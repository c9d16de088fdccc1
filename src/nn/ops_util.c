/* Shared checks for the op implementations. */

#include "nn/ops_internal.h"

const gpu_profile *nn_profile(gpu_seq *s) { return gpu_get_profile(gpu_seq_ctx(s)); }

uint32_t nn_check_contig(const char *what, const nn_tensor *t)
{
    GPU_ASSERT(t && t->buf.chunk, "%s: tensor missing", what);
    GPU_ASSERT(t->dtype == NN_F32, "%s: an fp16 tensor where fp32 is needed (fp16 is for matmul weights only)", what);
    GPU_ASSERT(!t->slab32, "%s: a slab-stored weight where a plain tensor is needed (slabs are for matmul's B only)", what);
    GPU_ASSERT(nn_is_contiguous(t), "%s: strided view (ld %u, cols %u) where a contiguous tensor is needed", what,
               t->ld, nn_cols(t));
    uint64_t n = nn_numel(t);
    GPU_ASSERT(((uint64_t)t->off + n) * 4 <= t->buf.size, "%s: %llu elements at offset %u exceed the %llu-byte range",
               what, (unsigned long long)n, t->off, (unsigned long long)t->buf.size);
    return (uint32_t)n;
}

void nn_check_same(const char *what, const nn_tensor *a, const nn_tensor *b)
{
    GPU_ASSERT(nn_numel(a) == nn_numel(b), "%s: %llu vs %llu elements", what, (unsigned long long)nn_numel(a),
               (unsigned long long)nn_numel(b));
}

void nn_dispatch_1d(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec, const gpu_buf *bind,
                    uint32_t n_bind, const void *push, uint32_t push_bytes, uint64_t n)
{
    gpu_cmd_dispatch_wide(s, op, spec, n_spec, bind, n_bind, push, push_bytes, n, 1, 1);
}

int nn_texel_reads = 1;

int nn_texel_bindable(const gpu_profile *prof, const gpu_buf *bind, uint32_t n, uint32_t texel_floats)
{
    if (!nn_texel_reads) return 0;
    uint64_t texel_bytes = 4ull * texel_floats;
    for (uint32_t i = 0; i < n; i++)
        if (bind[i].offset % prof->texel_align || bind[i].size % texel_bytes ||
            bind[i].size / texel_bytes > prof->max_texel_elements)
            return 0;
    return 1;
}

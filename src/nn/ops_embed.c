/* Embedding gather, deterministic fixed-point scatter-add and its conversion back to float. */
#include "nn/ops.h"
#include "nn/ops_internal.h"

void nn_embedding_fwd(gpu_seq *s, const nn_tensor *table, const nn_tensor *idx, nn_tensor *out)
{
    nn_check_contig("embedding", table);
    uint32_t n = nn_check_contig("embedding", idx);
    nn_check_contig("embedding", out);
    uint32_t cols = nn_cols(table);
    GPU_ASSERT(nn_numel(out) == (uint64_t)n * cols, "embedding: out needs %u x %u", n, cols);
    struct { uint32_t n, cols, vocab, t_off, i_off, o_off; } pc = {n, cols, nn_rows(table), table->off, idx->off, out->off};
    gpu_buf bind[3] = {table->buf, idx->buf, out->buf};
    const uint32_t per = 65535u * 4u; /* rows one dispatch covers in y; the rest spill into z */
    if (n <= per) gpu_cmd_dispatch(s, GPU_OP_nn_embedding, bind, 3, &pc, sizeof pc, cols, n, 1);
    else gpu_cmd_dispatch(s, GPU_OP_nn_embedding, bind, 3, &pc, sizeof pc, cols, per, (n + per - 1) / per);
}

typedef struct fx_push { uint32_t n, cols, vocab, i_off, s_off, acc_off, o_off; float scale; } fx_push;

/* rows beyond 65535*4 spill into z (the shader adds gid.z * 65535 * 4) */
static void dispatch_rows(gpu_seq *s, gpu_op op, const uint32_t *spec, const gpu_buf *bind, const fx_push *pc,
                          uint32_t cols, uint32_t rows)
{
    uint32_t per = 65535u * 4u;
    if (rows <= per) gpu_cmd_dispatch_spec(s, op, spec, 1, bind, 4, pc, sizeof *pc, cols, rows, 1);
    else gpu_cmd_dispatch_spec(s, op, spec, 1, bind, 4, pc, sizeof *pc, cols, per, (rows + per - 1) / per);
}

void nn_fixed_zero(gpu_seq *s, nn_tensor *acc)
{
    gpu_cmd_fill(s, gpu_view(acc->buf, (uint64_t)acc->off * 8, nn_numel(acc) * 8), 0);
}

void nn_fixed_scatter_add(gpu_seq *s, const nn_tensor *idx, const nn_tensor *src, nn_tensor *acc, float scale)
{
    uint32_t n = nn_check_contig("fixed_scatter_add", idx);
    nn_check_contig("fixed_scatter_add", src);
    uint32_t cols = nn_cols(src);
    GPU_ASSERT(nn_rows(src) == n, "fixed_scatter_add: %u indices for %u rows", n, nn_rows(src));
    GPU_ASSERT(nn_cols(acc) == cols, "fixed_scatter_add: acc has %u columns, src %u", nn_cols(acc), cols);
    GPU_ASSERT(acc->off * 8ull + nn_numel(acc) * 8 <= acc->buf.size, "fixed_scatter_add: acc is not an int64 tensor");
    fx_push pc = {n, cols, nn_rows(acc), idx->off, src->off, acc->off, 0, scale};
    uint32_t spec = 0;
    gpu_buf bind[4] = {idx->buf, src->buf, acc->buf, src->buf};
    gpu_op op = gpu_get_profile(gpu_seq_ctx(s))->fixed_words ? GPU_OP_nn_fixed_scatter_w32 : GPU_OP_nn_fixed_scatter;
    dispatch_rows(s, op, &spec, bind, &pc, cols, n);
}

void nn_fixed_to_float(gpu_seq *s, const nn_tensor *acc, float scale, nn_tensor *out, int flags)
{
    nn_check_contig("fixed_to_float", out);
    GPU_ASSERT(nn_numel(out) == nn_numel(acc), "fixed_to_float: sizes differ");
    fx_push pc = {nn_rows(acc), nn_cols(acc), 0, 0, 0, acc->off, out->off, scale};
    uint32_t spec = (flags & NN_ACCUMULATE) != 0;
    gpu_buf bind[4] = {acc->buf, acc->buf, acc->buf, out->buf};
    gpu_op op = gpu_get_profile(gpu_seq_ctx(s))->fixed_words ? GPU_OP_nn_fixed_to_float_w32 : GPU_OP_nn_fixed_to_float;
    dispatch_rows(s, op, &spec, bind, &pc, nn_cols(acc), nn_rows(acc));
}

void nn_embedding_bwd(gpu_seq *s, const nn_tensor *idx, const nn_tensor *dout, nn_tensor *acc, nn_tensor *dtable,
                      int flags)
{
    nn_fixed_zero(s, acc);
    nn_fixed_scatter_add(s, idx, dout, acc, NN_FIXED_SCALE);
    nn_fixed_to_float(s, acc, NN_FIXED_SCALE, dtable, flags);
}

/* Reductions: sum/mean, column sums, row L2 norms, row cosine similarity (fixed orders). */
#include "nn/ops.h"
#include "nn/ops_internal.h"

typedef struct red_push { uint32_t rows, cols, x_off, aux_off, aux2_off, o_off; float scale; } red_push;

void nn_reduce_fwd(gpu_seq *s, nn_reduce r, const nn_tensor *x, nn_tensor *out)
{
    uint32_t n = nn_check_contig("reduce", x);
    GPU_ASSERT(nn_numel(out) == 1, "reduce: out must have one element");
    red_push pc = {1, n, x->off, 0, 0, out->off, r == NN_MEAN ? 1.0f / (float)(n ? n : 1) : 1.0f};
    gpu_buf bind[4] = {x->buf, x->buf, x->buf, out->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_reduce_all, bind, 4, &pc, sizeof pc, 1, 1, 1);
}

void nn_reduce_bwd(gpu_seq *s, nn_reduce r, const nn_tensor *dout, nn_tensor *dx, int flags)
{
    uint32_t n = nn_check_contig("reduce_bwd", dx);
    red_push pc = {1, n, 0, dout->off, 0, dx->off, r == NN_MEAN ? 1.0f / (float)(n ? n : 1) : 1.0f};
    uint32_t acc = (flags & NN_ACCUMULATE) != 0;
    gpu_buf bind[4] = {dout->buf, dout->buf, dout->buf, dx->buf};
    nn_dispatch_1d(s, GPU_OP_nn_reduce_bcast, &acc, 1, bind, 4, &pc, sizeof pc, n);
}

void nn_sum_rows(gpu_seq *s, const nn_tensor *x, nn_tensor *out, int flags)
{
    nn_check_contig("sum_rows", x);
    GPU_ASSERT(nn_numel(out) == nn_cols(x), "sum_rows: out needs %u elements", nn_cols(x));
    red_push pc = {nn_rows(x), nn_cols(x), x->off, 0, 0, out->off, 1};
    uint32_t acc = (flags & NN_ACCUMULATE) != 0;
    gpu_buf bind[4] = {x->buf, x->buf, x->buf, out->buf};
    gpu_cmd_dispatch_spec(s, GPU_OP_nn_reduce_rows, &acc, 1, bind, 4, &pc, sizeof pc, nn_cols(x), 1, 1);
}

void nn_l2norm_fwd(gpu_seq *s, const nn_tensor *x, nn_tensor *out)
{
    nn_check_contig("l2norm", x);
    GPU_ASSERT(nn_numel(out) == nn_rows(x), "l2norm: out needs %u elements", nn_rows(x));
    red_push pc = {nn_rows(x), nn_cols(x), x->off, 0, 0, out->off, 1};
    gpu_buf bind[4] = {x->buf, x->buf, x->buf, out->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_reduce_l2, bind, 4, &pc, sizeof pc, nn_rows(x), 1, 1);
}

void nn_l2norm_bwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *norm, const nn_tensor *dout, nn_tensor *dx)
{
    nn_check_contig("l2norm_bwd", x);
    nn_check_contig("l2norm_bwd", dx);
    nn_check_same("l2norm_bwd", x, dx);
    GPU_ASSERT(nn_numel(norm) == nn_rows(x) && nn_numel(dout) == nn_rows(x), "l2norm_bwd: norm/dout need %u",
               nn_rows(x));
    red_push pc = {nn_rows(x), nn_cols(x), x->off, norm->off, dout->off, dx->off, 1};
    gpu_buf bind[4] = {x->buf, norm->buf, dout->buf, dx->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_reduce_l2_bwd, bind, 4, &pc, sizeof pc, nn_rows(x), 1, 1);
}

typedef struct cos_push {
    uint32_t rows, cols, a_off, b_off, d_off, o1_off, o2_off, b_rows, want_a, want_b;
} cos_push;

static uint32_t cos_check(const char *what, const nn_tensor *a, const nn_tensor *b)
{
    nn_check_contig(what, a);
    nn_check_contig(what, b);
    GPU_ASSERT(nn_cols(a) == nn_cols(b), "%s: %u vs %u columns", what, nn_cols(a), nn_cols(b));
    GPU_ASSERT(nn_rows(b) == 1 || nn_rows(b) == nn_rows(a), "%s: b has %u rows, a %u", what, nn_rows(b), nn_rows(a));
    return nn_rows(b);
}

void nn_cosine_fwd(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out)
{
    uint32_t br = cos_check("cosine", a, b);
    GPU_ASSERT(nn_numel(out) == nn_rows(a), "cosine: out needs %u", nn_rows(a));
    cos_push pc = {nn_rows(a), nn_cols(a), a->off, b->off, 0, out->off, 0, br, 1, 0};
    gpu_buf bind[5] = {a->buf, b->buf, a->buf, out->buf, out->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_cosine_fwd, bind, 5, &pc, sizeof pc, nn_rows(a), 1, 1);
}

void nn_cosine_bwd(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, const nn_tensor *dout, nn_tensor *da,
                   nn_tensor *db)
{
    uint32_t br = cos_check("cosine_bwd", a, b);
    GPU_ASSERT(nn_numel(dout) == nn_rows(a), "cosine_bwd: dout needs %u", nn_rows(a));
    if (da) nn_check_same("cosine_bwd da", a, da);
    if (db) nn_check_same("cosine_bwd db", b, db);
    int single = br == 1 && nn_rows(a) > 1;
    if (da || (db && !single)) {
        nn_tensor *o1 = da ? da : db, *o2 = db && !single ? db : o1;
        cos_push pc = {nn_rows(a), nn_cols(a), a->off, b->off, dout->off, o1->off, o2->off, br, da != NULL,
                       db != NULL && !single};
        gpu_buf bind[5] = {a->buf, b->buf, dout->buf, o1->buf, o2->buf};
        gpu_cmd_dispatch(s, GPU_OP_nn_cosine_bwd, bind, 5, &pc, sizeof pc, nn_rows(a), 1, 1);
    }
    if (db && single) {
        cos_push pc = {nn_rows(a), nn_cols(a), a->off, b->off, dout->off, 0, db->off, 1, 0, 1};
        gpu_buf bind[5] = {a->buf, b->buf, dout->buf, db->buf, db->buf};
        gpu_cmd_dispatch(s, GPU_OP_nn_cosine_bwd_b1, bind, 5, &pc, sizeof pc, nn_cols(a), 1, 1);
    }
}

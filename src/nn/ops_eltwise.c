/* Elementwise ops, copies and activations. */
#include "nn/ops.h"
#include "nn/ops_internal.h"

enum { EW_ADD = 0, EW_MUL = 1, EW_SCALE = 2, EW_AXPY = 3, EW_COPY = 4 };

typedef struct ew_push { uint32_t n, nb, a_off, b_off, o_off; float alpha; } ew_push;

static void eltwise(gpu_seq *s, uint32_t op, const nn_tensor *a, const nn_tensor *b, nn_tensor *out, float alpha)
{
    static const char *names[] = {"add", "mul", "scale", "axpy", "copy"};
    uint32_t n = nn_check_contig(names[op], a);
    uint32_t no = nn_check_contig(names[op], out);
    GPU_ASSERT(n == no, "%s: %u elements into %u", names[op], n, no);
    uint32_t nb = 1;
    if (b) {
        nb = nn_check_contig(names[op], b);
        GPU_ASSERT(nb > 0 && n % nb == 0, "%s: %u elements do not repeat %u", names[op], n, nb);
    }
    ew_push pc = {n, nb, a->off, b ? b->off : 0, out->off, alpha};
    gpu_buf bind[3] = {a->buf, b ? b->buf : a->buf, out->buf};
    nn_dispatch_1d(s, GPU_OP_nn_eltwise, &op, 1, bind, 3, &pc, sizeof pc, n);
}

void nn_add(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out) { eltwise(s, EW_ADD, a, b, out, 1); }
void nn_mul(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, nn_tensor *out) { eltwise(s, EW_MUL, a, b, out, 1); }
void nn_scale(gpu_seq *s, const nn_tensor *x, float alpha, nn_tensor *out) { eltwise(s, EW_SCALE, x, NULL, out, alpha); }
void nn_axpy(gpu_seq *s, float alpha, const nn_tensor *x, nn_tensor *y) { eltwise(s, EW_AXPY, x, NULL, y, alpha); }
void nn_copy(gpu_seq *s, const nn_tensor *src, nn_tensor *dst) { eltwise(s, EW_COPY, src, NULL, dst, 1); }

void nn_copy_2d(gpu_seq *s, const nn_tensor *src, nn_tensor *dst)
{
    uint32_t rows = nn_rows(src), cols = nn_cols(src);
    GPU_ASSERT(nn_rows(dst) == rows && nn_cols(dst) == cols, "copy_2d: %u x %u into %u x %u", rows, cols, nn_rows(dst),
               nn_cols(dst));
    struct { uint32_t rows, cols, s_off, s_ld, d_off, d_ld; } pc = {rows, cols, src->off, src->ld, dst->off, dst->ld};
    gpu_buf bind[2] = {src->buf, dst->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_copy2d, bind, 2, &pc, sizeof pc, cols, rows, 1);
}

typedef struct act_push { uint32_t n, x_off, dy_off, o_off; } act_push;

void nn_act_fwd(gpu_seq *s, nn_act act, const nn_tensor *x, nn_tensor *y)
{
    uint32_t n = nn_check_contig("act_fwd", x);
    GPU_ASSERT(nn_check_contig("act_fwd", y) == n, "act_fwd: sizes differ");
    act_push pc = {n, x->off, 0, y->off};
    uint32_t spec[2] = {(uint32_t)act, 0};
    gpu_buf bind[3] = {x->buf, x->buf, y->buf};
    gpu_op op = nn_texel_bindable(nn_profile(s), bind, 2, 1) ? GPU_OP_nn_act_fwd_t : GPU_OP_nn_act_fwd;
    nn_dispatch_1d(s, op, spec, 2, bind, 3, &pc, sizeof pc, n);
}

void nn_act_bwd(gpu_seq *s, nn_act act, const nn_tensor *saved, const nn_tensor *dy, nn_tensor *dx, int flags)
{
    uint32_t n = nn_check_contig("act_bwd", dy);
    GPU_ASSERT(nn_check_contig("act_bwd", saved) == n && nn_check_contig("act_bwd", dx) == n, "act_bwd: sizes differ");
    act_push pc = {n, saved->off, dy->off, dx->off};
    uint32_t spec[2] = {(uint32_t)act, (flags & NN_ACCUMULATE) != 0};
    gpu_buf bind[3] = {saved->buf, dy->buf, dx->buf};
    gpu_op op = nn_texel_bindable(nn_profile(s), bind, 2, 1) ? GPU_OP_nn_act_bwd_t : GPU_OP_nn_act_bwd;
    nn_dispatch_1d(s, op, spec, 2, bind, 3, &pc, sizeof pc, n);
}

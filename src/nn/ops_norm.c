/* LayerNorm and row softmax, forward and backward. */
#include "nn/ops.h"
#include "nn/ops_internal.h"

typedef struct ln_push {
    uint32_t rows, cols, x_off, g_off, b_off, m_off, r_off, dy_off, o_off, o2_off, has_o2;
    float eps;
} ln_push;

void nn_layernorm_fwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *gamma, const nn_tensor *beta, nn_tensor *y,
                      nn_tensor *mean_or_null, nn_tensor *rstd_or_null)
{
    nn_check_contig("layernorm", x);
    nn_check_contig("layernorm", y);
    nn_check_same("layernorm y", x, y);
    uint32_t rows = nn_rows(x), cols = nn_cols(x);
    GPU_ASSERT((gamma == NULL) == (beta == NULL), "layernorm: gamma and beta go together");
    if (gamma) GPU_ASSERT(nn_numel(gamma) == cols && nn_numel(beta) == cols, "layernorm: gamma/beta need %u", cols);
    GPU_ASSERT((mean_or_null == NULL) == (rstd_or_null == NULL), "layernorm: mean and rstd go together");
    if (mean_or_null)
        GPU_ASSERT(nn_numel(mean_or_null) == rows && nn_numel(rstd_or_null) == rows, "layernorm: stats need %u", rows);
    ln_push pc = {rows, cols, x->off, gamma ? gamma->off : 0, beta ? beta->off : 0,
                  mean_or_null ? mean_or_null->off : 0, rstd_or_null ? rstd_or_null->off : 0, 0, y->off, 0, 0,
                  NN_LAYERNORM_EPS};
    uint32_t spec[3] = {gamma != NULL, mean_or_null != NULL, 0};
    gpu_buf bind[8] = {x->buf, gamma ? gamma->buf : x->buf, beta ? beta->buf : x->buf,
                       mean_or_null ? mean_or_null->buf : y->buf, rstd_or_null ? rstd_or_null->buf : y->buf,
                       x->buf, y->buf, y->buf};
    /* the texel variant reads bindings 0, 1, 2, 5 through texel views (op_texel.def) */
    gpu_buf texel[4] = {bind[0], bind[1], bind[2], bind[5]};
    gpu_op op = nn_texel_bindable(nn_profile(s), texel, 4, 1) ? GPU_OP_nn_layernorm_fwd_t : GPU_OP_nn_layernorm_fwd;
    gpu_cmd_dispatch_spec(s, op, spec, 3, bind, 8, &pc, sizeof pc, rows, 1, 1);
}

void nn_layernorm_bwd(gpu_seq *s, const nn_tensor *x, const nn_tensor *gamma, const nn_tensor *mean,
                      const nn_tensor *rstd, const nn_tensor *dy, nn_tensor *dx, nn_tensor *dgamma_or_null,
                      nn_tensor *dbeta_or_null, int flags)
{
    nn_check_contig("layernorm_bwd", x);
    nn_check_contig("layernorm_bwd", dy);
    nn_check_same("layernorm_bwd dy", x, dy);
    uint32_t rows = nn_rows(x), cols = nn_cols(x);
    uint32_t acc = (flags & NN_ACCUMULATE) != 0;
    gpu_buf g = gamma ? gamma->buf : x->buf;
    if (dx) {
        nn_check_same("layernorm_bwd dx", x, dx);
        ln_push pc = {rows, cols, x->off, gamma ? gamma->off : 0, 0, mean->off, rstd->off, dy->off, dx->off, 0, 0, 0};
        uint32_t spec[3] = {gamma != NULL, 1, acc};
        gpu_buf bind[8] = {x->buf, g, x->buf, mean->buf, rstd->buf, dy->buf, dx->buf, dx->buf};
        gpu_buf texel[4] = {bind[0], bind[1], bind[2], bind[5]};
        gpu_op op = nn_texel_bindable(nn_profile(s), texel, 4, 1) ? GPU_OP_nn_layernorm_bwd_t : GPU_OP_nn_layernorm_bwd;
        gpu_cmd_dispatch_spec(s, op, spec, 3, bind, 8, &pc, sizeof pc, rows, 1, 1);
    }
    if (dgamma_or_null || dbeta_or_null) {
        nn_tensor *o = dgamma_or_null ? dgamma_or_null : dbeta_or_null;
        GPU_ASSERT(nn_numel(o) == cols, "layernorm_bwd: dgamma/dbeta need %u", cols);
        /* without dgamma the dbeta sums go to binding 7 and binding 6 gets dbeta too: write dgamma
           first, then dbeta wins (both are written by the same invocation, in order) */
        nn_tensor *o2 = dbeta_or_null ? dbeta_or_null : o;
        ln_push pc = {rows, cols, x->off, 0, 0, mean->off, rstd->off, dy->off, o->off, o2->off, dbeta_or_null != NULL, 0};
        uint32_t spec[3] = {1, 1, acc};
        gpu_buf bind[8] = {x->buf, g, x->buf, mean->buf, rstd->buf, dy->buf, o->buf, o2->buf};
        GPU_ASSERT(dgamma_or_null, "layernorm_bwd: dbeta without dgamma is not supported (use nn_sum_rows of dy)");
        gpu_cmd_dispatch_spec(s, GPU_OP_nn_layernorm_bwd_w, spec, 3, bind, 8, &pc, sizeof pc, cols, 1, 1);
    }
}

typedef struct sm_push { uint32_t rows, cols, x_off, dy_off, o_off, causal_t; float scale; } sm_push;

void nn_softmax_fwd(gpu_seq *s, const nn_tensor *x, float scale, uint32_t causal_t, nn_tensor *y)
{
    nn_check_contig("softmax", x);
    nn_check_contig("softmax", y);
    nn_check_same("softmax", x, y);
    sm_push pc = {nn_rows(x), nn_cols(x), x->off, 0, y->off, causal_t, scale};
    gpu_buf bind[3] = {x->buf, x->buf, y->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_softmax_fwd, bind, 3, &pc, sizeof pc, nn_rows(x), 1, 1);
}

void nn_softmax_bwd(gpu_seq *s, const nn_tensor *y, const nn_tensor *dy, float scale, nn_tensor *dx)
{
    nn_check_contig("softmax_bwd", y);
    nn_check_contig("softmax_bwd", dy);
    nn_check_contig("softmax_bwd", dx);
    nn_check_same("softmax_bwd", y, dy);
    nn_check_same("softmax_bwd", y, dx);
    sm_push pc = {nn_rows(y), nn_cols(y), y->off, dy->off, dx->off, 0, scale};
    gpu_buf bind[3] = {y->buf, dy->buf, dx->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_softmax_bwd, bind, 3, &pc, sizeof pc, nn_rows(y), 1, 1);
}

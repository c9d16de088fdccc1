/* LNSF on the device: allocation, feature construction, recorded forward/backward/step. */
#include "style/field/lnsf.h"

#include <stdlib.h>
#include <string.h>

#include "nn/ops.h"

#define W T2S_LNSF_WIDTH

static void layout_with(uint32_t n_parts, int displacement, uint32_t pad, t2s_lnsf_layout *L)
{
    memset(L, 0, sizeof *L);
    uint32_t o = 0;
    L->w_ld[1] = T2S_LNSF_IN + pad;
    L->w[1] = o, o += W * L->w_ld[1], L->b[1] = o, o += W;
    L->emb = o, o += n_parts * W;
    for (int k = 2; k <= 5; k++) L->w_ld[k] = W + pad, L->w[k] = o, o += W * L->w_ld[k], L->b[k] = o, o += W;
    /* every block starts at a multiple of 4 floats and the total is one too: the matmul's vec4
     * texel kernels need vec4-aligned operands and whole vec4 texels in the buffer (else the
     * products that read the weights fall back to the scalar kernel, measured ~10x slower) */
    L->w_ld[6] = W, L->w[6] = o, o += 3 * W, L->b[6] = o, o += 4;
    if (displacement) {
        L->dw5_ld = W + pad, L->dw5 = o, o += W * L->dw5_ld, L->db5 = o, o += W;
        L->dw6_ld = W, L->dw6 = o, o += W, L->db6 = o, o += 4;
    }
    L->total = o;
}

void t2s_lnsf_layout_of(uint32_t n_parts, int displacement, t2s_lnsf_layout *L)
{
    layout_with(n_parts, displacement, T2S_LNSF_ROW_PAD, L);
}

void t2s_lnsf_layout_packed(uint32_t n_parts, int displacement, t2s_lnsf_layout *L)
{
    layout_with(n_parts, displacement, 0, L);
}

/* A layout's blocks as rows x cols at a stride: the same list, in the same order, for every
 * layout of a model */
typedef struct lnsf_block { uint32_t off, rows, cols, ld; } lnsf_block;
#define LNSF_MAX_BLOCKS 17

static int layout_blocks(const t2s_lnsf_layout *L, lnsf_block *b)
{
    int n = 0;
    b[n++] = (lnsf_block){L->w[1], W, T2S_LNSF_IN, L->w_ld[1]};
    b[n++] = (lnsf_block){L->b[1], 1, W, W};
    b[n++] = (lnsf_block){L->emb, (L->w[2] - L->emb) / W, W, W};
    for (int k = 2; k <= 5; k++) {
        b[n++] = (lnsf_block){L->w[k], W, W, L->w_ld[k]};
        b[n++] = (lnsf_block){L->b[k], 1, W, W};
    }
    b[n++] = (lnsf_block){L->w[6], 3, W, W};
    b[n++] = (lnsf_block){L->b[6], 1, 4, 4};
    if (L->dw5) {
        b[n++] = (lnsf_block){L->dw5, W, W, L->dw5_ld};
        b[n++] = (lnsf_block){L->db5, 1, W, W};
        b[n++] = (lnsf_block){L->dw6, 1, W, W};
        b[n++] = (lnsf_block){L->db6, 1, 4, 4};
    }
    return n;
}

void t2s_lnsf_relayout(const t2s_lnsf_layout *from, const float *src, const t2s_lnsf_layout *to, float *dst)
{
    lnsf_block a[LNSF_MAX_BLOCKS], b[LNSF_MAX_BLOCKS];
    const int n = layout_blocks(from, a);
    GPU_ASSERT(layout_blocks(to, b) == n, "lnsf: relayout between models of different shapes");
    memset(dst, 0, sizeof(float) * to->total);
    for (int i = 0; i < n; i++)
        for (uint32_t r = 0; r < a[i].rows; r++)
            memcpy(dst + b[i].off + (size_t)r * b[i].ld, src + a[i].off + (size_t)r * a[i].ld, sizeof(float) * a[i].cols);
}

static nn_tensor pv(t2s_lnsf *l, uint32_t off, uint32_t rows, uint32_t cols) { return t2s_optim_view(&l->opt.param, off, rows, cols); }
static nn_tensor gv(t2s_lnsf *l, uint32_t off, uint32_t rows, uint32_t cols) { return t2s_optim_view(&l->opt.grad, off, rows, cols); }
/* A weight matrix of param (or grad): rows x cols, rows ld floats apart */
static nn_tensor wv(const nn_tensor *flat, uint32_t off, uint32_t rows, uint32_t cols, uint32_t ld)
{
    nn_tensor t = t2s_optim_view(flat, off, rows, ld);
    return ld == cols ? t : nn_view_cols(&t, 0, cols);
}

static void dispatch_1d(gpu_seq *s, gpu_op op, const gpu_buf *b, uint32_t nb, const void *pc, uint32_t pcs, uint64_t n)
{
    gpu_cmd_dispatch_wide(s, op, NULL, 0, b, nb, pc, pcs, n, 1, 1);
}

void t2s_lnsf_destroy(t2s_lnsf *l)
{
    if (!l->gpu) return;
    t2s_optim_destroy(&l->opt);
    nn_tensor *all[] = {&l->part, &l->base, &l->x0, &l->h[1], &l->h[2], &l->h[3], &l->h[4], &l->h5c, &l->h5d,
                        &l->f, &l->d, &l->da, &l->db, &l->dzc, &l->dzd, &l->emb_acc, &l->x0c, &l->vis_flag,
                        &l->vis_idx, &l->vis_part, &l->vis_count, &l->w6s, &l->vis_ga, &l->vis_gb};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (all[i]->buf.chunk) nn_tensor_free(l->gpu, all[i]);
    l->gpu = NULL;
}

t2s_status t2s_lnsf_create(gpu_ctx *gpu, const t2s_lnsf_cfg *cfg, t2s_lnsf *l)
{
    memset(l, 0, sizeof *l);
    if (!cfg->n_points || !cfg->n_parts)
        return t2s_fail(T2S_E_USAGE, "lnsf: %u points, %u parts", cfg->n_points, cfg->n_parts);
    l->gpu = gpu;
    l->cfg = *cfg;
    t2s_lnsf_layout_of(cfg->n_parts, cfg->displacement, &l->lay);
    t2s_status s = t2s_optim_create(gpu, l->lay.total, &cfg->optim, &l->opt);
    if (s != T2S_OK) { l->gpu = NULL; return s; }
    uint32_t n = cfg->n_points;
#define ALLOC2(t, r, c) if (s == T2S_OK) s = nn_tensor_alloc_2d(gpu, (r), (c), &(t))
    ALLOC2(l->part, n, 1);
    ALLOC2(l->base, cfg->n_parts, 3);
    ALLOC2(l->x0, n, T2S_LNSF_IN);
    for (int k = 1; k <= 4; k++) ALLOC2(l->h[k], n, W);
    ALLOC2(l->h5c, n, W);
    ALLOC2(l->f, n, 3);
    ALLOC2(l->da, n, W);
    ALLOC2(l->db, n, W);
    ALLOC2(l->dzc, n, 4);     /* 4 wide (4th column 0): the colour head's products take vec4 kernels */
    ALLOC2(l->w6s, 4, W);
    if (cfg->displacement) {
        ALLOC2(l->h5d, n, W);
        ALLOC2(l->d, n, 1);
        ALLOC2(l->dzd, n, 1);
    }
#undef ALLOC2
    uint32_t es[2] = {cfg->n_parts, W};
    if (s == T2S_OK) s = nn_tensor_alloc_i64(gpu, 2, es, &l->emb_acc);
    float *params = s == T2S_OK ? malloc(sizeof(float) * l->lay.total) : NULL;
    if (s == T2S_OK && !params) s = T2S_NOMEM("allocation");
    if (s == T2S_OK) {
        t2s_lnsf_init_host(cfg, &l->lay, params, l->bmat);
        s = nn_tensor_upload(gpu, &l->opt.param, params);
    }
    free(params);
    if (s != T2S_OK) t2s_lnsf_destroy(l);
    return s;
}

t2s_status t2s_lnsf_set_inputs(t2s_lnsf *l, const float *pos, const float *eig, const int32_t *part, const float *base)
{
    uint32_t n = l->cfg.n_points;
    for (uint32_t i = 0; i < n; i++)
        if (part[i] < 0 || (uint32_t)part[i] >= l->cfg.n_parts)
            return t2s_fail(T2S_E_INPUT, "lnsf: point %u has part id %d, the object has %u parts", i, part[i], l->cfg.n_parts);
    nn_tensor tp = {0}, tb = {0}, te = {0};
    uint32_t ps[2] = {n, 3}, bs[2] = {T2S_LNSF_FOURIER, 3}, es[2] = {n, T2S_LNSF_EIG};
    T2S_TRY(nn_tensor_upload(l->gpu, &l->part, (const float *)part)); /* 32-bit ints, same size */
    T2S_TRY(nn_tensor_upload(l->gpu, &l->base, base));
    T2S_TRY(nn_tensor_from_host(l->gpu, 2, ps, pos, &tp));
    t2s_status s = nn_tensor_from_host(l->gpu, 2, bs, l->bmat, &tb);
    if (s == T2S_OK) s = nn_tensor_from_host(l->gpu, 2, es, eig, &te);
    gpu_seq *seq = NULL;
    if (s == T2S_OK) s = gpu_seq_create(l->gpu, &seq);
    if (s == T2S_OK) {
        uint32_t pc = n;
        gpu_buf b[4] = {tp.buf, tb.buf, te.buf, l->x0.buf};
        dispatch_1d(seq, GPU_OP_lnsf_features, b, 4, &pc, sizeof pc, (uint64_t)n * T2S_LNSF_IN);
        s = gpu_seq_run(seq);
    }
    gpu_seq_destroy(seq);
    nn_tensor_free(l->gpu, &tp);
    if (tb.buf.chunk) nn_tensor_free(l->gpu, &tb);
    if (te.buf.chunk) nn_tensor_free(l->gpu, &te);
    if (s == T2S_OK) l->have_inputs = 1;
    return s;
}

/* The rows one recorded pass works on: every vertex (idx NULL: row i is vertex i), or the first
 * `rows` compact rows of the visible-set evaluation (row i is vertex idx[i], -1 for padding).
 * gather (backward only): the forward ran on every vertex, so the activations are per vertex
 * and the backward gathers the compact rows' copies as it goes (t2s_lnsf_record_backward_gathered). */
typedef struct lnsf_rows {
    uint32_t n;
    const nn_tensor *x0, *part, *idx;
    int gather;
} lnsf_rows;

static lnsf_rows all_rows(t2s_lnsf *l) { return (lnsf_rows){l->cfg.n_points, &l->x0, &l->part, NULL, 0}; }

static nn_tensor rows_of(const nn_tensor *t, uint32_t n) { return nn_view_rows(t, 0, n); }

/* CPU devices: the fused row passes of shaders/style/lnsf_rows.comp (one invocation per 4
 * columns of a row, or per 4 columns of all rows); GPUs keep the generic element-wise ops, whose
 * results are the same. */
int t2s_lnsf_force_generic = 0;
static int fused_rows(const t2s_lnsf *l)
{
    return !t2s_lnsf_force_generic && !gpu_get_profile(l->gpu)->prefer_shared_tiles;
}

/* The fused row passes read their row inputs through vec4 texel views where every range can be
 * bound as one (alignment, whole texels, the device's texel count), else through storage
 * buffers; the same arithmetic either way. */
int t2s_lnsf_texel_rows = 1;
static int texel_rows(const t2s_lnsf *l, const gpu_buf *b, uint32_t n)
{
    if (!t2s_lnsf_texel_rows) return 0;
    const gpu_profile *p = gpu_get_profile(l->gpu);
    for (uint32_t i = 0; i < n; i++)
        if (!p->texel_align || b[i].offset % p->texel_align || b[i].size % 16 || b[i].size / 16 > p->max_texel_elements)
            return 0;
    return 1;
}

/* g = dL/dh (rows x 256) of h = relu(z): g becomes dL/dz in place, and the bias gradient at
 * b_off their column sums. */
static void relu_bwd_bias(t2s_lnsf *l, gpu_seq *s, const nn_tensor *h, nn_tensor *g, uint32_t b_off)
{
    if (!fused_rows(l)) {
        nn_tensor db = gv(l, b_off, 1, W);
        db = nn_reshape(&db, 1, (uint32_t[]){W});
        nn_act_bwd(s, NN_ACT_RELU, h, g, g, 0);
        nn_sum_rows(s, g, &db, 0);
        return;
    }
    GPU_ASSERT(h->off == 0 && g->off == 0 && nn_cols(h) == W && nn_cols(g) == W && nn_rows(h) == nn_rows(g),
               "lnsf: relu backward on unaligned rows");
    struct { uint32_t rows, cols4, db_off; } pc = {nn_rows(g), W / 4, l->opt.grad.off + b_off};
    gpu_buf tb[4] = {h->buf, g->buf, g->buf, l->opt.grad.buf}, sb[3] = {h->buf, g->buf, l->opt.grad.buf};
    if (texel_rows(l, tb, 2)) gpu_cmd_dispatch(s, GPU_OP_lnsf_relu_bwd_t, tb, 4, &pc, sizeof pc, W / 4, 1, 1);
    else gpu_cmd_dispatch(s, GPU_OP_lnsf_relu_bwd, sb, 3, &pc, sizeof pc, W / 4, 1, 1);
}

/* dst[i] = src[vis_idx[i]] for the first `rows` compact rows (zeros for padding); cols % 4 == 0 */
static void gather_rows(t2s_lnsf *l, gpu_seq *s, const nn_tensor *src, const nn_tensor *dst, uint32_t rows, uint32_t cols)
{
    GPU_ASSERT(src->off == 0 && dst->off == 0 && cols % 4 == 0, "lnsf: gathered rows must start their buffers");
    struct { uint32_t rows, cols4, unused; } pc = {rows, cols / 4, 0};
    gpu_buf b[3] = {src->buf, l->vis_idx.buf, dst->buf};
    gpu_op op = fused_rows(l) && texel_rows(l, b, 1) ? GPU_OP_lnsf_gather_t : GPU_OP_lnsf_gather;
    dispatch_1d(s, op, b, 3, &pc, sizeof pc, (uint64_t)rows * (cols / 4));
}

/* An activation [rows x 256] as the backward reads it: the forward's own rows, or (R->gather)
 * the compact rows' copy of the per-vertex activation, gathered into slot now. */
static nn_tensor act_rows(t2s_lnsf *l, gpu_seq *s, const lnsf_rows *R, const nn_tensor *full, const nn_tensor *slot)
{
    if (!R->gather) return rows_of(full, R->n);
    gather_rows(l, s, full, slot, R->n, W);
    return rows_of(slot, R->n);
}

/* Layer 1's relu_bwd_bias and the part embedding's gradient (nn_embedding_bwd's bits): on CPU
 * devices one row pass (lnsf_rows.comp relu_bwd_emb) instead of the row pass and a fixed-point
 * scatter; the knob off keeps them apart. On lavapipe the fused pass is 4-6% faster over the
 * whole LNSF fwd+bwd at 8 and at 16 lanes, with parts alternating row by row and in runs alike
 * (`bench style`, rows `lnsf, emb grad apart`, `lnsf, parts in runs`). */
int t2s_lnsf_fuse_emb_grad = 1;
static void relu_bwd_bias_emb(t2s_lnsf *l, gpu_seq *s, const lnsf_rows *R, const nn_tensor *h, nn_tensor *g)
{
    const t2s_lnsf_layout *L = &l->lay;
    /* the fused pass sums in int64 registers: devices without shaderInt64 take the scatter */
    if (!fused_rows(l) || !t2s_lnsf_fuse_emb_grad || !gpu_get_profile(l->gpu)->int64) {
        relu_bwd_bias(l, s, h, g, L->b[1]);
        nn_tensor de = gv(l, L->emb, l->cfg.n_parts, W);
        nn_embedding_bwd(s, R->part, g, &l->emb_acc, &de, 0);
        return;
    }
    GPU_ASSERT(h->off == 0 && g->off == 0 && R->part->off == 0 && l->emb_acc.off == 0 && nn_rows(h) == nn_rows(g),
               "lnsf: relu backward on unaligned rows");
    struct { uint32_t rows, cols4, db_off, de_off, n_parts; float scale; } pc = {
        nn_rows(g), W / 4, l->opt.grad.off + L->b[1], l->opt.grad.off + L->emb, l->cfg.n_parts, NN_FIXED_SCALE};
    gpu_buf tb[6] = {h->buf, g->buf, g->buf, l->opt.grad.buf, R->part->buf, l->emb_acc.buf};
    gpu_buf sb[5] = {h->buf, g->buf, l->opt.grad.buf, R->part->buf, l->emb_acc.buf};
    if (texel_rows(l, tb, 2)) gpu_cmd_dispatch(s, GPU_OP_lnsf_relu_bwd_emb_t, tb, 6, &pc, sizeof pc, W / 4, 1, 1);
    else gpu_cmd_dispatch(s, GPU_OP_lnsf_relu_bwd_emb, sb, 5, &pc, sizeof pc, W / 4, 1, 1);
}

static void record_forward_rows(t2s_lnsf *l, gpu_seq *s, const lnsf_rows *R, nn_tensor *colour, nn_tensor *offset)
{
    GPU_ASSERT(l->have_inputs, "lnsf: forward recorded before t2s_lnsf_set_inputs");
    GPU_ASSERT(!offset || l->cfg.displacement, "lnsf: offset requested from a model without displacement head");
    const t2s_lnsf_layout *L = &l->lay;
    const uint32_t n = R->n;
    nn_tensor h[5], h5c = rows_of(&l->h5c, n), f = rows_of(&l->f, n), h5d = {0}, d = {0};
    for (int k = 1; k <= 4; k++) h[k] = rows_of(&l->h[k], n);
    nn_tensor e = pv(l, L->emb, l->cfg.n_parts, W), w1 = wv(&l->opt.param, L->w[1], W, T2S_LNSF_IN, L->w_ld[1]), b1 = pv(l, L->b[1], 1, W);
    b1 = nn_reshape(&b1, 1, (uint32_t[]){W});
    if (fused_rows(l)) { /* h1 = relu((W1 x0 + b1) + E[part]): one row pass after the product */
        nn_matmul(s, R->x0, &w1, &b1, &h[1], NN_TRANS_B, NN_ACT_NONE);
        GPU_ASSERT(h[1].off == 0 && l->opt.param.off % 4 == 0 && L->emb % 4 == 0, "lnsf: unaligned rows");
        struct { uint32_t rows, cols4, e_off4; } pc = {n, W / 4, (l->opt.param.off + L->emb) / 4};
        gpu_buf tb[4] = {h[1].buf, l->opt.param.buf, R->part->buf, h[1].buf}, sb[3] = {h[1].buf, l->opt.param.buf, R->part->buf};
        if (texel_rows(l, tb, 2)) dispatch_1d(s, GPU_OP_lnsf_emb_relu_t, tb, 4, &pc, sizeof pc, (uint64_t)n * (W / 4));
        else dispatch_1d(s, GPU_OP_lnsf_emb_relu, sb, 3, &pc, sizeof pc, (uint64_t)n * (W / 4));
    } else {
        nn_embedding_fwd(s, &e, R->part, &h[1]);                        /* h1 = E[part] */
        nn_matmul(s, R->x0, &w1, &b1, &h[1], NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE); /* += W1 x0 + b1 */
        nn_act_fwd(s, NN_ACT_RELU, &h[1], &h[1]);
    }
    for (int k = 2; k <= 4; k++) {
        nn_tensor wk = wv(&l->opt.param, L->w[k], W, W, L->w_ld[k]), bk = pv(l, L->b[k], 1, W);
        bk = nn_reshape(&bk, 1, (uint32_t[]){W});
        nn_matmul(s, &h[k - 1], &wk, &bk, &h[k], NN_TRANS_B, NN_ACT_RELU);
    }
    nn_tensor w5 = wv(&l->opt.param, L->w[5], W, W, L->w_ld[5]), b5 = pv(l, L->b[5], 1, W), w6 = pv(l, L->w[6], 3, W), b6 = pv(l, L->b[6], 1, 3);
    b5 = nn_reshape(&b5, 1, (uint32_t[]){W});
    b6 = nn_reshape(&b6, 1, (uint32_t[]){3});
    nn_matmul(s, &h[4], &w5, &b5, &h5c, NN_TRANS_B, NN_ACT_RELU);
    nn_matmul(s, &h5c, &w6, &b6, &f, NN_TRANS_B, NN_ACT_TANH);
    if (l->cfg.displacement) {
        nn_tensor dw5 = wv(&l->opt.param, L->dw5, W, W, L->dw5_ld), db5 = pv(l, L->db5, 1, W), dw6 = pv(l, L->dw6, 1, W), db6 = pv(l, L->db6, 1, 1);
        db5 = nn_reshape(&db5, 1, (uint32_t[]){W});
        db6 = nn_reshape(&db6, 1, (uint32_t[]){1});
        h5d = rows_of(&l->h5d, n), d = rows_of(&l->d, n);
        nn_matmul(s, &h[4], &dw5, &db5, &h5d, NN_TRANS_B, NN_ACT_RELU);
        nn_matmul(s, &h5d, &dw6, &db6, &d, NN_TRANS_B, NN_ACT_TANH);
    }
    GPU_ASSERT(nn_numel(colour) == 3ull * l->cfg.n_points, "lnsf: colour must hold N x 3");
    struct { uint32_t n, has_disp; float alpha, scale; uint32_t indexed; } pc = {
        n, (uint32_t)(offset != NULL), T2S_LNSF_ALPHA, T2S_LNSF_DISP_SCALE, (uint32_t)(R->idx != NULL)};
    gpu_buf b[7] = {l->f.buf, l->cfg.displacement ? l->d.buf : l->f.buf, R->part->buf, l->base.buf, colour->buf,
                    offset ? offset->buf : colour->buf, R->idx ? R->idx->buf : l->part.buf};
    GPU_ASSERT(colour->off == 0 && (!offset || offset->off == 0), "lnsf: outputs must start their buffers");
    dispatch_1d(s, GPU_OP_lnsf_head_fwd, b, 7, &pc, sizeof pc, n);
}

void t2s_lnsf_record_forward(t2s_lnsf *l, gpu_seq *s, nn_tensor *colour, nn_tensor *offset)
{
    lnsf_rows R = all_rows(l);
    record_forward_rows(l, s, &R, colour, offset);
}

/* One dense layer backward from dz (gradient w.r.t. the layer's pre-activation, [rows x out]):
 * the weight gradient dW = dz^T x, and dx = dz W ([rows x in]) when dx is given. The bias
 * gradient comes from relu_bwd_bias (or the head's own sum). */
static void dense_bwd(t2s_lnsf *l, gpu_seq *s, const nn_tensor *dz, const nn_tensor *x, uint32_t w_off, uint32_t out,
                      uint32_t in, uint32_t ld, nn_tensor *dx, int dx_flags)
{
    nn_tensor dw = wv(&l->opt.grad, w_off, out, in, ld), w = wv(&l->opt.param, w_off, out, in, ld);
    nn_matmul(s, dz, x, NULL, &dw, NN_TRANS_A, NN_ACT_NONE);
    if (dx) nn_matmul(s, dz, &w, NULL, dx, dx_flags, NN_ACT_NONE);
}

static void sum_rows_into(t2s_lnsf *l, gpu_seq *s, const nn_tensor *dz, uint32_t b_off, uint32_t cols)
{
    nn_tensor db = gv(l, b_off, 1, cols);
    db = nn_reshape(&db, 1, (uint32_t[]){cols});
    nn_sum_rows(s, dz, &db, 0);
}

static void record_backward_rows(t2s_lnsf *l, gpu_seq *s, const lnsf_rows *R, const nn_tensor *dcolour,
                                 const nn_tensor *doffset)
{
    const t2s_lnsf_layout *L = &l->lay;
    const uint32_t n = R->n;
    int disp = l->cfg.displacement && doffset;
    if (l->cfg.displacement && !doffset) gpu_cmd_fill(s, l->opt.grad.buf, 0); /* the unused head's gradients: 0 */
    /* indexed 1: F and D at the compact rows; 2 (gather): at the vertices, from the full forward */
    struct { uint32_t n, has_disp; float alpha, scale; uint32_t indexed; } pc = {
        n, (uint32_t)disp, T2S_LNSF_ALPHA, T2S_LNSF_DISP_SCALE, R->idx ? (R->gather ? 2u : 1u) : 0u};
    gpu_buf b[9] = {l->f.buf, disp ? l->d.buf : l->f.buf, R->part->buf, l->base.buf, dcolour->buf,
                    disp ? doffset->buf : dcolour->buf, l->dzc.buf, disp ? l->dzd.buf : l->dzc.buf,
                    R->idx ? R->idx->buf : l->part.buf};
    GPU_ASSERT(dcolour->off == 0 && (!doffset || doffset->off == 0), "lnsf: gradients must start their buffers");
    GPU_ASSERT(!R->gather || l->vis_ga.buf.chunk, "lnsf: gathered backward without its scratch rows");
    dispatch_1d(s, GPU_OP_lnsf_head_bwd, b, 9, &pc, sizeof pc, n);
    /* gathered activations live in two scratch slots, each overwritten once its rows are read */
    const nn_tensor *ga = &l->vis_ga, *gb = &l->vis_gb;
    nn_tensor h5c = act_rows(l, s, R, &l->h5c, ga), da = rows_of(&l->da, n), dbuf = rows_of(&l->db, n);
    /* colour head, dZc 4 wide with a zero 4th column: dW6 through a 4-row scratch (its first
     * three rows copied), db6 over 4 columns (b6 is padded to 4), dx from the first three */
    nn_tensor dzc4 = rows_of(&l->dzc, n), dzc3 = dzc4, gw6 = gv(l, L->w[6], 3, W), w6 = pv(l, L->w[6], 3, W);
    dzc3.shape[dzc3.ndim - 1] = 3;
    nn_tensor w6s3 = nn_view_rows(&l->w6s, 0, 3);
    nn_matmul(s, &dzc4, &h5c, NULL, &l->w6s, NN_TRANS_A, NN_ACT_NONE);
    nn_copy(s, &w6s3, &gw6);
    sum_rows_into(l, s, &dzc4, L->b[6], 4);
    nn_matmul(s, &dzc3, &w6, NULL, &da, 0, NN_ACT_NONE);
    relu_bwd_bias(l, s, &h5c, &da, L->b[5]);
    nn_tensor hk = act_rows(l, s, R, &l->h[4], gb);
    dense_bwd(l, s, &da, &hk, L->w[5], W, W, L->w_ld[5], &dbuf, 0);
    if (disp) {
        nn_tensor h5d = act_rows(l, s, R, &l->h5d, ga), dzd = rows_of(&l->dzd, n);
        dense_bwd(l, s, &dzd, &h5d, L->dw6, 1, W, L->dw6_ld, &da, 0);
        sum_rows_into(l, s, &dzd, L->db6, 1);
        relu_bwd_bias(l, s, &h5d, &da, L->db5);
        dense_bwd(l, s, &da, &hk, L->dw5, W, W, L->dw5_ld, &dbuf, NN_ACCUMULATE);
    }
    /* trunk: g holds dL/dh_k; h_k sits in gb, h_(k-1) goes to the other slot */
    nn_tensor *g = &dbuf, *o = &da;
    const nn_tensor *next = ga;
    for (int k = 4; k >= 2; k--) {
        relu_bwd_bias(l, s, &hk, g, L->b[k]);
        nn_tensor hp = act_rows(l, s, R, &l->h[k - 1], next);
        dense_bwd(l, s, g, &hp, L->w[k], W, W, L->w_ld[k], o, 0);
        nn_tensor *t = g; g = o; o = t;
        hk = hp;
        next = next == ga ? gb : ga;
    }
    relu_bwd_bias_emb(l, s, R, &hk, g);
    dense_bwd(l, s, g, R->x0, L->w[1], W, T2S_LNSF_IN, L->w_ld[1], NULL, 0);
}

void t2s_lnsf_record_backward(t2s_lnsf *l, gpu_seq *s, const nn_tensor *dcolour, const nn_tensor *doffset)
{
    lnsf_rows R = all_rows(l);
    record_backward_rows(l, s, &R, dcolour, doffset);
}

void t2s_lnsf_record_forward_visible(t2s_lnsf *l, gpu_seq *s, uint32_t rows, nn_tensor *colour)
{
    GPU_ASSERT(l->vis_idx.buf.chunk, "lnsf: visible-set forward before t2s_lnsf_visible_alloc");
    GPU_ASSERT(rows >= 1 && rows <= l->cfg.n_points, "lnsf: %u visible rows of %u", rows, l->cfg.n_points);
    nn_tensor idx = rows_of(&l->vis_idx, rows), part = rows_of(&l->vis_part, rows), x0 = rows_of(&l->x0c, rows);
    gather_rows(l, s, &l->x0, &l->x0c, rows, T2S_LNSF_IN); /* the features; padding rows (-1) get zeros */
    lnsf_rows R = {rows, &x0, &part, &idx, 0};
    record_forward_rows(l, s, &R, colour, NULL);
}

void t2s_lnsf_record_backward_visible(t2s_lnsf *l, gpu_seq *s, uint32_t rows, const nn_tensor *dcolour)
{
    GPU_ASSERT(l->vis_idx.buf.chunk, "lnsf: visible-set backward before t2s_lnsf_visible_alloc");
    nn_tensor idx = rows_of(&l->vis_idx, rows), part = rows_of(&l->vis_part, rows), x0 = rows_of(&l->x0c, rows);
    lnsf_rows R = {rows, &x0, &part, &idx, 0};
    record_backward_rows(l, s, &R, dcolour, NULL);
}

void t2s_lnsf_record_backward_gathered(t2s_lnsf *l, gpu_seq *s, uint32_t rows, const nn_tensor *dcolour,
                                       const nn_tensor *doffset)
{
    GPU_ASSERT(l->vis_ga.buf.chunk, "lnsf: gathered backward before t2s_lnsf_visible_alloc of a displacement model");
    GPU_ASSERT(rows >= 1 && rows <= l->cfg.n_points, "lnsf: %u visible rows of %u", rows, l->cfg.n_points);
    nn_tensor idx = rows_of(&l->vis_idx, rows), part = rows_of(&l->vis_part, rows), x0 = rows_of(&l->x0c, rows);
    gather_rows(l, s, &l->x0, &l->x0c, rows, T2S_LNSF_IN);
    lnsf_rows R = {rows, &x0, &part, &idx, 1};
    record_backward_rows(l, s, &R, dcolour, doffset);
}

void t2s_lnsf_record_step(t2s_lnsf *l, gpu_seq *s) { t2s_optim_record_step(&l->opt, s); }

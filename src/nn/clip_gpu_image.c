/* CLIP image tower on the GPU: the activation workspace of a batch, the recorded forward, and
 * the recorded loss + backward to the pixels (weights frozen: only activation gradients).
 *
 * What the backward keeps per layer l (B*T rows, T = 1 + patches):
 *   res[l]  residual entering the block (input of LN1)   y[l]  residual after attention (LN2 in)
 *   mean/rstd of both layer norms, qkv[l] (q, k, v for the attention backward), probs[l]
 *   (softmax probabilities), u[l] (fc1 pre-activation, for QuickGELU')
 * The LN outputs and the GELU output feed only weight gradients, so they are scratch.
 *
 * The last block only matters through its class-token rows (the embedding is the projection of
 * post-LN(class token)): its attention runs in full (the class token attends to every token, and
 * the keys and values need their gradients), but the output projection, LN2 and the MLP run on
 * the B class rows only (the "cls tail", forward and backward) — about 6% of the tower's work,
 * the same numbers. */
#include <stdlib.h>
#include <string.h>

#include "nn/clip_gpu_internal.h"

typedef struct layer_act {
    nn_tensor res, y, mean1, rstd1, mean2, rstd2, qkv, probs, u;
} layer_act;

struct clip_gpu_images {
    clip_gpu *c;
    uint32_t batch, tokens;
    int backward;
    uint64_t bytes;
    /* forward */
    nn_tensor patches;           /* [B*T][3*p*p]; reused for d patches */
    nn_tensor embed, pre_mean, pre_rstd;
    layer_act *act;              /* [layers]; forward-only: every entry aliases entry 0 */
    /* last block, class rows only: y after attention, LN2 out, fc1 pre-act, GELU out [B][.] */
    nn_tensor tail_y, tail_mean2, tail_rstd2, tail_h, tail_u, tail_g;
    nn_tensor h, g;              /* LN output [B*T][W], GELU output [B*T][mlp] (scratch) */
    nn_tensor attn;              /* attention output [B*T][W] (scratch) */
    nn_tensor cls, post_mean, post_rstd, pooled, emb;
    /* backward */
    nn_tensor text_rows, cosv, mean_cos, weight_t, dcos, demb, dpooled, dcls;
    nn_tensor dres, dbig, dh, dattn, dprobs, dembed;
    nn_tensor tail_dff, tail_dh, tail_dy; /* cls tail backward [B][.] */
    /* every allocation, for freeing */
    nn_tensor *owned;
    int n_owned, cap_owned;
};

static t2s_status ws_alloc(clip_gpu_images *w, int ndim, const uint32_t *shape, nn_tensor *out)
{
    if (w->n_owned == w->cap_owned) {
        int cap = w->cap_owned ? 2 * w->cap_owned : 64;
        nn_tensor *o = realloc(w->owned, (size_t)cap * sizeof *o);
        if (!o) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
        w->owned = o;
        w->cap_owned = cap;
    }
    T2S_TRY(nn_tensor_alloc(w->c->g, ndim, shape, out));
    w->owned[w->n_owned++] = *out;
    w->bytes += out->buf.size;
    return T2S_OK;
}

static t2s_status a2(clip_gpu_images *w, uint32_t rows, uint32_t cols, nn_tensor *out)
{
    return ws_alloc(w, 2, (uint32_t[]){rows, cols}, out);
}

static t2s_status a1(clip_gpu_images *w, uint32_t n, nn_tensor *out) { return ws_alloc(w, 1, (uint32_t[]){n}, out); }

static t2s_status layer_alloc(clip_gpu_images *w, layer_act *a)
{
    const clip_tower_config *v = &w->c->cfg.vision;
    uint32_t bt = w->batch * w->tokens, wd = (uint32_t)v->width;
    T2S_TRY(a2(w, bt, wd, &a->res));
    T2S_TRY(a1(w, bt, &a->mean1));
    T2S_TRY(a1(w, bt, &a->rstd1));
    T2S_TRY(a2(w, bt, 3 * wd, &a->qkv));
    T2S_TRY(ws_alloc(w, 3, (uint32_t[]){w->batch * (uint32_t)v->heads, w->tokens, w->tokens}, &a->probs));
    T2S_TRY(a1(w, bt, &a->mean2));
    T2S_TRY(a1(w, bt, &a->rstd2));
    T2S_TRY(a2(w, bt, (uint32_t)v->mlp, &a->u));
    if (w->backward) T2S_TRY(a2(w, bt, wd, &a->y));
    else a->y = a->res; /* forward only: the residual is updated in place */
    return T2S_OK;
}

static t2s_status images_init(clip_gpu_images *w)
{
    const clip_config *cfg = &w->c->cfg;
    const clip_tower_config *v = &cfg->vision;
    uint32_t B = w->batch, bt = B * w->tokens, wd = (uint32_t)v->width, p = (uint32_t)cfg->patch_size;
    uint32_t proj = (uint32_t)cfg->proj_dim, mlp = (uint32_t)v->mlp;
    w->act = calloc((size_t)v->layers, sizeof *w->act);
    if (!w->act) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    T2S_TRY(a2(w, bt, 3 * p * p, &w->patches));
    T2S_TRY(a2(w, bt, wd, &w->embed));
    T2S_TRY(a1(w, bt, &w->pre_mean));
    T2S_TRY(a1(w, bt, &w->pre_rstd));
    for (int l = 0; l < v->layers; l++) {
        if (w->backward || l == 0) T2S_TRY(layer_alloc(w, &w->act[l]));
        else w->act[l] = w->act[0];
    }
    T2S_TRY(a2(w, B, wd, &w->tail_y));
    T2S_TRY(a1(w, B, &w->tail_mean2));
    T2S_TRY(a1(w, B, &w->tail_rstd2));
    T2S_TRY(a2(w, B, wd, &w->tail_h));
    T2S_TRY(a2(w, B, mlp, &w->tail_u));
    T2S_TRY(a2(w, B, mlp, &w->tail_g));
    T2S_TRY(a2(w, bt, wd, &w->h));
    T2S_TRY(a2(w, bt, mlp, &w->g));
    T2S_TRY(a2(w, bt, wd, &w->attn));
    T2S_TRY(a2(w, B, wd, &w->cls));
    T2S_TRY(a1(w, B, &w->post_mean));
    T2S_TRY(a1(w, B, &w->post_rstd));
    T2S_TRY(a2(w, B, wd, &w->pooled));
    T2S_TRY(a2(w, B, proj, &w->emb));
    if (!w->backward) return T2S_OK;
    T2S_TRY(a2(w, B, proj, &w->text_rows));
    T2S_TRY(a1(w, B, &w->cosv));
    T2S_TRY(a1(w, 1, &w->mean_cos));
    T2S_TRY(a1(w, 1, &w->weight_t));
    T2S_TRY(a1(w, B, &w->dcos));
    T2S_TRY(a2(w, B, proj, &w->demb));
    T2S_TRY(a2(w, B, wd, &w->dpooled));
    T2S_TRY(a2(w, B, wd, &w->dcls));
    T2S_TRY(a2(w, bt, wd, &w->dres));
    T2S_TRY(a2(w, bt, mlp > 3 * wd ? mlp : 3 * wd, &w->dbig));
    T2S_TRY(a2(w, bt, wd, &w->dh));
    T2S_TRY(a2(w, bt, wd, &w->dattn));
    T2S_TRY(ws_alloc(w, 3, (uint32_t[]){B * (uint32_t)v->heads, w->tokens, w->tokens}, &w->dprobs));
    T2S_TRY(a2(w, bt, wd, &w->dembed));
    T2S_TRY(a2(w, B, mlp, &w->tail_dff));
    T2S_TRY(a2(w, B, wd, &w->tail_dh));
    T2S_TRY(a2(w, B, wd, &w->tail_dy));
    return T2S_OK;
}

t2s_status clip_gpu_images_create(clip_gpu *c, uint32_t batch, int backward, clip_gpu_images **out)
{
    *out = NULL;
    if (batch < 1 || batch > 4096) return t2s_fail(T2S_E_USAGE, "clip_gpu: batch of %u images", batch);
    clip_gpu_images *w = calloc(1, sizeof *w);
    if (!w) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    w->c = c;
    w->batch = batch;
    w->tokens = 1 + (uint32_t)clip_config_patches(&c->cfg);
    w->backward = backward != 0;
    t2s_status s = images_init(w);
    if (s != T2S_OK) {
        clip_gpu_images_free(w);
        return s;
    }
    *out = w;
    return T2S_OK;
}

void clip_gpu_images_free(clip_gpu_images *w)
{
    if (!w) return;
    for (int i = 0; i < w->n_owned; i++) nn_tensor_free(w->c->g, &w->owned[i]);
    free(w->owned);
    free(w->act);
    free(w);
}

uint32_t clip_gpu_images_batch(const clip_gpu_images *w) { return w->batch; }
uint64_t clip_gpu_images_bytes(const clip_gpu_images *w) { return w->bytes; }
const nn_tensor *clip_gpu_images_embeddings(const clip_gpu_images *w) { return &w->emb; }

/* dst = src for two whole workspace tensors (a transfer copy: no shader, memcpy speed). */
static void copy_whole(gpu_seq *s, const nn_tensor *src, const nn_tensor *dst)
{
    if (src->buf.chunk == dst->buf.chunk && src->buf.offset == dst->buf.offset) return;
    uint64_t bytes = nn_numel(src) * 4;
    gpu_cmd_copy(s, gpu_view(src->buf, (uint64_t)src->off * 4, bytes), gpu_view(dst->buf, (uint64_t)dst->off * 4, bytes));
}

/* The class-token rows (row 0 of every image) of a [B*T][W] tensor, as a strided [B][W] view. */
static nn_tensor cls_rows(const nn_tensor *x, uint32_t batch, uint32_t tokens)
{
    uint32_t wd = nn_cols(x);
    nn_tensor wide = nn_reshape_2d(x, batch, tokens * wd);
    return nn_view_cols(&wide, 0, wd);
}

static nn_attn_shape attn_shape(const clip_gpu_images *w)
{
    const clip_tower_config *v = &w->c->cfg.vision;
    return (nn_attn_shape){w->batch, w->tokens, (uint32_t)v->heads, (uint32_t)(v->width / v->heads), 0};
}

/* The last block after its attention, on the class rows only: w->cls = y + fc2(gelu(fc1(LN2(y))))
 * with y = res + out(attn), all [B][W]. */
static void tail_fwd(gpu_seq *s, clip_gpu_images *w, const clip_gpu_layer *L, const layer_act *a)
{
    nn_tensor res_cls = cls_rows(&a->res, w->batch, w->tokens), attn_cls = cls_rows(&w->attn, w->batch, w->tokens);
    nn_copy_2d(s, &res_cls, &w->tail_y);
    nn_matmul(s, &attn_cls, &L->out_w, &L->out_b, &w->tail_y, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
    nn_layernorm_fwd(s, &w->tail_y, &L->ln2_w, &L->ln2_b, &w->tail_h, &w->tail_mean2, &w->tail_rstd2);
    nn_matmul(s, &w->tail_h, &L->fc1_w, &L->fc1_b, &w->tail_u, NN_TRANS_B, NN_ACT_NONE);
    nn_act_fwd(s, NN_ACT_QUICKGELU, &w->tail_u, &w->tail_g);
    copy_whole(s, &w->tail_y, &w->cls);
    nn_matmul(s, &w->tail_g, &L->fc2_w, &L->fc2_b, &w->cls, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
}

static void layer_fwd(gpu_seq *s, clip_gpu_images *w, int l)
{
    const clip_gpu_layer *L = &w->c->vis_layers[l];
    layer_act *a = &w->act[l];
    int last = l + 1 == w->c->cfg.vision.layers;
    const nn_tensor *next = last ? NULL : &w->act[l + 1].res;
    uint32_t wd = (uint32_t)w->c->cfg.vision.width;
    nn_attn_shape sh = attn_shape(w);
    nn_tensor q = nn_view_cols(&a->qkv, 0, wd), k = nn_view_cols(&a->qkv, wd, wd), v = nn_view_cols(&a->qkv, 2 * wd, wd);

    nn_layernorm_fwd(s, &a->res, &L->ln1_w, &L->ln1_b, &w->h, &a->mean1, &a->rstd1);
    nn_matmul(s, &w->h, &L->qkv_w, &L->qkv_b, &a->qkv, NN_TRANS_B, NN_ACT_NONE);
    clip_attn_fwd(s, &sh, &q, &k, &v, &a->probs, &w->attn);
    if (last) {
        tail_fwd(s, w, L, a);
        return;
    }
    copy_whole(s, &a->res, &a->y);
    nn_matmul(s, &w->attn, &L->out_w, &L->out_b, &a->y, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
    nn_layernorm_fwd(s, &a->y, &L->ln2_w, &L->ln2_b, &w->h, &a->mean2, &a->rstd2);
    if (w->backward) {
        nn_matmul(s, &w->h, &L->fc1_w, &L->fc1_b, &a->u, NN_TRANS_B, NN_ACT_NONE);
        nn_act_fwd(s, NN_ACT_QUICKGELU, &a->u, &w->g);
    } else {
        nn_matmul(s, &w->h, &L->fc1_w, &L->fc1_b, &w->g, NN_TRANS_B, NN_ACT_QUICKGELU);
    }
    copy_whole(s, &a->y, next);
    nn_matmul(s, &w->g, &L->fc2_w, &L->fc2_b, (nn_tensor *)next, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
}

void clip_gpu_record_image_fwd(gpu_seq *s, clip_gpu_images *w, gpu_buf pixels)
{
    clip_gpu *c = w->c;
    const clip_config *cfg = &c->cfg;
    uint32_t S = (uint32_t)cfg->image_size, p = (uint32_t)cfg->patch_size;
    GPU_ASSERT(pixels.size >= (uint64_t)w->batch * 3 * S * S * 4, "clip image forward: pixel range of %llu bytes for %u images",
               (unsigned long long)pixels.size, w->batch);
    struct {
        uint32_t batch, image, patch, grid, tokens, in_off, out_off;
        float mean[3], std[3];
    } pc = {w->batch, S, p, S / p, w->tokens, 0, w->patches.off,
            {CLIP_PIXEL_MEAN[0], CLIP_PIXEL_MEAN[1], CLIP_PIXEL_MEAN[2]},
            {CLIP_PIXEL_STD[0], CLIP_PIXEL_STD[1], CLIP_PIXEL_STD[2]}};
    gpu_buf bind[2] = {pixels, w->patches.buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_clip_patchify, bind, 2, &pc, sizeof pc, 3 * p * p, w->batch * w->tokens, 1);
    nn_matmul(s, &w->patches, &c->patch_w, NULL, &w->embed, NN_TRANS_B, NN_ACT_NONE);
    nn_add(s, &w->embed, &c->clspos, &w->embed); /* class embedding + positions, repeated per image */
    nn_layernorm_fwd(s, &w->embed, &c->pre_ln_w, &c->pre_ln_b, &w->act[0].res, &w->pre_mean, &w->pre_rstd);
    for (int l = 0; l < cfg->vision.layers; l++) layer_fwd(s, w, l); /* the last one ends in w->cls */
    nn_layernorm_fwd(s, &w->cls, &c->post_ln_w, &c->post_ln_b, &w->pooled, &w->post_mean, &w->post_rstd);
    nn_matmul(s, &w->pooled, &c->vis_proj, NULL, &w->emb, NN_TRANS_B, NN_ACT_NONE);
}

/* Backward of the cls tail and the last block's attention: from dcls (d loss / d cls) to dres
 * (d loss / d res of the last block, all rows). */
static void tail_bwd(gpu_seq *s, clip_gpu_images *w, int l)
{
    const clip_gpu_layer *L = &w->c->vis_layers[l];
    layer_act *a = &w->act[l];
    uint32_t B = w->batch, bt = B * w->tokens, wd = (uint32_t)w->c->cfg.vision.width;
    nn_attn_shape sh = attn_shape(w);
    nn_tensor q = nn_view_cols(&a->qkv, 0, wd), k = nn_view_cols(&a->qkv, wd, wd), v = nn_view_cols(&a->qkv, 2 * wd, wd);
    nn_tensor dqkv = nn_tensor_of(w->dbig.buf, 2, (uint32_t[]){bt, 3 * wd});
    nn_tensor dq = nn_view_cols(&dqkv, 0, wd), dk = nn_view_cols(&dqkv, wd, wd), dv = nn_view_cols(&dqkv, 2 * wd, wd);
    /* MLP on the class rows: cls = y + fc2(gelu(fc1(LN2(y)))) */
    nn_matmul(s, &w->dcls, &L->fc2_w, NULL, &w->tail_dff, 0, NN_ACT_NONE);
    nn_act_bwd(s, NN_ACT_QUICKGELU, &w->tail_u, &w->tail_dff, &w->tail_dff, 0);
    nn_matmul(s, &w->tail_dff, &L->fc1_w, NULL, &w->tail_dh, 0, NN_ACT_NONE);
    copy_whole(s, &w->dcls, &w->tail_dy);
    nn_layernorm_bwd(s, &w->tail_y, &L->ln2_w, &w->tail_mean2, &w->tail_rstd2, &w->tail_dh, &w->tail_dy, NULL, NULL,
                     NN_ACCUMULATE);
    /* y = res + out(attn): only the class rows of attn get a gradient */
    gpu_cmd_fill(s, gpu_view(w->dattn.buf, (uint64_t)w->dattn.off * 4, nn_numel(&w->dattn) * 4), 0);
    nn_tensor dattn_cls = cls_rows(&w->dattn, B, w->tokens);
    nn_matmul(s, &w->tail_dy, &L->out_w, NULL, &dattn_cls, 0, NN_ACT_NONE);
    clip_attn_bwd(s, &sh, &q, &k, &v, &a->probs, &w->dattn, &w->dprobs, &dq, &dk, &dv);
    nn_matmul(s, &dqkv, &L->qkv_w, NULL, &w->dh, 0, NN_ACT_NONE);
    gpu_cmd_fill(s, gpu_view(w->dres.buf, (uint64_t)w->dres.off * 4, nn_numel(&w->dres) * 4), 0);
    nn_tensor dres_cls = cls_rows(&w->dres, B, w->tokens);
    nn_copy_2d(s, &w->tail_dy, &dres_cls);
    nn_layernorm_bwd(s, &a->res, &L->ln1_w, &a->mean1, &a->rstd1, &w->dh, &w->dres, NULL, NULL, NN_ACCUMULATE);
}

/* dres holds d loss / d res[l+1] on entry and d loss / d res[l] on return. */
static void layer_bwd(gpu_seq *s, clip_gpu_images *w, int l)
{
    const clip_gpu_layer *L = &w->c->vis_layers[l];
    layer_act *a = &w->act[l];
    uint32_t bt = w->batch * w->tokens, wd = (uint32_t)w->c->cfg.vision.width, mlp = (uint32_t)w->c->cfg.vision.mlp;
    nn_attn_shape sh = attn_shape(w);
    nn_tensor q = nn_view_cols(&a->qkv, 0, wd), k = nn_view_cols(&a->qkv, wd, wd), v = nn_view_cols(&a->qkv, 2 * wd, wd);
    nn_tensor dff = nn_tensor_of(w->dbig.buf, 2, (uint32_t[]){bt, mlp});
    nn_tensor dqkv = nn_tensor_of(w->dbig.buf, 2, (uint32_t[]){bt, 3 * wd});
    nn_tensor dq = nn_view_cols(&dqkv, 0, wd), dk = nn_view_cols(&dqkv, wd, wd), dv = nn_view_cols(&dqkv, 2 * wd, wd);

    /* MLP: res[l+1] = y + fc2(gelu(fc1(LN2(y)))) */
    nn_matmul(s, &w->dres, &L->fc2_w, NULL, &dff, 0, NN_ACT_NONE);
    nn_act_bwd(s, NN_ACT_QUICKGELU, &a->u, &dff, &dff, 0);
    nn_matmul(s, &dff, &L->fc1_w, NULL, &w->dh, 0, NN_ACT_NONE);
    nn_layernorm_bwd(s, &a->y, &L->ln2_w, &a->mean2, &a->rstd2, &w->dh, &w->dres, NULL, NULL, NN_ACCUMULATE);
    /* attention: y = res + out(attn(LN1(res))) */
    nn_matmul(s, &w->dres, &L->out_w, NULL, &w->dattn, 0, NN_ACT_NONE);
    clip_attn_bwd(s, &sh, &q, &k, &v, &a->probs, &w->dattn, &w->dprobs, &dq, &dk, &dv);
    nn_matmul(s, &dqkv, &L->qkv_w, NULL, &w->dh, 0, NN_ACT_NONE);
    nn_layernorm_bwd(s, &a->res, &L->ln1_w, &a->mean1, &a->rstd1, &w->dh, &w->dres, NULL, NULL, NN_ACCUMULATE);
}

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    return u;
}

static gpu_buf whole(const nn_tensor *t) { return gpu_view(t->buf, (uint64_t)t->off * 4, nn_numel(t) * 4); }

void clip_gpu_record_loss_bwd(gpu_seq *s, clip_gpu_images *w, const nn_tensor *texts, const nn_tensor *view_text,
                              float weight, nn_tensor *loss, gpu_buf dpixels)
{
    GPU_ASSERT(w->backward, "clip loss backward on a forward-only workspace");
    clip_gpu *c = w->c;
    const clip_config *cfg = &c->cfg;
    uint32_t B = w->batch, S = (uint32_t)cfg->image_size, p = (uint32_t)cfg->patch_size;
    GPU_ASSERT(nn_cols(texts) == (uint32_t)cfg->proj_dim, "clip loss: text embeddings of %u columns, proj_dim %d",
               nn_cols(texts), cfg->proj_dim);
    GPU_ASSERT(nn_numel(view_text) == B, "clip loss: %llu view text indices for %u views",
               (unsigned long long)nn_numel(view_text), B);
    GPU_ASSERT(dpixels.size >= (uint64_t)B * 3 * S * S * 4, "clip loss: d pixel range of %llu bytes",
               (unsigned long long)dpixels.size);

    /* loss = weight * (1 - mean_b cos_b) */
    nn_embedding_fwd(s, texts, view_text, &w->text_rows);
    nn_cosine_fwd(s, &w->emb, &w->text_rows, &w->cosv);
    if (loss) {
        nn_reduce_fwd(s, NN_MEAN, &w->cosv, &w->mean_cos);
        gpu_cmd_fill(s, whole(&w->weight_t), float_bits(weight));
        nn_scale(s, &w->mean_cos, -weight, loss);
        nn_add(s, loss, &w->weight_t, loss);
    }
    /* d loss / d cos_b = -weight / B */
    gpu_cmd_fill(s, whole(&w->dcos), float_bits(-weight / (float)B));
    nn_cosine_bwd(s, &w->emb, &w->text_rows, &w->dcos, &w->demb, NULL);
    nn_matmul(s, &w->demb, &c->vis_proj, NULL, &w->dpooled, 0, NN_ACT_NONE);
    nn_layernorm_bwd(s, &w->cls, &c->post_ln_w, &w->post_mean, &w->post_rstd, &w->dpooled, &w->dcls, NULL, NULL, 0);
    tail_bwd(s, w, cfg->vision.layers - 1);
    for (int l = cfg->vision.layers - 2; l >= 0; l--) layer_bwd(s, w, l);
    nn_layernorm_bwd(s, &w->embed, &c->pre_ln_w, &w->pre_mean, &w->pre_rstd, &w->dres, &w->dembed, NULL, NULL, 0);
    nn_matmul(s, &w->dembed, &c->patch_w, NULL, &w->patches, 0, NN_ACT_NONE); /* d patches */
    struct {
        uint32_t batch, image, patch, grid, tokens, in_off, out_off;
        float std[3];
    } pc = {B, S, p, S / p, w->tokens, w->patches.off, 0, {CLIP_PIXEL_STD[0], CLIP_PIXEL_STD[1], CLIP_PIXEL_STD[2]}};
    gpu_buf bind[2] = {w->patches.buf, dpixels};
    gpu_cmd_dispatch(s, GPU_OP_nn_clip_patchify_bwd, bind, 2, &pc, sizeof pc, S * S, B * 3, 1);
}

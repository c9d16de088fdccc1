/* CLIP text tower on the GPU, with the per-(ids, model) embedding cache.
 *
 * A prompt is encoded once per model and then served from the cache, so a sequence is simply
 * re-recorded per prompt (about ten dispatches per layer) instead of recording one per length. */
#include <stdlib.h>
#include <string.h>

#include "nn/clip_gpu_internal.h"

static t2s_status text_ws_init(clip_gpu *c)
{
    clip_gpu_text_ws *t = &c->tw;
    if (t->ready) return T2S_OK;
    const clip_config *cfg = &c->cfg;
    uint32_t ctx = (uint32_t)cfg->context, w = (uint32_t)cfg->text.width, h = (uint32_t)cfg->text.heads;
    T2S_TRY(nn_tensor_alloc(c->g, 1, (uint32_t[]){ctx}, &t->ids));
    T2S_TRY(nn_tensor_alloc_2d(c->g, ctx, w, &t->x));
    T2S_TRY(nn_tensor_alloc_2d(c->g, ctx, w, &t->h));
    T2S_TRY(nn_tensor_alloc_2d(c->g, ctx, 3 * w, &t->qkv));
    T2S_TRY(nn_tensor_alloc(c->g, 3, (uint32_t[]){h, ctx, ctx}, &t->probs));
    T2S_TRY(nn_tensor_alloc_2d(c->g, ctx, w, &t->attn));
    T2S_TRY(nn_tensor_alloc_2d(c->g, ctx, (uint32_t)cfg->text.mlp, &t->u));
    T2S_TRY(nn_tensor_alloc_2d(c->g, 1, w, &t->pooled));
    T2S_TRY(nn_tensor_alloc_2d(c->g, 1, (uint32_t)cfg->proj_dim, &t->emb));
    T2S_TRY(gpu_seq_create(c->g, &t->seq));
    t->ready = 1;
    return T2S_OK;
}

void clip_gpu_text_free(clip_gpu *c)
{
    clip_gpu_text_ws *t = &c->tw;
    if (t->seq) gpu_seq_destroy(t->seq);
    nn_tensor *all[] = {&t->ids, &t->x, &t->h, &t->qkv, &t->probs, &t->attn, &t->u, &t->pooled, &t->emb};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (all[i]->buf.chunk) nn_tensor_free(c->g, all[i]);
    memset(t, 0, sizeof *t);
    for (uint32_t i = 0; i < c->n_cache; i++) {
        free(c->cache[i].ids);
        free(c->cache[i].emb);
    }
    free(c->cache);
    c->cache = NULL;
    c->n_cache = c->cap_cache = 0;
}

/* Record the tower for ids already in t->ids[0..n): x = tok[ids] + pos; pre-LN blocks with
 * the causal mask; final LN and projection of row n-1 (the end token). Every residual add is
 * a matmul accumulating into x: no activations are kept (no backward through text). */
static void record_text(clip_gpu *c, uint32_t n)
{
    clip_gpu_text_ws *t = &c->tw;
    gpu_seq *s = t->seq;
    const clip_tower_config *tc = &c->cfg.text;
    uint32_t w = (uint32_t)tc->width, heads = (uint32_t)tc->heads;
    nn_tensor ids = nn_tensor_of(t->ids.buf, 1, (uint32_t[]){n});
    nn_tensor x = nn_view_rows(&t->x, 0, n), h = nn_view_rows(&t->h, 0, n), qkv = nn_view_rows(&t->qkv, 0, n);
    nn_tensor attn = nn_view_rows(&t->attn, 0, n), u = nn_view_rows(&t->u, 0, n);
    nn_tensor pos = nn_view_rows(&c->text_pos, 0, n);
    nn_tensor probs = nn_tensor_of(t->probs.buf, 3, (uint32_t[]){heads, n, n});
    nn_tensor q = nn_view_cols(&qkv, 0, w), k = nn_view_cols(&qkv, w, w), v = nn_view_cols(&qkv, 2 * w, w);
    nn_attn_shape sh = {1, n, heads, w / heads, 1};

    nn_embedding_fwd(s, &c->tok_emb, &ids, &x);
    nn_add(s, &x, &pos, &x);
    for (int l = 0; l < tc->layers; l++) {
        const clip_gpu_layer *L = &c->text_layers[l];
        nn_layernorm_fwd(s, &x, &L->ln1_w, &L->ln1_b, &h, NULL, NULL);
        nn_matmul(s, &h, &L->qkv_w, &L->qkv_b, &qkv, NN_TRANS_B, NN_ACT_NONE);
        clip_attn_fwd(s, &sh, &q, &k, &v, &probs, &attn);
        nn_matmul(s, &attn, &L->out_w, &L->out_b, &x, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
        nn_layernorm_fwd(s, &x, &L->ln2_w, &L->ln2_b, &h, NULL, NULL);
        nn_matmul(s, &h, &L->fc1_w, &L->fc1_b, &u, NN_TRANS_B, NN_ACT_QUICKGELU);
        nn_matmul(s, &u, &L->fc2_w, &L->fc2_b, &x, NN_TRANS_B | NN_ACCUMULATE, NN_ACT_NONE);
    }
    nn_tensor last = nn_view_rows(&x, n - 1, 1);
    nn_layernorm_fwd(s, &last, &c->final_ln_w, &c->final_ln_b, &t->pooled, NULL, NULL);
    nn_matmul(s, &t->pooled, &c->text_proj, NULL, &t->emb, NN_TRANS_B, NN_ACT_NONE);
}

static clip_gpu_text_entry *cache_find(clip_gpu *c, const int32_t *ids, int n)
{
    for (uint32_t i = 0; i < c->n_cache; i++)
        if (c->cache[i].n == n && !memcmp(c->cache[i].ids, ids, (size_t)n * sizeof *ids)) return &c->cache[i];
    return NULL;
}

static t2s_status cache_add(clip_gpu *c, const int32_t *ids, int n, const float *emb)
{
    if (c->n_cache == c->cap_cache) {
        uint32_t cap = c->cap_cache ? 2 * c->cap_cache : 16;
        clip_gpu_text_entry *e = realloc(c->cache, cap * sizeof *e);
        if (!e) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
        c->cache = e;
        c->cap_cache = cap;
    }
    clip_gpu_text_entry *e = &c->cache[c->n_cache];
    e->n = n;
    e->ids = malloc((size_t)n * sizeof *ids);
    e->emb = malloc((size_t)c->cfg.proj_dim * sizeof *emb);
    if (!e->ids || !e->emb) {
        free(e->ids);
        free(e->emb);
        return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    }
    memcpy(e->ids, ids, (size_t)n * sizeof *ids);
    memcpy(e->emb, emb, (size_t)c->cfg.proj_dim * sizeof *emb);
    c->n_cache++;
    return T2S_OK;
}

t2s_status clip_gpu_encode_text(clip_gpu *c, const int32_t *ids, int n, float *emb)
{
    const clip_config *cfg = &c->cfg;
    if (n < 1 || n > cfg->context)
        return t2s_fail(T2S_E_USAGE, "clip_gpu: %d token ids (the text tower takes 1..%d)", n, cfg->context);
    int eot = 0;
    for (int i = 0; i < n; i++) {
        if (ids[i] < 0 || ids[i] >= cfg->vocab_size)
            return t2s_fail(T2S_E_INPUT, "clip_gpu: token id %d at position %d is outside the vocabulary (0..%d)",
                            (int)ids[i], i, cfg->vocab_size - 1);
        if (ids[i] > ids[eot]) eot = i; /* first maximum, as torch.argmax */
    }
    int used = eot + 1; /* causal mask: later positions never reach the end token */
    clip_gpu_text_entry *e = cache_find(c, ids, used);
    if (e) {
        c->hits++;
        memcpy(emb, e->emb, (size_t)cfg->proj_dim * sizeof *emb);
        return T2S_OK;
    }
    c->misses++;
    T2S_TRY(text_ws_init(c));
    T2S_TRY(gpu_upload(c->g, c->tw.ids.buf, 0, ids, (uint64_t)used * sizeof *ids));
    T2S_TRY(gpu_seq_reset(c->tw.seq));
    record_text(c, (uint32_t)used);
    T2S_TRY(gpu_seq_run(c->tw.seq));
    T2S_TRY(nn_tensor_download(c->g, &c->tw.emb, emb));
    return cache_add(c, ids, used, emb);
}

t2s_status clip_gpu_encode_prompt(clip_gpu *c, const clip_tokenizer *tok, const char *text, float *emb, int *cut)
{
    int32_t ids[CLIP_CONTEXT_LENGTH];
    int n, ctx = c->cfg.context < CLIP_CONTEXT_LENGTH ? c->cfg.context : CLIP_CONTEXT_LENGTH;
    T2S_TRY(clip_tokenize_ctx(tok, text, ctx, ids, &n, cut));
    return clip_gpu_encode_text(c, ids, n, emb);
}

void clip_gpu_text_cache_stats(const clip_gpu *c, uint32_t *entries, uint32_t *hits, uint32_t *misses)
{
    if (entries) *entries = c->n_cache;
    if (hits) *hits = c->hits;
    if (misses) *misses = c->misses;
}

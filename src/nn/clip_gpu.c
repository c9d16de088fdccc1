/* CLIP on the GPU: uploading the weights (one device range per tensor) and the model hash. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nn/clip_gpu_internal.h"
#include "core/hash.h"

/* Upload one host array as a tensor the model owns; half: as fp16, slab: in 32-column slabs
 * (both for matmul weights only). */
static t2s_status up(clip_gpu *c, const float *src, int ndim, const uint32_t *shape, const char *what, int half,
                     int slab, nn_tensor *out)
{
    uint64_t n = 1;
    for (int i = 0; i < ndim; i++) n *= shape[i];
    if (slab) n = (uint64_t)shape[0] * ((shape[1] + 31) / 32 * 32);
    uint64_t bytes = n * (half ? 2 : 4);
    const gpu_profile *prof = gpu_get_profile(c->g);
    if (bytes > prof->max_storage_range)
        return t2s_fail(T2S_E_RUNTIME, "clip_gpu: weight %s (%.1f MiB) exceeds the device's maxStorageBufferRange %.1f MiB: a "
                        "smaller CLIP model fits (ViT-B/32's largest tensor, the 96.5 MiB token embedding, fits the "
                        "128 MiB every Vulkan device binds at least)", what, bytes / 1048576.0,
                        prof->max_storage_range / 1048576.0);
    if (c->n_owned == c->cap_owned) {
        int cap = c->cap_owned ? 2 * c->cap_owned : 64;
        nn_tensor *o = realloc(c->owned, (size_t)cap * sizeof *o);
        if (!o) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
        c->owned = o;
        c->cap_owned = cap;
    }
    t2s_status s = slab   ? nn_tensor_from_host_slab(c->g, shape[0], shape[1], src, half, out)
                   : half ? nn_tensor_from_host_f16(c->g, ndim, shape, src, out)
                          : nn_tensor_from_host(c->g, ndim, shape, src, out);
    if (s != T2S_OK) return t2s_fail(s, "clip_gpu: uploading %s: %s", what, t2s_last_error());
    c->owned[c->n_owned++] = *out;
    c->weight_bytes += out->buf.size;
    return T2S_OK;
}

static t2s_status up1(clip_gpu *c, const float *src, uint32_t n, const char *what, nn_tensor *out)
{
    return up(c, src, 1, (uint32_t[]){n}, what, 0, 0, out);
}

static t2s_status up2(clip_gpu *c, const float *src, uint32_t rows, uint32_t cols, const char *what, nn_tensor *out)
{
    return up(c, src, 2, (uint32_t[]){rows, cols}, what, 0, 0, out);
}

/* A linear layer's weight: only matmul's B operand reads it, so it may be stored in fp16, and
 * in 32-column slabs (on CPU devices: the backward products read W untransposed, one row per
 * page otherwise; fwd+bwd measured 1.3-1.7x faster on a busy 2-core machine, the same on a
 * quiet one). The embeddings, biases and layer norms stay
 * fp32 (they are small or read by fp32-only ops). */
static t2s_status up_w(clip_gpu *c, const float *src, uint32_t rows, uint32_t cols, const char *what, nn_tensor *out)
{
    return up(c, src, 2, (uint32_t[]){rows, cols}, what, c->fp16, c->slab, out);
}

static t2s_status up_layer(clip_gpu *c, const clip_layer *l, const clip_tower_config *t, clip_gpu_layer *d)
{
    uint32_t w = (uint32_t)t->width, m = (uint32_t)t->mlp;
    T2S_TRY(up1(c, l->ln1_w, w, "ln1.weight", &d->ln1_w));
    T2S_TRY(up1(c, l->ln1_b, w, "ln1.bias", &d->ln1_b));
    T2S_TRY(up_w(c, l->qkv_w, 3 * w, w, "qkv.weight", &d->qkv_w));
    T2S_TRY(up1(c, l->qkv_b, 3 * w, "qkv.bias", &d->qkv_b));
    T2S_TRY(up_w(c, l->out_w, w, w, "out_proj.weight", &d->out_w));
    T2S_TRY(up1(c, l->out_b, w, "out_proj.bias", &d->out_b));
    T2S_TRY(up1(c, l->ln2_w, w, "ln2.weight", &d->ln2_w));
    T2S_TRY(up1(c, l->ln2_b, w, "ln2.bias", &d->ln2_b));
    T2S_TRY(up_w(c, l->fc1_w, m, w, "fc1.weight", &d->fc1_w));
    T2S_TRY(up1(c, l->fc1_b, m, "fc1.bias", &d->fc1_b));
    T2S_TRY(up_w(c, l->fc2_w, w, m, "fc2.weight", &d->fc2_w));
    T2S_TRY(up1(c, l->fc2_b, w, "fc2.bias", &d->fc2_b));
    return T2S_OK;
}

/* The ops implement exactly OpenAI CLIP's choices; refuse other members of the family rather
 * than compute something subtly different. */
static t2s_status check_supported(const clip_config *cfg)
{
    const clip_tower_config *t[2] = {&cfg->text, &cfg->vision};
    const char *name[2] = {"text", "vision"};
    for (int i = 0; i < 2; i++) {
        if (t[i]->act != CLIP_ACT_QUICK_GELU)
            return t2s_fail(T2S_E_INPUT, "clip_gpu: %s tower uses hidden_act gelu; the GPU towers implement quick_gelu "
                            "(OpenAI CLIP) only", name[i]);
        if (fabsf(t[i]->ln_eps - NN_LAYERNORM_EPS) > 1e-9f)
            return t2s_fail(T2S_E_INPUT, "clip_gpu: %s tower layer_norm_eps %g; the GPU layer norm uses %g", name[i],
                            (double)t[i]->ln_eps, (double)NN_LAYERNORM_EPS);
    }
    return T2S_OK;
}

static t2s_status load(clip_gpu *c, const clip_model *m)
{
    const clip_config *cfg = &m->cfg;
    T2S_TRY(clip_config_check(cfg, "clip_gpu"));
    T2S_TRY(check_supported(cfg));
    c->cfg = *cfg;
    c->hash = t2s_hash64(0, cfg, sizeof *cfg);
    c->hash = t2s_hash64(c->hash, m->data, m->n_floats * sizeof(float));
    if (c->fp16) c->hash = t2s_hash64(c->hash, "fp16 weights", 12); /* other numbers: other cache entries */

    uint32_t tw = (uint32_t)cfg->text.width, vw = (uint32_t)cfg->vision.width, proj = (uint32_t)cfg->proj_dim;
    uint32_t p = (uint32_t)cfg->patch_size, tokens = 1 + (uint32_t)clip_config_patches(cfg);
    c->text_layers = calloc((size_t)cfg->text.layers, sizeof *c->text_layers);
    c->vis_layers = calloc((size_t)cfg->vision.layers, sizeof *c->vis_layers);
    if (!c->text_layers || !c->vis_layers) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");

    T2S_TRY(up2(c, m->token_embedding, (uint32_t)cfg->vocab_size, tw, "token_embedding", &c->tok_emb));
    T2S_TRY(up2(c, m->text_pos_embedding, (uint32_t)cfg->context, tw, "text position_embedding", &c->text_pos));
    for (int l = 0; l < cfg->text.layers; l++) T2S_TRY(up_layer(c, &m->text_layers[l], &cfg->text, &c->text_layers[l]));
    T2S_TRY(up1(c, m->final_ln_w, tw, "final_layer_norm.weight", &c->final_ln_w));
    T2S_TRY(up1(c, m->final_ln_b, tw, "final_layer_norm.bias", &c->final_ln_b));
    T2S_TRY(up_w(c, m->text_projection, proj, tw, "text_projection", &c->text_proj));

    T2S_TRY(up_w(c, m->patch_embedding, vw, 3 * p * p, "patch_embedding", &c->patch_w));
    float *clspos = malloc((size_t)tokens * vw * sizeof *clspos);
    if (!clspos) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    memcpy(clspos, m->vision_pos_embedding, (size_t)tokens * vw * sizeof *clspos);
    for (uint32_t i = 0; i < vw; i++) clspos[i] += m->class_embedding[i];
    t2s_status s = up2(c, clspos, tokens, vw, "class_embedding + position_embedding", &c->clspos);
    free(clspos);
    T2S_TRY(s);
    T2S_TRY(up1(c, m->pre_ln_w, vw, "pre_layrnorm.weight", &c->pre_ln_w));
    T2S_TRY(up1(c, m->pre_ln_b, vw, "pre_layrnorm.bias", &c->pre_ln_b));
    for (int l = 0; l < cfg->vision.layers; l++)
        T2S_TRY(up_layer(c, &m->vision_layers[l], &cfg->vision, &c->vis_layers[l]));
    T2S_TRY(up1(c, m->post_ln_w, vw, "post_layernorm.weight", &c->post_ln_w));
    T2S_TRY(up1(c, m->post_ln_b, vw, "post_layernorm.bias", &c->post_ln_b));
    T2S_TRY(up_w(c, m->visual_projection, proj, vw, "visual_projection", &c->vis_proj));
    return T2S_OK;
}

int clip_gpu_fp16_default(void)
{
    const char *e = getenv("T2S_CLIP_FP16");
    return e && *e && strcmp(e, "0") != 0;
}

t2s_status clip_gpu_load(gpu_ctx *g, const clip_model *m, clip_gpu **out)
{
    return clip_gpu_load_ex(g, m, clip_gpu_fp16_default(), out);
}

t2s_status clip_gpu_load_ex(gpu_ctx *g, const clip_model *m, int fp16_weights, clip_gpu **out)
{
    return clip_gpu_load_layout(g, m, fp16_weights, -1, out);
}

t2s_status clip_gpu_load_layout(gpu_ctx *g, const clip_model *m, int fp16_weights, int slab, clip_gpu **out)
{
    *out = NULL;
    const char *missing = fp16_weights ? nn_gemm_f16_missing(gpu_get_profile(g)) : NULL;
    if (missing)
        return t2s_fail(T2S_E_INPUT, "clip: fp16 weights (--clip-fp16, clip --fp16, T2S_CLIP_FP16=1) need %s, which "
                        "device '%s' lacks%s; run without them (fp32 weights)", missing, gpu_get_profile(g)->device_name,
                        gpu_get_profile(g)->fp16_forced_off ? " (T2S_NO_FP16)" : "");
    clip_gpu *c = calloc(1, sizeof *c);
    if (!c) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    c->g = g;
    c->fp16 = fp16_weights != 0;
    /* slab storage changes no result (same products, same order): a layout choice per device */
    c->slab = slab >= 0 ? slab != 0 : gpu_get_profile(g)->is_cpu;
    t2s_status s = load(c, m);
    if (s != T2S_OK) {
        clip_gpu_free(c);
        return s;
    }
    *out = c;
    return T2S_OK;
}

void clip_gpu_free(clip_gpu *c)
{
    if (!c) return;
    clip_gpu_text_free(c);
    for (int i = 0; i < c->n_owned; i++) nn_tensor_free(c->g, &c->owned[i]);
    free(c->owned);
    free(c->text_layers);
    free(c->vis_layers);
    free(c);
}

const clip_config *clip_gpu_config(const clip_gpu *c) { return &c->cfg; }
gpu_ctx *clip_gpu_context(const clip_gpu *c) { return c->g; }
uint64_t clip_gpu_model_hash(const clip_gpu *c) { return c->hash; }
uint64_t clip_gpu_weight_bytes(const clip_gpu *c) { return c->weight_bytes; }
int clip_gpu_fp16(const clip_gpu *c) { return c->fp16; }
int clip_gpu_slab(const clip_gpu *c) { return c->slab; }

/* Random CLIP models: OpenAI CLIP's initialisation scheme (model.py initialize_parameters),
 * plus a little noise on the layer-norm parameters and biases (which CLIP initialises to 1 and 0)
 * so that every weight takes part in the tests. */
#include "nn/clip_random.h"

#include <math.h>

#include "core/rng.h"

void clip_config_small(clip_config *c, int width, int layers, int heads, int image_size, int vocab_size)
{
    clip_config_vit_b32(c);
    c->text.width = c->vision.width = width;
    c->text.layers = c->vision.layers = layers;
    c->text.heads = c->vision.heads = heads;
    c->text.mlp = c->vision.mlp = 4 * width;
    c->image_size = image_size;
    c->vocab_size = vocab_size;
    c->proj_dim = width;
}

/* Tensor k of the model gets its own counter-based stream, so the values do not depend on the
 * order of drawing. */
static void fill_normal(float *x, size_t n, double mean, double std, uint64_t seed, uint64_t k)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 0xC11Fu, k));
    for (size_t i = 0; i < n; i++) x[i] = (float)(mean + std * t2s_rng_normal(&r));
}

static void fill_layers(clip_layer *layers, const clip_tower_config *c, uint64_t seed, uint64_t *k)
{
    size_t w = (size_t)c->width, f = (size_t)c->mlp;
    double attn_std = 1.0 / sqrt((double)w), proj_std = attn_std / sqrt(2.0 * c->layers), fc_std = 1.0 / sqrt(2.0 * w);
    for (int l = 0; l < c->layers; l++) {
        clip_layer *L = &layers[l];
        fill_normal(L->ln1_w, w, 1.0, 0.1, seed, (*k)++);
        fill_normal(L->ln1_b, w, 0.0, 0.05, seed, (*k)++);
        fill_normal(L->qkv_w, 3 * w * w, 0.0, attn_std, seed, (*k)++);
        fill_normal(L->qkv_b, 3 * w, 0.0, 0.02, seed, (*k)++);
        fill_normal(L->out_w, w * w, 0.0, proj_std, seed, (*k)++);
        fill_normal(L->out_b, w, 0.0, 0.02, seed, (*k)++);
        fill_normal(L->ln2_w, w, 1.0, 0.1, seed, (*k)++);
        fill_normal(L->ln2_b, w, 0.0, 0.05, seed, (*k)++);
        fill_normal(L->fc1_w, f * w, 0.0, fc_std, seed, (*k)++);
        fill_normal(L->fc1_b, f, 0.0, 0.02, seed, (*k)++);
        fill_normal(L->fc2_w, w * f, 0.0, proj_std, seed, (*k)++);
        fill_normal(L->fc2_b, w, 0.0, 0.02, seed, (*k)++);
    }
}

t2s_status clip_random_model(const clip_config *cfg, uint64_t seed, clip_model **out)
{
    clip_model *m;
    T2S_TRY(clip_model_alloc(cfg, &m));
    const clip_config *g = &m->cfg;
    size_t tw = (size_t)g->text.width, vw = (size_t)g->vision.width, p = (size_t)g->patch_size;
    size_t np = (size_t)clip_config_patches(g), pd = (size_t)g->proj_dim;
    uint64_t k = 1;
    fill_normal(m->token_embedding, (size_t)g->vocab_size * tw, 0.0, 0.02, seed, k++);
    fill_normal(m->text_pos_embedding, (size_t)g->context * tw, 0.0, 0.01, seed, k++);
    fill_layers(m->text_layers, &g->text, seed, &k);
    fill_normal(m->final_ln_w, tw, 1.0, 0.1, seed, k++);
    fill_normal(m->final_ln_b, tw, 0.0, 0.05, seed, k++);
    fill_normal(m->text_projection, pd * tw, 0.0, 1.0 / sqrt((double)tw), seed, k++);
    double vscale = 1.0 / sqrt((double)vw);
    fill_normal(m->class_embedding, vw, 0.0, vscale, seed, k++);
    fill_normal(m->patch_embedding, vw * 3 * p * p, 0.0, 1.0 / sqrt(3.0 * p * p), seed, k++);
    fill_normal(m->vision_pos_embedding, (1 + np) * vw, 0.0, vscale, seed, k++);
    fill_normal(m->pre_ln_w, vw, 1.0, 0.1, seed, k++);
    fill_normal(m->pre_ln_b, vw, 0.0, 0.05, seed, k++);
    fill_layers(m->vision_layers, &g->vision, seed, &k);
    fill_normal(m->post_ln_w, vw, 1.0, 0.1, seed, k++);
    fill_normal(m->post_ln_b, vw, 0.0, 0.05, seed, k++);
    fill_normal(m->visual_projection, pd * vw, 0.0, vscale, seed, k++);
    m->logit_scale[0] = (float)log(1.0 / 0.07);
    *out = m;
    return T2S_OK;
}

t2s_status clip_random_write(const char *dir, const clip_config *cfg, uint64_t seed, clip_naming naming, clip_dtype dtype)
{
    clip_model *m;
    T2S_TRY(clip_random_model(cfg, seed, &m));
    t2s_status st = clip_model_save(m, dir, naming, dtype);
    clip_model_free(m);
    return st;
}

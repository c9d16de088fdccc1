/* CLIP checkpoint reading and writing: config.json (cJSON) and safetensors (mmap). */
#define _POSIX_C_SOURCE 200809L
#include "nn/clip_weights.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fs.h"
#include "core/json_alloc.h"
#include "core/log.h"

const float CLIP_PIXEL_MEAN[3] = {0.48145466f, 0.4578275f, 0.40821073f};
const float CLIP_PIXEL_STD[3] = {0.26862954f, 0.26130258f, 0.27577711f};

/* ------------------------------------------------------------------------------------------ */
/* Config                                                                                      */

void clip_config_vit_b32(clip_config *c)
{
    memset(c, 0, sizeof *c);
    c->text = (clip_tower_config){512, 12, 8, 2048, CLIP_ACT_QUICK_GELU, 1e-5f};
    c->vision = (clip_tower_config){768, 12, 12, 3072, CLIP_ACT_QUICK_GELU, 1e-5f};
    c->vocab_size = 49408;
    c->context = 77;
    c->image_size = 224;
    c->patch_size = 32;
    c->proj_dim = 512;
}

static t2s_status check_range(const char *what, const char *field, int v, int lo, int hi)
{
    if (v < lo || v > hi) return t2s_fail(T2S_E_INPUT, "%s: %s = %d is outside [%d, %d]", what, field, v, lo, hi);
    return T2S_OK;
}

t2s_status clip_config_check(const clip_config *c, const char *what)
{
    const clip_tower_config *t[2] = {&c->text, &c->vision};
    const char *name[2] = {"text_config", "vision_config"};
    char f[64];
    for (int i = 0; i < 2; i++) {
        snprintf(f, sizeof f, "%s.hidden_size", name[i]);
        T2S_TRY(check_range(what, f, t[i]->width, 1, 16384));
        snprintf(f, sizeof f, "%s.num_hidden_layers", name[i]);
        T2S_TRY(check_range(what, f, t[i]->layers, 1, 256));
        snprintf(f, sizeof f, "%s.num_attention_heads", name[i]);
        T2S_TRY(check_range(what, f, t[i]->heads, 1, t[i]->width));
        snprintf(f, sizeof f, "%s.intermediate_size", name[i]);
        T2S_TRY(check_range(what, f, t[i]->mlp, 1, 65536));
        if (t[i]->width % t[i]->heads)
            return t2s_fail(T2S_E_INPUT, "%s: %s.hidden_size %d is not a multiple of num_attention_heads %d", what,
                            name[i], t[i]->width, t[i]->heads);
        if (!(t[i]->ln_eps > 0 && t[i]->ln_eps < 1))
            return t2s_fail(T2S_E_INPUT, "%s: %s.layer_norm_eps %g is not in (0, 1)", what, name[i], (double)t[i]->ln_eps);
    }
    T2S_TRY(check_range(what, "text_config.vocab_size", c->vocab_size, 2, 1 << 22));
    T2S_TRY(check_range(what, "text_config.max_position_embeddings", c->context, 2, 4096));
    T2S_TRY(check_range(what, "vision_config.patch_size", c->patch_size, 1, 1024));
    T2S_TRY(check_range(what, "vision_config.image_size", c->image_size, c->patch_size, 8192));
    T2S_TRY(check_range(what, "projection_dim", c->proj_dim, 1, 16384));
    if (c->image_size % c->patch_size)
        return t2s_fail(T2S_E_INPUT, "%s: vision_config.image_size %d is not a multiple of patch_size %d", what,
                        c->image_size, c->patch_size);
    return T2S_OK;
}

/* Read an integer field of obj (then of override when present) into *v. */
static t2s_status json_int(const char *path, const char *section, const cJSON *obj, const cJSON *override,
                           const char *key, int *v)
{
    const cJSON *src[2] = {obj, override};
    for (int i = 0; i < 2; i++) {
        const cJSON *e = cJSON_IsObject(src[i]) ? cJSON_GetObjectItemCaseSensitive(src[i], key) : NULL;
        if (!e || cJSON_IsNull(e)) continue;
        if (!cJSON_IsNumber(e) || e->valuedouble != floor(e->valuedouble) || fabs(e->valuedouble) > 1e9)
            return t2s_fail(T2S_E_INPUT, "%s: %s%s%s must be an integer", path, section, *section ? "." : "", key);
        *v = (int)e->valuedouble;
    }
    return T2S_OK;
}

static t2s_status json_tower(const char *path, const char *section, const cJSON *obj, const cJSON *override,
                             clip_tower_config *t)
{
    T2S_TRY(json_int(path, section, obj, override, "hidden_size", &t->width));
    T2S_TRY(json_int(path, section, obj, override, "num_hidden_layers", &t->layers));
    T2S_TRY(json_int(path, section, obj, override, "num_attention_heads", &t->heads));
    T2S_TRY(json_int(path, section, obj, override, "intermediate_size", &t->mlp));
    const cJSON *src[2] = {obj, override};
    for (int i = 0; i < 2; i++) {
        if (!cJSON_IsObject(src[i])) continue;
        const cJSON *a = cJSON_GetObjectItemCaseSensitive(src[i], "hidden_act");
        if (cJSON_IsString(a)) {
            if (!strcmp(a->valuestring, "quick_gelu")) t->act = CLIP_ACT_QUICK_GELU;
            else if (!strcmp(a->valuestring, "gelu")) t->act = CLIP_ACT_GELU;
            else return t2s_fail(T2S_E_INPUT, "%s: %s.hidden_act \"%s\" is not supported (quick_gelu, gelu)", path, section, a->valuestring);
        } else if (a && !cJSON_IsNull(a)) {
            return t2s_fail(T2S_E_INPUT, "%s: %s.hidden_act must be a string", path, section);
        }
        const cJSON *e = cJSON_GetObjectItemCaseSensitive(src[i], "layer_norm_eps");
        if (cJSON_IsNumber(e)) t->ln_eps = (float)e->valuedouble;
        else if (e && !cJSON_IsNull(e)) return t2s_fail(T2S_E_INPUT, "%s: %s.layer_norm_eps must be a number", path, section);
    }
    return T2S_OK;
}

t2s_status clip_config_load(const char *path, clip_config *cfg)
{
    clip_config_vit_b32(cfg);
    char *text;
    size_t size;
    T2S_TRY(t2s_read_file(path, &text, &size));
    cJSON *root = cJSON_ParseWithLength(text, size);
    free(text);
    if (!cJSON_IsObject(root)) {
        cJSON_Delete(root);
        return t2s_fail(T2S_E_INPUT, "%s: not a JSON object", path);
    }
    t2s_status st = T2S_OK;
    const cJSON *mt = cJSON_GetObjectItemCaseSensitive(root, "model_type");
    if (cJSON_IsString(mt) && strcmp(mt->valuestring, "clip"))
        st = t2s_fail(T2S_E_INPUT, "%s: model_type \"%s\" is not a CLIP model (\"clip\")", path, mt->valuestring);
    const cJSON *tc = cJSON_GetObjectItemCaseSensitive(root, "text_config");
    const cJSON *tcd = cJSON_GetObjectItemCaseSensitive(root, "text_config_dict");
    const cJSON *vc = cJSON_GetObjectItemCaseSensitive(root, "vision_config");
    const cJSON *vcd = cJSON_GetObjectItemCaseSensitive(root, "vision_config_dict");
    if (st == T2S_OK && !cJSON_IsObject(tc) && !cJSON_IsObject(tcd) && !cJSON_IsObject(vc) && !cJSON_IsObject(vcd))
        st = t2s_fail(T2S_E_INPUT, "%s: no text_config / vision_config: not a Hugging Face CLIP config.json", path);
    if (st == T2S_OK) st = json_tower(path, "text_config", tc, tcd, &cfg->text);
    if (st == T2S_OK) st = json_tower(path, "vision_config", vc, vcd, &cfg->vision);
    if (st == T2S_OK) st = json_int(path, "text_config", tc, tcd, "vocab_size", &cfg->vocab_size);
    if (st == T2S_OK) st = json_int(path, "text_config", tc, tcd, "max_position_embeddings", &cfg->context);
    if (st == T2S_OK) st = json_int(path, "vision_config", vc, vcd, "image_size", &cfg->image_size);
    if (st == T2S_OK) st = json_int(path, "vision_config", vc, vcd, "patch_size", &cfg->patch_size);
    if (st == T2S_OK) st = json_int(path, "", root, NULL, "projection_dim", &cfg->proj_dim);
    int channels = 3;
    if (st == T2S_OK) st = json_int(path, "vision_config", vc, vcd, "num_channels", &channels);
    if (st == T2S_OK && channels != 3)
        st = t2s_fail(T2S_E_INPUT, "%s: vision_config.num_channels = %d, only RGB (3) is supported", path, channels);
    cJSON_Delete(root);
    T2S_TRY(st);
    return clip_config_check(cfg, path);
}

static void tower_json(cJSON *o, const clip_tower_config *t)
{
    cJSON_AddNumberToObject(o, "hidden_size", t->width);
    cJSON_AddNumberToObject(o, "intermediate_size", t->mlp);
    cJSON_AddNumberToObject(o, "num_attention_heads", t->heads);
    cJSON_AddNumberToObject(o, "num_hidden_layers", t->layers);
    cJSON_AddStringToObject(o, "hidden_act", t->act == CLIP_ACT_GELU ? "gelu" : "quick_gelu");
    cJSON_AddNumberToObject(o, "layer_norm_eps", (double)t->ln_eps);
}

char *clip_config_to_json(const clip_config *c)
{
    const unsigned long mark = t2s_json_mark();
    cJSON *root = cJSON_CreateObject();
    cJSON *arch = cJSON_AddArrayToObject(root, "architectures");
    t2s_json_append(arch, cJSON_CreateString("CLIPModel"));
    cJSON_AddStringToObject(root, "model_type", "clip");
    cJSON_AddNumberToObject(root, "projection_dim", c->proj_dim);
    cJSON_AddNumberToObject(root, "logit_scale_init_value", 2.6592);
    cJSON *t = cJSON_AddObjectToObject(root, "text_config");
    tower_json(t, &c->text);
    cJSON_AddNumberToObject(t, "max_position_embeddings", c->context);
    cJSON_AddNumberToObject(t, "vocab_size", c->vocab_size);
    cJSON_AddNumberToObject(t, "projection_dim", c->proj_dim);
    cJSON *v = cJSON_AddObjectToObject(root, "vision_config");
    tower_json(v, &c->vision);
    cJSON_AddNumberToObject(v, "image_size", c->image_size);
    cJSON_AddNumberToObject(v, "patch_size", c->patch_size);
    cJSON_AddNumberToObject(v, "num_channels", 3);
    cJSON_AddNumberToObject(v, "projection_dim", c->proj_dim);
    char *s = t2s_json_check(mark, "cJSON (config.json)") == T2S_OK ? cJSON_Print(root) : NULL;
    cJSON_Delete(root);
    return s;
}

/* ------------------------------------------------------------------------------------------ */
/* Canonical model                                                                             */

static size_t layer_floats(int w, int mlp) { return (size_t)w * (3 * w + 3 + w + 1 + 4) + (size_t)mlp * (2 * w + 1) + (size_t)w; }

t2s_status clip_model_alloc(const clip_config *c, clip_model **out)
{
    *out = NULL;
    T2S_TRY(clip_config_check(c, "config"));
    int tw = c->text.width, vw = c->vision.width, p = c->patch_size, np = clip_config_patches(c);
    size_t n = (size_t)c->vocab_size * tw + (size_t)c->context * tw + 2 * (size_t)tw + (size_t)c->proj_dim * tw +
               (size_t)c->text.layers * layer_floats(tw, c->text.mlp) + (size_t)vw + (size_t)vw * 3 * p * p +
               (size_t)(1 + np) * vw + 4 * (size_t)vw + (size_t)c->vision.layers * layer_floats(vw, c->vision.mlp) +
               (size_t)c->proj_dim * vw + 1;
    clip_model *m = calloc(1, sizeof *m);
    if (m) {
        m->text_layers = calloc((size_t)c->text.layers, sizeof *m->text_layers);
        m->vision_layers = calloc((size_t)c->vision.layers, sizeof *m->vision_layers);
        m->data = calloc(n, sizeof(float));
    }
    if (!m || !m->text_layers || !m->vision_layers || !m->data) {
        clip_model_free(m);
        return t2s_fail(T2S_E_RUNTIME, "CLIP model: out of memory (%.1f MiB)", n * 4.0 / (1 << 20));
    }
    m->cfg = *c;
    m->n_floats = n;
    m->file_naming = -1;
    float *q = m->data;
#define TAKE(ptr, count) do { (ptr) = q; q += (count); } while (0)
    TAKE(m->token_embedding, (size_t)c->vocab_size * tw);
    TAKE(m->text_pos_embedding, (size_t)c->context * tw);
    const clip_tower_config *tc[2] = {&c->text, &c->vision};
    clip_layer *layers[2] = {m->text_layers, m->vision_layers};
    for (int t = 0; t < 2; t++) {
        if (t == 1) {
            TAKE(m->final_ln_w, tw);
            TAKE(m->final_ln_b, tw);
            TAKE(m->text_projection, (size_t)c->proj_dim * tw);
            TAKE(m->class_embedding, vw);
            TAKE(m->patch_embedding, (size_t)vw * 3 * p * p);
            TAKE(m->vision_pos_embedding, (size_t)(1 + np) * vw);
            TAKE(m->pre_ln_w, vw);
            TAKE(m->pre_ln_b, vw);
        }
        size_t w = (size_t)tc[t]->width, f = (size_t)tc[t]->mlp;
        for (int l = 0; l < tc[t]->layers; l++) {
            clip_layer *L = &layers[t][l];
            TAKE(L->ln1_w, w);
            TAKE(L->ln1_b, w);
            TAKE(L->qkv_w, 3 * w * w);
            TAKE(L->qkv_b, 3 * w);
            TAKE(L->out_w, w * w);
            TAKE(L->out_b, w);
            TAKE(L->ln2_w, w);
            TAKE(L->ln2_b, w);
            TAKE(L->fc1_w, f * w);
            TAKE(L->fc1_b, f);
            TAKE(L->fc2_w, w * f);
            TAKE(L->fc2_b, w);
        }
    }
    TAKE(m->post_ln_w, vw);
    TAKE(m->post_ln_b, vw);
    TAKE(m->visual_projection, (size_t)c->proj_dim * vw);
    TAKE(m->logit_scale, 1);
#undef TAKE
    if ((size_t)(q - m->data) != n) { /* layer_floats and the list above must agree */
        clip_model_free(m);
        return t2s_fail(T2S_E_RUNTIME, "CLIP model: internal layout error");
    }
    *out = m;
    return T2S_OK;
}

void clip_model_free(clip_model *m)
{
    if (!m) return;
    free(m->data);
    free(m->text_layers);
    free(m->vision_layers);
    free(m);
}

/* ------------------------------------------------------------------------------------------ */
/* Tensor names                                                                                */

typedef struct list_ctx {
    clip_tensor_ref *out;
    int n, max;
} list_ctx;

static void add_ref(list_ctx *c, float *dst, int transpose, int ndim, int64_t d0, int64_t d1, int64_t d2, int64_t d3,
                    const char *fmt, ...) __attribute__((format(printf, 9, 10)));
static void add_ref(list_ctx *c, float *dst, int transpose, int ndim, int64_t d0, int64_t d1, int64_t d2, int64_t d3,
                    const char *fmt, ...)
{
    if (c->n < c->max) {
        clip_tensor_ref *r = &c->out[c->n];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->name, sizeof r->name, fmt, ap);
        va_end(ap);
        r->ndim = ndim;
        r->shape[0] = d0;
        r->shape[1] = d1;
        r->shape[2] = d2;
        r->shape[3] = d3;
        r->dst = dst;
        r->transpose = transpose;
    }
    c->n++;
}
#define REF1(dst, a, ...) add_ref(&c, dst, 0, 1, a, 0, 0, 0, __VA_ARGS__)
#define REF2(dst, a, b, ...) add_ref(&c, dst, 0, 2, a, b, 0, 0, __VA_ARGS__)

static void hf_layers(list_ctx *cp, const char *prefix, const clip_tower_config *t, const clip_layer *layers)
{
    list_ctx c = *cp;
    int64_t w = t->width, f = t->mlp;
    for (int l = 0; l < t->layers; l++) {
        const clip_layer *L = &layers[l];
        const char *proj[3] = {"q", "k", "v"};
        for (int k = 0; k < 3; k++) {
            REF2(L->qkv_w + k * w * w, w, w, "%s.encoder.layers.%d.self_attn.%s_proj.weight", prefix, l, proj[k]);
            REF1(L->qkv_b + k * w, w, "%s.encoder.layers.%d.self_attn.%s_proj.bias", prefix, l, proj[k]);
        }
        REF2(L->out_w, w, w, "%s.encoder.layers.%d.self_attn.out_proj.weight", prefix, l);
        REF1(L->out_b, w, "%s.encoder.layers.%d.self_attn.out_proj.bias", prefix, l);
        REF1(L->ln1_w, w, "%s.encoder.layers.%d.layer_norm1.weight", prefix, l);
        REF1(L->ln1_b, w, "%s.encoder.layers.%d.layer_norm1.bias", prefix, l);
        REF2(L->fc1_w, f, w, "%s.encoder.layers.%d.mlp.fc1.weight", prefix, l);
        REF1(L->fc1_b, f, "%s.encoder.layers.%d.mlp.fc1.bias", prefix, l);
        REF2(L->fc2_w, w, f, "%s.encoder.layers.%d.mlp.fc2.weight", prefix, l);
        REF1(L->fc2_b, w, "%s.encoder.layers.%d.mlp.fc2.bias", prefix, l);
        REF1(L->ln2_w, w, "%s.encoder.layers.%d.layer_norm2.weight", prefix, l);
        REF1(L->ln2_b, w, "%s.encoder.layers.%d.layer_norm2.bias", prefix, l);
    }
    *cp = c;
}

static void openai_layers(list_ctx *cp, const char *prefix, const clip_tower_config *t, const clip_layer *layers)
{
    list_ctx c = *cp;
    int64_t w = t->width, f = t->mlp;
    for (int l = 0; l < t->layers; l++) {
        const clip_layer *L = &layers[l];
        REF2(L->qkv_w, 3 * w, w, "%stransformer.resblocks.%d.attn.in_proj_weight", prefix, l);
        REF1(L->qkv_b, 3 * w, "%stransformer.resblocks.%d.attn.in_proj_bias", prefix, l);
        REF2(L->out_w, w, w, "%stransformer.resblocks.%d.attn.out_proj.weight", prefix, l);
        REF1(L->out_b, w, "%stransformer.resblocks.%d.attn.out_proj.bias", prefix, l);
        REF1(L->ln1_w, w, "%stransformer.resblocks.%d.ln_1.weight", prefix, l);
        REF1(L->ln1_b, w, "%stransformer.resblocks.%d.ln_1.bias", prefix, l);
        REF2(L->fc1_w, f, w, "%stransformer.resblocks.%d.mlp.c_fc.weight", prefix, l);
        REF1(L->fc1_b, f, "%stransformer.resblocks.%d.mlp.c_fc.bias", prefix, l);
        REF2(L->fc2_w, w, f, "%stransformer.resblocks.%d.mlp.c_proj.weight", prefix, l);
        REF1(L->fc2_b, w, "%stransformer.resblocks.%d.mlp.c_proj.bias", prefix, l);
        REF1(L->ln2_w, w, "%stransformer.resblocks.%d.ln_2.weight", prefix, l);
        REF1(L->ln2_b, w, "%stransformer.resblocks.%d.ln_2.bias", prefix, l);
    }
    *cp = c;
}

int clip_tensor_list(const clip_model *m, clip_naming naming, clip_tensor_ref *out, int max)
{
    list_ctx c = {out, 0, max};
    const clip_config *g = &m->cfg;
    int64_t tw = g->text.width, vw = g->vision.width, p = g->patch_size, np = clip_config_patches(g), pd = g->proj_dim;
    if (naming == CLIP_NAMING_HF) {
        REF2(m->token_embedding, g->vocab_size, tw, "text_model.embeddings.token_embedding.weight");
        REF2(m->text_pos_embedding, g->context, tw, "text_model.embeddings.position_embedding.weight");
        hf_layers(&c, "text_model", &g->text, m->text_layers);
        REF1(m->final_ln_w, tw, "text_model.final_layer_norm.weight");
        REF1(m->final_ln_b, tw, "text_model.final_layer_norm.bias");
        REF2(m->text_projection, pd, tw, "text_projection.weight");
        REF1(m->class_embedding, vw, "vision_model.embeddings.class_embedding");
        add_ref(&c, m->patch_embedding, 0, 4, vw, 3, p, p, "vision_model.embeddings.patch_embedding.weight");
        REF2(m->vision_pos_embedding, 1 + np, vw, "vision_model.embeddings.position_embedding.weight");
        REF1(m->pre_ln_w, vw, "vision_model.pre_layrnorm.weight");
        REF1(m->pre_ln_b, vw, "vision_model.pre_layrnorm.bias");
        hf_layers(&c, "vision_model", &g->vision, m->vision_layers);
        REF1(m->post_ln_w, vw, "vision_model.post_layernorm.weight");
        REF1(m->post_ln_b, vw, "vision_model.post_layernorm.bias");
        REF2(m->visual_projection, pd, vw, "visual_projection.weight");
    } else {
        REF2(m->token_embedding, g->vocab_size, tw, "token_embedding.weight");
        REF2(m->text_pos_embedding, g->context, tw, "positional_embedding");
        openai_layers(&c, "", &g->text, m->text_layers);
        REF1(m->final_ln_w, tw, "ln_final.weight");
        REF1(m->final_ln_b, tw, "ln_final.bias");
        add_ref(&c, m->text_projection, 1, 2, tw, pd, 0, 0, "text_projection");
        REF1(m->class_embedding, vw, "visual.class_embedding");
        add_ref(&c, m->patch_embedding, 0, 4, vw, 3, p, p, "visual.conv1.weight");
        REF2(m->vision_pos_embedding, 1 + np, vw, "visual.positional_embedding");
        REF1(m->pre_ln_w, vw, "visual.ln_pre.weight");
        REF1(m->pre_ln_b, vw, "visual.ln_pre.bias");
        openai_layers(&c, "visual.", &g->vision, m->vision_layers);
        REF1(m->post_ln_w, vw, "visual.ln_post.weight");
        REF1(m->post_ln_b, vw, "visual.ln_post.bias");
        add_ref(&c, m->visual_projection, 1, 2, vw, pd, 0, 0, "visual.proj");
    }
    add_ref(&c, m->logit_scale, 0, 0, 0, 0, 0, 0, "logit_scale");
    return c.n;
}

/* Buffers a checkpoint may carry that are not weights. */
static int ignored_tensor(const char *name)
{
    size_t n = strlen(name);
    return (n >= 12 && !strcmp(name + n - 12, "position_ids")) || !strcmp(name, "input_resolution") ||
           !strcmp(name, "context_length") || !strcmp(name, "vocab_size");
}

/* ------------------------------------------------------------------------------------------ */
/* safetensors reading                                                                         */

static size_t dtype_size(const char *d)
{
    static const struct { const char *name; size_t size; } t[] = {
        {"F64", 8}, {"F32", 4}, {"F16", 2}, {"BF16", 2}, {"I64", 8}, {"I32", 4}, {"I16", 2},
        {"I8", 1}, {"U8", 1}, {"U16", 2}, {"U32", 4}, {"U64", 8}, {"BOOL", 1}, {"F8_E4M3", 1}, {"F8_E5M2", 1}};
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        if (!strcmp(d, t[i].name)) return t[i].size;
    return 0;
}

static void shape_str(char *buf, size_t size, const int64_t *shape, int ndim)
{
    size_t o = 0;
    o += (size_t)snprintf(buf + o, size - o, "[");
    for (int i = 0; i < ndim && o < size; i++) o += (size_t)snprintf(buf + o, size - o, "%s%lld", i ? ", " : "", (long long)shape[i]);
    if (o < size) snprintf(buf + o, size - o, "]");
}

static void convert(float *dst, const unsigned char *src, size_t n, const char *dtype)
{
    if (!strcmp(dtype, "F32")) memcpy(dst, src, n * 4); /* safetensors is little-endian, as is every target */
    else {
        int bf = !strcmp(dtype, "BF16");
        for (size_t i = 0; i < n; i++) {
            uint16_t h = (uint16_t)(src[2 * i] | (src[2 * i + 1] << 8));
            dst[i] = bf ? t2s_bf16_to_f32(h) : t2s_f16_to_f32(h);
        }
    }
}

/* Copy a file tensor into its canonical place (transposing [a][b] -> [b][a] when asked). */
static int place(const clip_tensor_ref *r, const unsigned char *src, const char *dtype)
{
    size_t n = 1;
    for (int i = 0; i < r->ndim; i++) n *= (size_t)r->shape[i];
    if (!r->transpose) { convert(r->dst, src, n, dtype); return 1; }
    size_t a = (size_t)r->shape[0], b = (size_t)r->shape[1];
    float *tmp = malloc(n * sizeof *tmp);
    if (!tmp) return 0;
    convert(tmp, src, n, dtype);
    for (size_t i = 0; i < a; i++)
        for (size_t j = 0; j < b; j++) r->dst[j * a + i] = tmp[i * b + j];
    free(tmp);
    return 1;
}

typedef struct st_file {
    const char *path;
    int fd;
    unsigned char *map;
    size_t size;
    cJSON *header;
    const unsigned char *data; /* byte buffer after the header */
    size_t data_size;
} st_file;

static void st_close(st_file *f)
{
    cJSON_Delete(f->header);
    if (f->map && f->map != MAP_FAILED) munmap(f->map, f->size);
    if (f->fd >= 0) close(f->fd);
}

static t2s_status st_open(const char *path, st_file *f)
{
    memset(f, 0, sizeof *f);
    f->path = path;
    f->fd = open(path, O_RDONLY);
    if (f->fd < 0) return t2s_fail(T2S_E_INPUT, "%s: cannot open: %s", path, strerror(errno));
    struct stat s;
    if (fstat(f->fd, &s) != 0 || !S_ISREG(s.st_mode)) return t2s_fail(T2S_E_INPUT, "%s: not a regular file", path);
    f->size = (size_t)s.st_size;
    if (f->size < 8) return t2s_fail(T2S_E_INPUT, "%s: truncated: %zu bytes, a safetensors file starts with an 8-byte header size", path, f->size);
    f->map = mmap(NULL, f->size, PROT_READ, MAP_PRIVATE, f->fd, 0);
    if (f->map == MAP_FAILED) return t2s_fail(T2S_E_INPUT, "%s: cannot map: %s", path, strerror(errno));
    posix_madvise(f->map, f->size, POSIX_MADV_SEQUENTIAL | POSIX_MADV_WILLNEED); /* read ahead: every byte is used once */
    uint64_t hn = 0;
    for (int i = 7; i >= 0; i--) hn = (hn << 8) | f->map[i];
    if (hn > f->size - 8)
        return t2s_fail(T2S_E_INPUT, "%s: truncated or not safetensors: header of %llu bytes but the file has %zu", path,
                        (unsigned long long)hn, f->size);
    if (hn < 2 || hn > (100u << 20)) return t2s_fail(T2S_E_INPUT, "%s: bad header: size %llu", path, (unsigned long long)hn);
    if (f->map[8] != '{') return t2s_fail(T2S_E_INPUT, "%s: bad header: not a JSON object", path);
    const char *end = NULL;
    f->header = cJSON_ParseWithLengthOpts((const char *)f->map + 8, (size_t)hn, &end, 0);
    if (!cJSON_IsObject(f->header)) {
        size_t at = end ? (size_t)(end - (const char *)f->map - 8) : 0;
        return t2s_fail(T2S_E_INPUT, "%s: bad header: invalid JSON near byte %zu of %llu", path, at, (unsigned long long)hn);
    }
    f->data = f->map + 8 + hn;
    f->data_size = f->size - 8 - (size_t)hn;
    return T2S_OK;
}

/* Validate one header entry: dtype, shape, offsets within the file. */
static t2s_status st_entry(const st_file *f, const cJSON *e, const char **dtype, int64_t shape[8], int *ndim,
                           size_t *begin, size_t *nbytes)
{
    const char *name = e->string;
    const cJSON *dt = cJSON_GetObjectItemCaseSensitive(e, "dtype");
    const cJSON *sh = cJSON_GetObjectItemCaseSensitive(e, "shape");
    const cJSON *off = cJSON_GetObjectItemCaseSensitive(e, "data_offsets");
    if (!cJSON_IsObject(e) || !cJSON_IsString(dt) || !cJSON_IsArray(sh) || !cJSON_IsArray(off) || cJSON_GetArraySize(off) != 2)
        return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' needs dtype, shape and data_offsets [begin, end]", f->path, name);
    size_t es = dtype_size(dt->valuestring);
    if (!es) return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' has unknown dtype \"%s\"", f->path, name, dt->valuestring);
    *dtype = dt->valuestring;
    *ndim = cJSON_GetArraySize(sh);
    if (*ndim > 8) return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' has %d dimensions", f->path, name, *ndim);
    double numel = 1;
    int i = 0;
    for (const cJSON *d = sh->child; d; d = d->next, i++) {
        if (!cJSON_IsNumber(d) || d->valuedouble < 0 || d->valuedouble != floor(d->valuedouble) || d->valuedouble > 1e12)
            return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' has a bad shape", f->path, name);
        shape[i] = (int64_t)d->valuedouble;
        numel *= d->valuedouble;
    }
    double b = cJSON_GetArrayItem(off, 0)->valuedouble, en = cJSON_GetArrayItem(off, 1)->valuedouble;
    if (!cJSON_IsNumber(cJSON_GetArrayItem(off, 0)) || !cJSON_IsNumber(cJSON_GetArrayItem(off, 1)) || b < 0 || en < b ||
        b != floor(b) || en != floor(en) || en > 1e15)
        return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' has bad data_offsets", f->path, name);
    if (en - b != numel * (double)es)
        return t2s_fail(T2S_E_INPUT, "%s: bad header: tensor '%s' has %.0f bytes of data but %s of its shape needs %.0f",
                        f->path, name, en - b, *dtype, numel * (double)es);
    if (en > (double)f->data_size)
        return t2s_fail(T2S_E_INPUT, "%s: truncated: tensor '%s' ends at data byte %.0f but the file has only %zu data bytes",
                        f->path, name, en, f->data_size);
    *begin = (size_t)b;
    *nbytes = (size_t)(en - b);
    return T2S_OK;
}

static int starts_with(const char *s, const char *p) { return !strncmp(s, p, strlen(p)); }

static t2s_status load_safetensors(clip_model *m, const char *path)
{
    st_file f;
    t2s_status st = st_open(path, &f);
    if (st != T2S_OK) { st_close(&f); return st; }
    /* which naming? */
    int hf = 0, oa = 0;
    for (const cJSON *e = f.header->child; e; e = e->next) {
        if (starts_with(e->string, "vision_model.") || starts_with(e->string, "text_model.")) hf++;
        if (starts_with(e->string, "visual.") || starts_with(e->string, "transformer.resblocks.")) oa++;
    }
    if (!hf && !oa) {
        st_close(&f);
        return t2s_fail(T2S_E_INPUT, "%s: no CLIP tensors (neither Hugging Face vision_model.* / text_model.* nor OpenAI visual.* names)", path);
    }
    clip_naming naming = hf >= oa ? CLIP_NAMING_HF : CLIP_NAMING_OPENAI;
    int n = clip_tensor_list(m, naming, NULL, 0);
    clip_tensor_ref *refs = malloc((size_t)n * sizeof *refs);
    unsigned char *seen = calloc((size_t)n, 1);
    if (!refs || !seen) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    else clip_tensor_list(m, naming, refs, n);
    const char *first_dtype = NULL;
    int mixed = 0;
    for (const cJSON *e = f.header->child; e && st == T2S_OK; e = e->next) {
        if (!strcmp(e->string, "__metadata__")) continue;
        const char *dtype = "";
        int64_t shape[8] = {0};
        int ndim = 0;
        size_t begin = 0, nbytes = 0;
        st = st_entry(&f, e, &dtype, shape, &ndim, &begin, &nbytes);
        if (st != T2S_OK) break;
        if (ignored_tensor(e->string)) continue;
        int k = -1;
        for (int i = 0; i < n; i++)
            if (!strcmp(refs[i].name, e->string)) { k = i; break; }
        if (k < 0) {
            st = t2s_fail(T2S_E_INPUT, "%s: unknown tensor '%s' (not part of a %s CLIPModel checkpoint)", path, e->string,
                          naming == CLIP_NAMING_HF ? "Hugging Face" : "OpenAI");
            break;
        }
        if (seen[k]) { st = t2s_fail(T2S_E_INPUT, "%s: tensor '%s' appears twice", path, e->string); break; }
        seen[k] = 1;
        const clip_tensor_ref *r = &refs[k];
        int same = ndim == r->ndim;
        for (int i = 0; same && i < ndim; i++) same = shape[i] == r->shape[i];
        if (!same && r->ndim == 0 && ndim == 1 && shape[0] == 1) same = 1; /* a scalar stored as [1] */
        if (!same) {
            char got[128], want[128];
            shape_str(got, sizeof got, shape, ndim);
            shape_str(want, sizeof want, r->shape, r->ndim);
            st = t2s_fail(T2S_E_INPUT, "%s: tensor '%s' has shape %s but config.json implies %s", path, e->string, got, want);
            break;
        }
        if (strcmp(dtype, "F32") && strcmp(dtype, "F16") && strcmp(dtype, "BF16")) {
            st = t2s_fail(T2S_E_INPUT, "%s: tensor '%s' has dtype %s (supported: F32, F16, BF16)", path, e->string, dtype);
            break;
        }
        if (!first_dtype) first_dtype = dtype;
        else if (strcmp(first_dtype, dtype)) mixed = 1;
        if (!place(r, f.data + begin, dtype)) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        (void)nbytes;
    }
    if (st == T2S_OK) {
        int missing = 0, first = -1;
        for (int i = 0; i < n; i++)
            if (!seen[i]) { if (first < 0) first = i; missing++; }
        if (missing)
            st = t2s_fail(T2S_E_INPUT, "%s: missing tensor '%s'%s", path, refs[first].name,
                          missing > 1 ? " (and others)" : "");
    }
    if (st == T2S_OK) {
        snprintf(m->file_dtype, sizeof m->file_dtype, "%s", mixed ? "mixed" : first_dtype ? first_dtype : "");
        m->file_naming = (int)naming;
        for (size_t i = 0; i < m->n_floats; i++)
            if (!isfinite(m->data[i])) {
                st = t2s_fail(T2S_E_INPUT, "%s: weights contain NaN or infinity", path);
                break;
            }
    }
    free(refs);
    free(seen);
    st_close(&f);
    return st;
}

static int is_dir(const char *p)
{
    struct stat s;
    return stat(p, &s) == 0 && S_ISDIR(s.st_mode);
}

t2s_status clip_model_load(const char *path, clip_model **out)
{
    *out = NULL;
    char dir[4096], cfg_path[4096], st_path[4096];
    if (is_dir(path)) {
        snprintf(dir, sizeof dir, "%s", path);
        t2s_path_join(st_path, sizeof st_path, dir, "model.safetensors");
    } else {
        t2s_path_dirname(dir, sizeof dir, path);
        snprintf(st_path, sizeof st_path, "%s", path);
    }
    t2s_path_join(cfg_path, sizeof cfg_path, dir, "config.json");
    struct stat s;
    if (stat(st_path, &s) != 0) {
        char bin[4096];
        t2s_path_join(bin, sizeof bin, dir, "pytorch_model.bin");
        if (stat(bin, &s) == 0)
            return t2s_fail(T2S_E_INPUT, "%s: no model.safetensors (only pytorch_model.bin, which is not read: download model.safetensors, see tools/get-clip.sh)", dir);
        return t2s_fail(T2S_E_INPUT, "%s: no such file (a CLIP folder holds config.json and model.safetensors; see tools/get-clip.sh)", st_path);
    }
    clip_config cfg;
    T2S_TRY(clip_config_load(cfg_path, &cfg));
    clip_model *m;
    T2S_TRY(clip_model_alloc(&cfg, &m));
    t2s_status st = load_safetensors(m, st_path);
    if (st != T2S_OK) { clip_model_free(m); return st; }
    *out = m;
    return T2S_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Writing                                                                                     */

static t2s_status write_safetensors(const clip_model *m, const char *path, clip_naming naming, clip_dtype dtype)
{
    int n = clip_tensor_list(m, naming, NULL, 0);
    clip_tensor_ref *refs = malloc((size_t)n * sizeof *refs);
    if (!refs) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    clip_tensor_list(m, naming, refs, n);
    const char *dname = dtype == CLIP_DTYPE_F32 ? "F32" : dtype == CLIP_DTYPE_F16 ? "F16" : "BF16";
    size_t es = dtype == CLIP_DTYPE_F32 ? 4 : 2;
    const unsigned long mark = t2s_json_mark();
    cJSON *h = cJSON_CreateObject();
    cJSON *meta = cJSON_AddObjectToObject(h, "__metadata__");
    cJSON_AddStringToObject(meta, "format", "pt");
    size_t off = 0;
    int n_pos = naming == CLIP_NAMING_HF ? 2 : 0;
    int64_t pos_len[2] = {m->cfg.context, 1 + clip_config_patches(&m->cfg)};
    const char *pos_name[2] = {"text_model.embeddings.position_ids", "vision_model.embeddings.position_ids"};
    for (int i = 0; i < n + n_pos; i++) {
        cJSON *e = cJSON_CreateObject();
        size_t bytes;
        cJSON *shape = cJSON_CreateArray();
        if (i < n) {
            size_t numel = 1;
            for (int d = 0; d < refs[i].ndim; d++) {
                numel *= (size_t)refs[i].shape[d];
                t2s_json_append(shape, cJSON_CreateNumber((double)refs[i].shape[d]));
            }
            bytes = numel * es;
            cJSON_AddStringToObject(e, "dtype", dname);
        } else {
            t2s_json_append(shape, cJSON_CreateNumber(1));
            t2s_json_append(shape, cJSON_CreateNumber((double)pos_len[i - n]));
            bytes = (size_t)pos_len[i - n] * 8;
            cJSON_AddStringToObject(e, "dtype", "I64");
        }
        t2s_json_set(e, "shape", shape);
        cJSON *o = cJSON_AddArrayToObject(e, "data_offsets");
        t2s_json_append(o, cJSON_CreateNumber((double)off));
        t2s_json_append(o, cJSON_CreateNumber((double)(off + bytes)));
        off += bytes;
        t2s_json_set(h, i < n ? refs[i].name : pos_name[i - n], e);
    }
    char *hs = t2s_json_check(mark, "cJSON (safetensors header)") == T2S_OK ? cJSON_PrintUnformatted(h) : NULL;
    cJSON_Delete(h);
    if (!hs) { free(refs); return T2S_NOMEM("cJSON_PrintUnformatted(safetensors header)"); }
    size_t hn = strlen(hs), padded = (hn + 7) & ~(size_t)7; /* data starts 8-aligned, padded with spaces */

    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        free(hs);
        free(refs);
        return t2s_fail(T2S_E_RUNTIME, "%s: cannot write: %s", path, strerror(errno));
    }
    unsigned char len8[8];
    for (int i = 0; i < 8; i++) len8[i] = (unsigned char)((uint64_t)padded >> (8 * i));
    int ok = fwrite(len8, 1, 8, f) == 8 && fwrite(hs, 1, hn, f) == hn;
    for (size_t i = hn; i < padded && ok; i++) ok = fputc(' ', f) != EOF;
    free(hs);
    size_t cap = 1 << 16;
    unsigned char *buf = malloc(cap * 4);
    ok = ok && buf;
    for (int i = 0; i < n && ok; i++) {
        const clip_tensor_ref *r = &refs[i];
        size_t numel = 1;
        for (int d = 0; d < r->ndim; d++) numel *= (size_t)r->shape[d];
        size_t a = r->ndim == 2 ? (size_t)r->shape[0] : 1, b = r->ndim == 2 ? (size_t)r->shape[1] : numel;
        for (size_t k0 = 0; k0 < numel && ok; k0 += cap) {
            size_t cnt = numel - k0 < cap ? numel - k0 : cap;
            for (size_t k = 0; k < cnt; k++) {
                size_t idx = k0 + k;
                /* file element (i, j) of [a][b]; canonical [b][a] when transposed */
                float v = r->transpose ? r->dst[(idx % b) * a + idx / b] : r->dst[idx];
                if (dtype == CLIP_DTYPE_F32) memcpy(buf + 4 * k, &v, 4);
                else {
                    uint16_t hv = dtype == CLIP_DTYPE_F16 ? t2s_f32_to_f16(v) : t2s_f32_to_bf16(v);
                    buf[2 * k] = (unsigned char)hv;
                    buf[2 * k + 1] = (unsigned char)(hv >> 8);
                }
            }
            ok = fwrite(buf, es, cnt, f) == cnt;
        }
    }
    for (int i = 0; i < n_pos && ok; i++)
        for (int64_t k = 0; k < pos_len[i] && ok; k++) {
            unsigned char v[8] = {0};
            for (int b = 0; b < 8; b++) v[b] = (unsigned char)((uint64_t)k >> (8 * b));
            ok = fwrite(v, 1, 8, f) == 8;
        }
    free(buf);
    free(refs);
    ok = fflush(f) == 0 && ok;
    ok = fsync(fileno(f)) == 0 && ok;
    ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return t2s_fail(T2S_E_RUNTIME, "%s: write failed: %s", path, strerror(e));
    }
    return T2S_OK;
}

t2s_status clip_model_save(const clip_model *m, const char *dir, clip_naming naming, clip_dtype dtype)
{
    T2S_TRY(t2s_mkdir_p(dir));
    char path[4096];
    char *cfg = clip_config_to_json(&m->cfg);
    if (!cfg) return T2S_NOMEM("clip_config_to_json");
    t2s_path_join(path, sizeof path, dir, "config.json");
    t2s_status st = t2s_write_file_atomic(path, cfg, strlen(cfg));
    free(cfg);
    T2S_TRY(st);
    t2s_path_join(path, sizeof path, dir, "model.safetensors");
    return write_safetensors(m, path, naming, dtype);
}

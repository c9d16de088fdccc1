#include "style/loss/clip_guide.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/str.h"
#include "nn/clip_tokenizer.h"

t2s_status t2s_clip_guide_open(gpu_ctx *g, const char *dir, int fp16_weights, t2s_clip_guide **out)
{
    *out = NULL;
    static const char *needed[] = {"config.json", "model.safetensors", "vocab.json", "merges.txt"};
    char p[2048];
    for (size_t i = 0; i < sizeof needed / sizeof needed[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, needed[i]);
        if (access(p, R_OK) != 0)
            return t2s_fail(T2S_E_INPUT, "%s: missing %s (a Hugging Face openai/clip-vit-base-patch32 folder; "
                            "tools/get-clip.sh fetches one)", dir, needed[i]);
    }
    t2s_clip_guide *c = calloc(1, sizeof *c);
    if (!c) return T2S_NOMEM("allocation");
    clip_model *m = NULL;
    t2s_status s = clip_model_load(dir, &m);
    if (s == T2S_OK) s = clip_gpu_load_ex(g, m, fp16_weights, &c->model);
    clip_model_free(m);
    if (s == T2S_OK) s = clip_tokenizer_load(dir, &c->tok);
    if (s != T2S_OK) { t2s_clip_guide_close(c); return s; }
    c->image_size = clip_gpu_config(c->model)->image_size;
    c->proj_dim = clip_gpu_config(c->model)->proj_dim;
    *out = c;
    return T2S_OK;
}

void t2s_clip_guide_close(t2s_clip_guide *c)
{
    if (!c) return;
    clip_gpu_free(c->model);
    clip_tokenizer_free(c->tok);
    for (uint32_t i = 0; i < c->n_cut; i++) free(c->cut[i]);
    free(c->cut);
    free(c);
}

/* Tell on_cut about a cut prompt, once per distinct text. */
static t2s_status report_cut(t2s_clip_guide *c, const char *prompt, int tokens)
{
    for (uint32_t i = 0; i < c->n_cut; i++)
        if (!strcmp(c->cut[i], prompt)) return T2S_OK;
    if (c->n_cut == c->cap_cut) {
        uint32_t cap = c->cap_cut ? 2 * c->cap_cut : 8;
        char **grown = realloc(c->cut, sizeof *grown * cap);
        if (!grown) return T2S_NOMEM("realloc(cut prompts)");
        c->cut = grown, c->cap_cut = cap;
    }
    T2S_ALLOC_OR_FAIL(c->cut[c->n_cut], t2s_strdup(prompt));
    c->n_cut++;
    int context = clip_gpu_config(c->model)->context;
    if (c->on_cut) c->on_cut(c->on_cut_user, prompt, tokens, context < CLIP_CONTEXT_LENGTH ? context : CLIP_CONTEXT_LENGTH);
    return T2S_OK;
}

t2s_status t2s_clip_guide_text(t2s_clip_guide *c, const char *prompt, float *emb)
{
    int cut = 0;
    T2S_TRY(clip_gpu_encode_prompt(c->model, c->tok, prompt, emb, &cut));
    if (cut) T2S_TRY(report_cut(c, prompt, cut));
    double n = 0;
    for (int i = 0; i < c->proj_dim; i++) n += (double)emb[i] * emb[i];
    n = sqrt(n);
    for (int i = 0; i < c->proj_dim; i++) emb[i] = (float)(emb[i] / (n > 1e-12 ? n : 1e-12));
    return T2S_OK;
}

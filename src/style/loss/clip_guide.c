#include "style/loss/clip_guide.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
    free(c);
}

t2s_status t2s_clip_guide_text(t2s_clip_guide *c, const char *prompt, float *emb)
{
    T2S_TRY(clip_gpu_encode_prompt(c->model, c->tok, prompt, emb));
    double n = 0;
    for (int i = 0; i < c->proj_dim; i++) n += (double)emb[i] * emb[i];
    n = sqrt(n);
    for (int i = 0; i < c->proj_dim; i++) emb[i] = (float)(emb[i] / (n > 1e-12 ? n : 1e-12));
    return T2S_OK;
}

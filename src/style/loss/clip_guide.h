/* CLIP guidance for the pipeline: the model on the device plus its tokenizer, opened once per
 * process (batch jobs share it), and prompt embeddings. */
#ifndef T2S_STYLE_LOSS_CLIP_GUIDE_H
#define T2S_STYLE_LOSS_CLIP_GUIDE_H

#include "gpu/gpu.h"
#include "nn/clip_gpu.h"

/* A prompt longer than CLIP's context: its whole length in tokens and the tokens kept (the
 * context, start and end tokens included). The app prints it (app_warn_clip_cut). */
typedef void (*t2s_clip_cut_fn)(void *user, const char *prompt, int tokens, int kept);

typedef struct t2s_clip_guide {
    clip_gpu *model;
    clip_tokenizer *tok;
    int image_size;   /* renders for CLIP are image_size² (224 for ViT-B/32) */
    int proj_dim;
    t2s_clip_cut_fn on_cut; /* may be NULL; called once per distinct prompt that is cut */
    void *on_cut_user;
    char **cut;       /* the prompts reported so far (for the whole process: batch jobs share it) */
    uint32_t n_cut, cap_cut;
} t2s_clip_guide;

/* dir: Hugging Face CLIP folder (config.json, model.safetensors, vocab.json, merges.txt).
 * Every problem (missing file, wrong shapes) is reported before any stage runs. */
t2s_status t2s_clip_guide_open(gpu_ctx *g, const char *dir, int fp16_weights, t2s_clip_guide **out);
void t2s_clip_guide_close(t2s_clip_guide *c); /* NULL-safe */
/* proj_dim floats, L2-normalised, cached by the model per token ids. A prompt longer than the
 * context is cut to it, and on_cut hears of it the first time. */
t2s_status t2s_clip_guide_text(t2s_clip_guide *c, const char *prompt, float *emb);

#endif

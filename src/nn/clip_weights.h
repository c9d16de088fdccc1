/* CLIP weights: a Hugging Face CLIP folder (config.json + model.safetensors) read into one
 * canonical in-memory layout that the C reference (nn/clip_ref.h) and the GPU towers share.
 *
 * Accepted tensor names: Hugging Face CLIPModel (vision_model.encoder.layers.N.self_attn.q_proj
 * .weight, ...) or OpenAI / open_clip (visual.transformer.resblocks.N.attn.in_proj_weight, ...).
 * position_ids buffers (and the OpenAI JIT scalars input_resolution, context_length, vocab_size)
 * are ignored. Every other tensor must be known, present once, and have exactly the shape the
 * config implies; dtypes F32, F16 and BF16 are converted to float on load.
 *
 * Canonical layout (all float32, row-major, C order; "[a][b]" = a rows of b):
 *   linear weights are [out][in] (as HF / torch.nn.Linear): y[o] = b[o] + sum_i W[o][i] x[i]
 *   qkv_w   [3*width][width]: rows 0..w-1 = q, w..2w-1 = k, 2w..3w-1 = v (OpenAI in_proj order;
 *           HF q_proj/k_proj/v_proj are stacked); qkv_b [3*width] likewise
 *   head h of q/k/v is columns h*d .. h*d+d-1 of the projected row (d = width / heads)
 *   patch_embedding [vw][3][p][p]  (conv weight, no bias): token i+1 = W * patch i, patches in
 *           row-major order over the (image/p)^2 grid, channels RGB
 *   text_projection [proj][tw], visual_projection [proj][vw]  ([out][in]; OpenAI's
 *           text_projection and visual.proj are stored [in][out] and are transposed on load)
 *   positional embeddings [positions][width]; class_embedding [vw]
 * All arrays live in one allocation, model->data (n_floats floats), in the order of the fields
 * of clip_model and clip_layer below (text tower, then image tower, logit_scale last), so the
 * whole model uploads as one buffer and each array is at (pointer - data) floats. */
#ifndef T2S_NN_CLIP_WEIGHTS_H
#define T2S_NN_CLIP_WEIGHTS_H

#include <stddef.h>
#include <stdint.h>

#include "core/half.h"
#include "core/status.h"

typedef enum clip_act { CLIP_ACT_QUICK_GELU = 0, CLIP_ACT_GELU = 1 } clip_act;

typedef struct clip_tower_config {
    int width;      /* hidden_size */
    int layers;     /* num_hidden_layers */
    int heads;      /* num_attention_heads */
    int mlp;        /* intermediate_size */
    clip_act act;   /* hidden_act: quick_gelu (OpenAI CLIP) or gelu (erf) */
    float ln_eps;   /* layer_norm_eps */
} clip_tower_config;

typedef struct clip_config {
    clip_tower_config text, vision;
    int vocab_size;  /* text_config.vocab_size */
    int context;     /* text_config.max_position_embeddings */
    int image_size;  /* vision_config.image_size */
    int patch_size;  /* vision_config.patch_size */
    int proj_dim;    /* projection_dim */
} clip_config;

/* openai/clip-vit-base-patch32 (also the Hugging Face defaults for missing config fields). */
void clip_config_vit_b32(clip_config *cfg);
/* Checks ranges and divisibility; errors name `what` (a file name or "config"). */
t2s_status clip_config_check(const clip_config *cfg, const char *what);
static inline int clip_config_patches(const clip_config *c)
{
    return (c->image_size / c->patch_size) * (c->image_size / c->patch_size);
}
/* Reads a Hugging Face CLIPConfig config.json (text_config / vision_config, and the legacy
 * text_config_dict / vision_config_dict which override them); fields missing take the defaults
 * above, as transformers does. */
t2s_status clip_config_load(const char *path, clip_config *cfg);
/* config.json text of cfg (HF CLIPConfig format); malloc'd. */
char *clip_config_to_json(const clip_config *cfg);

typedef struct clip_layer {
    float *ln1_w, *ln1_b;   /* [width] */
    float *qkv_w, *qkv_b;   /* [3*width][width], [3*width] */
    float *out_w, *out_b;   /* [width][width], [width] */
    float *ln2_w, *ln2_b;   /* [width] */
    float *fc1_w, *fc1_b;   /* [mlp][width], [mlp] */
    float *fc2_w, *fc2_b;   /* [width][mlp], [width] */
} clip_layer;

typedef struct clip_model {
    clip_config cfg;
    /* text tower */
    float *token_embedding;      /* [vocab_size][tw] */
    float *text_pos_embedding;   /* [context][tw] */
    clip_layer *text_layers;     /* [text.layers] */
    float *final_ln_w, *final_ln_b;
    float *text_projection;      /* [proj][tw] */
    /* image tower */
    float *class_embedding;      /* [vw] */
    float *patch_embedding;      /* [vw][3][p][p] */
    float *vision_pos_embedding; /* [1 + patches][vw] */
    float *pre_ln_w, *pre_ln_b;
    clip_layer *vision_layers;   /* [vision.layers] */
    float *post_ln_w, *post_ln_b;
    float *visual_projection;    /* [proj][vw] */
    float *logit_scale;          /* [1] (log of the CLIP temperature; exp() it for logits) */

    float *data;                 /* the one allocation holding all of the above */
    size_t n_floats;
    char file_dtype[8];          /* "F32", "F16", "BF16" or "mixed" (empty for generated models) */
    int file_naming;             /* clip_naming of the file read (-1 for generated models) */
} clip_model;

/* A zero-filled model with the canonical layout of cfg. */
t2s_status clip_model_alloc(const clip_config *cfg, clip_model **out);
void clip_model_free(clip_model *m);

/* path: a folder with config.json + model.safetensors, or the .safetensors file itself (its
 * folder must hold config.json). */
t2s_status clip_model_load(const char *path, clip_model **out);

typedef enum clip_naming { CLIP_NAMING_HF = 0, CLIP_NAMING_OPENAI = 1 } clip_naming;
typedef enum clip_dtype { CLIP_DTYPE_F32 = 0, CLIP_DTYPE_F16 = 1, CLIP_DTYPE_BF16 = 2 } clip_dtype;

/* Writes config.json and model.safetensors into dir (created), each atomically. With HF naming
 * the position_ids buffers are written too (I64), as transformers checkpoints have them.
 * F16/BF16 round to nearest even. */
t2s_status clip_model_save(const clip_model *m, const char *dir, clip_naming naming, clip_dtype dtype);

/* One tensor of a checkpoint and where it lives in the canonical model. */
typedef struct clip_tensor_ref {
    char name[96];
    int ndim;           /* 0 for the scalar logit_scale */
    int64_t shape[4];   /* as stored in the file */
    float *dst;         /* canonical destination */
    int transpose;      /* file [a][b] is canonical [b][a] */
} clip_tensor_ref;
/* Every tensor of the naming scheme (without ignored buffers), in a fixed order; returns the
 * count (at most max written; call with max 0 to size). */
int clip_tensor_list(const clip_model *m, clip_naming naming, clip_tensor_ref *out, int max);

/* CLIP's image normalisation (OpenAI / Hugging Face CLIPImageProcessor). */
extern const float CLIP_PIXEL_MEAN[3];
extern const float CLIP_PIXEL_STD[3];

#endif

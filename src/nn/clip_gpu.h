/* CLIP on the GPU (clip.cpp-style small C API): both towers as recorded nn ops, and the image
 * tower's gradient to the pixels — the guidance signal of every optimisation stage.
 *
 * clip_gpu_load uploads the weights once (one device range per tensor, so nothing bound ever
 * exceeds maxStorageBufferRange). Then:
 *   text:   clip_gpu_encode_text(ids) -> projection output, cached per (token ids, model hash);
 *           only positions 0..eot (eot = argmax of the ids) are computed.
 *   images: a clip_gpu_images workspace for a fixed batch B holds every activation the backward
 *           needs; clip_gpu_record_image_fwd / clip_gpu_record_loss_bwd RECORD into the caller's
 *           gpu_seq (so a stage records render + CLIP + its backward as one sequence, once, and
 *           resubmits it). clip_gpu_step packages that for callers who only want a loss.
 * Pixels are the renderer's layout: B images of 3 x S x S planar float sRGB in [0, 1]
 * (S = cfg.image_size); the CLIP mean/std normalisation happens inside. Embeddings are
 * unnormalised (as HF get_image_features / get_text_features).
 *
 * Loss (clip_gpu_record_loss_bwd): loss = weight * mean_b (1 - cos(img_emb[b], texts[view[b]])),
 * so each view may use its own prompt ("front view of ...", "back view of ..."). Its gradient
 * to the pixels goes through every layer; weights are frozen (no weight gradients).
 *
 * fp32 arithmetic throughout. Weights are fp32 by default; with fp16 weight storage
 * (clip_gpu_load_ex, or T2S_CLIP_FP16=1 for clip_gpu_load) the linear layers' weights live on the
 * device as IEEE halves (half the weight memory and the matmul's weight traffic; the
 * embeddings, biases and norms stay fp32). Its error against fp32 is measured by
 * `text2scene bench clip` and bounded in tests/test_nn_clip_gpu.c. Supports the quick_gelu
 * activation and layer-norm eps 1e-5 (OpenAI CLIP); other configs fail to load with a clear
 * message. */
#ifndef T2S_NN_CLIP_GPU_H
#define T2S_NN_CLIP_GPU_H

#include <stdint.h>

#include "core/status.h"
#include "gpu/gpu.h"
#include "nn/clip_tokenizer.h"
#include "nn/clip_weights.h"
#include "nn/tensor.h"

typedef struct clip_gpu clip_gpu;

/* Upload m's weights to g (the model may be freed afterwards); fp16 weights when the
 * environment says T2S_CLIP_FP16=1 (clip_gpu_fp16_default). */
t2s_status clip_gpu_load(gpu_ctx *g, const clip_model *m, clip_gpu **out);
/* The same with fp16 weight storage on (1) or off (0); fails with a clear message on a device
 * that can read neither fp16 texel buffers nor 16-bit storage (nn_gemm_f16_supported). */
t2s_status clip_gpu_load_ex(gpu_ctx *g, const clip_model *m, int fp16_weights, clip_gpu **out);
/* The same choosing the weight layout too: slab 1 stores the linear weights in 32-column slabs
 * (nn_tensor_from_host_slab), 0 row-major, -1 the device's default (slabs on CPU devices, where
 * they were measured faster). The layout changes no result, only speed. */
t2s_status clip_gpu_load_layout(gpu_ctx *g, const clip_model *m, int fp16_weights, int slab, clip_gpu **out);
int clip_gpu_fp16_default(void);
int clip_gpu_fp16(const clip_gpu *c); /* weights stored as fp16 */
int clip_gpu_slab(const clip_gpu *c); /* weights stored in 32-column slabs */
void clip_gpu_free(clip_gpu *c); /* NULL-safe */
const clip_config *clip_gpu_config(const clip_gpu *c);
gpu_ctx *clip_gpu_context(const clip_gpu *c);
/* Hash of the config and every weight (cache keys). */
uint64_t clip_gpu_model_hash(const clip_gpu *c);
uint64_t clip_gpu_weight_bytes(const clip_gpu *c);

/* ---- text tower ---- */
/* ids: n ids as clip_tokenize_ctx gives them (n <= context, zero padded is fine), each in
 * [0, vocab). emb: proj_dim floats. Cached: the same ids on the same model are computed once. */
t2s_status clip_gpu_encode_text(clip_gpu *c, const int32_t *ids, int n, float *emb);
/* Tokenize (the model's context, at most 77 tokens) and encode. *cut (may be NULL): 0, or the
 * text's whole length in tokens when the context cut it (clip_tokenize_ctx's truncated). */
t2s_status clip_gpu_encode_prompt(clip_gpu *c, const clip_tokenizer *tok, const char *text, float *emb, int *cut);
/* Text-cache statistics (tests, logging). */
void clip_gpu_text_cache_stats(const clip_gpu *c, uint32_t *entries, uint32_t *hits, uint32_t *misses);

/* ---- image tower ---- */
typedef struct clip_gpu_images clip_gpu_images;
/* Activations for `batch` images; backward = 0 keeps only what a forward needs (one layer's
 * worth, reused), 1 keeps every layer's activations for clip_gpu_record_loss_bwd. */
t2s_status clip_gpu_images_create(clip_gpu *c, uint32_t batch, int backward, clip_gpu_images **out);
void clip_gpu_images_free(clip_gpu_images *w); /* NULL-safe */
uint32_t clip_gpu_images_batch(const clip_gpu_images *w);
uint64_t clip_gpu_images_bytes(const clip_gpu_images *w); /* device bytes of the workspace */
/* Image embeddings [batch][proj_dim], valid after the recorded forward ran. */
const nn_tensor *clip_gpu_images_embeddings(const clip_gpu_images *w);

/* Record the forward of pixels (batch x 3 x S x S floats from the start of the range). */
void clip_gpu_record_image_fwd(gpu_seq *s, clip_gpu_images *w, gpu_buf pixels);
/* Record, after clip_gpu_record_image_fwd in the same sequence, the loss and its gradient.
 * texts: [n_texts][proj_dim] embeddings; view_text: int32 [batch], the text row of each view
 * (an index outside [0, n_texts) gives a zero text and cosine 0); loss: 1 float (may be NULL);
 * dpixels: batch x 3 x S x S floats, overwritten with d loss / d pixels. */
void clip_gpu_record_loss_bwd(gpu_seq *s, clip_gpu_images *w, const nn_tensor *texts, const nn_tensor *view_text,
                              float weight, nn_tensor *loss, gpu_buf dpixels);

/* ---- a recorded forward + loss + backward with its own buffers, resubmitted per step ---- */
typedef struct clip_gpu_step clip_gpu_step;
t2s_status clip_gpu_step_create(clip_gpu *c, uint32_t batch, uint32_t max_texts, float weight, clip_gpu_step **out);
void clip_gpu_step_free(clip_gpu_step *st); /* NULL-safe */
gpu_buf clip_gpu_step_pixels(const clip_gpu_step *st);  /* where the images go */
gpu_buf clip_gpu_step_dpixels(const clip_gpu_step *st); /* d loss / d pixels after a run */
/* Text embeddings [n][proj_dim] (n <= max_texts) and the text row of each view [batch]. */
t2s_status clip_gpu_step_set_texts(clip_gpu_step *st, const float *emb, uint32_t n);
t2s_status clip_gpu_step_set_views(clip_gpu_step *st, const int32_t *view_text);
/* Submit the recorded sequence and wait; loss (may be NULL) receives the loss. */
t2s_status clip_gpu_step_run(clip_gpu_step *st, float *loss);
gpu_seq *clip_gpu_step_seq(clip_gpu_step *st); /* for T2S_PROFILE-style inspection */
t2s_status clip_gpu_step_embeddings(const clip_gpu_step *st, float *emb); /* [batch][proj_dim] */

/* ---- host conveniences (command, tests) ---- */
/* Embeddings [n][proj_dim] of n host images (3 x S x S each), in batches of up to 8. */
t2s_status clip_gpu_encode_images(clip_gpu *c, const float *pixels, uint32_t n, float *emb);
/* cos(image, text_emb) of one host image and d cos / d pixels (3 x S x S; may be NULL);
 * emb (may be NULL) receives the image embedding. */
t2s_status clip_gpu_image_text_grad(clip_gpu *c, const float *pixels, const float *text_emb, float *cos_out,
                                    float *emb, float *d_pixels);

#endif

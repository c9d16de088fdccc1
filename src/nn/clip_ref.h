/* Plain C reference of both CLIP towers and of the image tower's backward pass to the pixels.
 * It is the oracle the GPU towers are checked against, so it favours obviously-right code:
 * float storage, double accumulation in every dot product, softmax and layer-norm statistic,
 * one image at a time, single-threaded. Works at full ViT-B/32 size (slowly).
 *
 * The math is Hugging Face CLIPModel / OpenAI CLIP:
 *   text:  x = token_embedding[ids] + pos; per layer x += attn(LN1(x)) (causal),
 *          x += fc2(act(fc1(LN2(x)))); emb = text_projection * LN_final(x[eot])
 *          where eot = argmax(ids) (the <|endoftext|> position, first one on ties).
 *          Only positions 0..eot are computed: with the causal mask nothing later reaches eot.
 *   image: pixels (3 x S x S planar RGB in [0,1]) -> (p - mean[c]) / std[c]; token 0 =
 *          class_embedding, token 1+i = patch_embedding * patch i (row-major patch grid,
 *          vectors in [c][py][px] order); + pos; pre-LN; layers (no mask); post-LN of token 0;
 *          emb = visual_projection * that.
 *   attention: softmax(q k^T / sqrt(d)) v per head, d = width / heads.
 * Embeddings are returned unnormalised (as get_text_features / get_image_features). */
#ifndef T2S_NN_CLIP_REF_H
#define T2S_NN_CLIP_REF_H

#include <stdint.h>

#include "core/status.h"
#include "nn/clip_weights.h"

/* ids: n ids (n <= cfg.context; 0-padded sequences from clip_tokenize work with n = 77), each in
 * [0, vocab_size). emb: proj_dim floats. */
t2s_status clip_ref_text(const clip_model *m, const int32_t *ids, int n, float *emb);

/* The activations of one image forward that its backward needs. */
typedef struct clip_ref_tape clip_ref_tape;

/* pixels: 3 x S x S (S = cfg.image_size), planar RGB in [0, 1]. emb: proj_dim floats.
 * tape: NULL for a forward only; else *tape receives the activations (free with
 * clip_ref_tape_free). */
t2s_status clip_ref_image(const clip_model *m, const float *pixels, float *emb, clip_ref_tape **tape);
/* d_pixels (3 x S x S) = d_emb^T * d emb / d pixels, for the image the tape was recorded on. */
t2s_status clip_ref_image_backward(const clip_model *m, const clip_ref_tape *tape, const float *d_emb, float *d_pixels);
void clip_ref_tape_free(clip_ref_tape *tape);
/* Residual stream [tokens][vision width] entering layer l (0 = after pre-LN; l = layers: the
 * output of the last layer, before post-LN); NULL when l is out of range. For localising
 * differences in the GPU tower layer by layer. */
const float *clip_ref_tape_hidden(const clip_ref_tape *tape, int l);
int clip_ref_tape_tokens(const clip_ref_tape *tape);

/* loss = 1 - cos(a, b) over n elements; d_a (may be NULL) receives d loss / d a. */
double clip_ref_cosine_loss(const float *a, const float *b, int n, float *d_a);

/* The guidance signal: loss = 1 - cos(image embedding of pixels, text_emb) and its gradient
 * d loss / d pixels (3 x S x S; may be NULL). emb (may be NULL) receives the image embedding. */
t2s_status clip_ref_image_loss_grad(const clip_model *m, const float *pixels, const float *text_emb, double *loss,
                                    float *emb, float *d_pixels);

#endif

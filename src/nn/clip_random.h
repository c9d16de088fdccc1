/* Random CLIP models of any architecture, for tests and benchmarks: the weights are drawn
 * like OpenAI CLIP's initialisation (so activations keep sensible magnitudes at any depth) from
 * a seed (core/rng.h: the same seed gives the same model on every machine), and can be saved as
 * a Hugging Face folder (config.json + model.safetensors) with HF or OpenAI tensor names and
 * F32/F16/BF16 storage, so the loader is exercised exactly like with downloaded weights. */
#ifndef T2S_NN_CLIP_RANDOM_H
#define T2S_NN_CLIP_RANDOM_H

#include <stdint.h>

#include "core/status.h"
#include "nn/clip_weights.h"

/* A small architecture of the CLIP family: both towers width `width` with `layers` layers and
 * `heads` heads, MLP 4x width, patch 32, image image_size (a multiple of 32), projection
 * width, the full 77-token context, vocab_size tokens (>= 49408 to take real token ids). */
void clip_config_small(clip_config *cfg, int width, int layers, int heads, int image_size, int vocab_size);

/* The random model of cfg and seed, in memory. */
t2s_status clip_random_model(const clip_config *cfg, uint64_t seed, clip_model **out);

/* The same model written to dir (created) as config.json + model.safetensors. */
t2s_status clip_random_write(const char *dir, const clip_config *cfg, uint64_t seed, clip_naming naming, clip_dtype dtype);

#endif

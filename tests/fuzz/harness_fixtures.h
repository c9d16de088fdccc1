/* Small generated inputs shared by the harnesses and the seed generator (make_fuzz_seeds.c):
 * meshes a manifest can name, a tiny CLIP config, a tiny BPE vocabulary. Made with the
 * project's own writers, so nothing is copied from ../shared/data. Each returns 0 on success. */
#ifndef T2S_FUZZ_HARNESS_FIXTURES_H
#define T2S_FUZZ_HARNESS_FIXTURES_H

#include "nn/clip_tokenizer.h"
#include "nn/clip_weights.h"

/* dir/cube.obj (groups Floor, Ceiling, Wall_1..4), cube.off, cube.glb: a unit cube. */
int fuzz_write_meshes(const char *dir);
/* A CLIP config small enough that a whole model is a few kilobytes. */
void fuzz_tiny_clip_config(clip_config *c);
/* dir (created) /config.json of fuzz_tiny_clip_config. */
int fuzz_write_tiny_clip_config(const char *dir);
/* dir/vocab.json + dir/merges.txt: the 512 byte symbols, FUZZ_TINY_MERGES merges, the two
 * special tokens (the Hugging Face layout). */
int fuzz_write_tiny_vocab(const char *dir);
/* fuzz_write_tiny_vocab into dir/tiny-vocab, then clip_tokenizer_load of it. */
int fuzz_load_tiny_tokenizer(const char *dir, clip_tokenizer **out);
/* The merge lines, in rank order. */
extern const char *const fuzz_tiny_merges[];
extern const int fuzz_tiny_merge_count;

#endif

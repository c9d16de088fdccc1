/* Helpers shared by the op implementations (not part of the public API). */
#ifndef T2S_NN_OPS_INTERNAL_H
#define T2S_NN_OPS_INTERNAL_H

#include "gpu/gpu.h"
#include "nn/tensor.h"

/* The profile of the device a sequence records for. */
const gpu_profile *nn_profile(gpu_seq *s);
/* Assert a tensor is contiguous and return its element count (what = op name for the message). */
uint32_t nn_check_contig(const char *what, const nn_tensor *t);
/* Assert two tensors have the same element count. */
void nn_check_same(const char *what, const nn_tensor *a, const nn_tensor *b);

#endif

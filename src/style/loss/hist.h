/* Colour-histogram loss (HistoGAN RGB-uv histogram, Hellinger distance) on the device.
 *
 * For each pixel (sRGB values in [0,1]; values outside are clamped, the gradient is zero there):
 *   I_y = sqrt(R^2 + G^2 + B^2 + eps), eps = 1e-6, weight w = I_y * mask (mask optional, in [0,1])
 *   log-chroma pairs, l_x = log(x + eps):  R: (lR-lG, lR-lB)  G: (lG-lR, lG-lB)  B: (lB-lR, lB-lG)
 *   A_c[i][j] = sum_pixels w * k(u_c - c_i) * k(v_c - c_j),  c_i = -3 + 6i/63 (64 bins over [-3,3]),
 *   k(d) = 1 / (1 + (d/sigma)^2), sigma = 0.02  (the inverse-quadratic kernel of HistoGAN)
 *   H = A / (sum over all three channels of A + eps)   (jointly normalised; eps guards empty masks)
 *   L = (1/sqrt 2) * || sqrt H - sqrt T ||_2            (Hellinger distance to the target T)
 * Histograms are 3 x 64 x 64 floats, channel-major, row (u) major: index c*4096 + i*64 + j.
 * One histogram per image, or one for the whole batch (pooled, e.g. all views of a scene).
 *
 * Cost: the kernel never vanishes, so every pixel touches all 3*64*64 bins. It is separable,
 * k(u)k(v), so a pixel costs 64+64 kernel values and a 64x64 outer product. Accumulation is
 * per-chunk partial histograms summed in a fixed order: bit-identical on every run.
 *
 * Recording: t2s_hist_record_forward then t2s_hist_record_backward into one gpu_seq; the
 * backward reads the bin gradients that the forward left in the plan. */
#ifndef T2S_STYLE_LOSS_HIST_H
#define T2S_STYLE_LOSS_HIST_H

#include <stdint.h>

#include "gpu/gpu.h"

#define T2S_HIST_BINS 64
#define T2S_HIST_SIZE (3 * T2S_HIST_BINS * T2S_HIST_BINS) /* floats per histogram */
#define T2S_HIST_EPS 1e-6
#define T2S_HIST_SIGMA 0.02

typedef struct t2s_hist_desc {
    uint32_t batch, width, height; /* images are batch x 3 x height x width, planar float */
    int pooled;                    /* 1: one histogram over the whole batch; 0: one per image */
    int has_mask;                  /* 1: a batch x height x width weight buffer is given */
    int kernels;                   /* 0: by device; 1: direct kernels (GPUs: hardware broadcast
                                      of uniform loads); 2: matmul formulation (CPU devices such
                                      as llvmpipe; needs subgroups of a multiple of 8 lanes:
                                      elsewhere the plan is refused, T2S_E_USAGE).
                                      Tests pin both to check each against the reference. */
} t2s_hist_desc;

typedef struct t2s_hist_plan t2s_hist_plan;

t2s_status t2s_hist_plan_create(gpu_ctx *gpu, const t2s_hist_desc *desc, t2s_hist_plan **out);
void t2s_hist_plan_destroy(t2s_hist_plan *plan);
/* Number of histograms (and losses) the plan produces: 1 when pooled, else batch. */
uint32_t t2s_hist_count(const t2s_hist_plan *plan);
/* Device memory the plan holds (scratch + partials), for memory reports. */
uint64_t t2s_hist_plan_bytes(const t2s_hist_plan *plan);

/* Record the forward pass. images: batch*3*H*W floats; mask: batch*H*W floats or a null
 * gpu_buf (must match desc.has_mask); hist_out: count*T2S_HIST_SIZE floats, the normalised
 * histograms. target: T2S_HIST_SIZE floats (a normalised histogram, e.g. from this function
 * run on the target image) or a null gpu_buf for histograms only; then loss_out (count floats)
 * receives L per histogram and the plan keeps grad_scale * dL/dbins for the backward pass
 * (grad_scale = 1/count gives the gradient of the mean loss). loss_out may be null without
 * a target. */
void t2s_hist_record_forward(t2s_hist_plan *plan, gpu_seq *seq, gpu_buf images, gpu_buf mask, gpu_buf target,
                             gpu_buf hist_out, gpu_buf loss_out, float grad_scale);
/* Record the backward pass (after a forward with a target in the same sequence): dimages
 * (batch*3*H*W) = dL/dimages, or += when accumulate (to add to other losses' gradients). */
void t2s_hist_record_backward(t2s_hist_plan *plan, gpu_seq *seq, gpu_buf images, gpu_buf mask, gpu_buf dimages,
                              int accumulate);

/* Convenience for one-off use (CLI, target precompute): normalised histogram(s) of host images
 * (batch x 3 x H x W planar), run to completion. hist: count*T2S_HIST_SIZE floats. */
t2s_status t2s_hist_compute(gpu_ctx *gpu, const t2s_hist_desc *desc, const float *images, const float *mask,
                            float *hist);
/* L between host images and a target histogram, per histogram (count floats). */
t2s_status t2s_hist_loss(gpu_ctx *gpu, const t2s_hist_desc *desc, const float *images, const float *mask,
                         const float *target, float *hist, float *loss);

/* Tests, bench: 1 (the default) has the matmul path's forward form its kernel values in the tile
 * (hist_fwd_mm, on 8- and 16-lane devices with rgba32f storage texel views); 0 stores them
 * (hist_kprep fwd) for nn_gemm. The same bits. Read when a plan is created. */
extern int t2s_hist_kv_in_tile;
/* Which of the plan's passes form their kernel values in the tiles: 1 the forward, 2 the backward. */
int t2s_hist_kv_tiles(const t2s_hist_plan *plan);

/* Plain C reference of the same formula in double precision (tests, bench). hist: count x
 * T2S_HIST_SIZE; loss: count (may be NULL without target); dimages (may be NULL): gradient of
 * grad_scale * sum of the losses. mask may be NULL. T2S_E_NOMEM when its scratch cannot be had. */
t2s_status t2s_hist_ref(const t2s_hist_desc *desc, const float *images, const float *mask, const float *target,
                  float *hist, float *loss, float grad_scale, float *dimages);

#endif

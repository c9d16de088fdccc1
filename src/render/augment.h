/* Differentiable augmentations of rendered views before CLIP, as one sampling op:
 * random crop (10-20% of the image area), random perspective warp (torchvision
 * RandomPerspective: distortion 0.5, fill white) and resize to S x S (224) by bilinear
 * sampling. Backgrounds are composited earlier, in the shading pass, with the coverage of each
 * sample (render.h: t2s_render_view_bg_*), so edges are antialiased against them.
 * Images are planar B x 3 x H x W sRGB floats (render.h). */
#ifndef T2S_RENDER_AUGMENT_H
#define T2S_RENDER_AUGMENT_H

#include <stdint.h>

#include "core/rng.h"
#include "core/status.h"
#include "gpu/gpu.h"

/* One output image (std430, 80 bytes; AugParams in shaders/render/augment_common.glsl).
 * H: row-major homography from output pixel coordinates (centres at +0.5) to the unit square
 * of the crop; crop (x0, y0, cw, ch) in source pixels; fill: sRGB value outside; src: view. */
typedef struct t2s_augment_params {
    float H[9];
    float x0, y0, cw, ch;
    float fill;
    uint32_t src;
    float pad[5];
} t2s_augment_params;

typedef struct t2s_augment_opts {
    float crop_min, crop_max;   /* crop area as a fraction of the image: default 0.1, 0.2; 1,1: none */
    float distortion;           /* default 0.5 */
    float p_perspective;        /* probability of the warp, default 0.8 (Text2Mesh) */
    float fill;                 /* default 1 (white) */
} t2s_augment_opts;
void t2s_augment_opts_default(t2s_augment_opts *o);

/* The whole source resized to S x S, no warp. */
void t2s_augment_identity(uint32_t sw, uint32_t sh, uint32_t s, uint32_t src, t2s_augment_params *p);
/* A random square crop (area fraction uniform in [crop_min, crop_max], clamped to fit) and, with
 * probability p_perspective, a random perspective warp, drawn from r. */
void t2s_augment_random(t2s_rng *r, uint32_t sw, uint32_t sh, uint32_t s, uint32_t src, const t2s_augment_opts *o,
                        t2s_augment_params *p);
/* Homography mapping the four points from[] to to[] (x, y pairs); returns 0 when singular. */
int t2s_homography(const float from[8], const float to[8], float H[9]);

/* Record: out (n x 3 x s x s) from src (views x 3 x sh x sw) with n params on the device. */
void t2s_augment_record(gpu_seq *q, gpu_buf src, gpu_buf params, uint32_t n, uint32_t sw, uint32_t sh, uint32_t s,
                        gpu_buf out);
/* Record the backward: gsrc (views x 3 x sh x sw floats, written) from gout; gsrc_fixed is an
 * int64 scratch of the same element count (cleared inside). scale: fixed-point scale (2^32). */
void t2s_augment_record_bwd(gpu_seq *q, gpu_buf gout, gpu_buf params, uint32_t n, uint32_t n_src, uint32_t sw,
                            uint32_t sh, uint32_t s, gpu_buf gsrc_fixed, gpu_buf gsrc, float scale);

/* Plain C reference of the forward (the tests' oracle). */
void t2s_augment_ref(const float *src, const t2s_augment_params *p, uint32_t n, uint32_t sw, uint32_t sh, uint32_t s,
                     float *out);

#endif

/* Augmentation parameters, recording and the C reference (see augment.h). */
#include <math.h>
#include <string.h>

#include "render/augment.h"

_Static_assert(sizeof(t2s_augment_params) == 80, "t2s_augment_params must match AugParams in augment_common.glsl");

void t2s_augment_opts_default(t2s_augment_opts *o)
{
    o->crop_min = 0.1f;
    o->crop_max = 0.2f;
    o->distortion = 0.5f;
    o->p_perspective = 0.8f;
    o->fill = 1.0f;
}

static void scale_h(uint32_t s, float H[9])
{
    memset(H, 0, 9 * sizeof *H);
    H[0] = H[4] = 1.0f / s;
    H[8] = 1.0f;
}

void t2s_augment_identity(uint32_t sw, uint32_t sh, uint32_t s, uint32_t src, t2s_augment_params *p)
{
    memset(p, 0, sizeof *p);
    scale_h(s, p->H);
    p->cw = (float)sw;
    p->ch = (float)sh;
    p->fill = 1.0f;
    p->src = src;
}

int t2s_homography(const float from[8], const float to[8], float H[9])
{
    /* h33 = 1; two equations per correspondence, solved by Gaussian elimination with pivoting */
    double A[8][9];
    for (int i = 0; i < 4; i++) {
        double x = from[2 * i], y = from[2 * i + 1], u = to[2 * i], v = to[2 * i + 1];
        double r0[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, u};
        double r1[9] = {0, 0, 0, x, y, 1, -v * x, -v * y, v};
        memcpy(A[2 * i], r0, sizeof r0);
        memcpy(A[2 * i + 1], r1, sizeof r1);
    }
    for (int c = 0; c < 8; c++) {
        int piv = c;
        for (int r = c + 1; r < 8; r++)
            if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        if (fabs(A[piv][c]) < 1e-12) return 0;
        if (piv != c)
            for (int k = 0; k < 9; k++) { double t = A[c][k]; A[c][k] = A[piv][k]; A[piv][k] = t; }
        for (int r = 0; r < 8; r++) {
            if (r == c) continue;
            double f = A[r][c] / A[c][c];
            for (int k = c; k < 9; k++) A[r][k] -= f * A[c][k];
        }
    }
    for (int i = 0; i < 8; i++) H[i] = (float)(A[i][8] / A[i][i]);
    H[8] = 1.0f;
    return 1;
}

void t2s_augment_random(t2s_rng *r, uint32_t sw, uint32_t sh, uint32_t s, uint32_t src, const t2s_augment_opts *o,
                        t2s_augment_params *p)
{
    memset(p, 0, sizeof *p);
    p->src = src;
    p->fill = o->fill;
    float frac = o->crop_min + (o->crop_max - o->crop_min) * t2s_rng_uniform(r);
    float side = sqrtf(frac * (float)sw * (float)sh);
    float cw = fminf(side, (float)sw), ch = fminf(side, (float)sh);
    p->cw = cw;
    p->ch = ch;
    p->x0 = ((float)sw - cw) * t2s_rng_uniform(r);
    p->y0 = ((float)sh - ch) * t2s_rng_uniform(r);
    scale_h(s, p->H);
    if (t2s_rng_uniform(r) >= o->p_perspective || o->distortion <= 0) return;
    /* torchvision RandomPerspective: each corner of the output moves inwards by up to
     * distortion * half the size; the image corners land on those points, outside is fill */
    float d = o->distortion * 0.5f * (float)s, S = (float)s;
    float e[8] = {d * t2s_rng_uniform(r), d * t2s_rng_uniform(r),
                  S - d * t2s_rng_uniform(r), d * t2s_rng_uniform(r),
                  S - d * t2s_rng_uniform(r), S - d * t2s_rng_uniform(r),
                  d * t2s_rng_uniform(r), S - d * t2s_rng_uniform(r)};
    const float unit[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    float H[9];
    if (t2s_homography(e, unit, H)) memcpy(p->H, H, sizeof H);
}

typedef struct aug_push { uint32_t sw, sh, s, n; } aug_push;
typedef struct aug_bwd_push { uint32_t sw, sh, s, n; float scale; } aug_bwd_push;
typedef struct conv_push { uint32_t n; float inv_scale; } conv_push;

void t2s_augment_record(gpu_seq *q, gpu_buf src, gpu_buf params, uint32_t n, uint32_t sw, uint32_t sh, uint32_t s,
                        gpu_buf out)
{
    GPU_ASSERT(out.size >= (uint64_t)n * 3 * s * s * 4, "augment: output buffer too small");
    aug_push p = {sw, sh, s, n};
    gpu_buf b[3] = {src, params, out};
    gpu_cmd_dispatch(q, GPU_OP_render_augment, b, 3, &p, sizeof p, s, s, n);
}

void t2s_augment_record_bwd(gpu_seq *q, gpu_buf gout, gpu_buf params, uint32_t n, uint32_t n_src, uint32_t sw,
                            uint32_t sh, uint32_t s, gpu_buf gsrc_fixed, gpu_buf gsrc, float scale)
{
    uint64_t ne = (uint64_t)n_src * 3 * sw * sh;
    GPU_ASSERT(gsrc_fixed.size >= ne * 8 && gsrc.size >= ne * 4, "augment backward: buffers too small");
    gpu_cmd_fill(q, gsrc_fixed, 0);
    aug_bwd_push p = {sw, sh, s, n, scale};
    gpu_buf b[3] = {gout, params, gsrc_fixed};
    const int words = gpu_get_profile(gpu_seq_ctx(q))->fixed_words; /* no 64-bit atomics: word pairs, same bytes */
    gpu_cmd_dispatch(q, words ? GPU_OP_render_augment_bwd_w32 : GPU_OP_render_augment_bwd, b, 3, &p, sizeof p, s, s, n);
    conv_push cp = {(uint32_t)ne, 1.0f / scale};
    gpu_buf cb[2] = {gsrc_fixed, gsrc};
    gpu_cmd_dispatch_wide(q, words ? GPU_OP_render_fixed_to_float_w32 : GPU_OP_render_fixed_to_float, NULL, 0, cb, 2, &cp,
                          sizeof cp, ne, 1, 1);
}

void t2s_augment_ref(const float *src, const t2s_augment_params *p, uint32_t n, uint32_t sw, uint32_t sh, uint32_t s,
                     float *out)
{
    size_t plane = (size_t)s * s, splane = (size_t)sw * sh;
    for (uint32_t b = 0; b < n; b++) {
        const t2s_augment_params *a = &p[b];
        for (uint32_t y = 0; y < s; y++)
            for (uint32_t x = 0; x < s; x++) {
                float ox = x + 0.5f, oy = y + 0.5f;
                float qx = a->H[0] * ox + a->H[1] * oy + a->H[2], qy = a->H[3] * ox + a->H[4] * oy + a->H[5],
                      qz = a->H[6] * ox + a->H[7] * oy + a->H[8];
                size_t o = (size_t)b * 3 * plane + (size_t)y * s + x;
                float u = qx / qz, v = qy / qz;
                if (!(qz > 0) || u < 0 || u > 1 || v < 0 || v > 1) {
                    for (int c = 0; c < 3; c++) out[o + c * plane] = a->fill;
                    continue;
                }
                float sx = a->x0 + u * a->cw - 0.5f, sy = a->y0 + v * a->ch - 0.5f;
                float fx = floorf(sx), fy = floorf(sy), tx = sx - fx, ty = sy - fy;
                int x0 = (int)fx, y0 = (int)fy;
                int xa = x0 < 0 ? 0 : x0 > (int)sw - 1 ? (int)sw - 1 : x0;
                int xb = x0 + 1 < 0 ? 0 : x0 + 1 > (int)sw - 1 ? (int)sw - 1 : x0 + 1;
                int ya = y0 < 0 ? 0 : y0 > (int)sh - 1 ? (int)sh - 1 : y0;
                int yb = y0 + 1 < 0 ? 0 : y0 + 1 > (int)sh - 1 ? (int)sh - 1 : y0 + 1;
                for (int c = 0; c < 3; c++) {
                    const float *I = src + (size_t)a->src * 3 * splane + c * splane;
                    out[o + c * plane] = (1 - tx) * (1 - ty) * I[(size_t)ya * sw + xa] + tx * (1 - ty) * I[(size_t)ya * sw + xb] +
                                         (1 - tx) * ty * I[(size_t)yb * sw + xa] + tx * ty * I[(size_t)yb * sw + xb];
                }
            }
    }
}

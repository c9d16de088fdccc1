/* LNSF on the host: the plain C forward/backward the device is tested against (same layout,
 * same formula, straightforward loops in double accumulation). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "style/field/lnsf.h"

#define W T2S_LNSF_WIDTH

typedef struct ref_act {
    float *x0, *h[5], *h5c, *h5d, *f, *d;
} ref_act;

static void features(const float *bmat, uint32_t n, const float *pos, const float *eig, float *x0)
{
    for (uint32_t i = 0; i < n; i++) {
        for (int k = 0; k < T2S_LNSF_FOURIER; k++) {
            double t = bmat[3 * k] * pos[3 * i] + bmat[3 * k + 1] * pos[3 * i + 1] + bmat[3 * k + 2] * pos[3 * i + 2];
            double ph = 6.283185307179586 * (t - floor(t));
            x0[(size_t)i * T2S_LNSF_IN + k] = (float)cos(ph);
            x0[(size_t)i * T2S_LNSF_IN + T2S_LNSF_FOURIER + k] = (float)sin(ph);
        }
        memcpy(x0 + (size_t)i * T2S_LNSF_IN + 2 * T2S_LNSF_FOURIER, eig + (size_t)i * T2S_LNSF_EIG, sizeof(float) * T2S_LNSF_EIG);
    }
}

/* y[n x out] = x[n x in] W^T + b (+ y when acc), then relu/tanh (act 1/2); W's rows ld apart */
static void dense(const float *x, uint32_t n, uint32_t in, const float *w, uint32_t ld, const float *b, uint32_t out,
                  float *y, int acc, int act)
{
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t o = 0; o < out; o++) {
            double s = b[o] + (acc ? y[(size_t)i * out + o] : 0);
            const float *xr = x + (size_t)i * in, *wr = w + (size_t)o * ld;
            for (uint32_t k = 0; k < in; k++) s += (double)xr[k] * wr[k];
            y[(size_t)i * out + o] = act == 1 ? (s > 0 ? (float)s : 0.0f) : act == 2 ? (float)tanh(s) : (float)s;
        }
}

static void forward_all(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *L, const float *p, const float *bmat, uint32_t n,
                        const float *pos, const float *eig, const int32_t *part, ref_act *a)
{
    a->x0 = malloc(sizeof(float) * n * T2S_LNSF_IN);
    for (int k = 1; k <= 4; k++) a->h[k] = malloc(sizeof(float) * n * W);
    a->h5c = malloc(sizeof(float) * n * W);
    a->h5d = malloc(sizeof(float) * n * W);
    a->f = malloc(sizeof(float) * n * 3);
    a->d = malloc(sizeof(float) * n);
    features(bmat, n, pos, eig, a->x0);
    for (uint32_t i = 0; i < n; i++) memcpy(a->h[1] + (size_t)i * W, p + L->emb + (size_t)part[i] * W, sizeof(float) * W);
    dense(a->x0, n, T2S_LNSF_IN, p + L->w[1], L->w_ld[1], p + L->b[1], W, a->h[1], 1, 1);
    for (int k = 2; k <= 4; k++) dense(a->h[k - 1], n, W, p + L->w[k], L->w_ld[k], p + L->b[k], W, a->h[k], 0, 1);
    dense(a->h[4], n, W, p + L->w[5], L->w_ld[5], p + L->b[5], W, a->h5c, 0, 1);
    dense(a->h5c, n, W, p + L->w[6], L->w_ld[6], p + L->b[6], 3, a->f, 0, 2);
    if (cfg->displacement) {
        dense(a->h[4], n, W, p + L->dw5, L->dw5_ld, p + L->db5, W, a->h5d, 0, 1);
        dense(a->h5d, n, W, p + L->dw6, L->dw6_ld, p + L->db6, 1, a->d, 0, 2);
    }
}

static void free_act(ref_act *a)
{
    free(a->x0);
    for (int k = 1; k <= 4; k++) free(a->h[k]);
    free(a->h5c); free(a->h5d); free(a->f); free(a->d);
}

void t2s_lnsf_ref_forward(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *L, const float *p, const float *bmat,
                          uint32_t n, const float *pos, const float *eig, const int32_t *part, const float *base,
                          float *colour, float *offset)
{
    ref_act a;
    forward_all(cfg, L, p, bmat, n, pos, eig, part, &a);
    for (uint32_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            float x = base[3 * part[i] + c] + T2S_LNSF_ALPHA * a.f[3 * i + c];
            colour[3 * i + c] = x < 0 ? 0 : x > 1 ? 1 : x;
        }
        if (offset) offset[i] = T2S_LNSF_DISP_SCALE * a.d[i];
    }
    free_act(&a);
}

/* dz [n x out] -> dW = dz^T x, db = sum dz, dx = dz W (when dx); W's and dW's rows ld apart */
static void dense_bwd(const float *dz, const float *x, uint32_t n, uint32_t in, uint32_t out, const float *w, uint32_t ld,
                      float *dw, float *db, float *dx)
{
    for (uint32_t o = 0; o < out; o++) {
        double sb = 0;
        for (uint32_t i = 0; i < n; i++) sb += dz[(size_t)i * out + o];
        db[o] = (float)sb;
        for (uint32_t k = 0; k < in; k++) {
            double s = 0;
            for (uint32_t i = 0; i < n; i++) s += (double)dz[(size_t)i * out + o] * x[(size_t)i * in + k];
            dw[(size_t)o * ld + k] = (float)s;
        }
    }
    if (dx)
        for (uint32_t i = 0; i < n; i++)
            for (uint32_t k = 0; k < in; k++) {
                double s = 0;
                for (uint32_t o = 0; o < out; o++) s += (double)dz[(size_t)i * out + o] * w[(size_t)o * ld + k];
                dx[(size_t)i * in + k] = (float)s;
            }
}

static void relu_bwd(const float *h, float *g, size_t n)
{
    for (size_t i = 0; i < n; i++) if (!(h[i] > 0)) g[i] = 0;
}

void t2s_lnsf_ref_backward(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *L, const float *p, const float *bmat,
                           uint32_t n, const float *pos, const float *eig, const int32_t *part, const float *base,
                           const float *dcolour, const float *doffset, float *dp)
{
    ref_act a;
    forward_all(cfg, L, p, bmat, n, pos, eig, part, &a);
    memset(dp, 0, sizeof(float) * L->total);
    float *dzc = calloc((size_t)n * 3, sizeof(float)), *dzd = calloc(n ? n : 1, sizeof(float));
    float *g = malloc(sizeof(float) * n * W), *g2 = malloc(sizeof(float) * n * W), *t = malloc(sizeof(float) * n * W);
    for (uint32_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            float fv = a.f[3 * i + c], x = base[3 * part[i] + c] + T2S_LNSF_ALPHA * fv;
            dzc[3 * i + c] = (x >= 0 && x <= 1) ? T2S_LNSF_ALPHA * dcolour[3 * i + c] * (1 - fv * fv) : 0;
        }
        if (doffset) dzd[i] = T2S_LNSF_DISP_SCALE * doffset[i] * (1 - a.d[i] * a.d[i]);
    }
    dense_bwd(dzc, a.h5c, n, W, 3, p + L->w[6], L->w_ld[6], dp + L->w[6], dp + L->b[6], t);
    relu_bwd(a.h5c, t, (size_t)n * W);
    dense_bwd(t, a.h[4], n, W, W, p + L->w[5], L->w_ld[5], dp + L->w[5], dp + L->b[5], g);
    if (cfg->displacement && doffset) {
        dense_bwd(dzd, a.h5d, n, W, 1, p + L->dw6, L->dw6_ld, dp + L->dw6, dp + L->db6, t);
        relu_bwd(a.h5d, t, (size_t)n * W);
        dense_bwd(t, a.h[4], n, W, W, p + L->dw5, L->dw5_ld, dp + L->dw5, dp + L->db5, g2);
        for (size_t i = 0; i < (size_t)n * W; i++) g[i] += g2[i];
    }
    for (int k = 4; k >= 2; k--) {
        relu_bwd(a.h[k], g, (size_t)n * W);
        dense_bwd(g, a.h[k - 1], n, W, W, p + L->w[k], L->w_ld[k], dp + L->w[k], dp + L->b[k], g2);
        float *s = g; g = g2; g2 = s;
    }
    relu_bwd(a.h[1], g, (size_t)n * W);
    dense_bwd(g, a.x0, n, T2S_LNSF_IN, W, p + L->w[1], L->w_ld[1], dp + L->w[1], dp + L->b[1], NULL);
    for (uint32_t i = 0; i < n; i++)
        for (int k = 0; k < W; k++) dp[L->emb + (size_t)part[i] * W + k] += g[(size_t)i * W + k];
    free(dzc); free(dzd); free(g); free(g2); free(t);
    free_act(&a);
}

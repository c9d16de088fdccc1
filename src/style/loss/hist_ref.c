/* Plain C reference of the histogram loss (src/style/loss/hist.h), double precision, written
 * straight from the formula: tests and the bench compare the device against it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "style/loss/hist.h"

#define NB T2S_HIST_BINS

static double centre(int i) { return -3.0 + 6.0 * i / 63.0; }
static double kern(double d) { return 1.0 / (1.0 + d * d / (T2S_HIST_SIGMA * T2S_HIST_SIGMA)); }
static double kern_d(double d) /* dk/dd */
{
    double k = kern(d);
    return -2.0 * d / (T2S_HIST_SIGMA * T2S_HIST_SIGMA) * k * k;
}
static double clamp01(double x) { return x < 0 ? 0 : x > 1 ? 1 : x; }

typedef struct px_feat { double rgb[3], iy, m, u[3], v[3]; } px_feat;

static void features(const t2s_hist_desc *d, const float *images, const float *mask, uint32_t b, uint64_t p, px_feat *f)
{
    uint64_t hw = (uint64_t)d->width * d->height;
    for (int c = 0; c < 3; c++) f->rgb[c] = clamp01(images[(b * 3 + c) * hw + p]);
    f->iy = sqrt(f->rgb[0] * f->rgb[0] + f->rgb[1] * f->rgb[1] + f->rgb[2] * f->rgb[2] + T2S_HIST_EPS);
    f->m = mask ? mask[b * hw + p] : 1.0;
    double l[3];
    for (int c = 0; c < 3; c++) l[c] = log(f->rgb[c] + T2S_HIST_EPS);
    f->u[0] = l[0] - l[1]; f->v[0] = l[0] - l[2];
    f->u[1] = l[1] - l[0]; f->v[1] = l[1] - l[2];
    f->u[2] = l[2] - l[0]; f->v[2] = l[2] - l[1];
}

t2s_status t2s_hist_ref(const t2s_hist_desc *d, const float *images, const float *mask, const float *target,
                        float *hist, float *loss, float grad_scale, float *dimages)
{
    uint64_t hw = (uint64_t)d->width * d->height;
    uint32_t n_hist = d->pooled ? 1 : d->batch, per = d->pooled ? d->batch : 1;
    double *A = malloc(sizeof(double) * T2S_HIST_SIZE), *G = malloc(sizeof(double) * T2S_HIST_SIZE);
    if (!A || !G) {
        free(A), free(G);
        return T2S_NOMEM("malloc(histogram scratch)");
    }
    double ku[NB], kv[NB], kud[NB], kvd[NB];
    if (dimages) memset(dimages, 0, sizeof(float) * d->batch * 3 * hw);
    for (uint32_t h = 0; h < n_hist; h++) {
        memset(A, 0, sizeof(double) * T2S_HIST_SIZE);
        for (uint32_t b = h * per; b < (h + 1) * per; b++)
            for (uint64_t p = 0; p < hw; p++) {
                px_feat f;
                features(d, images, mask, b, p, &f);
                double w = f.iy * f.m;
                for (int c = 0; c < 3; c++) {
                    for (int i = 0; i < NB; i++) ku[i] = w * kern(f.u[c] - centre(i)), kv[i] = kern(f.v[c] - centre(i));
                    double *Ac = A + c * NB * NB;
                    for (int i = 0; i < NB; i++)
                        for (int j = 0; j < NB; j++) Ac[i * NB + j] += ku[i] * kv[j];
                }
            }
        double S = T2S_HIST_EPS;
        for (int k = 0; k < T2S_HIST_SIZE; k++) S += A[k];
        double D = 0;
        for (int k = 0; k < T2S_HIST_SIZE; k++) {
            double H = A[k] / S;
            hist[(uint64_t)h * T2S_HIST_SIZE + k] = (float)H;
            if (target) D += (sqrt(H) - sqrt(target[k])) * (sqrt(H) - sqrt(target[k]));
        }
        if (!target) continue;
        if (loss) loss[h] = (float)(sqrt(D) / sqrt(2.0));
        if (!dimages) continue;
        /* dL/dH_k, then through the normalisation H = A/S */
        double gh_h = 0;
        for (int k = 0; k < T2S_HIST_SIZE; k++) {
            double H = A[k] / S;
            G[k] = D > 0 && H > 0 ? grad_scale * (sqrt(H) - sqrt(target[k])) / (sqrt(2.0) * sqrt(D) * 2.0 * sqrt(H)) : 0;
            gh_h += G[k] * H;
        }
        for (int k = 0; k < T2S_HIST_SIZE; k++) G[k] = (G[k] - gh_h) / S;
        for (uint32_t b = h * per; b < (h + 1) * per; b++)
            for (uint64_t p = 0; p < hw; p++) {
                px_feat f;
                features(d, images, mask, b, p, &f);
                double w = f.iy * f.m, dw = 0, du[3], dv[3];
                for (int c = 0; c < 3; c++) {
                    for (int i = 0; i < NB; i++) {
                        ku[i] = kern(f.u[c] - centre(i)), kud[i] = kern_d(f.u[c] - centre(i));
                        kv[i] = kern(f.v[c] - centre(i)), kvd[i] = kern_d(f.v[c] - centre(i));
                    }
                    const double *Gc = G + c * NB * NB;
                    du[c] = dv[c] = 0;
                    for (int i = 0; i < NB; i++)
                        for (int j = 0; j < NB; j++) {
                            double g = Gc[i * NB + j];
                            dw += g * ku[i] * kv[j];
                            du[c] += g * w * kud[i] * kv[j];
                            dv[c] += g * w * ku[i] * kvd[j];
                        }
                }
                double dl[3] = {du[0] + dv[0] - du[1] - du[2], -du[0] + du[1] + dv[1] - dv[2],
                                -dv[0] - dv[1] + du[2] + dv[2]};
                for (int c = 0; c < 3; c++) {
                    float raw = images[(b * 3 + c) * hw + p];
                    double g = dw * f.m * f.rgb[c] / f.iy + dl[c] / (f.rgb[c] + T2S_HIST_EPS);
                    dimages[(b * 3 + c) * hw + p] = raw >= 0 && raw <= 1 ? (float)g : 0.0f;
                }
            }
    }
    free(A);
    free(G);
    return T2S_OK;
}

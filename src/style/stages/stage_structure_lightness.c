/* Lightness for stage 1 (stage_structure.h): the L* distributions the lightness term compares,
 * and the median L*C*h of a set of pixels that the log records for every pick. The histogram
 * terms compare chromaticity only (HistoGAN's log-chroma histogram): a near-black maroon and a
 * light ochre of the same hue score alike, so without this term a dark pick in the wall's hue
 * cost nothing. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/colour.h"
#include "style/stages/stage_structure.h"

void structure_lstar_add(float *hist, float lstar, float w)
{
    int b = (int)(lstar * (LSTAR_BINS / 100.0f));
    hist[b < 0 ? 0 : b >= LSTAR_BINS ? LSTAR_BINS - 1 : b] += w;
}

void structure_lstar_normalise(float *hist)
{
    double sum = 0;
    for (int b = 0; b < LSTAR_BINS; b++) sum += hist[b];
    if (sum > 0)
        for (int b = 0; b < LSTAR_BINS; b++) hist[b] = (float)(hist[b] / sum);
}

/* The earth mover's (W1) distance of two normalised L* histograms, in L* units / 100: the mean
 * lightness shift that turns one into the other, so 0.3 is a wall 30 L* too dark (or light). */
double structure_lightness_loss(const float *a, const float *b)
{
    double ca = 0, cb = 0, d = 0;
    for (int k = 0; k < LSTAR_BINS; k++) {
        ca += a[k], cb += b[k];
        d += fabs(ca - cb);
    }
    return d / LSTAR_BINS;
}

static int float_cmp(const void *x, const void *y)
{
    const float a = *(const float *)x, b = *(const float *)y;
    return a < b ? -1 : a > b;
}

static float median_of(float *v, size_t n)
{
    qsort(v, n, sizeof *v, float_cmp);
    return n % 2 ? v[n / 2] : 0.5f * (v[n / 2 - 1] + v[n / 2]);
}

t2s_status structure_lab_list_add(structure_lab_list *l, const float lin[3])
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 4096;
        float *v = realloc(l->lab, sizeof(float) * 3 * cap);
        if (!v) return T2S_NOMEM("realloc(L*a*b* list)");
        l->lab = v, l->cap = cap;
    }
    t2s_linear_to_lab(lin, l->lab + 3 * l->n++);
    return T2S_OK;
}

/* The median L*, and the chroma and hue of the median a* and b* (a hue's median over a circle
 * is not defined; the medians of a* and b* are, and for one surface's pixels they agree with a
 * person's reading of its hue). lch: L*, C*, h in degrees 0..360. Empty: all 0. */
t2s_status structure_lab_list_lch(structure_lab_list *l, float lch[3])
{
    lch[0] = lch[1] = lch[2] = 0;
    if (l->n == 0) return T2S_OK;
    float *v = malloc(sizeof(float) * l->n);
    if (!v) return T2S_NOMEM("allocation");
    float med[3];
    for (int k = 0; k < 3; k++) {
        for (size_t i = 0; i < l->n; i++) v[i] = l->lab[3 * i + k];
        med[k] = median_of(v, l->n);
    }
    free(v);
    float h = atan2f(med[2], med[1]) * (float)(180.0 / 3.14159265358979323846);
    lch[0] = med[0], lch[1] = hypotf(med[1], med[2]), lch[2] = h < 0 ? h + 360.0f : h;
    return T2S_OK;
}

void structure_lab_list_free(structure_lab_list *l)
{
    free(l->lab);
    memset(l, 0, sizeof *l);
}

/* The fine lightness contrast of a surface (surface_contrast.h): local means from summed-area
 * tables, so the cost does not grow with the box, and the quantile by selection, not sorting. */
#include "style/loss/surface_contrast.h"

#include <math.h>
#include <stdlib.h>

#include "core/colour.h"
#include "io/image.h"

float t2s_srgb_lstar(float r, float g, float b)
{
    float lin[3] = { t2s_srgb_to_linear(r), t2s_srgb_to_linear(g), t2s_srgb_to_linear(b) }, lab[3];
    t2s_linear_to_lab(lin, lab);
    return lab[0];
}

/* sum over the box [x0,x1) x [y0,y1) of a (w+1)-wide summed-area table */
static double box(const double *sat, uint32_t w, uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1)
{
    const size_t s = (size_t)w + 1;
    return sat[y1 * s + x1] - sat[y0 * s + x1] - sat[y1 * s + x0] + sat[y0 * s + x0];
}

static t2s_status push(t2s_contrast_acc *a, float v)
{
    if (a->n == a->cap) {
        uint64_t cap = a->cap ? 2 * a->cap : 4096;
        float *d = realloc(a->d, sizeof(float) * cap);
        if (!d) return T2S_NOMEM("realloc(contrast differences)");
        a->d = d, a->cap = cap;
    }
    a->d[a->n++] = v;
    return T2S_OK;
}

t2s_status t2s_contrast_add(t2s_contrast_acc *a, const float *lstar, const float *mask, uint32_t w, uint32_t h,
                            uint32_t r, double min_cover)
{
    const size_t s = (size_t)w + 1;
    double *cnt = calloc(s * (h + 1), sizeof *cnt), *sum = calloc(s * (h + 1), sizeof *sum);
    t2s_status st = cnt && sum ? T2S_OK : T2S_NOMEM("calloc(summed-area tables)");
    for (uint32_t y = 0; st == T2S_OK && y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            size_t p = (size_t)y * w + x;
            double m = mask[p] > 0.5f ? 1.0 : 0.0;
            cnt[(y + 1) * s + x + 1] = m + cnt[y * s + x + 1] + cnt[(y + 1) * s + x] - cnt[y * s + x];
            sum[(y + 1) * s + x + 1] = m * lstar[p] + sum[y * s + x + 1] + sum[(y + 1) * s + x] - sum[y * s + x];
        }
    const double area = (double)(2 * r + 1) * (2 * r + 1);
    for (uint32_t y = 0; st == T2S_OK && y < h; y++)
        for (uint32_t x = 0; x < w && st == T2S_OK; x++) {
            size_t p = (size_t)y * w + x;
            if (!(mask[p] > 0.5f)) continue;
            uint32_t x0 = x > r ? x - r : 0, y0 = y > r ? y - r : 0;
            uint32_t x1 = x + r + 1 < w ? x + r + 1 : w, y1 = y + r + 1 < h ? y + r + 1 : h;
            double k = box(cnt, w, x0, y0, x1, y1);
            if (k < min_cover * area) continue; /* near the surface's outline or the image's edge */
            double d = lstar[p] - box(sum, w, x0, y0, x1, y1) / k;
            st = push(a, (float)(d < 0 ? -d : d));
        }
    free(cnt), free(sum);
    return st;
}

static int cmp_float(const void *a, const void *b)
{
    const float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

#define CLEAN_DEVIATIONS 3.0f
#define CLEAN_MIN_SIGMA 1.0f
#define CLEAN_MAX_OUTLIERS 0.10

t2s_status t2s_contrast_clean_mask(const float *lstar, float *mask, uint32_t w, uint32_t h, uint64_t *kept)
{
    const size_t n = (size_t)w * h;
    float *inner = malloc(sizeof(float) * (n ? n : 1)), *v = malloc(sizeof(float) * (n ? n : 1));
    if (!inner || !v) {
        free(inner), free(v);
        return T2S_NOMEM("malloc(contrast mask)");
    }
    size_t m = 0;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            int in = mask[(size_t)y * w + x] > 0.5f;
            for (int dy = -1; in && dy <= 1; dy++)
                for (int dx = -1; in && dx <= 1; dx++) {
                    const int64_t xx = (int64_t)x + dx, yy = (int64_t)y + dy;
                    if (xx >= 0 && yy >= 0 && xx < w && yy < h && !(mask[(size_t)yy * w + (size_t)xx] > 0.5f)) in = 0;
                }
            inner[(size_t)y * w + x] = in ? 1.0f : 0.0f;
            if (in) v[m++] = lstar[(size_t)y * w + x];
        }
    float med = 0, sigma = CLEAN_MIN_SIGMA;
    if (m) {
        qsort(v, m, sizeof *v, cmp_float);
        med = v[m / 2];
        for (size_t i = 0; i < m; i++) v[i] = fabsf(v[i] - med);
        qsort(v, m, sizeof *v, cmp_float);
        if (1.4826f * v[m / 2] > sigma) sigma = 1.4826f * v[m / 2];
    }
    size_t outliers = 0;
    for (size_t p = 0; p < n; p++) outliers += inner[p] > 0 && fabsf(lstar[p] - med) > CLEAN_DEVIATIONS * sigma;
    const int trim = (double)outliers <= CLEAN_MAX_OUTLIERS * (double)m; /* more are the surface's own pattern */
    uint64_t k = 0;
    for (size_t p = 0; p < n; p++) {
        mask[p] = inner[p] > 0 && (!trim || fabsf(lstar[p] - med) <= CLEAN_DEVIATIONS * sigma) ? 1.0f : 0.0f;
        k += mask[p] > 0;
    }
    free(inner), free(v);
    if (kept) *kept = k;
    return T2S_OK;
}

/* Hoare selection: the k-th smallest of v[0..n), the array partly reordered. Deterministic
 * (middle pivot). */
static float select_kth(float *v, int64_t n, int64_t k)
{
    int64_t lo = 0, hi = n - 1;
    while (lo < hi) {
        const float pivot = v[lo + (hi - lo) / 2];
        int64_t i = lo, j = hi;
        while (i <= j) {
            while (v[i] < pivot) i++;
            while (v[j] > pivot) j--;
            if (i <= j) {
                float t = v[i];
                v[i++] = v[j], v[j--] = t;
            }
        }
        /* now v[lo..j] <= pivot <= v[i..hi], and anything between equals the pivot */
        if (k <= j) hi = j;
        else if (k >= i) lo = i;
        else return v[k];
    }
    return v[k];
}

double t2s_contrast_quantile(t2s_contrast_acc *a, double q)
{
    if (a->n == 0) return 0.0;
    int64_t k = (int64_t)(q * (double)(a->n - 1));
    if (k < 0) k = 0;
    if (k >= (int64_t)a->n) k = (int64_t)a->n - 1;
    return select_kth(a->d, (int64_t)a->n, k);
}

void t2s_contrast_acc_free(t2s_contrast_acc *a)
{
    free(a->d);
    *a = (t2s_contrast_acc){ 0 };
}

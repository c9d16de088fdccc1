#include "style/services/hue.h"

#include <math.h>
#include <string.h>

/* HSV hue bin of an sRGB colour, or -1 when it is too grey or dark to have one. */
static int hue_bin(float r, float g, float b)
{
    float mx = fmaxf(r, fmaxf(g, b)), mn = fminf(r, fminf(g, b)), d = mx - mn;
    if (mx < 0.1f || d / mx < 0.2f) return -1;
    float h;
    if (mx == r) h = fmodf((g - b) / d + 6.0f, 6.0f);
    else if (mx == g) h = (b - r) / d + 2.0f;
    else h = (r - g) / d + 4.0f;
    int bin = (int)(h / 6.0f * STZ_HUE_BINS);
    return bin < 0 ? 0 : bin >= STZ_HUE_BINS ? STZ_HUE_BINS - 1 : bin;
}

static float normalise(float hist[STZ_HUE_BINS], uint64_t chromatic, uint64_t total)
{
    for (int i = 0; i < STZ_HUE_BINS; i++) hist[i] = chromatic ? hist[i] / (float)chromatic : 0.0f;
    return total ? (float)chromatic / (float)total : 0.0f;
}

float stz_hue_hist_image(const t2s_image *img, float hist[STZ_HUE_BINS])
{
    memset(hist, 0, sizeof(float) * STZ_HUE_BINS);
    uint64_t n = (uint64_t)img->w * img->h, chromatic = 0;
    for (uint64_t i = 0; i < n; i++) {
        int b = hue_bin(img->px[4 * i], img->px[4 * i + 1], img->px[4 * i + 2]);
        if (b >= 0) hist[b] += 1, chromatic++;
    }
    return normalise(hist, chromatic, n);
}

float stz_hue_hist_planar(const float *planar, const float *mask, uint32_t w, uint32_t h, float hist[STZ_HUE_BINS])
{
    memset(hist, 0, sizeof(float) * STZ_HUE_BINS);
    const uint64_t plane = (uint64_t)w * h;
    uint64_t covered = 0, chromatic = 0;
    for (uint64_t i = 0; i < plane; i++) {
        if (mask && mask[i] < 0.99f) continue;
        covered++;
        int b = hue_bin(planar[i], planar[plane + i], planar[2 * plane + i]);
        if (b >= 0) hist[b] += 1, chromatic++;
    }
    return normalise(hist, chromatic, covered);
}

float stz_hue_outside(const float object[STZ_HUE_BINS], const float target[STZ_HUE_BINS])
{
    float outside = 0;
    for (int i = 0; i < STZ_HUE_BINS; i++) {
        float near = target[i] + target[(i + 1) % STZ_HUE_BINS] + target[(i + STZ_HUE_BINS - 1) % STZ_HUE_BINS];
        if (near < 0.005f) outside += object[i];
    }
    return outside;
}

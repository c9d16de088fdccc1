/* The target's structure surfaces (services/target_surfaces.h). */
#include "style/services/target_surfaces.h"

#include <math.h>
#include <stdlib.h>

#include "core/colour.h"

/* Where each class appears in the target, as fractions of its height from the top: the floor
 * is its bottom 30 %, the walls the band from 25 % to 60 %, the ceiling its top 20 %.
 * A photograph taken at eye height with a level camera puts the horizon near the middle: the
 * floor fills the bottom third and the walls the middle, and the ceiling, when it shows at all,
 * only the top edge (above it is more wall, a harmless stand-in for a light ceiling). An
 * equirectangular panorama has the horizon exactly at 50 %, the ceiling above about 25-30 % and
 * the floor below about 62-70 % for a camera at 1.2-1.6 m in an ordinary room. The fractions
 * keep inside both: the gaps between them (20-25 %, 60-70 %) are where a ceiling line, the
 * furniture standing on the floor or a skirting board would mix two surfaces. */
static const float region_band[3][2] = {
    { 0.70f, 1.00f }, /* floor */
    { 0.25f, 0.60f }, /* walls */
    { 0.00f, 0.20f }, /* ceiling */
};

/* Class r's band of the target (a view into its pixels). */
t2s_image stz_target_band(const t2s_image *t, int r)
{
    uint32_t y0 = (uint32_t)floorf(region_band[r][0] * (float)t->h), y1 = (uint32_t)ceilf(region_band[r][1] * (float)t->h);
    if (y1 > t->h) y1 = t->h;
    if (y1 <= y0) y0 = y1 > 0 ? y1 - 1 : 0, y1 = y0 + 1; /* a target a few pixels high */
    return (t2s_image){ .w = t->w, .h = y1 - y0, .px = t->px + 4 * (size_t)y0 * t->w, .srgb = t->srgb };
}

static float lab_d2(const float *a, const float *b)
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

/* The surface inside a band: its dominant colour family. A band is not all floor (or wall): a
 * rug, a sofa, a window or a door stand in front of it, and a histogram of the whole band
 * would reward the multicoloured candidates (a terrazzo whose chips match the rug and the
 * pouf). The surface is taken to be the band's most common colour, with the colours near it:
 * the mode of the band's pixels in CIE L*a*b* (the sample with the most others within
 * SURF_MODE_DE, on a grid of about 64 x 64; the first in scan order on ties, so it is
 * deterministic), refined to the mean of those neighbours, and then every pixel within
 * SURF_KEEP_DE of it. Lightness counts half (SURF_L_WEIGHT): across one wall or floor the
 * light changes the lightness far more than the hue. mask: n pixels, 1 on the surface;
 * returns the share kept. */
enum { SURF_GRID = 64 };
#define SURF_MODE_DE 10.0f
#define SURF_KEEP_DE 15.0f
#define SURF_L_WEIGHT 0.5f

t2s_status stz_surface_mask(const t2s_image *band, float *mask, double *share, float mode_lab[3], float mode_rgb[3])
{
    const uint32_t w = band->w, h = band->h, n = w * h;
    const uint32_t sx = w / SURF_GRID ? w / SURF_GRID : 1, sy = h / SURF_GRID ? h / SURF_GRID : 1;
    float *lab = malloc(sizeof(float) * 3 * n);
    if (!lab) return T2S_NOMEM("allocation");
    for (uint32_t p = 0; p < n; p++) {
        float lin[3];
        for (int k = 0; k < 3; k++) lin[k] = t2s_srgb_to_linear(band->px[4 * p + k]);
        t2s_linear_to_lab(lin, lab + 3 * p);
        lab[3 * p] *= SURF_L_WEIGHT;
    }
    const float mode_d2 = SURF_MODE_DE * SURF_MODE_DE, keep_d2 = SURF_KEEP_DE * SURF_KEEP_DE;
    uint32_t best = 0, best_n = 0;
    for (uint32_t y = 0; y < h; y += sy)
        for (uint32_t x = 0; x < w; x += sx) {
            uint32_t cnt = 0;
            for (uint32_t y2 = 0; y2 < h; y2 += sy)
                for (uint32_t x2 = 0; x2 < w; x2 += sx) cnt += lab_d2(lab + 3 * (y * w + x), lab + 3 * (y2 * w + x2)) <= mode_d2;
            if (cnt > best_n) best_n = cnt, best = y * w + x;
        }
    double sum[3] = { 0, 0, 0 }, rgb[3] = { 0, 0, 0 }, cnt = 0, kept = 0;
    for (uint32_t p = 0; p < n; p++)
        if (lab_d2(lab + 3 * best, lab + 3 * p) <= mode_d2) {
            for (int k = 0; k < 3; k++) sum[k] += lab[3 * p + k], rgb[k] += t2s_srgb_to_linear(band->px[4 * p + k]);
            cnt++;
        }
    if (mode_rgb)
        for (int k = 0; k < 3; k++) mode_rgb[k] = (float)(rgb[k] / cnt);
    const float mode[3] = { (float)(sum[0] / cnt), (float)(sum[1] / cnt), (float)(sum[2] / cnt) }; /* cnt >= 1: best itself */
    for (uint32_t p = 0; p < n; p++) {
        mask[p] = lab_d2(mode, lab + 3 * p) <= keep_d2 ? 1.0f : 0.0f;
        kept += mask[p];
    }
    free(lab);
    *share = kept / n;
    if (mode_lab) mode_lab[0] = mode[0] / SURF_L_WEIGHT, mode_lab[1] = mode[1], mode_lab[2] = mode[2];
    return T2S_OK;
}

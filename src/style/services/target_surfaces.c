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
 * rug, a sofa, a fireplace, a window or a door stand in front of it, and a histogram of the whole
 * band would reward the multicoloured candidates (a terrazzo whose chips match the rug and the
 * pouf). The surface is taken to be the band's most common colour, with the colours near it:
 * the mode of the band's pixels (the sample with the largest weight of others within
 * SURF_MODE_DE, on a grid of about 64 x 64; the first in scan order on ties, so it is
 * deterministic) in a space where light does not move a surface's colour (surface_feature),
 * refined to the weighted mean of those neighbours, and then every pixel within SURF_KEEP_DE of
 * it. In plain L*a*b* (lightness counted half) the mode was often not the surface: a lit wall's
 * chroma grows with its lightness, so an ochre plaster shaded from L* 34 to 66 spread over
 * several clusters, each smaller than the one of the dark things in front of it (near black every
 * hue is within a few units: a fireplace, a bookcase and the shadows between them), and a band
 * with more furniture and shadow than wall gave the walls near-black colours. Each pixel's vote
 * is also weighted by where it is and how it looks:
 *   - its row (row_prior): furniture stands on the floor, so the top of the wall band is mostly
 *     wall and its bottom mostly furniture; the floor band's top holds the furniture's feet and
 *     its bottom the floor nearest the camera;
 *   - its smoothness (SURF_EDGE_L): a pixel on an edge or in fine clutter (books, plants,
 *     picture frames) counts less than one inside a large even region.
 * A surface that really fills its band (black drapes, a white floor) still wins: the weights
 * only move the balance where the band is shared. r: 0 floor, 1 walls, 2 ceiling. mask: n
 * pixels, 1 on the surface; returns the share kept. */
enum { SURF_GRID = 64 };
#define SURF_MODE_DE 10.0f
#define SURF_KEEP_DE 15.0f
#define SURF_L_WEIGHT 0.25f
#define SURF_EDGE_L 8.0f

/* The space the mode is found in: a* and b* divided by L* + 16 (scaled to their size at L* 34),
 * which light does not change (under a brighter or dimmer light L* + 16 and a*, b* all scale
 * with the cube root of the light: a shaded ochre wall keeps one chromaticity from L* 34 to 66,
 * where plain L*a*b* spread it over three clusters and let a dark blob win), and L* counted a
 * quarter, since across one wall the light changes it far more than the hue. */
static void surface_feature(const float lab[3], float out[3])
{
    const float s = 50.0f / (lab[0] + 16.0f);
    out[0] = SURF_L_WEIGHT * lab[0], out[1] = s * lab[1], out[2] = s * lab[2];
}

/* t: 0 at the band's top, 1 at its bottom */
static float row_prior(int r, float t)
{
    if (r == 1) return 1.0f - 0.75f * t;
    if (r == 0) return 0.25f + 0.75f * t;
    return 1.0f;
}

t2s_status stz_surface_mask(const t2s_image *band, int r, float *mask, double *share, float mode_lab[3], float mode_rgb[3])
{
    const uint32_t w = band->w, h = band->h, n = w * h;
    const uint32_t sx = w / SURF_GRID ? w / SURF_GRID : 1, sy = h / SURF_GRID ? h / SURF_GRID : 1;
    float *lab = malloc(sizeof(float) * 3 * n), *wt = malloc(sizeof(float) * n);
    if (!lab || !wt) {
        free(lab), free(wt);
        return T2S_NOMEM("allocation");
    }
    for (uint32_t p = 0; p < n; p++) {
        float lin[3];
        for (int k = 0; k < 3; k++) lin[k] = t2s_srgb_to_linear(band->px[4 * p + k]);
        t2s_linear_to_lab(lin, lab + 3 * p);
    }
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            const uint32_t xl = x ? x - 1 : x, xr = x + 1 < w ? x + 1 : x, yu = y ? y - 1 : y, yd = y + 1 < h ? y + 1 : y;
            const float gx = lab[3 * (y * w + xr)] - lab[3 * (y * w + xl)], gy = lab[3 * (yd * w + x)] - lab[3 * (yu * w + x)];
            const float g2 = (gx * gx + gy * gy) / (SURF_EDGE_L * SURF_EDGE_L);
            wt[y * w + x] = row_prior(r, h > 1 ? (float)y / (float)(h - 1) : 0.0f) / (1.0f + g2);
        }
    float *feat = malloc(sizeof(float) * 3 * n);
    if (!feat) {
        free(lab), free(wt);
        return T2S_NOMEM("allocation");
    }
    for (uint32_t p = 0; p < n; p++) surface_feature(lab + 3 * p, feat + 3 * p);
    const float mode_d2 = SURF_MODE_DE * SURF_MODE_DE, keep_d2 = SURF_KEEP_DE * SURF_KEEP_DE;
    uint32_t best = 0;
    double best_n = -1;
    for (uint32_t y = 0; y < h; y += sy)
        for (uint32_t x = 0; x < w; x += sx) {
            double cnt = 0;
            for (uint32_t y2 = 0; y2 < h; y2 += sy)
                for (uint32_t x2 = 0; x2 < w; x2 += sx)
                    if (lab_d2(feat + 3 * (y * w + x), feat + 3 * (y2 * w + x2)) <= mode_d2) cnt += wt[y2 * w + x2];
            if (cnt > best_n) best_n = cnt, best = y * w + x;
        }
    double sum[3] = { 0, 0, 0 }, rgb[3] = { 0, 0, 0 }, cnt = 0, kept = 0;
    for (uint32_t p = 0; p < n; p++)
        if (lab_d2(feat + 3 * best, feat + 3 * p) <= mode_d2) {
            const double v = wt[p] + 1e-6; /* best itself counts: cnt > 0 */
            for (int k = 0; k < 3; k++) sum[k] += v * lab[3 * p + k], rgb[k] += v * t2s_srgb_to_linear(band->px[4 * p + k]);
            cnt += v;
        }
    if (mode_rgb)
        for (int k = 0; k < 3; k++) mode_rgb[k] = (float)(rgb[k] / cnt);
    const float mode[3] = { (float)(sum[0] / cnt), (float)(sum[1] / cnt), (float)(sum[2] / cnt) };
    float mode_f[3];
    surface_feature(mode, mode_f);
    for (uint32_t p = 0; p < n; p++) {
        mask[p] = lab_d2(mode_f, feat + 3 * p) <= keep_d2 ? 1.0f : 0.0f;
        kept += mask[p];
    }
    free(lab), free(wt), free(feat);
    *share = kept / n;
    if (mode_lab) mode_lab[0] = mode[0], mode_lab[1] = mode[1], mode_lab[2] = mode[2];
    return T2S_OK;
}

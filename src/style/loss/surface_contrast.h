/* How patterned a surface looks in an image: the fine contrast of its lightness.
 *
 * The log-chroma histograms of the structure search see colour, not layout: a plain beige
 * plaster and a beige brick or damask of the same hues score alike, although only one looks
 * like the target's plain wall. This measures what they leave out. For each pixel of the
 * surface: the absolute difference between its CIE L* and the mean L* of the surface's own
 * pixels in the box of radius r around it. Smooth shading and gradients give almost nothing; a
 * pattern of mortar lines, motifs or grain at about the box's scale gives a lot. Only the
 * surface's pixels enter the local means, so its outline (a door, a window, the next wall) adds
 * little, and the contrast is an upper quantile of the differences, not their mean, so the few
 * pixels where a target's surface mask takes in the edge of a picture frame do not decide it. */
#ifndef T2S_STYLE_LOSS_SURFACE_CONTRAST_H
#define T2S_STYLE_LOSS_SURFACE_CONTRAST_H

#include <stdint.h>

#include "core/status.h"

/* The differences of one or more images of a surface, gathered before taking the quantile. */
typedef struct t2s_contrast_acc {
    float *d;
    uint64_t n, cap;
} t2s_contrast_acc;

/* Add the differences of one image. lstar: w*h CIE L* (0-100); mask: w*h weights, a pixel is
 * the surface's when > 0.5. A pixel counts when it is the surface's and at least `min_cover` of
 * its box is. */
t2s_status t2s_contrast_add(t2s_contrast_acc *a, const float *lstar, const float *mask, uint32_t w, uint32_t h,
                            uint32_t r, double min_cover);
/* A photograph's surface mask made fit for measuring its pattern (the target's band: a colour
 * mask, services/target_surfaces.h). A colour mask keeps a surface's colour family over a wide
 * range of lightness, so that a wall in light and shade stays one surface; but resampled to the
 * renders' scale, the edges of what stands in front of it (a picture frame, a mirror's rim, a
 * sideboard) blend into pixels of the wall's hue at other lightnesses, which the mask keeps and
 * which read as pattern. Two robust steps drop them, in place (mask: w*h, 1 kept, 0 not):
 *   - every kept pixel with a pixel outside the mask among its 8 neighbours (the blended rims);
 *   - every kept pixel whose L* is more than 3 robust deviations (1.4826 MAD, at least 1 L*)
 *     from the kept pixels' median, when those are at most 10 % of them: rims are a few per
 *     cent of a band, while a real pattern's light or dark part (mortar, a damask's motifs) is
 *     more, or spreads the surface's L* so that its deviation grows with it and keeps it.
 * *kept (may be NULL): the pixels left. */
t2s_status t2s_contrast_clean_mask(const float *lstar, float *mask, uint32_t w, uint32_t h, uint64_t *kept);
/* The q-quantile (0..1) of the gathered differences (reorders them), 0 when there are none. */
double t2s_contrast_quantile(t2s_contrast_acc *a, double q);
/* Forget the gathered differences, keeping the storage. */
static inline void t2s_contrast_clear(t2s_contrast_acc *a) { a->n = 0; }
void t2s_contrast_acc_free(t2s_contrast_acc *a);

/* CIE L* of one sRGB-encoded pixel (channels in [0,1]). */
float t2s_srgb_lstar(float r, float g, float b);

#endif

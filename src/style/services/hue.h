/* Does an object take hues that the target image does not contain? Hue histograms (36 bins of
 * 10°) over chromatic pixels only (HSV saturation >= 0.2 and value >= 0.1: greys, blacks and
 * whites have no meaningful hue), compared bin by bin. */
#ifndef T2S_STYLE_SERVICES_HUE_H
#define T2S_STYLE_SERVICES_HUE_H

#include <stdint.h>

#include "io/image.h"

enum { STZ_HUE_BINS = 36 };

/* Normalised hue histogram of an sRGB image's chromatic pixels; returns their fraction of all pixels. */
float stz_hue_hist_image(const t2s_image *srgb, float hist[STZ_HUE_BINS]);
/* The same for a planar 3 x h x w sRGB render, over pixels fully covered by the mesh (mask >= 0.99). */
float stz_hue_hist_planar(const float *planar, const float *mask, uint32_t w, uint32_t h, float hist[STZ_HUE_BINS]);
/* Share of the object's chromatic pixels in hue bins where the target (and its two neighbour
 * bins) holds less than 0.5% of its chromatic pixels. */
float stz_hue_outside(const float object[STZ_HUE_BINS], const float target[STZ_HUE_BINS]);

#endif

/* The target image's dominant colours, and starting colours for the parts drawn from them.
 * Without CLIP, stage 2 leaves every part grey, and a histogram gradient reaches far-away
 * colours only weakly; starting each part at one of the target's own colours (an object's parts
 * at different ones, so they contrast as a designer's would) lets stage 3 refine instead of
 * search. */
#ifndef T2S_STYLE_SERVICES_TARGET_PALETTE_H
#define T2S_STYLE_SERVICES_TARGET_PALETTE_H

#include <stdint.h>

#include "core/status.h"
#include "io/image.h"

enum { STZ_PALETTE_MAX = 16 };

typedef struct stz_target_palette {
    uint32_t n;
    float color[STZ_PALETTE_MAX][3]; /* linear RGB, most frequent first */
    float share[STZ_PALETTE_MAX];    /* fraction of the target's pixels; sums to 1 */
} stz_target_palette;

/* k-means (k <= STZ_PALETTE_MAX) in CIE L*a*b* over the target (sRGB image), seeded by key. */
t2s_status stz_target_palette_compute(const t2s_image *target_srgb, uint32_t k, uint64_t key, stz_target_palette *out);
/* Colours for n_parts parts of one object (largest first by part_weight): drawn by share
 * without replacement while the palette lasts, so parts of one object differ. */
void stz_target_palette_assign(const stz_target_palette *p, uint64_t key, uint32_t n_parts, const float *part_weight,
                               float *colors);

#endif

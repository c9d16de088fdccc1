/* What the target image says about each structure surface, for the stage-1 search and the room
 * service: where in the target each class appears (its band) and which of the band's pixels
 * are the surface itself (its dominant colour family), with that colour. */
#ifndef T2S_STYLE_SERVICES_TARGET_SURFACES_H
#define T2S_STYLE_SERVICES_TARGET_SURFACES_H

#include "core/status.h"
#include "io/image.h"

/* Class r's band of the target (0 floor, 1 walls, 2 ceiling): a view into its pixels, not a
 * copy (the bands: services/target_surfaces.c). */
t2s_image stz_target_band(const t2s_image *target, int r);
/* The surface inside class r's band (sRGB): mask (w*h) 1 on it; *share: the part of the band
 * kept; mode_lab (may be NULL): its CIE L*a*b*; mode_rgb (may be NULL): its mean linear RGB. */
t2s_status stz_surface_mask(const t2s_image *band, int r, float *mask, double *share, float mode_lab[3], float mode_rgb[3]);

#endif

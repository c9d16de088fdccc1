/* CIE colour arithmetic shared by the layers that compare colours (part discovery merges
 * super-segments whose colours are close; its oracle test mode in geom does the same). */
#ifndef T2S_CORE_COLOUR_H
#define T2S_CORE_COLOUR_H

/* linear sRGB (D65) -> XYZ -> L*a*b* (D65 white); negative channels count as 0 */
void t2s_linear_to_lab(const float rgb[3], float lab[3]);
/* CIE76 ΔE between two linear-RGB colours */
float t2s_delta_e76(const float a[3], const float b[3]);
/* The i-th of a sequence of distinct linear-RGB colours (golden-ratio hue steps, alternating
 * value): any two of the first 32 are more than 10 ΔE apart. */
void t2s_distinct_colour(unsigned i, float rgb[3]);

#endif

/* Still renders for the output directory (before/after scene poses, object and part views):
 * a mesh with per-vertex linear colours, n views, one submission, sRGB images back on the host. */
#ifndef T2S_STYLE_SERVICES_STILLS_H
#define T2S_STYLE_SERVICES_STILLS_H

#include "io/image.h"
#include "render/render.h"

/* col: nv*3 linear. images: n_views*3*size*size planar sRGB (malloc'd); mask may be NULL or
 * receives n_views*size*size coverage (malloc'd). ss: supersampling factor. */
t2s_status stz_render_stills(gpu_ctx *g, const t2s_mesh *m, const float *col, const t2s_render_view *views,
                             uint32_t n_views, uint32_t size, uint32_t ss, float **images, float **mask);
/* View b of a planar batch as an sRGB image (for PNG writing). */
t2s_status stz_planar_to_image(const float *planar, uint32_t b, uint32_t w, uint32_t h, t2s_image *out);
/* Write view b of a planar batch to a PNG. */
t2s_status stz_write_planar_png(const char *path, const float *planar, uint32_t b, uint32_t w, uint32_t h);

#endif

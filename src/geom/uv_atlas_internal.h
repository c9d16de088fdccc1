/* Internal to the UV atlas (src/geom/uv_*.c): charts as cut and flattened, and the packer. */
#ifndef T2S_GEOM_UV_ATLAS_INTERNAL_H
#define T2S_GEOM_UV_ATLAS_INTERNAL_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef struct t2s_uv_chart {
    uint32_t n_faces;
    uint32_t *faces;         /* input face ids, ascending */
    uint32_t *corner_vert;   /* 3 * n_faces: chart-local vertex of each face corner */
    uint32_t nv;
    double *uv;              /* nv * 2, in [0,w] x [0,h]; metres, or texels when fixed_texels */
    double w, h;             /* w >= h */
    double area;             /* 3D area (= uv area), m^2 */
    int fixed_texels;        /* zero-area faces laid out at one texel each, not scaled */
} t2s_uv_chart;

typedef struct t2s_uv_charts {
    t2s_uv_chart *c;
    uint32_t n, cap;
} t2s_uv_charts;

/* Cut m into charts (never across part_of_face, may be NULL), each flattened counter-clockwise
 * with the faces' winding, scaled to its 3D area and turned to its smallest bounding rectangle. */
t2s_status t2s_uv_charts_build(const t2s_mesh *m, const uint32_t *part_of_face, t2s_uv_charts *out);
void t2s_uv_charts_free(t2s_uv_charts *s);

/* Orient chart-local points: turn them so that their smallest-area bounding rectangle is axis
 * aligned, then move them to [0,w] x [0,h]. */
void t2s_uv_orient_min_rect(double *uv, uint32_t n, double *w, double *h);

typedef struct t2s_uv_place {
    uint32_t x, y;           /* texel of the box's lower left corner */
    int rotated;             /* 1: the chart is turned by 90 degrees in its box */
    double offset;           /* texels from the box corner to the chart's [0,0] */
} t2s_uv_place;

/* Pack the charts into a size x size texture with gutter empty texels between any two charts'
 * texels (and half of it at the texture border), at the largest common scale (texels per
 * metre, *scale) that fits. T2S_E_INPUT when they cannot fit at any scale. */
t2s_status t2s_uv_pack(const t2s_uv_charts *charts, uint32_t size, uint32_t gutter, double *scale,
                       t2s_uv_place *place);

/* One packing of the charts by their shape at this scale (uv_pack_shape.c); 0 when they do
 * not all fit. */
int t2s_uv_pack_shapes(const t2s_uv_charts *charts, uint32_t size, uint32_t gutter, double scale, t2s_uv_place *place);

#endif

/* Is a mesh's UV set a usable texture layout (see uv_atlas.h)? Overlap is tested by
 * rasterising every triangle at texel centres in exact fixed point with a tie rule that gives
 * a sample on a shared edge or vertex to exactly one triangle: any sample covered twice is an
 * overlap. */
#include <math.h>
#include <stdlib.h>

#include "geom/uv_atlas.h"

#define SUB 256 /* fixed-point steps per texel */

/* Edge a->b owns the samples on it when it points up, or left when horizontal (antisymmetric:
 * of two triangles sharing the edge in opposite directions exactly one owns them). */
static int owns(int64_t ax, int64_t ay, int64_t bx, int64_t by) { return by > ay || (by == ay && bx < ax); }

int t2s_uv_layout_valid(const t2s_mesh *m, uint32_t res)
{
    if (!m || !m->uv || !m->tri || res == 0 || res > 16384) return 0;
    for (size_t i = 0; i < 2 * (size_t)m->nv; i++)
        if (!isfinite(m->uv[i]) || m->uv[i] < 0.0f || m->uv[i] > 1.0f) return 0;
    for (uint32_t f = 0; f < m->nf; f++)
        for (int k = 0; k < 3; k++)
            if (m->tri[3 * f + k] >= m->nv) return 0;
    uint8_t *hit = calloc((size_t)res * res, 1);
    if (!hit) return 0;
    int ok = 1;
    const double q = (double)res * SUB;
    for (uint32_t f = 0; f < m->nf && ok; f++) {
        const float *a = m->uv + 2 * m->tri[3 * f], *b = m->uv + 2 * m->tri[3 * f + 1], *c = m->uv + 2 * m->tri[3 * f + 2];
        double area = ((double)b[0] - a[0]) * ((double)c[1] - a[1]) - ((double)b[1] - a[1]) * ((double)c[0] - a[0]);
        if (area == 0.0) {
            ok = 0;
            break;
        }
        int64_t x[3] = {llround(a[0] * q), llround(b[0] * q), llround(c[0] * q)};
        int64_t y[3] = {llround(a[1] * q), llround(b[1] * q), llround(c[1] * q)};
        int64_t fixed_area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
        if (fixed_area == 0) continue; /* thinner than the grid: covers no sample */
        if (fixed_area < 0) { /* counter-clockwise from here on */
            int64_t t = x[1];
            x[1] = x[2], x[2] = t;
            t = y[1];
            y[1] = y[2], y[2] = t;
        }
        int64_t lx = x[0], hx = x[0], ly = y[0], hy = y[0];
        for (int k = 1; k < 3; k++) {
            lx = x[k] < lx ? x[k] : lx, hx = x[k] > hx ? x[k] : hx;
            ly = y[k] < ly ? y[k] : ly, hy = y[k] > hy ? y[k] : hy;
        }
        /* samples (i + 0.5) * SUB inside [lx, hx] */
        int64_t i0 = (lx - SUB / 2 + SUB - 1) / SUB, i1 = (hx - SUB / 2) / SUB;
        int64_t j0 = (ly - SUB / 2 + SUB - 1) / SUB, j1 = (hy - SUB / 2) / SUB;
        if (lx < SUB / 2) i0 = 0;
        if (ly < SUB / 2) j0 = 0;
        if (i1 >= (int64_t)res) i1 = res - 1;
        if (j1 >= (int64_t)res) j1 = res - 1;
        int own[3];
        for (int k = 0; k < 3; k++) own[k] = owns(x[k], y[k], x[(k + 1) % 3], y[(k + 1) % 3]);
        for (int64_t j = j0; j <= j1 && ok; j++) {
            int64_t py = j * SUB + SUB / 2;
            for (int64_t i = i0; i <= i1; i++) {
                int64_t px = i * SUB + SUB / 2;
                int in = 1;
                for (int k = 0; k < 3 && in; k++) {
                    int64_t ax = x[k], ay = y[k], bx = x[(k + 1) % 3], by = y[(k + 1) % 3];
                    int64_t e = (bx - ax) * (py - ay) - (by - ay) * (px - ax);
                    in = e > 0 || (e == 0 && own[k]);
                }
                if (!in) continue;
                uint8_t *h = &hit[(size_t)j * res + (size_t)i];
                if (*h) {
                    ok = 0;
                    break;
                }
                *h = 1;
            }
        }
    }
    free(hit);
    return ok;
}

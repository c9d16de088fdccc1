/* Chart orientation (smallest bounding rectangle, by rotating calipers over the convex hull) and
 * packing (skyline bottom-left, largest side first, each box tried both ways round), with a
 * bisection for the largest common scale that fits. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/uv_atlas_internal.h"

typedef struct pt { double x, y; } pt;

static int cmp_pt(const void *pa, const void *pb)
{
    const pt *a = pa, *b = pb;
    if (a->x != b->x) return a->x < b->x ? -1 : 1;
    return a->y < b->y ? -1 : a->y > b->y;
}

static double turn(pt o, pt a, pt b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

/* Andrew's monotone chain; hull (counter-clockwise) written to h, returns its size. */
static uint32_t convex_hull(pt *p, uint32_t n, pt *h)
{
    qsort(p, n, sizeof *p, cmp_pt);
    uint32_t k = 0;
    for (uint32_t i = 0; i < n; i++) {
        while (k >= 2 && turn(h[k - 2], h[k - 1], p[i]) <= 0) k--;
        h[k++] = p[i];
    }
    for (uint32_t i = n - 1, t = k + 1; i-- > 0;) {
        while (k >= t && turn(h[k - 2], h[k - 1], p[i]) <= 0) k--;
        h[k++] = p[i];
    }
    return k > 1 ? k - 1 : k;
}

void t2s_uv_orient_min_rect(double *uv, uint32_t n, double *w, double *h)
{
    pt *p = malloc(sizeof(pt) * n), *hull = malloc(sizeof(pt) * (n + 1));
    double best_c = 1, best_s = 0;
    if (p && hull && n >= 3) {
        for (uint32_t i = 0; i < n; i++) p[i] = (pt){uv[2 * i], uv[2 * i + 1]};
        uint32_t m = convex_hull(p, n, hull);
        double best = DBL_MAX;
        for (uint32_t i = 0; i < m; i++) {
            pt a = hull[i], b = hull[(i + 1) % m];
            double dx = b.x - a.x, dy = b.y - a.y, len = sqrt(dx * dx + dy * dy);
            if (!(len > 0)) continue;
            double c = dx / len, s = dy / len;
            double lo0 = DBL_MAX, hi0 = -DBL_MAX, lo1 = DBL_MAX, hi1 = -DBL_MAX;
            for (uint32_t j = 0; j < m; j++) {
                double u = c * hull[j].x + s * hull[j].y, v = -s * hull[j].x + c * hull[j].y;
                lo0 = fmin(lo0, u), hi0 = fmax(hi0, u), lo1 = fmin(lo1, v), hi1 = fmax(hi1, v);
            }
            double area = (hi0 - lo0) * (hi1 - lo1);
            if (area < best * (1 - 1e-9)) {
                best = area;
                best_c = c;
                best_s = s;
            }
        }
    }
    free(p);
    free(hull);
    double lo0 = DBL_MAX, lo1 = DBL_MAX, hi0 = -DBL_MAX, hi1 = -DBL_MAX;
    for (uint32_t i = 0; i < n; i++) {
        double x = uv[2 * i], y = uv[2 * i + 1];
        uv[2 * i] = best_c * x + best_s * y;
        uv[2 * i + 1] = -best_s * x + best_c * y;
        lo0 = fmin(lo0, uv[2 * i]), hi0 = fmax(hi0, uv[2 * i]);
        lo1 = fmin(lo1, uv[2 * i + 1]), hi1 = fmax(hi1, uv[2 * i + 1]);
    }
    for (uint32_t i = 0; i < n; i++) {
        uv[2 * i] -= lo0;
        uv[2 * i + 1] -= lo1;
    }
    *w = n ? hi0 - lo0 : 0;
    *h = n ? hi1 - lo1 : 0;
    if (*h > *w) { /* long side along u: a quarter turn, (u, v) -> (h - v, u), keeps the winding */
        for (uint32_t i = 0; i < n; i++) {
            double u = uv[2 * i];
            uv[2 * i] = *h - uv[2 * i + 1];
            uv[2 * i + 1] = u;
        }
        double t = *w;
        *w = *h;
        *h = t;
    }
}

/* ---- skyline ---- */

typedef struct skyline {
    uint32_t *x, *y, *w; /* segments left to right, covering [0, size) */
    uint32_t n;
    uint32_t size;
} skyline;

/* Lowest top at which a box of bw x bh fits with its left edge on segment i; UINT32_MAX if not. */
static uint32_t fit_at(const skyline *s, uint32_t i, uint32_t bw, uint32_t bh)
{
    uint32_t x = s->x[i];
    if (x + bw > s->size) return UINT32_MAX;
    uint32_t y = 0, left = bw;
    for (uint32_t j = i; left > 0; j++) {
        if (s->y[j] > y) y = s->y[j];
        if (y + bh > s->size) return UINT32_MAX;
        left = s->w[j] >= left ? 0 : left - s->w[j];
    }
    return y;
}

static void place_at(skyline *s, uint32_t i, uint32_t y, uint32_t bw, uint32_t bh)
{
    uint32_t x = s->x[i], end = x + bw;
    /* drop or trim the segments the box covers, then insert it */
    uint32_t j = i;
    while (j < s->n && s->x[j] + s->w[j] <= end) j++;
    uint32_t removed = j - i;
    if (j < s->n && s->x[j] < end) {
        s->w[j] -= end - s->x[j];
        s->x[j] = end;
    }
    /* segments [i, j) replaced by one */
    if (removed == 0) {
        memmove(s->x + i + 1, s->x + i, sizeof(uint32_t) * (s->n - i));
        memmove(s->y + i + 1, s->y + i, sizeof(uint32_t) * (s->n - i));
        memmove(s->w + i + 1, s->w + i, sizeof(uint32_t) * (s->n - i));
        s->n++;
    } else if (removed > 1) {
        memmove(s->x + i + 1, s->x + j, sizeof(uint32_t) * (s->n - j));
        memmove(s->y + i + 1, s->y + j, sizeof(uint32_t) * (s->n - j));
        memmove(s->w + i + 1, s->w + j, sizeof(uint32_t) * (s->n - j));
        s->n -= removed - 1;
    }
    s->x[i] = x;
    s->y[i] = y + bh;
    s->w[i] = bw;
    /* merge equal neighbours */
    for (uint32_t k = i > 0 ? i - 1 : 0; k + 1 < s->n && k <= i + 1;) {
        if (s->y[k] == s->y[k + 1]) {
            s->w[k] += s->w[k + 1];
            memmove(s->x + k + 1, s->x + k + 2, sizeof(uint32_t) * (s->n - k - 2));
            memmove(s->y + k + 1, s->y + k + 2, sizeof(uint32_t) * (s->n - k - 2));
            memmove(s->w + k + 1, s->w + k + 2, sizeof(uint32_t) * (s->n - k - 2));
            s->n--;
        } else k++;
    }
}

typedef struct box { uint32_t w, h, chart; } box;

static int cmp_box(const void *pa, const void *pb)
{
    const box *a = pa, *b = pb;
    uint32_t am = a->w > a->h ? a->w : a->h, bm = b->w > b->h ? b->w : b->h;
    if (am != bm) return am > bm ? -1 : 1;
    uint32_t an = a->w + a->h, bn = b->w + b->h;
    if (an != bn) return an > bn ? -1 : 1;
    return a->chart < b->chart ? -1 : a->chart > b->chart;
}

/* Texels a chart's texels span at this scale (it sits half a texel in from its box corner). */
static uint32_t span(double extent, double scale, int fixed)
{
    if (fixed) return (uint32_t)ceil(extent);
    return (uint32_t)floor(extent * scale + 0.5) + 1;
}

/* 1 when all boxes fit at this scale; place filled then. */
static int try_pack(const t2s_uv_charts *cs, uint32_t size, uint32_t gutter, double scale, box *b, skyline *sk,
                    t2s_uv_place *place)
{
    for (uint32_t i = 0; i < cs->n; i++) {
        const t2s_uv_chart *c = &cs->c[i];
        double w = span(c->w, scale, c->fixed_texels), h = span(c->h, scale, c->fixed_texels);
        if (w + gutter > size || h + gutter > size) return 0;
        b[i] = (box){(uint32_t)w + gutter, (uint32_t)h + gutter, i};
    }
    qsort(b, cs->n, sizeof *b, cmp_box);
    sk->n = 1;
    sk->x[0] = 0;
    sk->y[0] = 0;
    sk->w[0] = size;
    for (uint32_t i = 0; i < cs->n; i++) {
        uint32_t best_top = UINT32_MAX, best_i = 0, best_y = 0;
        int best_rot = 0;
        for (int rot = 0; rot < 2; rot++) {
            uint32_t bw = rot ? b[i].h : b[i].w, bh = rot ? b[i].w : b[i].h;
            if (rot && bw == bh) break;
            for (uint32_t j = 0; j < sk->n; j++) {
                uint32_t y = fit_at(sk, j, bw, bh);
                if (y == UINT32_MAX) continue;
                if (y + bh < best_top || (y + bh == best_top && sk->x[j] < sk->x[best_i])) {
                    best_top = y + bh;
                    best_i = j;
                    best_y = y;
                    best_rot = rot;
                }
            }
        }
        if (best_top == UINT32_MAX) return 0;
        uint32_t bw = best_rot ? b[i].h : b[i].w, bh = best_rot ? b[i].w : b[i].h;
        t2s_uv_place *p = &place[b[i].chart];
        p->x = sk->x[best_i] + gutter / 2;
        p->y = best_y + gutter / 2;
        p->rotated = best_rot;
        p->offset = cs->c[b[i].chart].fixed_texels ? 0.0 : 0.5;
        place_at(sk, best_i, best_y, bw, bh);
    }
    return 1;
}

/* Largest scale at which the charts' bounding boxes fit (skyline). */
static t2s_status pack_rects(const t2s_uv_charts *cs, uint32_t size, uint32_t gutter, double *scale, t2s_uv_place *place)
{
    box *b = malloc(sizeof(box) * (cs->n ? cs->n : 1));
    skyline sk = {malloc(sizeof(uint32_t) * (cs->n + 2)), malloc(sizeof(uint32_t) * (cs->n + 2)),
                  malloc(sizeof(uint32_t) * (cs->n + 2)), 0, size};
    t2s_status st = T2S_OK;
    if (!b || !sk.x || !sk.y || !sk.w) {
        st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        goto out;
    }
    double area = 0, longest = 0;
    for (uint32_t i = 0; i < cs->n; i++)
        if (!cs->c[i].fixed_texels) {
            area += cs->c[i].w * cs->c[i].h;
            longest = fmax(longest, fmax(cs->c[i].w, cs->c[i].h));
        }
    /* no scale can do better than filling the texture with the charts' rectangles alone */
    double hi = area > 0 ? size / sqrt(area) : 1.0, lo = hi * 1e-6;
    if (longest > 0) hi = fmin(hi, size / longest);
    if (!try_pack(cs, size, gutter, lo, b, &sk, place)) {
        st = t2s_fail(T2S_E_INPUT, "uv atlas: %u charts do not fit a %ux%u texture with a %u-texel gutter", cs->n,
                      size, size, gutter);
        goto out;
    }
    if (try_pack(cs, size, gutter, hi, b, &sk, place)) lo = hi;
    else
        for (int it = 0; it < 40 && hi > lo * 1.002; it++) {
            double mid = lo > hi * 1e-3 ? 0.5 * (lo + hi) : sqrt(lo * hi);
            if (try_pack(cs, size, gutter, mid, b, &sk, place)) lo = mid;
            else hi = mid;
        }
    if (!try_pack(cs, size, gutter, lo, b, &sk, place)) st = t2s_fail(T2S_E_RUNTIME, "uv atlas: packing is not repeatable");
    *scale = lo;
out:
    free(b);
    free(sk.x);
    free(sk.y);
    free(sk.w);
    return st;
}

t2s_status t2s_uv_pack(const t2s_uv_charts *cs, uint32_t size, uint32_t gutter, double *scale, t2s_uv_place *place)
{
    double rect_scale = 0;
    T2S_TRY(pack_rects(cs, size, gutter, &rect_scale, place));
    *scale = rect_scale;
    /* by shape: from the rectangles' scale up to where the charts' own area fills the texture */
    double area = 0;
    for (uint32_t i = 0; i < cs->n; i++)
        if (!cs->c[i].fixed_texels) area += cs->c[i].area;
    t2s_uv_place *trial = malloc(sizeof(t2s_uv_place) * (cs->n ? cs->n : 1));
    if (!trial) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    double lo = rect_scale, hi = area > 0 ? size / sqrt(area) : rect_scale;
    if (hi > lo && t2s_uv_pack_shapes(cs, size, gutter, lo, trial)) {
        memcpy(place, trial, sizeof(t2s_uv_place) * cs->n);
        *scale = lo;
        for (int it = 0; it < 8 && hi > lo * 1.005; it++) {
            double mid = 0.5 * (lo + hi);
            if (t2s_uv_pack_shapes(cs, size, gutter, mid, trial)) {
                lo = mid;
                memcpy(place, trial, sizeof(t2s_uv_place) * cs->n);
                *scale = lo;
            } else hi = mid;
        }
    }
    free(trial);
    return T2S_OK;
}

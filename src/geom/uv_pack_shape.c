/* Packing by chart shape: each chart is the set of texels its triangles touch (per row, the span
 * from the first to the last), and it is placed at the lowest, then leftmost, position where it
 * keeps the gutter from everything placed before (an occupancy bitmap that holds every placed
 * chart grown by the gutter). Charts thus nest into each other's bounding rectangles, which is
 * where most of a rectangle packer's waste is. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/uv_atlas_internal.h"

typedef struct spans {
    int32_t *lo, *hi;   /* per row, texels touched from lo to hi; lo > hi: none */
    uint32_t rows, width;
} spans;

/* Texel (i, j)'s square meets the counter-clockwise triangle p (texel units). */
static int square_meets(const double p[3][2], int i, int j)
{
    for (int k = 0; k < 3; k++) {
        const double *a = p[k], *b = p[(k + 1) % 3];
        double ex = b[0] - a[0], ey = b[1] - a[1];
        /* the corner where the edge function is largest */
        double x = i + (ey < 0 ? 1 : 0), y = j + (ex > 0 ? 1 : 0);
        if (ex * (y - a[1]) - ey * (x - a[0]) < 0) return 0;
    }
    return 1;
}

static int chart_spans(const t2s_uv_chart *c, double scale, spans *s)
{
    double k = c->fixed_texels ? 1.0 : scale, off = c->fixed_texels ? 0.0 : 0.5;
    s->rows = (uint32_t)floor(c->h * k + off) + 1;
    s->width = 0;
    s->lo = malloc(sizeof(int32_t) * s->rows);
    s->hi = malloc(sizeof(int32_t) * s->rows);
    if (!s->lo || !s->hi) return 0;
    for (uint32_t r = 0; r < s->rows; r++) s->lo[r] = INT32_MAX, s->hi[r] = -1;
    for (uint32_t f = 0; f < c->n_faces; f++) {
        double p[3][2];
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 2; d++) p[v][d] = c->uv[2 * c->corner_vert[3 * f + v] + d] * k + off;
        int i0 = (int)floor(fmin(p[0][0], fmin(p[1][0], p[2][0]))), i1 = (int)floor(fmax(p[0][0], fmax(p[1][0], p[2][0])));
        int j0 = (int)floor(fmin(p[0][1], fmin(p[1][1], p[2][1]))), j1 = (int)floor(fmax(p[0][1], fmax(p[1][1], p[2][1])));
        if (j1 >= (int)s->rows) j1 = (int)s->rows - 1;
        for (int j = j0 < 0 ? 0 : j0; j <= j1; j++) {
            int first = -1, last = -1;
            for (int i = i0 < 0 ? 0 : i0; i <= i1; i++)
                if (square_meets(p, i, j)) {
                    first = i;
                    break;
                }
            if (first < 0) continue;
            for (int i = i1; i >= first; i--)
                if (square_meets(p, i, j)) {
                    last = i;
                    break;
                }
            if (first < s->lo[j]) s->lo[j] = first;
            if (last > s->hi[j]) s->hi[j] = last;
            if ((uint32_t)last + 1 > s->width) s->width = (uint32_t)last + 1;
        }
    }
    return 1;
}

/* ---- occupancy rows as bitsets ---- */

typedef struct bitmap { uint64_t *bits; uint32_t size, words; } bitmap;

static uint64_t *row_of(const bitmap *b, int32_t y) { return b->bits + (size_t)y * b->words; }

/* First set bit in [a, b] of the row, or -1. */
static int32_t first_set(const uint64_t *row, int32_t a, int32_t b)
{
    for (int32_t w = a >> 6; w <= b >> 6; w++) {
        uint64_t m = row[w];
        if (w == a >> 6) m &= ~0ull << (a & 63);
        if (w == b >> 6 && (b & 63) != 63) m &= (1ull << ((b & 63) + 1)) - 1;
        if (m) return w * 64 + __builtin_ctzll(m);
    }
    return -1;
}

/* First clear bit at or after a in a row of `words` words (words * 64 when none). */
static int32_t first_clear(const uint64_t *row, int32_t a, uint32_t words)
{
    for (int32_t w = a >> 6; w < (int32_t)words; w++) {
        uint64_t m = ~row[w];
        if (w == a >> 6) m &= ~0ull << (a & 63);
        if (m) return w * 64 + __builtin_ctzll(m);
    }
    return (int32_t)words * 64;
}

static void set_range(uint64_t *row, int32_t a, int32_t b)
{
    for (int32_t w = a >> 6; w <= b >> 6; w++) {
        uint64_t m = ~0ull;
        if (w == a >> 6) m &= ~0ull << (a & 63);
        if (w == b >> 6 && (b & 63) != 63) m &= (1ull << ((b & 63) + 1)) - 1;
        row[w] |= m;
    }
}

/* Lowest-then-leftmost free position for s; 0 when none. */
static int find_place(const bitmap *b, const spans *s, int32_t *px, int32_t *py)
{
    int32_t size = (int32_t)b->size;
    if ((int32_t)s->rows > size || (int32_t)s->width > size) return 0;
    uint32_t last = 0; /* the row that failed last is tried first: it usually fails again */
    for (int32_t y = 0; y + (int32_t)s->rows <= size; y++) {
        int32_t x = 0;
        while (x + (int32_t)s->width <= size) {
            int32_t hit = -1;
            for (uint32_t q = 0; q <= s->rows && hit < 0; q++) {
                uint32_t r = q == 0 ? last : q - 1;
                if (s->lo[r] > s->hi[r]) continue;
                const uint64_t *row = row_of(b, y + (int32_t)r);
                int32_t c = first_set(row, x + s->lo[r], x + s->hi[r]);
                /* every start whose span still meets the run of taken texels from c fails too */
                if (c >= 0) {
                    hit = first_clear(row, c, b->words) - s->lo[r];
                    last = r;
                }
            }
            if (hit < 0) {
                *px = x;
                *py = y;
                return 1;
            }
            x = hit;
        }
    }
    return 0;
}

/* Marks s at (x, y) grown by g texels in every direction. */
static void occupy(bitmap *b, const spans *s, int32_t x, int32_t y, int32_t g)
{
    int32_t size = (int32_t)b->size;
    for (int32_t r = -g; r < (int32_t)s->rows + g; r++) {
        int32_t lo = INT32_MAX, hi = -1;
        for (int32_t q = r - g; q <= r + g; q++) {
            if (q < 0 || q >= (int32_t)s->rows || s->lo[q] > s->hi[q]) continue;
            if (s->lo[q] < lo) lo = s->lo[q];
            if (s->hi[q] > hi) hi = s->hi[q];
        }
        int32_t yy = y + r;
        if (hi < 0 || yy < 0 || yy >= size) continue;
        int32_t a = x + lo - g, e = x + hi + g;
        set_range(row_of(b, yy), a < 0 ? 0 : a, e >= size ? size - 1 : e);
    }
}

typedef struct order_key { double area; uint32_t chart; } order_key;

static int cmp_order(const void *pa, const void *pb)
{
    const order_key *a = pa, *b = pb;
    if (a->area != b->area) return a->area > b->area ? -1 : 1;
    return a->chart < b->chart ? -1 : a->chart > b->chart;
}

int t2s_uv_pack_shapes(const t2s_uv_charts *cs, uint32_t size, uint32_t gutter, double scale, t2s_uv_place *place)
{
    bitmap b = {NULL, size, (size + 63) / 64};
    b.bits = calloc((size_t)b.words * size, sizeof(uint64_t));
    order_key *ord = malloc(sizeof(order_key) * (cs->n ? cs->n : 1));
    int ok = b.bits && ord;
    /* half the gutter at the texture's border; bits past size in the last word are taken */
    int32_t border = (int32_t)(gutter + 1) / 2;
    for (int32_t y = 0; ok && y < (int32_t)size; y++) {
        uint64_t *row = row_of(&b, y);
        if (y < border || y >= (int32_t)size - border) set_range(row, 0, (int32_t)(b.words * 64) - 1);
        else {
            set_range(row, 0, border - 1);
            set_range(row, (int32_t)size - border, (int32_t)(b.words * 64) - 1);
        }
    }
    for (uint32_t i = 0; ok && i < cs->n; i++) {
        double k = cs->c[i].fixed_texels ? 1.0 : scale;
        ord[i] = (order_key){(cs->c[i].w * k + 1) * (cs->c[i].h * k + 1), i};
    }
    if (ok) qsort(ord, cs->n, sizeof *ord, cmp_order);
    for (uint32_t i = 0; ok && i < cs->n; i++) {
        const t2s_uv_chart *c = &cs->c[ord[i].chart];
        spans s = {0};
        int32_t x, y;
        ok = chart_spans(c, scale, &s) && find_place(&b, &s, &x, &y);
        if (ok) {
            occupy(&b, &s, x, y, (int32_t)gutter);
            place[ord[i].chart] = (t2s_uv_place){(uint32_t)x, (uint32_t)y, 0, c->fixed_texels ? 0.0 : 0.5};
        }
        free(s.lo);
        free(s.hi);
    }
    free(b.bits);
    free(ord);
    return ok;
}

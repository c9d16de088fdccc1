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
    int32_t *run;       /* pairs (lo, hi): texels touched from lo to hi, row by row */
    uint32_t *first;    /* rows + 1: row r's runs are run[2 first[r] .. 2 first[r+1]) */
    uint32_t rows, width;
} spans;

/* Texel (i, j)'s square (grown a little) meets the counter-clockwise triangle p (texel units). */
static int square_meets(const double p[3][2], int i, int j)
{
    for (int k = 0; k < 3; k++) {
        const double *a = p[k], *b = p[(k + 1) % 3];
        double ex = b[0] - a[0], ey = b[1] - a[1];
        /* the corner where the edge function is largest, of the square grown by a hundredth of
         * a texel: the float texture coordinates written later may round across a texel edge */
        double x = i + (ey < 0 ? 1.01 : -0.01), y = j + (ex > 0 ? 1.01 : -0.01);
        if (ex * (y - a[1]) - ey * (x - a[0]) < 0) return 0;
    }
    return 1;
}

/* The texels the chart touches at this scale, as runs per row (holes and concave bays stay free
 * for other charts). */
static int chart_spans(const t2s_uv_chart *c, double scale, spans *s)
{
    double k = c->fixed_texels ? 1.0 : scale, off = c->fixed_texels ? 0.0 : 0.5;
    s->rows = (uint32_t)floor(c->h * k + off + 0.02) + 1; /* room for the grown squares */
    s->width = (uint32_t)floor(c->w * k + off + 0.02) + 1;
    uint32_t words = (s->width + 63) / 64;
    uint64_t *mask = calloc((size_t)words * s->rows, sizeof(uint64_t));
    s->first = malloc(sizeof(uint32_t) * (s->rows + 1));
    s->run = NULL;
    if (!mask || !s->first) {
        free(mask);
        return 0;
    }
    for (uint32_t f = 0; f < c->n_faces; f++) {
        double p[3][2];
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 2; d++) p[v][d] = c->uv[2 * c->corner_vert[3 * f + v] + d] * k + off;
        double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
        if (area < 0)
            for (int d = 0; d < 2; d++) {
                double t = p[1][d];
                p[1][d] = p[2][d];
                p[2][d] = t;
            }
        int i0 = (int)floor(fmin(p[0][0], fmin(p[1][0], p[2][0]))), i1 = (int)floor(fmax(p[0][0], fmax(p[1][0], p[2][0])));
        int j0 = (int)floor(fmin(p[0][1], fmin(p[1][1], p[2][1]))), j1 = (int)floor(fmax(p[0][1], fmax(p[1][1], p[2][1])));
        if (i0 < 0) i0 = 0;
        if (j0 < 0) j0 = 0;
        if (i1 >= (int)s->width) i1 = (int)s->width - 1;
        if (j1 >= (int)s->rows) j1 = (int)s->rows - 1;
        for (int j = j0; j <= j1; j++)
            for (int i = i0; i <= i1; i++)
                if (square_meets(p, i, j)) mask[(size_t)j * words + (uint32_t)i / 64] |= 1ull << (i & 63);
    }
    size_t n = 0, cap = 2 * (size_t)s->rows + 16;
    s->run = malloc(sizeof(int32_t) * cap);
    for (uint32_t r = 0; s->run && r < s->rows; r++) {
        s->first[r] = (uint32_t)(n / 2);
        const uint64_t *m = mask + (size_t)r * words;
        for (int32_t i = 0; i < (int32_t)s->width;) {
            if (!(m[i / 64] >> (i & 63) & 1)) {
                i++;
                continue;
            }
            int32_t e = i;
            while (e + 1 < (int32_t)s->width && (m[(e + 1) / 64] >> ((e + 1) & 63) & 1)) e++;
            if (n + 2 > cap) {
                int32_t *g = realloc(s->run, sizeof(int32_t) * (cap *= 2));
                if (!g) {
                    free(s->run);
                    s->run = NULL;
                    break;
                }
                s->run = g;
            }
            s->run[n++] = i;
            s->run[n++] = e;
            i = e + 1;
        }
    }
    s->first[s->rows] = (uint32_t)(n / 2);
    free(mask);
    return s->run != NULL;
}

/* ---- occupancy rows as bitsets ---- */

typedef struct bitmap {
    uint64_t *bits;
    uint32_t size, words;
    int32_t floor; /* rows below are full: every chart's bottom row is touched, so it starts here or higher */
} bitmap;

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
    uint32_t last = 0; /* the run that failed last is tried first: it usually fails again */
    uint32_t nr = s->first[s->rows];
    /* row of each run, for trying them in any order */
    for (int32_t y = b->floor; y + (int32_t)s->rows <= size; y++) {
        int32_t x = 0;
        while (x + (int32_t)s->width <= size) {
            int32_t hit = -1;
            for (uint32_t r = 0, q = 0; q <= s->rows && hit < 0; q++) {
                uint32_t r0, r1, row;
                if (q == 0) { /* the last failing run first */
                    if (nr == 0) continue;
                    r0 = last, r1 = last + 1;
                    for (row = 0; s->first[row + 1] <= last; row++) {}
                } else {
                    row = q - 1;
                    r0 = s->first[row], r1 = s->first[row + 1];
                }
                const uint64_t *bits = row_of(b, y + (int32_t)row);
                for (r = r0; r < r1; r++) {
                    int32_t lo = s->run[2 * r], hi = s->run[2 * r + 1];
                    int32_t c = first_set(bits, x + lo, x + hi);
                    /* every start whose run still meets the taken texels from c fails too */
                    if (c >= 0) {
                        hit = first_clear(bits, c, b->words) - lo;
                        last = r;
                        break;
                    }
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
    for (uint32_t row = 0; row < s->rows; row++)
        for (uint32_t r = s->first[row]; r < s->first[row + 1]; r++) {
            int32_t a = x + s->run[2 * r] - g, e = x + s->run[2 * r + 1] + g;
            if (a < 0) a = 0;
            if (e >= size) e = size - 1;
            for (int32_t yy = y + (int32_t)row - g; yy <= y + (int32_t)row + g; yy++)
                if (yy >= 0 && yy < size) set_range(row_of(b, yy), a, e);
        }
    while (b->floor < size) {
        const uint64_t *row = row_of(b, b->floor);
        uint32_t w = 0;
        while (w < b->words && row[w] == ~0ull) w++;
        if (w < b->words) break;
        b->floor++;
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
    bitmap b = {NULL, size, (size + 63) / 64, 0};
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
        free(s.run);
        free(s.first);
    }
    free(b.bits);
    free(ord);
    return ok;
}

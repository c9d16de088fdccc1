/* Chart cutting and flattening for the UV atlas (see uv_atlas.h).
 *
 * Connectivity: vertices with bit-identical positions are welded (files split vertices at
 * normal and UV seams); two faces of the same part are neighbours across an edge when it is
 * shared by exactly one face in each direction, or, on non-manifold edges (double-sided shells,
 * fins), by the pairing of opposite directions whose normals agree best. Faces with a repeated
 * welded vertex or no area are left out of all charts and laid out at one texel each.
 *
 * A candidate (faces of one part, edge-connected) becomes a chart when it is a disk (one
 * boundary loop, Euler characteristic 1; vertices are split into fans, so it is always a
 * manifold) and its LSCM flattening has every triangle counter-clockwise and non-degenerate, a
 * simple boundary (with the orientation this makes the map one-to-one) and a texel-density
 * spread below MAX_CHART_SPREAD. Otherwise it is split: first by the axis its normals are
 * closest to (once), then in halves along its longest extent, down to single triangles, which
 * are always flat. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"
#include "core/union_find.h"
#include "geom/uv_atlas_internal.h"
#include "geom/uv_param.h"

#define NONE UINT32_MAX
/* Ratio of the 95th to the 5th area-weighted percentile of the density inside one chart. */
#define MAX_CHART_SPREAD 2.0
/* Faces with area <= AREA_EPS * diag^2 count as degenerate. */
#define AREA_EPS 1e-14

typedef struct cut_ctx {
    const t2s_mesh *m;
    const uint32_t *part;       /* may be NULL */
    uint32_t *weld;             /* nv: representative input vertex */
    uint32_t *partner;          /* 3 nf: the paired corner across each edge, or NONE */
    double *area;               /* nf */
    double *normal;             /* nf * 3, unit (zero for degenerate) */
    uint8_t *degenerate;        /* nf */
    /* scratch, sized for the whole mesh */
    uint32_t *stamp;            /* nf: candidate id a face belongs to right now */
    uint32_t *local;            /* nf: index of the face inside its candidate */
    uint32_t stamp_now;
    uint32_t *uf;               /* 3 nf union-find */
    uint32_t *cls;              /* 3 nf */
    double *pos;                /* 9 nf local positions */
    double *uvs;                /* 6 nf local uvs */
    uint32_t *tri;              /* 3 nf */
    t2s_uv_charts *out;
} cut_ctx;

typedef struct cand {
    uint32_t *faces;
    uint32_t n;
    int axis_split;
} cand;

typedef struct cand_stack {
    cand *c;
    uint32_t n, cap;
} cand_stack;

static uint32_t part_of(const cut_ctx *x, uint32_t f) { return x->part ? x->part[f] : 0; }

/* ---- welding and edge pairing ---- */

static t2s_status weld_positions(cut_ctx *x)
{
    const t2s_mesh *m = x->m;
    t2s_hmap first; /* position -> first vertex there */
    T2S_TRY(t2s_hmap_init(&first, 3 * sizeof(float), m->nv));
    for (uint32_t v = 0; v < m->nv; v++) {
        float key[3];
        for (int k = 0; k < 3; k++) key[k] = m->pos[3 * v + k] + 0.0f; /* -0 welds with +0 */
        t2s_status s = t2s_hmap_get_or_put(&first, key, 0, v, &x->weld[v], NULL);
        if (s != T2S_OK) { t2s_hmap_free(&first); return s; }
    }
    t2s_hmap_free(&first);
    return T2S_OK;
}

static void face_geometry(cut_ctx *x)
{
    const t2s_mesh *m = x->m;
    float lo[3], hi[3];
    t2s_mesh_bounds(m, lo, hi);
    double diag2 = 0;
    for (int k = 0; k < 3; k++) diag2 += ((double)hi[k] - lo[k]) * ((double)hi[k] - lo[k]);
    for (uint32_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        uint32_t a = x->weld[t[0]], b = x->weld[t[1]], c = x->weld[t[2]];
        const float *p = m->pos + 3 * a, *q = m->pos + 3 * b, *r = m->pos + 3 * c;
        double e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)q[k] - p[k];
            e2[k] = (double)r[k] - p[k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        x->area[f] = 0.5 * len;
        x->degenerate[f] = a == b || b == c || a == c || !(x->area[f] > AREA_EPS * diag2);
        for (int k = 0; k < 3; k++) x->normal[3 * f + k] = x->degenerate[f] ? 0.0 : n[k] / len;
    }
}

typedef struct half_edge {
    uint32_t part, lo, hi; /* welded endpoints, lo < hi */
    uint32_t corner;       /* 3 f + k: the edge from corner k to corner k+1 of face f */
} half_edge;

static int cmp_half_edge(const void *pa, const void *pb)
{
    const half_edge *a = pa, *b = pb;
    if (a->part != b->part) return a->part < b->part ? -1 : 1;
    if (a->lo != b->lo) return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi) return a->hi < b->hi ? -1 : 1;
    return a->corner < b->corner ? -1 : a->corner > b->corner;
}

static int forward(const cut_ctx *x, uint32_t corner)
{
    uint32_t f = corner / 3, k = corner % 3;
    return x->weld[x->m->tri[3 * f + k]] < x->weld[x->m->tri[3 * f + (k + 1) % 3]];
}

static double normal_dot(const cut_ctx *x, uint32_t f, uint32_t g)
{
    const double *a = x->normal + 3 * f, *b = x->normal + 3 * g;
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Opposite-direction half-edges of one undirected edge, paired greedily by normal agreement
 * (ties: lowest corner ids, as the group is sorted). */
static void pair_group(cut_ctx *x, const half_edge *g, uint32_t n)
{
    if (n == 2) {
        if (forward(x, g[0].corner) != forward(x, g[1].corner)) {
            x->partner[g[0].corner] = g[1].corner;
            x->partner[g[1].corner] = g[0].corner;
        }
        return;
    }
    for (;;) {
        double best = 0.0; /* non-manifold edges pair only faces whose normals agree */
        uint32_t bi = NONE, bj = NONE;
        for (uint32_t i = 0; i < n; i++) {
            if (x->partner[g[i].corner] != NONE || !forward(x, g[i].corner)) continue;
            for (uint32_t j = 0; j < n; j++) {
                if (x->partner[g[j].corner] != NONE || forward(x, g[j].corner)) continue;
                double d = normal_dot(x, g[i].corner / 3, g[j].corner / 3);
                if (d > best) {
                    best = d;
                    bi = i;
                    bj = j;
                }
            }
        }
        if (bi == NONE) return;
        x->partner[g[bi].corner] = g[bj].corner;
        x->partner[g[bj].corner] = g[bi].corner;
    }
}

static t2s_status pair_edges(cut_ctx *x)
{
    const t2s_mesh *m = x->m;
    half_edge *he = malloc(sizeof(half_edge) * 3 * (size_t)m->nf);
    if (!he) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    size_t n = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        for (int k = 0; k < 3; k++) x->partner[3 * f + k] = NONE;
        if (x->degenerate[f]) continue;
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t a = x->weld[m->tri[3 * f + k]], b = x->weld[m->tri[3 * f + (k + 1) % 3]];
            he[n++] = (half_edge){part_of(x, f), a < b ? a : b, a < b ? b : a, 3 * f + k};
        }
    }
    qsort(he, n, sizeof *he, cmp_half_edge);
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && he[j].part == he[i].part && he[j].lo == he[i].lo && he[j].hi == he[i].hi) j++;
        if (j - i >= 2) pair_group(x, he + i, (uint32_t)(j - i));
        i = j;
    }
    free(he);
    return T2S_OK;
}

/* ---- candidates ---- */

static t2s_status push_cand(cand_stack *s, uint32_t *faces, uint32_t n, int axis_split)
{
    if (s->n == s->cap) {
        uint32_t cap = s->cap ? 2 * s->cap : 64;
        cand *c = realloc(s->c, sizeof(cand) * cap);
        if (!c) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        s->c = c;
        s->cap = cap;
    }
    s->c[s->n++] = (cand){faces, n, axis_split};
    return T2S_OK;
}

static void mark(cut_ctx *x, const uint32_t *faces, uint32_t n)
{
    x->stamp_now++;
    for (uint32_t i = 0; i < n; i++) {
        x->stamp[faces[i]] = x->stamp_now;
        x->local[faces[i]] = i;
    }
}

/* Partner corner of corner c when its face is in the marked candidate, else NONE. */
static uint32_t inner_partner(const cut_ctx *x, uint32_t c)
{
    uint32_t p = x->partner[c];
    return p != NONE && x->stamp[p / 3] == x->stamp_now ? p : NONE;
}

/* Split faces[0..n) (marked) into edge-connected components and push each; takes ownership
 * of nothing: copies. */
static t2s_status push_components(cut_ctx *x, const uint32_t *faces, uint32_t n, int axis_split, cand_stack *s)
{
    mark(x, faces, n);
    uint32_t *uf = x->uf;
    t2s_uf_init(uf, n);
    for (uint32_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            uint32_t p = inner_partner(x, 3 * faces[i] + k);
            if (p != NONE) t2s_uf_union(uf, i, x->local[p / 3]);
        }
    /* component id by first face; count sizes in cls */
    uint32_t *comp = x->cls, nc = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t r = t2s_uf_find(uf, i);
        comp[i] = r == i ? nc++ : comp[r];
    }
    uint32_t *count = calloc(nc, sizeof(uint32_t));
    uint32_t **list = calloc(nc, sizeof(uint32_t *));
    t2s_status st = T2S_OK;
    if (!count || !list) st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    for (uint32_t i = 0; st == T2S_OK && i < n; i++) count[comp[i]]++;
    for (uint32_t c = 0; st == T2S_OK && c < nc; c++)
        if (!(list[c] = malloc(sizeof(uint32_t) * count[c]))) st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    if (st == T2S_OK) {
        memset(count, 0, sizeof(uint32_t) * nc);
        for (uint32_t i = 0; i < n; i++) list[comp[i]][count[comp[i]]++] = faces[i];
        /* pushed last-first so that the stack pops them in order */
        for (uint32_t c = nc; c-- > 0 && st == T2S_OK;) {
            st = push_cand(s, list[c], count[c], axis_split);
            if (st == T2S_OK) list[c] = NULL;
        }
    }
    for (uint32_t c = 0; list && c < nc; c++) free(list[c]);
    free(list);
    free(count);
    return st;
}

/* ---- flattening one candidate ---- */

/* Builds local vertices (fans of corners) for the marked candidate; returns their count and
 * whether the candidate is a disk. */
static uint32_t local_vertices(cut_ctx *x, const uint32_t *faces, uint32_t n, int *disk)
{
    uint32_t *uf = x->uf, *cls = x->cls;
    t2s_uf_init(uf, 3 * n);
    uint32_t boundary = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t p = inner_partner(x, 3 * faces[i] + k);
            if (p == NONE) {
                boundary++;
                continue;
            }
            uint32_t j = x->local[p / 3], kp = p % 3;
            /* edge a->b at (i,k),(i,k+1) meets b->a at (j,kp),(j,kp+1) */
            t2s_uf_union(uf, 3 * i + k, 3 * j + (kp + 1) % 3);
            t2s_uf_union(uf, 3 * i + (k + 1) % 3, 3 * j + kp);
        }
    uint32_t nv = 0;
    for (uint32_t c = 0; c < 3 * n; c++) {
        uint32_t r = t2s_uf_find(uf, c);
        cls[c] = r == c ? nv++ : cls[r];
    }
    long euler = (long)nv - (long)(3 * n + boundary) / 2 + (long)n;
    *disk = 0;
    if (euler != 1 || boundary < 3) return nv;
    /* one boundary loop: follow the boundary from one vertex and count its edges */
    uint32_t *next = malloc(sizeof(uint32_t) * nv);
    if (!next) return nv;
    for (uint32_t v = 0; v < nv; v++) next[v] = NONE;
    uint32_t start = NONE, ok = 1;
    for (uint32_t i = 0; i < n && ok; i++)
        for (uint32_t k = 0; k < 3; k++)
            if (inner_partner(x, 3 * faces[i] + k) == NONE) {
                uint32_t a = cls[3 * i + k], b = cls[3 * i + (k + 1) % 3];
                if (next[a] != NONE) ok = 0;
                next[a] = b;
                start = a;
            }
    if (ok) {
        uint32_t len = 0, v = start;
        do {
            v = next[v];
            len++;
        } while (v != NONE && v != start && len <= boundary);
        *disk = v == start && len == boundary;
    }
    free(next);
    return nv;
}

static double cross2(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int segments_cross(const double *a, const double *b, const double *c, const double *d)
{
    double d1 = cross2(a, b, c), d2 = cross2(a, b, d), d3 = cross2(c, d, a), d4 = cross2(c, d, b);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 1;
    /* touching or collinear overlap counts as crossing: the layout must stay strictly simple */
    double lo0 = fmin(a[0], b[0]), hi0 = fmax(a[0], b[0]), lo1 = fmin(a[1], b[1]), hi1 = fmax(a[1], b[1]);
    if (d1 == 0 && c[0] >= lo0 && c[0] <= hi0 && c[1] >= lo1 && c[1] <= hi1) return 1;
    if (d2 == 0 && d[0] >= lo0 && d[0] <= hi0 && d[1] >= lo1 && d[1] <= hi1) return 1;
    lo0 = fmin(c[0], d[0]), hi0 = fmax(c[0], d[0]), lo1 = fmin(c[1], d[1]), hi1 = fmax(c[1], d[1]);
    if (d3 == 0 && a[0] >= lo0 && a[0] <= hi0 && a[1] >= lo1 && a[1] <= hi1) return 1;
    if (d4 == 0 && b[0] >= lo0 && b[0] <= hi0 && b[1] >= lo1 && b[1] <= hi1) return 1;
    return 0;
}

typedef struct seg_grid {
    double lo[2], cw, ch;
    uint32_t g;
} seg_grid;

/* Cells [x0, x1] x [y0, y1] that segment s's bounding box covers. */
static void seg_cells(const seg_grid *G, const double *uv, const uint32_t *seg, uint32_t s, uint32_t c[4])
{
    const double *a = uv + 2 * seg[2 * s], *b = uv + 2 * seg[2 * s + 1];
    c[0] = (uint32_t)fmin(G->g - 1, (fmin(a[0], b[0]) - G->lo[0]) / G->cw);
    c[1] = (uint32_t)fmin(G->g - 1, (fmax(a[0], b[0]) - G->lo[0]) / G->cw);
    c[2] = (uint32_t)fmin(G->g - 1, (fmin(a[1], b[1]) - G->lo[1]) / G->ch);
    c[3] = (uint32_t)fmin(G->g - 1, (fmax(a[1], b[1]) - G->lo[1]) / G->ch);
}

/* 1 when the boundary edges (pairs of local vertices) of the flattened chart do not cross or
 * touch each other except where they share an endpoint. A uniform grid of about one segment per
 * cell keeps it near-linear. */
static int boundary_simple(const double *uv, const uint32_t *seg, uint32_t ns)
{
    seg_grid G = {{DBL_MAX, DBL_MAX}, 0, 0, (uint32_t)ceil(sqrt((double)ns)) + 1};
    double hi[2] = {-DBL_MAX, -DBL_MAX};
    for (uint32_t s = 0; s < 2 * ns; s++)
        for (int k = 0; k < 2; k++) {
            G.lo[k] = fmin(G.lo[k], uv[2 * seg[s] + k]);
            hi[k] = fmax(hi[k], uv[2 * seg[s] + k]);
        }
    G.cw = fmax(hi[0] - G.lo[0], 1e-300) / G.g;
    G.ch = fmax(hi[1] - G.lo[1], 1e-300) / G.g;
    size_t cells = (size_t)G.g * G.g;
    uint32_t *start = calloc(cells + 1, sizeof(uint32_t)), *fill = calloc(cells, sizeof(uint32_t)), c[4];
    uint32_t *items = NULL;
    int ok = start && fill;
    for (uint32_t s = 0; ok && s < ns; s++) { /* count per cell */
        seg_cells(&G, uv, seg, s, c);
        for (uint32_t y = c[2]; y <= c[3]; y++)
            for (uint32_t x = c[0]; x <= c[1]; x++) start[(size_t)y * G.g + x + 1]++;
    }
    if (ok) {
        for (size_t i = 0; i < cells; i++) start[i + 1] += start[i];
        ok = (items = malloc(sizeof(uint32_t) * (start[cells] ? start[cells] : 1))) != NULL;
    }
    for (uint32_t s = 0; ok && s < ns; s++) { /* fill */
        seg_cells(&G, uv, seg, s, c);
        for (uint32_t y = c[2]; y <= c[3]; y++)
            for (uint32_t x = c[0]; x <= c[1]; x++) {
                size_t i = (size_t)y * G.g + x;
                items[start[i] + fill[i]++] = s;
            }
    }
    for (size_t i = 0; ok && i < cells; i++) /* every pair sharing a cell */
        for (uint32_t p = start[i]; p < start[i + 1] && ok; p++)
            for (uint32_t q = p + 1; q < start[i + 1] && ok; q++) {
                uint32_t a = seg[2 * items[p]], b = seg[2 * items[p] + 1], d0 = seg[2 * items[q]], d1 = seg[2 * items[q] + 1];
                if (a == d0 || a == d1 || b == d0 || b == d1) continue;
                if (segments_cross(uv + 2 * a, uv + 2 * b, uv + 2 * d0, uv + 2 * d1)) ok = 0;
            }
    free(start);
    free(fill);
    free(items);
    return ok;
}

typedef struct weighted { double v, w; } weighted;

static int cmp_weighted(const void *pa, const void *pb)
{
    const weighted *a = pa, *b = pb;
    return a->v < b->v ? -1 : a->v > b->v;
}

/* Ratio of the 95th to the 5th percentile of v weighted by w (sorted in place). */
static double weighted_spread(weighted *d, uint32_t n)
{
    qsort(d, n, sizeof *d, cmp_weighted);
    double total = 0;
    for (uint32_t i = 0; i < n; i++) total += d[i].w;
    double acc = 0, p5 = d[0].v, p95 = d[n - 1].v;
    int got5 = 0;
    for (uint32_t i = 0; i < n; i++) {
        acc += d[i].w;
        if (!got5 && acc >= 0.05 * total) {
            p5 = d[i].v;
            got5 = 1;
        }
        if (acc >= 0.95 * total) {
            p95 = d[i].v;
            break;
        }
    }
    return p5 > 0 ? p95 / p5 : HUGE_VAL;
}

/* Checks the flattening in x->uvs (local vertices, n faces in x->tri); mirrors it when it came
 * out clockwise. Returns 1 when it can be a chart. */
static int flattening_ok(cut_ctx *x, const uint32_t *faces, uint32_t n, uint32_t nv)
{
    double *uv = x->uvs;
    for (uint32_t v = 0; v < 2 * nv; v++)
        if (!isfinite(uv[v])) return 0;
    double total3 = 0, total2 = 0;
    uint32_t neg = 0;
    for (uint32_t i = 0; i < n; i++) {
        double a = cross2(uv + 2 * x->tri[3 * i], uv + 2 * x->tri[3 * i + 1], uv + 2 * x->tri[3 * i + 2]);
        neg += a < 0;
        total2 += fabs(a);
        total3 += x->area[faces[i]];
    }
    if (neg == n)
        for (uint32_t v = 0; v < nv; v++) uv[2 * v] = -uv[2 * v];
    else if (neg) return 0;
    if (!(total2 > 0)) return 0;
    weighted *d = malloc(sizeof(weighted) * n);
    if (!d) return 0;
    int ok = 1;
    for (uint32_t i = 0; i < n && ok; i++) {
        double a = 0.5 * cross2(uv + 2 * x->tri[3 * i], uv + 2 * x->tri[3 * i + 1], uv + 2 * x->tri[3 * i + 2]);
        /* relative to the chart: below this a float texture coordinate cannot hold the triangle */
        if (!(a > 1e-11 * total2)) ok = 0;
        d[i] = (weighted){sqrt(a / (0.5 * total2)) / sqrt(x->area[faces[i]] / total3), x->area[faces[i]]};
    }
    if (ok && n > 1 && weighted_spread(d, n) > MAX_CHART_SPREAD) ok = 0;
    free(d);
    if (!ok) return 0;
    uint32_t *seg = malloc(sizeof(uint32_t) * 6 * n), ns = 0;
    if (!seg) return 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t k = 0; k < 3; k++)
            if (inner_partner(x, 3 * faces[i] + k) == NONE) {
                seg[2 * ns] = x->tri[3 * i + k];
                seg[2 * ns + 1] = x->tri[3 * i + (k + 1) % 3];
                ns++;
            }
    ok = boundary_simple(uv, seg, ns);
    free(seg);
    return ok;
}

static t2s_status add_chart(cut_ctx *x, const uint32_t *faces, uint32_t n, uint32_t nv, const double *uv, int fixed)
{
    t2s_uv_charts *s = x->out;
    if (s->n == s->cap) {
        uint32_t cap = s->cap ? 2 * s->cap : 64;
        t2s_uv_chart *c = realloc(s->c, sizeof(t2s_uv_chart) * cap);
        if (!c) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        s->c = c;
        s->cap = cap;
    }
    t2s_uv_chart *c = &s->c[s->n];
    memset(c, 0, sizeof *c);
    c->faces = malloc(sizeof(uint32_t) * n);
    c->corner_vert = malloc(sizeof(uint32_t) * 3 * n);
    c->uv = malloc(sizeof(double) * 2 * nv);
    if (!c->faces || !c->corner_vert || !c->uv) {
        free(c->faces);
        free(c->corner_vert);
        free(c->uv);
        return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    }
    s->n++;
    c->n_faces = n;
    c->nv = nv;
    c->fixed_texels = fixed;
    memcpy(c->faces, faces, sizeof(uint32_t) * n);
    memcpy(c->corner_vert, x->tri, sizeof(uint32_t) * 3 * n);
    memcpy(c->uv, uv, sizeof(double) * 2 * nv);
    if (!fixed) {
        double a3 = 0, a2 = 0;
        for (uint32_t i = 0; i < n; i++) {
            a3 += x->area[faces[i]];
            a2 += 0.5 * cross2(c->uv + 2 * x->tri[3 * i], c->uv + 2 * x->tri[3 * i + 1], c->uv + 2 * x->tri[3 * i + 2]);
        }
        double scale = sqrt(a3 / a2);
        c->area = a3;
        for (uint32_t v = 0; v < 2 * nv; v++) c->uv[v] *= scale;
        t2s_uv_orient_min_rect(c->uv, nv, &c->w, &c->h);
    } else {
        c->w = c->h = 0;
        for (uint32_t v = 0; v < nv; v++) {
            c->w = fmax(c->w, c->uv[2 * v]);
            c->h = fmax(c->h, c->uv[2 * v + 1]);
        }
    }
    return T2S_OK;
}

/* One triangle laid flat with its true edge lengths. */
static void flatten_triangle(cut_ctx *x, uint32_t f)
{
    const double *p = x->pos;
    double ab[3], ac[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = p[3 + k] - p[k];
        ac[k] = p[6 + k] - p[k];
    }
    double lab = sqrt(ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2]);
    double along = (ab[0] * ac[0] + ab[1] * ac[1] + ab[2] * ac[2]) / lab;
    double *uv = x->uvs;
    uv[0] = uv[1] = 0;
    uv[2] = lab;
    uv[3] = 0;
    uv[4] = along;
    uv[5] = 2 * x->area[f] / lab;
}

/* Tries the marked candidate as a chart; *done = 1 when it became one. */
static t2s_status try_chart(cut_ctx *x, const uint32_t *faces, uint32_t n, int *done)
{
    *done = 0;
    int disk;
    uint32_t nv = local_vertices(x, faces, n, &disk);
    if (!disk) return T2S_OK;
    const t2s_mesh *m = x->m;
    double centre[3] = {0, 0, 0};
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t c = 3 * i + k, v = x->cls[c];
            x->tri[c] = v;
            const float *q = m->pos + 3 * x->weld[m->tri[3 * faces[i] + k]];
            for (int d = 0; d < 3; d++) {
                x->pos[3 * v + d] = q[d];
                if (i == 0 && k == 0) centre[d] = q[d];
            }
        }
    /* relative to one of its points, for precision far from the origin */
    for (uint32_t v = 0; v < nv; v++)
        for (int d = 0; d < 3; d++) x->pos[3 * v + d] -= centre[d];
    if (n == 1) flatten_triangle(x, faces[0]);
    else if (t2s_uv_param_lscm(x->pos, nv, x->tri, n, x->uvs) != 0) return T2S_OK;
    if (!flattening_ok(x, faces, n, nv)) return T2S_OK;
    T2S_TRY(add_chart(x, faces, n, nv, x->uvs, 0));
    *done = 1;
    return T2S_OK;
}

/* ---- splitting ---- */

static int axis_of(const cut_ctx *x, uint32_t f)
{
    const double *n = x->normal + 3 * f;
    int best = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[best])) best = k;
    return 2 * best + (n[best] < 0);
}

typedef struct keyed { double key; uint32_t face; } keyed;

static int cmp_keyed(const void *pa, const void *pb)
{
    const keyed *a = pa, *b = pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

static t2s_status split_by_axis(cut_ctx *x, const uint32_t *faces, uint32_t n, cand_stack *s, int *split)
{
    uint32_t count[6] = {0};
    for (uint32_t i = 0; i < n; i++) count[axis_of(x, faces[i])]++;
    int used = 0;
    for (int a = 0; a < 6; a++) used += count[a] > 0;
    *split = used > 1;
    if (!*split) return T2S_OK;
    uint32_t *sub = malloc(sizeof(uint32_t) * n);
    if (!sub) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    t2s_status st = T2S_OK;
    for (int a = 5; a >= 0 && st == T2S_OK; a--) {
        uint32_t k = 0;
        for (uint32_t i = 0; i < n; i++)
            if (axis_of(x, faces[i]) == a) sub[k++] = faces[i];
        if (k) st = push_components(x, sub, k, 1, s);
    }
    free(sub);
    return st;
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

static t2s_status split_in_halves(cut_ctx *x, const uint32_t *faces, uint32_t n, cand_stack *s)
{
    const t2s_mesh *m = x->m;
    keyed *kf = malloc(sizeof(keyed) * n);
    uint32_t *sub = malloc(sizeof(uint32_t) * n);
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    if (!kf || !sub) {
        free(kf);
        free(sub);
        return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    }
    for (uint32_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            const float *p = m->pos + 3 * m->tri[3 * faces[i] + k];
            for (int d = 0; d < 3; d++) {
                lo[d] = fmin(lo[d], p[d]);
                hi[d] = fmax(hi[d], p[d]);
            }
        }
    int axis = 0;
    for (int d = 1; d < 3; d++)
        if (hi[d] - lo[d] > hi[axis] - lo[axis]) axis = d;
    for (uint32_t i = 0; i < n; i++) {
        const uint32_t *t = m->tri + 3 * faces[i];
        kf[i] = (keyed){(double)m->pos[3 * t[0] + axis] + m->pos[3 * t[1] + axis] + m->pos[3 * t[2] + axis], faces[i]};
    }
    qsort(kf, n, sizeof *kf, cmp_keyed);
    uint32_t half = n / 2;
    t2s_status st = T2S_OK;
    /* both halves in face order, so components (and charts) stay in a stable order */
    for (int h = 1; h >= 0 && st == T2S_OK; h--) {
        uint32_t a = h ? half : 0, b = h ? n : half, k = 0;
        for (uint32_t i = a; i < b; i++) sub[k++] = kf[i].face;
        qsort(sub, k, sizeof(uint32_t), cmp_u32);
        if (k) st = push_components(x, sub, k, 1, s);
    }
    free(kf);
    free(sub);
    return st;
}

/* ---- zero-area faces ---- */

/* All degenerate faces of one part as a grid of one-texel cells, each holding a small
 * counter-clockwise triangle. */
static t2s_status add_degenerate_chart(cut_ctx *x, const uint32_t *faces, uint32_t n)
{
    uint32_t cols = (uint32_t)ceil(sqrt((double)n));
    double *uv = x->uvs;
    for (uint32_t i = 0; i < n; i++) {
        double cx = i % cols, cy = i / cols;
        double *t = uv + 6 * i;
        t[0] = cx + 0.2, t[1] = cy + 0.2;
        t[2] = cx + 0.8, t[3] = cy + 0.2;
        t[4] = cx + 0.2, t[5] = cy + 0.8;
        for (int k = 0; k < 3; k++) x->tri[3 * i + k] = 3 * i + k;
    }
    return add_chart(x, faces, n, 3 * n, uv, 1);
}

/* ---- driver ---- */

typedef struct part_face { uint32_t part, face; } part_face;

static int cmp_part_face(const void *pa, const void *pb)
{
    const part_face *a = pa, *b = pb;
    if (a->part != b->part) return a->part < b->part ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

static t2s_status cut_all(cut_ctx *x)
{
    const t2s_mesh *m = x->m;
    part_face *pf = malloc(sizeof(part_face) * m->nf);
    uint32_t *faces = malloc(sizeof(uint32_t) * m->nf);
    uint32_t *deg = malloc(sizeof(uint32_t) * m->nf);
    cand_stack s = {0};
    t2s_status st = T2S_OK;
    if (!pf || !faces || !deg) st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    if (st == T2S_OK) { /* faces grouped by part, in face order within each */
        for (uint32_t f = 0; f < m->nf; f++) pf[f] = (part_face){part_of(x, f), f};
        qsort(pf, m->nf, sizeof *pf, cmp_part_face);
    }
    for (uint32_t i = 0; st == T2S_OK && i < m->nf;) {
        uint32_t j = i, nk = 0, nd = 0;
        for (; j < m->nf && pf[j].part == pf[i].part; j++) {
            if (x->degenerate[pf[j].face]) deg[nd++] = pf[j].face;
            else faces[nk++] = pf[j].face;
        }
        i = j;
        if (nd) st = add_degenerate_chart(x, deg, nd);
        if (st == T2S_OK && nk) st = push_components(x, faces, nk, 0, &s);
        while (st == T2S_OK && s.n) {
            cand c = s.c[--s.n];
            mark(x, c.faces, c.n);
            int done = 0, split = 0;
            st = try_chart(x, c.faces, c.n, &done);
            if (st == T2S_OK && !done && c.n == 1) /* cannot happen for a face with area; never loop */
                st = t2s_fail(T2S_E_RUNTIME, "uv atlas: face %u cannot be laid flat", c.faces[0]);
            if (st == T2S_OK && !done && !c.axis_split) st = split_by_axis(x, c.faces, c.n, &s, &split);
            if (st == T2S_OK && !done && !split) st = split_in_halves(x, c.faces, c.n, &s);
            free(c.faces);
        }
    }
    while (s.n) free(s.c[--s.n].faces);
    free(s.c);
    free(pf);
    free(faces);
    free(deg);
    return st;
}

t2s_status t2s_uv_charts_build(const t2s_mesh *m, const uint32_t *part_of_face, t2s_uv_charts *out)
{
    memset(out, 0, sizeof *out);
    cut_ctx x = {.m = m, .part = part_of_face, .out = out};
    size_t nf = m->nf;
    x.weld = malloc(sizeof(uint32_t) * (m->nv ? m->nv : 1));
    x.partner = malloc(sizeof(uint32_t) * 3 * nf);
    x.area = malloc(sizeof(double) * nf);
    x.normal = malloc(sizeof(double) * 3 * nf);
    x.degenerate = malloc(nf);
    x.stamp = calloc(nf, sizeof(uint32_t));
    x.local = malloc(sizeof(uint32_t) * nf);
    x.uf = malloc(sizeof(uint32_t) * 3 * nf);
    x.cls = malloc(sizeof(uint32_t) * 3 * nf);
    x.pos = malloc(sizeof(double) * 9 * nf);
    x.uvs = malloc(sizeof(double) * 6 * nf);
    x.tri = malloc(sizeof(uint32_t) * 3 * nf);
    t2s_status st = T2S_OK;
    if (!x.weld || !x.partner || !x.area || !x.normal || !x.degenerate || !x.stamp || !x.local || !x.uf || !x.cls ||
        !x.pos || !x.uvs || !x.tri)
        st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    if (st == T2S_OK) st = weld_positions(&x);
    if (st == T2S_OK) face_geometry(&x);
    if (st == T2S_OK) st = pair_edges(&x);
    if (st == T2S_OK) st = cut_all(&x);
    free(x.weld);
    free(x.partner);
    free(x.area);
    free(x.normal);
    free(x.degenerate);
    free(x.stamp);
    free(x.local);
    free(x.uf);
    free(x.cls);
    free(x.pos);
    free(x.uvs);
    free(x.tri);
    if (st != T2S_OK) t2s_uv_charts_free(out);
    return st;
}

void t2s_uv_charts_free(t2s_uv_charts *s)
{
    for (uint32_t i = 0; i < s->n; i++) {
        free(s->c[i].faces);
        free(s->c[i].corner_vert);
        free(s->c[i].uv);
    }
    free(s->c);
    memset(s, 0, sizeof *s);
}

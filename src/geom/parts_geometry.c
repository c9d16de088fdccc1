/* Geometric part merging for stage 2 without CLIP (see parts_geometry.h for the outline).
 *
 * Strength of the boundary between two touching segments A and B of one group, in [0, 1]:
 *   per shared arc  AngDist = omc (1 - cos of the dihedral angle) on concave arcs, eta_convex *
 *                   omc on convex ones (parts meet at concave creases, the minima rule of
 *                   Hoffman & Richards that Katz–Tal's eta follows; a box's convex edge is inside
 *                   a part), and its weakness w = 1 / (1 + AngDist / crease_scale): 1 across
 *                   smooth surface, 1/2 at a 30° concave crease, 0.12 at a right-angle one,
 *                   0.82 at a right-angle convex edge;
 *   crease weakness W = sum(len * w) / sum(len): the mean over the boundary, normalised by its
 *                   length, so one sharp corner on a long smooth cut does not make it a crease;
 *   neck            n = max(0, 1 - L / (neck_ratio * max(width A, width B))), L the boundary
 *                   length, width = area / length along the principal axis (sqrt(12 lambda_1)
 *                   of the surface's second moments), about the perimeter of a cross-section of
 *                   a closed piece: a boundary short against the wider side's cross-section is a
 *                   neck (a leg on a seat, a knob on a door) even where the surface runs smoothly
 *                   through it; a strip or a tube cut across (both sides as wide as the cut) is
 *                   not, which L / sqrt(area) could not tell (it kept a rug's border as corners);
 *   strength        S = 1 - W (1 - n): weak only when it is neither a crease nor a neck.
 * Segments of one group in different components (modelled pieces, not welded):
 *   contact c       the share of the more attached one's area within contact_tol of the other
 *                   (trim lying on a cushion, a rail inside a leg);
 *   strength        S = 1 - contact_weight c + (1 - c) (gap / diagonal + similarity * dis), with
 *                   the bounding-box gap and dis the mean |difference| of (log area, log principal
 *                   spreads) of the two pieces' typical members (a cluster of legs is described by
 *                   one leg): never weak, above every touching boundary unless in contact, nearest
 *                   and most alike first (legs with legs, petals with petals, not legs with rails);
 *                   a factor two in area and spreads (dis 0.7) weighs as a gap of 0.7 diagonals.
 * Copies: two pieces with dis < twin, neither attached (touching or in contact) to any other
 * segment of their group, get S = weak * dis / twin, a weak boundary: the legs of a chair, the
 * doors of a wardrobe, the two halves of a frame cut at its mitres become one part however far
 * apart or however sharp their joint. Attached copies do not (two pipings, each on its own
 * cushion, would chain the cushions into one part).
 *
 * The size term of tier 2 (size_weight * sqrt(area fraction of the smaller segment)) makes the
 * merges forced by the budget take small segments first: a slat joins its frame before the seat
 * joins the back at about the same strength. The square root keeps it from swamping the strength
 * for mid-sized segments (0.05 of the area adds 0.11, a half adds 0.35).
 *
 * Measured on the Princeton chairs and cups (no named groups, so budget 16; Rand-index error
 * against the human segmentations, Katz–Tal levels 2): 0.218 for the raw segments, 0.181
 * merged (cups 0.208 → 0.080; chairs 0.228 → 0.283: tube frames whose legs meet the rails with
 * neither a crease nor a neck merge). weak = 0.3 and eta_convex = 0.03 were picked there and on
 * the demo and lounge scenes: weak 0.5 merged more of the chairs' legs (0.225 in all), weak 0.35
 * with eta_convex 0.1 left the lounge's side table (a 12-triangle box) in two.
 *
 * Ties break by the segment indices, the graph is built in face and arc order, and all sums run
 * in a fixed order, so the result depends only on the inputs. */
#define _POSIX_C_SOURCE 200809L
#include "geom/parts_geometry.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/clock.h"
#include "core/heap.h"
#include "core/union_find.h"
#include "geom/dual.h"
#include "geom/edges.h"

static const double PI = 3.14159265358979323846;

void t2s_parts_geo_opts_default(t2s_parts_geo_opts *o)
{
    memset(o, 0, sizeof *o);
    o->budget = 0;
    o->tiny_area = 0.01;
    o->weak = 0.3;
    o->crease_scale = 1.0 - cos(30.0 * PI / 180.0);
    o->eta_convex = 0.03;
    o->neck_ratio = 0.5;
    o->similarity = 1.0;
    o->contact_tol = 0.005;
    o->contact_weight = 0.5;
    o->twin = 0.1;
    o->size_weight = 0.5;
    o->knn = 3;
}

/* Dense labels 0..n-1 in order of first face (labels below n_in). */
static uint32_t relabel_first_face(uint32_t nf, uint32_t *label, uint32_t n_in, uint32_t *map)
{
    for (uint32_t i = 0; i < n_in; i++) map[i] = UINT32_MAX;
    uint32_t n = 0;
    for (uint32_t f = 0; f < nf; f++) {
        if (map[label[f]] == UINT32_MAX) map[label[f]] = n++;
        label[f] = map[label[f]];
    }
    return n;
}

typedef struct lg_key { uint64_t key; uint32_t f; } lg_key;

static int lg_cmp(const void *x, const void *y)
{
    const lg_key *a = x, *b = y;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->f < b->f ? -1 : a->f > b->f;
}

uint32_t t2s_parts_intersect_groups(uint32_t nf, uint32_t *label, uint32_t n_in, const uint32_t *group)
{
    if (!nf) return 0;
    uint32_t *map = malloc(sizeof(uint32_t) * nf);
    if (!group) {
        uint32_t n = map ? relabel_first_face(nf, label, n_in, map) : n_in;
        free(map);
        return n;
    }
    /* (label, group) pairs by sorting, so any counts work (no dense label × group table) */
    lg_key *k = malloc(sizeof *k * nf);
    if (!k || !map) { free(k); free(map); return n_in; }
    for (uint32_t f = 0; f < nf; f++) k[f].key = ((uint64_t)label[f] << 32) | group[f], k[f].f = f;
    qsort(k, nf, sizeof *k, lg_cmp);
    uint32_t runs = 0;
    for (uint32_t i = 0; i < nf; i++) {
        if (i && k[i].key != k[i - 1].key) runs++;
        label[k[i].f] = runs;
    }
    runs++;
    uint32_t n = relabel_first_face(nf, label, runs, map);
    free(k);
    free(map);
    return n;
}

/* ---- the region graph ---- */

typedef struct rg_nbr {
    uint32_t r;        /* neighbouring region */
    double len, wlen;  /* shared boundary length, and sum of len * weakness over it */
    double mine, theirs; /* disjoint pieces in contact: area of this region within contact_tol of
                            the neighbour, and of the neighbour within contact_tol of this one */
} rg_nbr;

typedef struct rg_list { rg_nbr *e; uint32_t n, cap; } rg_list;

typedef struct rg_entry {
    int tier;
    double k1, k2;
    uint32_t a, b, va, vb;
} rg_entry;

static int ent_lt(const rg_entry *x, const rg_entry *y)
{
    if (x->tier != y->tier) return x->tier < y->tier;
    if (x->k1 != y->k1) return x->k1 < y->k1;
    if (x->k2 != y->k2) return x->k2 < y->k2;
    if (x->a != y->a) return x->a < y->a;
    return x->b < y->b;
}

T2S_HEAP_DEFINE(rg_heap, rg_entry, ent_lt)

enum { MOM = 9, DESC = 4 };

typedef struct rg {
    const t2s_parts_geo_opts *o;
    uint32_t n, alive_n, budget;
    double area_total, diag;
    double *area;
    double *mom;          /* MOM per region: area-weighted first (3) and second (6) moments */
    double *ext;          /* per region: length along the principal axis, sqrt(12 lambda_1) */
    double *desc;         /* DESC per region: log area and log principal spreads of a typical
                             member (for disjoint pieces: the area-weighted mean of theirs) */
    float *lo, *hi;       /* 3 per region: bounding box */
    uint32_t *grp, *ver, *parent;
    uint8_t *alive;
    rg_list *nb;
    rg_heap heap;
} rg;


static rg_nbr *list_find(rg_list *l, uint32_t r)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (l->e[i].r == r) return &l->e[i];
    return NULL;
}

static rg_nbr *list_add(rg_list *l, uint32_t r)
{
    rg_nbr *e = list_find(l, r);
    if (e) return e;
    if (l->n == l->cap) {
        uint32_t cap = l->cap ? 2 * l->cap : 4;
        rg_nbr *ne = realloc(l->e, sizeof *ne * cap);
        if (!ne) return NULL;
        l->e = ne, l->cap = cap;
    }
    e = &l->e[l->n++];
    memset(e, 0, sizeof *e);
    e->r = r;
    return e;
}

static void list_del(rg_list *l, uint32_t r)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (l->e[i].r == r) { memmove(&l->e[i], &l->e[i + 1], sizeof *l->e * (l->n - i - 1)); l->n--; return; }
}

/* Eigenvalues (descending) of the symmetric 3×3 matrix (xx, xy, xz, yy, yz, zz). */
static void eig3(const double c[6], double l[3])
{
    double p1 = c[1] * c[1] + c[2] * c[2] + c[4] * c[4];
    double q = (c[0] + c[3] + c[5]) / 3;
    if (p1 < 1e-30 * (q * q + 1e-300)) {
        l[0] = c[0], l[1] = c[3], l[2] = c[5];
    } else {
        double p2 = (c[0] - q) * (c[0] - q) + (c[3] - q) * (c[3] - q) + (c[5] - q) * (c[5] - q) + 2 * p1;
        double p = sqrt(p2 / 6);
        double b[6] = {(c[0] - q) / p, c[1] / p, c[2] / p, (c[3] - q) / p, c[4] / p, (c[5] - q) / p};
        double r = (b[0] * (b[3] * b[5] - b[4] * b[4]) - b[1] * (b[1] * b[5] - b[4] * b[2]) +
                    b[2] * (b[1] * b[4] - b[3] * b[2])) / 2;
        double phi = r <= -1 ? (PI / 3) : r >= 1 ? 0 : acos(r) / 3;
        l[0] = q + 2 * p * cos(phi);
        l[2] = q + 2 * p * cos(phi + 2 * (PI / 3));
        l[1] = 3 * q - l[0] - l[2];
    }
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (l[j] > l[i]) { double t = l[i]; l[i] = l[j]; l[j] = t; }
}

/* Principal variances of region r's surface (from its moments). */
static void region_spread(const rg *g, uint32_t r, double l[3])
{
    const double *m = g->mom + MOM * r, a = g->area[r];
    if (!(a > 0)) { l[0] = l[1] = l[2] = 0; return; }
    double mu[3] = {m[0] / a, m[1] / a, m[2] / a};
    double c[6] = {m[3] / a - mu[0] * mu[0], m[4] / a - mu[0] * mu[1], m[5] / a - mu[0] * mu[2],
                   m[6] / a - mu[1] * mu[1], m[7] / a - mu[1] * mu[2], m[8] / a - mu[2] * mu[2]};
    eig3(c, l);
    for (int k = 0; k < 3; k++) l[k] = l[k] > 0 ? l[k] : 0;
}

/* ext and (when with_desc) desc of region r from its own moments. */
static void region_shape(rg *g, uint32_t r, int with_desc)
{
    double l[3];
    region_spread(g, r, l);
    g->ext[r] = sqrt(12 * l[0]);
    if (!with_desc) return;
    const double e = 1e-3 * g->diag;
    g->desc[DESC * r] = log(g->area[r] + e * e);
    for (int k = 0; k < 3; k++) g->desc[DESC * r + 1 + k] = 0.5 * log(l[k] + e * e);
}

/* How different two pieces look: the mean |difference| of their descriptors (natural logs, so
 * 0.7 is a factor of two in area or in one spread). Rotation-free: principal spreads. */
static double dissimilarity(const rg *g, uint32_t a, uint32_t b)
{
    double s = 0;
    for (int k = 0; k < DESC; k++) s += fabs(g->desc[DESC * a + k] - g->desc[DESC * b + k]);
    return s / DESC;
}

static double bbox_gap(const rg *g, uint32_t a, uint32_t b)
{
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double d = fmax(g->lo[3 * b + k] - g->hi[3 * a + k], g->lo[3 * a + k] - g->hi[3 * b + k]);
        if (d > 0) s += d * d;
    }
    return sqrt(s);
}

/* Whether region r touches or lies against a region of its group other than `except`. Copies of
 * a piece attached to others (piping on two cushions) are not merged as copies: that would chain
 * what they are attached to into one part; copies attached only to each other (two doors) are. */
static int attached(const rg *g, uint32_t r, uint32_t except)
{
    for (uint32_t i = 0; i < g->nb[r].n; i++) {
        const rg_nbr *e = &g->nb[r].e[i];
        if (e->r != except && (e->len > 0 || e->mine > 0 || e->theirs > 0)) return 1;
    }
    return 0;
}

/* The heap key of the boundary between a and b (e: a's entry for b). */
static rg_entry edge_key(const rg *g, uint32_t a, uint32_t b, const rg_nbr *e)
{
    const t2s_parts_geo_opts *o = g->o;
    double amin = fmin(g->area[a], g->area[b]);
    double frac = g->area_total > 0 ? amin / g->area_total : 0;
    double strength;
    if (e->len > 0) {
        double w = e->wlen / e->len;
        double wa = g->area[a] / fmax(g->ext[a], 1e-30), wb = g->area[b] / fmax(g->ext[b], 1e-30);
        double rho = e->len / (o->neck_ratio * fmax(fmax(wa, wb), 1e-30));
        double neck = rho < 1 ? 1 - rho : 0;
        strength = 1 - w * (1 - neck);
    } else {
        /* disjoint: c, how much of the more attached of the two lies against the other (trim on
         * a cushion, a rail in a leg) makes them closer; likeness matters only where they are not
         * attached (legs with legs, petals with petals) */
        double ca = g->area[a] > 0 ? e->mine / g->area[a] : 0, cb = g->area[b] > 0 ? e->theirs / g->area[b] : 0;
        double c = fmin(1.0, fmax(ca, cb));
        strength = 1 - o->contact_weight * c +
                   (1 - c) * ((g->diag > 0 ? bbox_gap(g, a, b) / g->diag : 0) + o->similarity * dissimilarity(g, a, b));
    }
    /* copies attached to nothing else of their group (legs, knobs, two doors, the two halves of
     * a frame cut at its mitres): one part, however far apart or however sharp their joint */
    if (strength >= o->weak) {
        double dis = dissimilarity(g, a, b);
        if (dis < o->twin && !attached(g, a, b) && !attached(g, b, a)) strength = o->weak * dis / o->twin;
    }
    rg_entry v = {.a = a < b ? a : b, .b = a < b ? b : a};
    v.va = g->ver[v.a], v.vb = g->ver[v.b];
    if (frac < o->tiny_area) v.tier = 0, v.k1 = frac, v.k2 = strength;
    else if (strength < o->weak) v.tier = 1, v.k1 = strength, v.k2 = frac;
    else v.tier = 2, v.k1 = strength + o->size_weight * sqrt(frac), v.k2 = frac;
    return v;
}

static int push_edges(rg *g, uint32_t a)
{
    for (uint32_t i = 0; i < g->nb[a].n; i++)
        if (rg_heap_push(&g->heap, edge_key(g, a, g->nb[a].e[i].r, &g->nb[a].e[i]))) return -1;
    return 0;
}

/* Merge regions a and b into the smaller index; 0 on success. */
static int merge(rg *g, uint32_t a, uint32_t b)
{
    uint32_t r = a < b ? a : b, d = a < b ? b : a;
    const rg_nbr *rd = list_find(&g->nb[r], d);
    const int touching = rd && rd->len > 0;
    /* disjoint pieces: the typical member's look, area-weighted; touching: the union's */
    double ar = g->area[r], ad = g->area[d], t = ar + ad > 0 ? ad / (ar + ad) : 0.5;
    for (int k = 0; k < DESC; k++) g->desc[DESC * r + k] += t * (g->desc[DESC * d + k] - g->desc[DESC * r + k]);
    for (int k = 0; k < MOM; k++) g->mom[MOM * r + k] += g->mom[MOM * d + k];
    g->area[r] += g->area[d];
    region_shape(g, r, touching);
    for (int k = 0; k < 3; k++) {
        g->lo[3 * r + k] = fminf(g->lo[3 * r + k], g->lo[3 * d + k]);
        g->hi[3 * r + k] = fmaxf(g->hi[3 * r + k], g->hi[3 * d + k]);
    }
    list_del(&g->nb[r], d);
    for (uint32_t i = 0; i < g->nb[d].n; i++) {
        rg_nbr ed = g->nb[d].e[i];
        if (ed.r == r) continue;
        rg_nbr *er = list_add(&g->nb[r], ed.r);
        if (!er) return -1;
        er->len += ed.len, er->wlen += ed.wlen;
        er->mine += ed.mine, er->theirs += ed.theirs;
        /* the neighbour's side: its entry for d folds into its entry for r */
        rg_list *lx = &g->nb[ed.r];
        rg_nbr *xd = list_find(lx, d), *xr = list_find(lx, r);
        if (xr && xd) {
            xr->len += xd->len, xr->wlen += xd->wlen;
            xr->mine += xd->mine, xr->theirs += xd->theirs;
            list_del(lx, d);
        } else if (xd) {
            xd->r = r;
        }
    }
    free(g->nb[d].e);
    memset(&g->nb[d], 0, sizeof g->nb[d]);
    g->alive[d] = 0;
    t2s_uf_link(g->parent, r, d);
    g->ver[r]++;
    g->alive_n--;
    return push_edges(g, r);
}

typedef struct arc_rec { uint32_t a, b; double len, wlen; } arc_rec;

static int arc_cmp(const void *x, const void *y)
{
    const arc_rec *p = x, *q = y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    if (p->b != q->b) return p->b < q->b ? -1 : 1;
    return 0;
}

static int u32_cmp(const void *x, const void *y)
{
    uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
    return a < b ? -1 : a > b;
}

/* Squared distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5). */
static double point_tri_d2(const double p[3], const float *a, const float *b, const float *c)
{
    double ab[3], ac[3], ap[3], q[3];
    for (int k = 0; k < 3; k++) ab[k] = (double)b[k] - a[k], ac[k] = (double)c[k] - a[k], ap[k] = p[k] - a[k];
#define DOT(u, v) ((u)[0] * (v)[0] + (u)[1] * (v)[1] + (u)[2] * (v)[2])
    double d1 = DOT(ab, ap), d2 = DOT(ac, ap);
    if (d1 <= 0 && d2 <= 0) { for (int k = 0; k < 3; k++) q[k] = a[k]; goto done; }
    double bp[3];
    for (int k = 0; k < 3; k++) bp[k] = p[k] - b[k];
    double d3 = DOT(ab, bp), d4 = DOT(ac, bp);
    if (d3 >= 0 && d4 <= d3) { for (int k = 0; k < 3; k++) q[k] = b[k]; goto done; }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double v = d1 / (d1 - d3);
        for (int k = 0; k < 3; k++) q[k] = a[k] + v * ab[k];
        goto done;
    }
    double cp[3];
    for (int k = 0; k < 3; k++) cp[k] = p[k] - c[k];
    double d5 = DOT(ab, cp), d6 = DOT(ac, cp);
    if (d6 >= 0 && d5 <= d6) { for (int k = 0; k < 3; k++) q[k] = c[k]; goto done; }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double w = d2 / (d2 - d6);
        for (int k = 0; k < 3; k++) q[k] = a[k] + w * ac[k];
        goto done;
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++) q[k] = b[k] + w * ((double)c[k] - b[k]);
        goto done;
    }
    {
        double den = 1 / (va + vb + vc), v = vb * den, w = vc * den;
        for (int k = 0; k < 3; k++) q[k] = a[k] + ab[k] * v + ac[k] * w;
    }
done:;
    double dq[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    return DOT(dq, dq);
#undef DOT
}

typedef struct cell_ent { uint32_t t, comp; float box[6]; } cell_ent; /* inline: the scan stays in cache */

/* Grid cell (x, y, z) → bucket of a power-of-two table (collisions only cost distance tests). */
static uint32_t cell_bucket(int x, int y, int z, uint32_t mask)
{
    uint32_t h = (uint32_t)x * 73856093u ^ (uint32_t)y * 19349663u ^ (uint32_t)z * 83492791u;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    return h & mask;
}

typedef struct contact_rec { uint32_t a, b; double area; } contact_rec;

static int contact_cmp(const void *x, const void *y)
{
    const contact_rec *p = x, *q = y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    return p->b < q->b ? -1 : p->b > q->b;
}

/* Disjoint pieces of one group in contact (unwelded pieces that touch or interpenetrate, as
 * modellers build furniture): for every face, the regions of other components with a triangle
 * within contact_tol of its centroid (triangles binned, by their boxes grown by tol, into a hashed
 * uniform grid, so a query reads the one cell of the point); the face's area counts towards that pair,
 * which is linked. 0, or -1 when out of memory. */
static int find_contacts(rg *g, const t2s_clean *cl, const uint32_t *label, const float *farea)
{
    const t2s_mesh *m = &cl->mesh;
    const double tol = g->o->contact_tol * g->diag;
    if (!(tol > 0) || cl->stats.components < 2) return 0;
    const uint32_t nf = m->nf;
    float lo[3], hi[3];
    t2s_mesh_bounds(m, lo, hi);
    double h = fmax(3 * tol, g->diag / 200);
    float *tb = malloc(sizeof(float) * 6 * (size_t)nf); /* triangle boxes, grown by tol */
    uint32_t *boff = NULL;
    cell_ent *btri = NULL;
    contact_rec *rec = NULL;
    size_t nrec = 0, rcap = 0, nct = 0;
    uint32_t mask = 0;
    int rc = -1;
    if (!tb) goto out;
    for (uint32_t t = 0; t < nf; t++)
        for (int k = 0; k < 3; k++) {
            float a = INFINITY, b = -INFINITY;
            for (int j = 0; j < 3; j++) {
                float x = m->pos[3 * (size_t)m->tri[3 * (size_t)t + j] + k];
                a = fminf(a, x), b = fmaxf(b, x);
            }
            tb[6 * (size_t)t + k] = a - (float)tol, tb[6 * (size_t)t + 3 + k] = b + (float)tol;
        }
#define CELL_RANGE(box, i0, i1) \
    for (int k_ = 0; k_ < 3; k_++) \
        i0[k_] = (int)floor(((box)[k_] - lo[k_]) / h), i1[k_] = (int)floor(((box)[3 + k_] - lo[k_]) / h)
    /* coarser cells while big triangles would fill too many */
    for (int attempt = 0;; attempt++, h *= 2) {
        nct = 0;
        for (uint32_t t = 0; t < nf; t++) {
            int i0[3], i1[3];
            CELL_RANGE(tb + 6 * (size_t)t, i0, i1);
            nct += (size_t)(i1[0] - i0[0] + 1) * (i1[1] - i0[1] + 1) * (i1[2] - i0[2] + 1);
        }
        if (nct <= ((size_t)16 << 20)) break;
        if (attempt == 4) { rc = 0; goto out; } /* give up on contacts: the proximity links remain */
    }
    for (mask = 1024; mask < 2 * nct && mask < (1u << 30); mask *= 2) {}
    mask--;
    boff = calloc((size_t)mask + 2, sizeof(uint32_t));
    btri = malloc(sizeof *btri * (nct ? nct : 1));
    if (!boff || !btri) goto out;
    for (int pass = 0; pass < 2; pass++) { /* count, then fill (a counting sort by bucket) */
        for (uint32_t t = 0; t < nf; t++) {
            int i0[3], i1[3];
            CELL_RANGE(tb + 6 * (size_t)t, i0, i1);
            for (int x = i0[0]; x <= i1[0]; x++)
                for (int y = i0[1]; y <= i1[1]; y++)
                    for (int z = i0[2]; z <= i1[2]; z++) {
                        uint32_t b = cell_bucket(x, y, z, mask);
                        if (pass == 0) boff[b + 1]++;
                        else {
                            cell_ent *ce = &btri[boff[b]++];
                            ce->t = t, ce->comp = cl->component[t];
                            memcpy(ce->box, tb + 6 * (size_t)t, sizeof ce->box);
                        }
                    }
        }
        if (pass == 0)
            for (uint32_t b = 0; b <= mask; b++) boff[b + 1] += boff[b];
        else
            for (uint32_t b = mask + 1; b > 0; b--) boff[b] = boff[b - 1]; /* filling advanced each start */
        if (pass == 1) boff[0] = 0;
    }
    for (uint32_t f = 0; f < nf; f++) {
        const uint32_t ra = label[cl->face_map[f]], comp_f = cl->component[f];
        const uint32_t *fv = m->tri + 3 * (size_t)f;
        double p[3];
        float pf[6]; /* the centroid as a box: the triangle boxes are grown by tol, so the
                        point's own cell holds every triangle within tol of it */
        for (int k = 0; k < 3; k++) {
            p[k] = ((double)m->pos[3 * (size_t)fv[0] + k] + m->pos[3 * (size_t)fv[1] + k] + m->pos[3 * (size_t)fv[2] + k]) / 3;
            pf[k] = pf[3 + k] = (float)p[k];
        }
        int c[3];
        for (int k = 0; k < 3; k++) c[k] = (int)floor((pf[k] - lo[k]) / h); /* as CELL_RANGE does */
        const uint32_t b = cell_bucket(c[0], c[1], c[2], mask);
        uint32_t seen[16], nseen = 0;
        for (uint32_t i = boff[b]; i < boff[b + 1]; i++) {
            const cell_ent *ce = &btri[i];
            if (ce->comp == comp_f) continue; /* one component: its boundaries say how they meet */
            const float *bx = ce->box;
            if (pf[0] < bx[0] || pf[0] > bx[3] || pf[1] < bx[1] || pf[1] > bx[4] || pf[2] < bx[2] || pf[2] > bx[5]) continue;
            const uint32_t t = ce->t, rb = label[cl->face_map[t]];
            if (rb == ra || g->grp[rb] != g->grp[ra]) continue;
            int dup = 0;
            for (uint32_t q = 0; q < nseen; q++) dup |= seen[q] == rb;
            if (dup) continue;
            const uint32_t *tv = m->tri + 3 * (size_t)t;
            if (point_tri_d2(p, m->pos + 3 * (size_t)tv[0], m->pos + 3 * (size_t)tv[1], m->pos + 3 * (size_t)tv[2]) > tol * tol)
                continue;
            if (nseen < 16) seen[nseen++] = rb;
            if (nrec == rcap) {
                size_t nc = rcap ? 2 * rcap : 1024;
                contact_rec *q = realloc(rec, sizeof *q * nc);
                if (!q) goto out;
                rec = q, rcap = nc;
            }
            rec[nrec++] = (contact_rec){ra, rb, farea[f]};
        }
    }
#undef CELL_RANGE
    if (nrec) qsort(rec, nrec, sizeof *rec, contact_cmp);
    for (size_t i = 0, j; i < nrec; i = j) {
        double a = 0;
        for (j = i; j < nrec && rec[j].a == rec[i].a && rec[j].b == rec[i].b; j++) a += rec[j].area;
        rg_nbr *x = list_add(&g->nb[rec[i].a], rec[i].b), *y = list_add(&g->nb[rec[i].b], rec[i].a);
        if (!x || !y) goto out;
        x->mine += a, y->theirs += a;
    }
    rc = 0;
out:
    free(tb);
    free(boff);
    free(btri);
    free(rec);
    return rc;
}

static int u64_cmp(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

static int link_prox(rg *g, uint32_t a, uint32_t b)
{
    return list_add(&g->nb[a], b) && list_add(&g->nb[b], a) ? 0 : -1;
}

/* Proximity links inside every group (between live regions): Prim's minimum spanning tree over
 * the bounding-box gaps (so the group can always become one part) plus each region's knn nearest
 * (so a merge can choose among more than the tree's links). O(m^2) per group of m regions. Run
 * again after the tiny and after the weak merges, as the nearest of a fragment are mostly its
 * own piece's other fragments. */
static int link_groups(rg *g)
{
    const uint32_t n = g->n, kk = g->o->knn;
    uint64_t *key = malloc(sizeof(uint64_t) * n);
    uint32_t *idx = malloc(sizeof(uint32_t) * n), *from = malloc(sizeof(uint32_t) * n);
    double *dist = malloc(sizeof(double) * n);
    uint8_t *in = malloc(n);
    uint32_t *best = malloc(sizeof(uint32_t) * (kk + 1));
    double *bestd = malloc(sizeof(double) * (kk + 1));
    int rc = -1;
    if (!key || !idx || !from || !dist || !in || !best || !bestd) goto out;
    uint32_t na = 0;
    for (uint32_t i = 0; i < n; i++)
        if (g->alive[i]) key[na++] = ((uint64_t)g->grp[i] << 32) | i;
    qsort(key, na, sizeof *key, u64_cmp);
    for (uint32_t s = 0, e; s < na; s = e) {
        for (e = s + 1; e < na && key[e] >> 32 == key[s] >> 32; e++) {}
        uint32_t m = e - s;
        if (m < 2) continue;
        for (uint32_t j = 0; j < m; j++) idx[j] = (uint32_t)key[s + j], in[j] = 0;
        in[0] = 1;
        for (uint32_t j = 1; j < m; j++) dist[j] = bbox_gap(g, idx[0], idx[j]), from[j] = 0;
        for (uint32_t it = 1; it < m; it++) {
            uint32_t jb = UINT32_MAX;
            for (uint32_t j = 1; j < m; j++)
                if (!in[j] && (jb == UINT32_MAX || dist[j] < dist[jb])) jb = j;
            in[jb] = 1;
            if (link_prox(g, idx[from[jb]], idx[jb])) goto out;
            for (uint32_t j = 1; j < m; j++) {
                if (in[j]) continue;
                double d = bbox_gap(g, idx[jb], idx[j]);
                if (d < dist[j]) dist[j] = d, from[j] = jb;
            }
        }
        for (uint32_t j = 0; j < m && kk; j++) {
            uint32_t nb = 0;
            for (uint32_t t = 0; t < m; t++) {
                if (t == j) continue;
                double d = bbox_gap(g, idx[j], idx[t]);
                if (nb == kk && d >= bestd[nb - 1]) continue;
                uint32_t q = nb < kk ? nb++ : nb - 1;
                while (q > 0 && bestd[q - 1] > d) best[q] = best[q - 1], bestd[q] = bestd[q - 1], q--;
                best[q] = t, bestd[q] = d;
            }
            for (uint32_t q = 0; q < nb; q++)
                if (link_prox(g, idx[j], idx[best[q]])) goto out;
        }
    }
    rc = 0;
out:
    free(key), free(idx), free(from), free(dist), free(in), free(best), free(bestd);
    return rc;
}

static void rg_free(rg *g)
{
    if (g->nb)
        for (uint32_t i = 0; i < g->n; i++) free(g->nb[i].e);
    free(g->nb), free(g->area), free(g->mom), free(g->ext), free(g->desc), free(g->lo), free(g->hi);
    free(g->grp), free(g->ver), free(g->parent), free(g->alive);
    rg_heap_free(&g->heap);
}

t2s_status t2s_parts_merge_geometry(const t2s_mesh *in, const t2s_clean *cl, const t2s_parts_geo_opts *opts,
                                    uint32_t *label, uint32_t *n_io, t2s_parts_geo_stats *stats)
{
    const double t0 = t2s_now_s();
    t2s_parts_geo_opts od;
    if (!opts) t2s_parts_geo_opts_default(&od), opts = &od;
    const uint32_t nf = in->nf;
    const uint32_t *group = in->face_group;
    const uint32_t n = t2s_parts_intersect_groups(nf, label, *n_io, group);
    t2s_parts_geo_stats st = {.before = n};
    rg g = {.o = opts, .n = n, .alive_n = n};
    t2s_dual d = {0};
    arc_rec *rec = NULL;
    uint32_t *tmp = NULL;
    t2s_status s = T2S_OK;
    g.area = calloc(n + 1, sizeof(double));
    g.mom = calloc((size_t)MOM * (n + 1), sizeof(double));
    g.ext = calloc(n + 1, sizeof(double));
    g.desc = calloc((size_t)DESC * (n + 1), sizeof(double));
    g.lo = malloc(sizeof(float) * 3 * (n + 1));
    g.hi = malloc(sizeof(float) * 3 * (n + 1));
    g.grp = calloc(n + 1, sizeof(uint32_t));
    g.ver = calloc(n + 1, sizeof(uint32_t));
    g.parent = malloc(sizeof(uint32_t) * (n + 1));
    g.alive = malloc(n + 1);
    g.nb = calloc(n + 1, sizeof(rg_list));
    tmp = malloc(sizeof(uint32_t) * ((size_t)n + 1));
    if (!g.area || !g.mom || !g.ext || !g.desc || !g.lo || !g.hi || !g.grp || !g.ver || !g.parent || !g.alive || !g.nb ||
        !tmp)
        goto oom;
    for (uint32_t i = 0; i < n; i++) {
        g.parent[i] = i, g.alive[i] = 1;
        for (int k = 0; k < 3; k++) g.lo[3 * i + k] = INFINITY, g.hi[3 * i + k] = -INFINITY;
    }
    /* groups, boxes (from the input faces, so a label made only of faces the cleanup dropped
     * still has a place), the budget */
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t r = label[f];
        g.grp[r] = group ? group[f] : 0;
        for (int j = 0; j < 3; j++) {
            const float *p = in->pos + 3 * (size_t)in->tri[3 * (size_t)f + j];
            for (int k = 0; k < 3; k++)
                g.lo[3 * r + k] = fminf(g.lo[3 * r + k], p[k]), g.hi[3 * r + k] = fmaxf(g.hi[3 * r + k], p[k]);
        }
    }
    memcpy(tmp, g.grp, sizeof(uint32_t) * n);
    qsort(tmp, n, sizeof(uint32_t), u32_cmp);
    for (uint32_t i = 0; i < n; i++) st.groups += !i || tmp[i] != tmp[i - 1];
    g.budget = opts->budget ? opts->budget : st.groups <= 1 ? 16 : 2 * st.groups;
    st.budget = g.budget;
    float blo[3], bhi[3];
    t2s_mesh_bounds(in, blo, bhi);
    g.diag = sqrt((double)(bhi[0] - blo[0]) * (bhi[0] - blo[0]) + (double)(bhi[1] - blo[1]) * (bhi[1] - blo[1]) +
                  (double)(bhi[2] - blo[2]) * (bhi[2] - blo[2]));
    /* areas and the touching boundaries, from the welded mesh's dual graph */
    if ((s = t2s_dual_build(&cl->mesh, &d)) != T2S_OK) goto out;
    for (uint32_t cf = 0; cf < d.nf; cf++) {
        uint32_t r = label[cl->face_map[cf]];
        double A = d.area[cf], *m = g.mom + MOM * r;
        g.area[r] += A;
        g.area_total += A;
        /* ∫x dA = A g and ∫x xᵀ dA = A/12 (Σ v vᵀ + 9 g gᵀ) over the triangle (g its centroid) */
        const float *v[3];
        for (int j = 0; j < 3; j++) v[j] = cl->mesh.pos + 3 * (size_t)cl->mesh.tri[3 * (size_t)cf + j];
        double c[3];
        for (int k = 0; k < 3; k++) c[k] = ((double)v[0][k] + v[1][k] + v[2][k]) / 3, m[k] += A * c[k];
        static const int I[6] = {0, 0, 0, 1, 1, 2}, J[6] = {0, 1, 2, 1, 2, 2};
        for (int q = 0; q < 6; q++) {
            double sv = 9 * c[I[q]] * c[J[q]];
            for (int j = 0; j < 3; j++) sv += (double)v[j][I[q]] * v[j][J[q]];
            m[3 + q] += A / 12 * sv;
        }
    }
    for (uint32_t r = 0; r < n; r++) region_shape(&g, r, 1);
    rec = malloc(sizeof *rec * (d.narc + 1));
    if (!rec) goto oom;
    uint32_t nrec = 0;
    for (uint32_t a = 0; a < d.narc; a++) {
        uint32_t la = label[cl->face_map[d.arc_f[2 * a]]], lb = label[cl->face_map[d.arc_f[2 * a + 1]]];
        if (la == lb || g.grp[la] != g.grp[lb]) continue; /* inside one segment / a designer's boundary */
        double ang = d.omc[a] * (d.concave[a] ? 1.0 : opts->eta_convex);
        double w = 1.0 / (1.0 + ang / opts->crease_scale);
        rec[nrec++] = (arc_rec){.a = la < lb ? la : lb, .b = la < lb ? lb : la, .len = d.len[a], .wlen = d.len[a] * w};
    }
    qsort(rec, nrec, sizeof *rec, arc_cmp);
    for (uint32_t i = 0, j; i < nrec; i = j) {
        double len = 0, wlen = 0;
        for (j = i; j < nrec && rec[j].a == rec[i].a && rec[j].b == rec[i].b; j++) len += rec[j].len, wlen += rec[j].wlen;
        if (!(len > 0)) continue; /* zero-length contact: leave it to the proximity links */
        rg_nbr *x = list_add(&g.nb[rec[i].a], rec[i].b), *y = list_add(&g.nb[rec[i].b], rec[i].a);
        if (!x || !y) goto oom;
        x->len = y->len = len;
        x->wlen = y->wlen = wlen;
    }
    free(rec), rec = NULL;
    if (n > 1 && find_contacts(&g, cl, label, d.area)) goto oom;
    t2s_dual_free(&d);
    /* greedy: lowest key first; stale entries (an end merged since) are skipped. The proximity
     * links are built (again) when a phase begins: before the tiny merges, before the weak ones,
     * before those for the budget. */
    for (int phase = -1;;) {
        rg_entry e = {.tier = 3};
        while (g.heap.n) {
            e = rg_heap_pop(&g.heap);
            if (g.alive[e.a] && g.alive[e.b] && g.ver[e.a] == e.va && g.ver[e.b] == e.vb) break;
            e.tier = 3;
        }
        if (phase < 2 && e.tier > phase) {
            phase = phase < 0 ? 0 : e.tier < 2 ? e.tier : 2;
            if (g.alive_n > 1 && link_groups(&g)) goto oom;
            g.heap.n = 0;
            for (uint32_t a = 0; a < n; a++)
                for (uint32_t i = 0; g.alive[a] && i < g.nb[a].n; i++)
                    if (g.nb[a].e[i].r > a && rg_heap_push(&g.heap, edge_key(&g, a, g.nb[a].e[i].r, &g.nb[a].e[i]))) goto oom;
            continue;
        }
        if (e.tier == 3) break; /* nothing left to merge */
        if (e.tier == 2 && g.alive_n <= g.budget) break; /* within budget, nothing weak or tiny left */
        if (e.tier == 0) st.merged_tiny++;
        else if (e.tier == 1) st.merged_weak++;
        else st.merged_budget++;
        if (merge(&g, e.a, e.b)) goto oom;
    }
    for (uint32_t f = 0; f < nf; f++) label[f] = t2s_uf_find(g.parent, label[f]);
    *n_io = relabel_first_face(nf, label, n, tmp);
    st.after = *n_io;
    st.seconds = t2s_now_s() - t0;
    if (stats) *stats = st;
    goto out;
oom:
    s = t2s_fail(T2S_E_RUNTIME, "parts: out of memory merging %u segments", n);
out:
    t2s_dual_free(&d);
    free(rec);
    free(tmp);
    rg_free(&g);
    return s;
}

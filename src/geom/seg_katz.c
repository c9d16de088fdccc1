/* Katz–Tal hierarchical fuzzy decomposition (see segment.h for the outline). */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "geom/dual.h"
#include "geom/edges.h"
#include "geom/maxflow.h"
#include "geom/segment.h"

typedef struct kctx {
    const t2s_mesh *m;
    const t2s_dual *d;
    const t2s_seg_opts *o;
    float *ang;          /* per arc: eta * (1 - cos) */
    float *perim;        /* per face */
    uint32_t *label;
    uint32_t next_label;
    uint32_t *local;     /* face -> index in the current patch, or T2S_NONE */
    uint32_t root_nf;
    double comp_area, comp_diag;
    int threads;
} kctx;

/* ---------- proxy: greedy crease-aware face clustering ---------- */

typedef struct cadj { uint32_t c; float len, alen; } cadj;
typedef struct clist { cadj *e; uint32_t n, cap; } clist;
typedef struct cent { double cost; uint32_t a, b, va, vb; } cent;
typedef struct cheap { cent *e; size_t n, cap; } cheap;

static int cl_lt(const cent *x, const cent *y)
{
    if (x->cost != y->cost) return x->cost < y->cost;
    if (x->a != y->a) return x->a < y->a;
    return x->b < y->b;
}

static int ch_push(cheap *h, cent v)
{
    if (h->n == h->cap) {
        size_t nc = h->cap ? h->cap * 2 : 1024;
        cent *e = realloc(h->e, sizeof(cent) * nc);
        if (!e) return 0;
        h->e = e; h->cap = nc;
    }
    size_t i = h->n++;
    while (i) { size_t p = (i - 1) / 2; if (!cl_lt(&v, &h->e[p])) break; h->e[i] = h->e[p]; i = p; }
    h->e[i] = v;
    return 1;
}

static cent ch_pop(cheap *h)
{
    cent top = h->e[0], last = h->e[--h->n];
    size_t i = 0;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= h->n) break;
        if (c + 1 < h->n && cl_lt(&h->e[c + 1], &h->e[c])) c++;
        if (!cl_lt(&h->e[c], &last)) break;
        h->e[i] = h->e[c]; i = c;
    }
    if (h->n) h->e[i] = last;
    return top;
}

static int clist_add(clist *l, uint32_t c, float len, float alen)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (l->e[i].c == c) { l->e[i].len += len; l->e[i].alen += alen; return 1; }
    if (l->n == l->cap) {
        uint32_t nc = l->cap ? l->cap * 2 : 8;
        cadj *e = realloc(l->e, sizeof(cadj) * nc);
        if (!e) return 0;
        l->e = e; l->cap = nc;
    }
    l->e[l->n++] = (cadj){ c, len, alen };
    return 1;
}

static void clist_del(clist *l, uint32_t c)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (l->e[i].c == c) { l->e[i] = l->e[--l->n]; return; }
}

/* Merge cost: area relative to the target cluster area, times a crease penalty (mean AngDist
 * across the shared boundary) and a compactness factor, so clusters stay round, similar in
 * size, and do not straddle creases until they have to. */
static double merge_cost(double aa, double ab, double pa, double pb, float len, float alen, double target)
{
    double area = aa + ab;
    double per = pa + pb - 2.0 * len;
    if (per < 0) per = 0;
    double compact = per * per / (4.0 * M_PI * area + 1e-300);
    double angm = len > 0 ? alen / len : 0;
    return area / target * (1.0 + 30.0 * angm) * sqrt(compact);
}

/* Cluster the n faces of F into at most P clusters; cl[i] gets the cluster of F[i], numbered by
 * first face. Returns the cluster count, or 0 on out-of-memory. */
static uint32_t cluster_patch(kctx *k, const uint32_t *F, uint32_t n, uint32_t P, uint32_t *cl)
{
    const t2s_dual *d = k->d;
    double *area = malloc(sizeof(double) * n), *per = malloc(sizeof(double) * n);
    uint32_t *ver = calloc(n, sizeof(uint32_t)), *par = malloc(sizeof(uint32_t) * n);
    clist *adj = calloc(n, sizeof(clist));
    cheap h = { 0 };
    uint32_t result = 0;
    if (!area || !per || !ver || !par || !adj) goto out;
    double tot = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t f = F[i];
        area[i] = d->area[f];
        per[i] = k->perim[f];
        par[i] = i;
        tot += area[i];
        for (uint32_t s = d->off[f]; s < d->off[f + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE) continue;
            uint32_t a = d->arc[s];
            if (!clist_add(&adj[i], j, d->len[a], d->len[a] * k->ang[a])) goto out;
        }
    }
    double target = tot / P;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t q = 0; q < adj[i].n; q++) {
            uint32_t j = adj[i].e[q].c;
            if (j < i) continue;
            double c = merge_cost(area[i], area[j], per[i], per[j], adj[i].e[q].len, adj[i].e[q].alen, target);
            if (!ch_push(&h, (cent){ c, i, j, 0, 0 })) goto out;
        }
    uint32_t count = n;
    while (count > P && h.n) {
        cent e = ch_pop(&h);
        if (par[e.a] != e.a || par[e.b] != e.b || ver[e.a] != e.va || ver[e.b] != e.vb) continue;
        uint32_t a = e.a, b = e.b; /* b merges into a */
        if (adj[b].n > adj[a].n) { uint32_t t = a; a = b; b = t; }
        par[b] = a;
        area[a] += area[b];
        float shared = 0;
        for (uint32_t q = 0; q < adj[b].n; q++)
            if (adj[b].e[q].c == a) shared = adj[b].e[q].len;
        per[a] += per[b] - 2.0 * shared;
        clist_del(&adj[a], b);
        for (uint32_t q = 0; q < adj[b].n; q++) {
            cadj x = adj[b].e[q];
            if (x.c == a) continue;
            if (!clist_add(&adj[a], x.c, x.len, x.alen)) goto out;
            clist_del(&adj[x.c], b);
            if (!clist_add(&adj[x.c], a, x.len, x.alen)) goto out;
            ver[x.c]++;
        }
        free(adj[b].e);
        adj[b] = (clist){ 0 };
        ver[a]++;
        count--;
        for (uint32_t q = 0; q < adj[a].n; q++) {
            uint32_t c = adj[a].e[q].c;
            double cost = merge_cost(area[a], area[c], per[a], per[c], adj[a].e[q].len, adj[a].e[q].alen, target);
            uint32_t x = a < c ? a : c, y = a < c ? c : a;
            if (!ch_push(&h, (cent){ cost, x, y, ver[x], ver[y] })) goto out;
        }
        /* neighbours' other entries went stale through ver[c]++: refresh theirs too */
        for (uint32_t q = 0; q < adj[a].n; q++) {
            uint32_t c = adj[a].e[q].c;
            for (uint32_t r = 0; r < adj[c].n; r++) {
                uint32_t g = adj[c].e[r].c;
                if (g == a) continue;
                double cost = merge_cost(area[c], area[g], per[c], per[g], adj[c].e[r].len, adj[c].e[r].alen, target);
                uint32_t x = c < g ? c : g, y = c < g ? g : c;
                if (!ch_push(&h, (cent){ cost, x, y, ver[x], ver[y] })) goto out;
            }
        }
    }
    uint32_t *map = (uint32_t *)ver; /* reuse */
    for (uint32_t i = 0; i < n; i++) map[i] = T2S_NONE;
    uint32_t nc = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t r = i;
        while (par[r] != r) r = par[r];
        par[i] = r;
        if (map[r] == T2S_NONE) map[r] = nc++;
        cl[i] = map[r];
    }
    result = nc;
out:
    if (adj) for (uint32_t i = 0; i < n; i++) free(adj[i].e);
    free(adj); free(area); free(per); free(ver); free(par); free(h.e);
    return result;
}

/* ---------- all-pairs shortest paths on the proxy graph ---------- */

typedef struct pgraph {
    uint32_t n;
    uint32_t *off, *nbr;
    float *w;
    float *dist; /* n*n */
    int threads;
} pgraph;

typedef struct dj_job { pgraph *g; int tid, nth; int ok; } dj_job;
typedef struct hq { float d; uint32_t v; } hq;

static void *dijkstra_worker(void *arg)
{
    dj_job *j = arg;
    pgraph *g = j->g;
    uint32_t n = g->n;
    size_t cap = 4 * (size_t)n + 16;
    hq *heap = malloc(sizeof(hq) * cap);
    if (!heap) { j->ok = 0; return NULL; }
    for (uint32_t s = (uint32_t)j->tid; s < n; s += (uint32_t)j->nth) {
        float *D = g->dist + (size_t)s * n;
        for (uint32_t v = 0; v < n; v++) D[v] = INFINITY;
        D[s] = 0;
        size_t hn = 0;
        heap[hn++] = (hq){ 0, s };
        while (hn) {
            hq top = heap[0], last = heap[--hn];
            size_t i = 0;
            for (;;) {
                size_t c = 2 * i + 1;
                if (c >= hn) break;
                if (c + 1 < hn && heap[c + 1].d < heap[c].d) c++;
                if (heap[c].d >= last.d) break;
                heap[i] = heap[c]; i = c;
            }
            if (hn) heap[i] = last;
            if (top.d > D[top.v]) continue;
            for (uint32_t q = g->off[top.v]; q < g->off[top.v + 1]; q++) {
                uint32_t w = g->nbr[q];
                float nd = top.d + g->w[q];
                if (nd < D[w]) {
                    D[w] = nd;
                    if (hn == cap) {
                        cap *= 2;
                        hq *h2 = realloc(heap, sizeof(hq) * cap);
                        if (!h2) { free(heap); j->ok = 0; return NULL; }
                        heap = h2;
                    }
                    size_t i2 = hn++;
                    while (i2) { size_t p = (i2 - 1) / 2; if (heap[p].d <= nd) break; heap[i2] = heap[p]; i2 = p; }
                    heap[i2] = (hq){ nd, w };
                }
            }
        }
    }
    free(heap);
    j->ok = 1;
    return NULL;
}

static int all_pairs(pgraph *g)
{
    int nth = g->threads > 1 ? g->threads : 1;
    if (g->n < 256) nth = 1;
    dj_job jobs[8];
    pthread_t th[8];
    if (nth > 8) nth = 8;
    for (int t = 0; t < nth; t++) jobs[t] = (dj_job){ g, t, nth, 0 };
    int started[8] = { 0 };
    for (int t = 1; t < nth; t++) started[t] = pthread_create(&th[t], NULL, dijkstra_worker, &jobs[t]) == 0;
    dijkstra_worker(&jobs[0]);
    int ok = jobs[0].ok;
    for (int t = 1; t < nth; t++) {
        if (started[t]) { pthread_join(th[t], NULL); ok &= jobs[t].ok; }
        else { dijkstra_worker(&jobs[t]); ok &= jobs[t].ok; }
    }
    /* disconnected pairs (should not happen inside a patch): a large finite distance */
    float mx = 0;
    size_t nn = (size_t)g->n * g->n;
    for (size_t i = 0; i < nn; i++) if (isfinite(g->dist[i]) && g->dist[i] > mx) mx = g->dist[i];
    for (size_t i = 0; i < nn; i++) if (!isfinite(g->dist[i])) g->dist[i] = 10 * mx + 1;
    return ok;
}

/* ---------- one decomposition step ---------- */

typedef struct parc { uint64_t key; float len, alen, clen; float geod; } parc;
static int parc_cmp(const void *x, const void *y)
{
    const parc *p = x, *q = y;
    return p->key < q->key ? -1 : p->key > q->key;
}
static int float_cmp(const void *x, const void *y)
{
    float a = *(const float *)x, b = *(const float *)y;
    return a < b ? -1 : a > b;
}

static void make_leaf(kctx *k, const uint32_t *F, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) k->label[F[i]] = k->next_label;
    k->next_label++;
}

static t2s_status decompose(kctx *k, uint32_t *F, uint32_t n, uint32_t depth);

/* AngDist that makes a boundary strong: concave arcs only. A convex edge (a table's rim, the
 * lip of a cup) bounds a face of a part, not a part; with AngDist relative to the patch's
 * average even a mild convex bend would otherwise pass for a crease. */
static double strength_ang(const kctx *k, uint32_t a)
{
    return k->d->concave[a] ? k->ang[a] : 0.0;
}

#define OOM() do { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto done; } while (0)

static t2s_status decompose(kctx *k, uint32_t *F, uint32_t n, uint32_t depth)
{
    const t2s_dual *d = k->d;
    const t2s_seg_opts *o = k->o;
    t2s_status st = T2S_OK;
    double areaF = 0;
    for (uint32_t i = 0; i < n; i++) areaF += d->area[F[i]];
    if (depth >= o->levels || n < 8 || (depth > 0 && areaF < o->stop_area * k->comp_area)) {
        make_leaf(k, F, n);
        return T2S_OK;
    }
    for (uint32_t i = 0; i < n; i++) k->local[F[i]] = i;

    uint32_t *reps0 = NULL;
    uint32_t *W = NULL; /* refinement scratch: owner, faces by owner, offsets */
    uint32_t *cl = NULL, *poff = NULL, *pnbr = NULL, *lab = NULL, *reps = NULL, *t1 = NULL, *t2 = NULL;
    uint32_t *bandp = NULL, *bidx = NULL, *queue = NULL, *piece = NULL;
    float *pw = NULL, *angs = NULL, *P = NULL, *G = NULL;
    double *parea = NULL, *pcen = NULL, *pnrm = NULL;
    parc *pa = NULL;
    uint8_t *fuzzy = NULL, *side = NULL;
    t2s_flow_edge *fe = NULL;
    pgraph g = { 0 };
    int leaf = 0;

    /* internal arcs: smoothness test and averages for the cut capacities */
    size_t nia = 0;
    double sum_len = 0, sum_ang = 0, sum_str = 0;
    angs = malloc(sizeof(float) * ((size_t)3 * n + 1));
    if (!angs) OOM();
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE || j < i) continue;
            uint32_t a = d->arc[s];
            if (nia < (size_t)3 * n) angs[nia] = k->ang[a];
            nia++;
            sum_len += d->len[a];
            sum_ang += k->ang[a];
            sum_str += strength_ang(k, a);
        }
    if (nia > (size_t)3 * n) nia = (size_t)3 * n;
    if (nia == 0) { leaf = 1; goto done; }
    qsort(angs, nia, sizeof(float), float_cmp);
    if (angs[nia - 1] < o->stop_angle) { leaf = 1; goto done; }
    double avg_len = sum_len / nia, avg_ang_full = sum_ang / nia, avg_str = sum_str / nia;

    /* proxy */
    uint32_t Pmax = o->proxy_faces;
    double scaled = (double)o->proxy_faces * n / k->root_nf;
    if (scaled < Pmax) Pmax = scaled < 600 ? 600 : (uint32_t)scaled;
    cl = malloc(sizeof(uint32_t) * n);
    if (!cl) OOM();
    uint32_t np;
    int identity = n <= Pmax;
    if (identity) { for (uint32_t i = 0; i < n; i++) cl[i] = i; np = n; }
    else if (!(np = cluster_patch(k, F, n, Pmax, cl))) OOM();
    if (np < 3) { leaf = 1; goto done; }
    parea = calloc(np, sizeof(double));
    pcen = calloc(3 * (size_t)np, sizeof(double));
    pnrm = calloc(3 * (size_t)np, sizeof(double));
    if (!parea || !pcen || !pnrm) OOM();
    for (uint32_t i = 0; i < n; i++) {
        uint32_t f = F[i], c = cl[i];
        double a = d->area[f];
        parea[c] += a;
        for (int q = 0; q < 3; q++) { pcen[3 * c + q] += a * d->centroid[3 * f + q]; pnrm[3 * c + q] += a * d->normal[3 * f + q]; }
    }
    for (uint32_t c = 0; c < np; c++) {
        double l = sqrt(pnrm[3 * c] * pnrm[3 * c] + pnrm[3 * c + 1] * pnrm[3 * c + 1] + pnrm[3 * c + 2] * pnrm[3 * c + 2]);
        for (int q = 0; q < 3; q++) {
            pcen[3 * c + q] /= parea[c] > 0 ? parea[c] : 1;
            pnrm[3 * c + q] /= l > 0 ? l : 1;
        }
    }
    /* proxy arcs */
    pa = malloc(sizeof(parc) * (nia + 1));
    if (!pa) OOM();
    size_t npa = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE || j < i || cl[i] == cl[j]) continue;
            uint32_t a = d->arc[s], x = cl[i] < cl[j] ? cl[i] : cl[j], y = cl[i] < cl[j] ? cl[j] : cl[i];
            if (npa == nia) break;
            pa[npa++] = (parc){ (uint64_t)x << 32 | y, d->len[a], d->len[a] * k->ang[a],
                                d->concave[a] ? d->len[a] : 0.f, d->geod[a] };
        }
    qsort(pa, npa, sizeof(parc), parc_cmp);
    size_t nu = 0;
    for (size_t i = 0; i < npa; i++) {
        if (nu && pa[nu - 1].key == pa[i].key) {
            pa[nu - 1].len += pa[i].len; pa[nu - 1].alen += pa[i].alen; pa[nu - 1].clen += pa[i].clen;
        } else pa[nu++] = pa[i];
    }
    /* arc weights */
    double sg = 0, sa = 0;
    float *pgeo = malloc(sizeof(float) * (nu + 1)), *pang = malloc(sizeof(float) * (nu + 1));
    if (!pgeo || !pang) { free(pgeo); free(pang); OOM(); }
    for (size_t i = 0; i < nu; i++) {
        uint32_t x = (uint32_t)(pa[i].key >> 32), y = (uint32_t)pa[i].key;
        if (identity) {
            pgeo[i] = pa[i].geod;
            pang[i] = pa[i].alen / (pa[i].len > 0 ? pa[i].len : 1);
        } else {
            double dx = pcen[3 * x] - pcen[3 * y], dy = pcen[3 * x + 1] - pcen[3 * y + 1], dz = pcen[3 * x + 2] - pcen[3 * y + 2];
            pgeo[i] = (float)sqrt(dx * dx + dy * dy + dz * dz);
            double cs = pnrm[3 * x] * pnrm[3 * y] + pnrm[3 * x + 1] * pnrm[3 * y + 1] + pnrm[3 * x + 2] * pnrm[3 * y + 2];
            double eta = pa[i].clen > 0.5 * pa[i].len ? o->eta_concave : o->eta_convex;
            double a1 = eta * (1.0 - cs), a2 = pa[i].alen / (pa[i].len > 0 ? pa[i].len : 1);
            pang[i] = (float)(a1 > a2 ? a1 : a2);
        }
        sg += pgeo[i];
        sa += pang[i];
    }
    double avg_g = nu ? sg / nu : 1, avg_a = nu ? sa / nu : 0;
    g.n = np;
    g.threads = k->threads;
    g.off = calloc((size_t)np + 1, sizeof(uint32_t));
    g.nbr = malloc(sizeof(uint32_t) * (2 * nu + 1));
    g.w = malloc(sizeof(float) * (2 * nu + 1));
    g.dist = malloc(sizeof(float) * (size_t)np * np);
    if (!g.off || !g.nbr || !g.w || !g.dist) { free(pgeo); free(pang); OOM(); }
    for (size_t i = 0; i < nu; i++) { g.off[(pa[i].key >> 32) + 1]++; g.off[(uint32_t)pa[i].key + 1]++; }
    for (uint32_t c = 0; c < np; c++) g.off[c + 1] += g.off[c];
    {
        uint32_t *fill = malloc(sizeof(uint32_t) * np);
        if (!fill) { free(pgeo); free(pang); OOM(); }
        memcpy(fill, g.off, sizeof(uint32_t) * np);
        for (size_t i = 0; i < nu; i++) {
            uint32_t x = (uint32_t)(pa[i].key >> 32), y = (uint32_t)pa[i].key;
            float w = (float)(o->delta * pgeo[i] / (avg_g > 0 ? avg_g : 1) +
                              (avg_a > 0 ? (1.0 - o->delta) * pang[i] / avg_a : 0.0));
            g.nbr[fill[x]] = y; g.w[fill[x]++] = w;
            g.nbr[fill[y]] = x; g.w[fill[y]++] = w;
        }
        free(fill);
    }
    free(pgeo); free(pang);
    if (!all_pairs(&g)) OOM();

    /* representatives: first minimises the summed (area-weighted) distance, then max-min */
    uint32_t kmax = o->kmax < 2 ? 2 : o->kmax > 62 ? 62 : o->kmax; /* per-split tables hold 64 */
    if (kmax + 1 > np) kmax = np - 1;
    reps = malloc(sizeof(uint32_t) * (kmax + 2));
    G = malloc(sizeof(float) * (kmax + 2));
    float *mind = malloc(sizeof(float) * np);
    if (!reps || !G || !mind) { free(mind); OOM(); }
    {
        double best = INFINITY;
        for (uint32_t c = 0; c < np; c++) {
            double s = 0;
            const float *D = g.dist + (size_t)c * np;
            for (uint32_t q = 0; q < np; q++) s += parea[q] * D[q];
            if (s < best) { best = s; reps[0] = c; }
        }
        for (uint32_t q = 0; q < np; q++) mind[q] = g.dist[(size_t)reps[0] * np + q];
        uint32_t nr = 1;
        while (nr < kmax + 1) {
            uint32_t bi = 0;
            float bv = -1;
            for (uint32_t q = 0; q < np; q++) if (mind[q] > bv) { bv = mind[q]; bi = q; }
            if (bv <= 0) break;
            reps[nr] = bi;
            G[nr] = bv; /* G(nr+1) in 1-based terms */
            nr++;
            for (uint32_t q = 0; q < np; q++) { float v = g.dist[(size_t)bi * np + q]; if (v < mind[q]) mind[q] = v; }
        }
        free(mind);
        if (nr < 2) { leaf = 1; goto done; }
        /* stop when the two farthest representatives are geometrically close */
        {
            const double *a = pcen + 3 * reps[0], *b = pcen + 3 * reps[1];
            double dd = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            if (dd < o->stop_dist * k->comp_diag) { leaf = 1; goto done; }
        }
        /* k = argmax over k of G(k) - G(k+1); G index i holds rep i (0-based), i.e. G(i+1) */
        uint32_t kk = 2;
        float bestdrop = -INFINITY;
        for (uint32_t q = 1; q + 1 < nr; q++) {
            float drop = G[q] - G[q + 1];
            if (drop > bestdrop) { bestdrop = drop; kk = q + 1; }
        }
        if (nr == 2) kk = 2;
        if (kk > kmax) kk = kmax;
        /* fuzzy clustering: P_i(f) ~ 1/d(f, rep_i); reps re-chosen to minimise sum P d */
        P = malloc(sizeof(float) * (size_t)(nr + 1) * np);
        W = malloc(sizeof(uint32_t) * (2 * (size_t)np + 66));
        if (!W) OOM();
        reps0 = malloc(sizeof(uint32_t) * (nr + 1));
        if (!P || !reps0) OOM();
        memcpy(reps0, reps, sizeof(uint32_t) * nr);
        const uint32_t kk0 = kk;
        /* weak merges only in the top weak_levels: there they find the parts (a cup's handle,
         * not its body cut in half); below, every cut stays, as part discovery only merges */
        int nomerge = o->weak_cut >= 1.0 || depth >= o->weak_levels;
        for (uint32_t attempt = 0;; attempt++) {
        memcpy(reps, reps0, sizeof(uint32_t) * nr);
        for (int iter = 0; iter < 10; iter++) {
            for (uint32_t q = 0; q < np; q++) {
                double s = 0;
                int hit = -1;
                for (uint32_t i = 0; i < kk; i++) {
                    float dv = g.dist[(size_t)reps[i] * np + q];
                    if (dv <= 0) { hit = (int)i; break; }
                    s += 1.0 / dv;
                }
                for (uint32_t i = 0; i < kk; i++)
                    P[(size_t)i * np + q] = hit >= 0 ? (hit == (int)i) : (float)((1.0 / g.dist[(size_t)reps[i] * np + q]) / s);
            }
            int changed = 0;
            /* crisp weights: only the faces a representative owns pull it. With the soft
             * 1/d memberships every far face keeps a sizeable share, and a small part's
             * representative (a box on a slab, a handle) drifts to the middle of the big one.
             * The new representative is the medoid of its faces (candidates among them too). */
            uint32_t *owner = W, *byown = W + np, *ooff = W + 2 * (size_t)np;
            memset(ooff, 0, sizeof(uint32_t) * (kk + 1));
            for (uint32_t q = 0; q < np; q++) {
                uint32_t bi = 0;
                for (uint32_t i = 1; i < kk; i++) if (P[(size_t)i * np + q] > P[(size_t)bi * np + q]) bi = i;
                owner[q] = bi;
                ooff[bi + 1]++;
            }
            for (uint32_t i = 0; i < kk; i++) ooff[i + 1] += ooff[i];
            for (uint32_t q = 0; q < np; q++) byown[ooff[owner[q]]++] = q;
            for (uint32_t i = kk; i > 0; i--) ooff[i] = ooff[i - 1];
            ooff[0] = 0;
            for (uint32_t i = 0; i < kk; i++) {
                double best = INFINITY;
                uint32_t bi = reps[i];
                const uint32_t *M = byown + ooff[i], nm = ooff[i + 1] - ooff[i];
                for (uint32_t x = 0; x < nm; x++) {
                    const float *D = g.dist + (size_t)M[x] * np;
                    double s = 0;
                    for (uint32_t y = 0; y < nm; y++) s += parea[M[y]] * D[M[y]];
                    if (s < best) { best = s; bi = M[x]; }
                }
                int dup = 0;
                for (uint32_t j = 0; j < kk; j++) if (j != i && reps[j] == bi) dup = 1;
                if (!dup && bi != reps[i]) { reps[i] = bi; changed = 1; }
            }
            if (!changed) break;
        }
        /* top two memberships per proxy node; fuzzy band */
        if (!t1) t1 = malloc(sizeof(uint32_t) * np);
        if (!t2) t2 = malloc(sizeof(uint32_t) * np);
        if (!fuzzy) fuzzy = malloc(np);
        if (!t1 || !t2 || !fuzzy) OOM();
        memset(fuzzy, 0, np);
        for (uint32_t q = 0; q < np; q++) {
            uint32_t a = 0, b = 1;
            if (P[(size_t)b * np + q] > P[(size_t)a * np + q]) { a = 1; b = 0; }
            for (uint32_t i = 2; i < kk; i++) {
                float v = P[(size_t)i * np + q];
                if (v > P[(size_t)a * np + q]) { b = a; a = i; }
                else if (v > P[(size_t)b * np + q]) b = i;
            }
            t1[q] = a; t2[q] = b;
            if (P[(size_t)a * np + q] - P[(size_t)b * np + q] < 2 * o->eps) fuzzy[q] = 1;
        }
        /* crisp proxy nodes on a crisp boundary join the band of that pair, so the cut can
         * move every boundary by at least one cluster */
        for (uint32_t q = 0; q < np; q++) {
            if (fuzzy[q]) continue;
            for (uint32_t s = g.off[q]; s < g.off[q + 1]; s++) {
                uint32_t r = g.nbr[s];
                if (t1[r] != t1[q] && (fuzzy[r] != 1 || t1[r] != t1[q])) {
                    fuzzy[q] = 2;
                    t2[q] = t1[r];
                    break;
                }
            }
        }
        /* full resolution labels and refinement */
        if (!lab) lab = malloc(sizeof(uint32_t) * n);
        if (!bandp) bandp = malloc(sizeof(uint32_t) * n);
        if (!lab || !bandp) OOM();
        for (uint32_t i = 0; i < n; i++) {
            uint32_t c = cl[i];
            lab[i] = t1[c];
            if (fuzzy[c]) {
                uint32_t a = t1[c], b = t2[c];
                bandp[i] = a < b ? a * kk + b : b * kk + a;
            } else bandp[i] = T2S_NONE;
        }
        if (!bidx) bidx = malloc(sizeof(uint32_t) * n);
        if (!fe) fe = malloc(sizeof(t2s_flow_edge) * (3 * (size_t)n + 1));
        if (!side) side = malloc((size_t)n + 2);
        if (!bidx || !fe || !side) OOM();
        for (uint32_t pi = 0; pi < kk; pi++)
            for (uint32_t pj = pi + 1; pj < kk; pj++) {
                uint32_t key = pi * kk + pj, nb = 0;
                for (uint32_t i = 0; i < n; i++) bidx[i] = bandp[i] == key ? nb++ : T2S_NONE;
                if (!nb) continue;
                uint32_t S = nb, T = nb + 1;
                size_t ne = 0;
                int has_s = 0, has_t = 0;
                for (uint32_t i = 0; i < n; i++) {
                    if (bidx[i] == T2S_NONE) continue;
                    for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
                        uint32_t j = k->local[d->nbr[s]];
                        if (j == T2S_NONE) continue;
                        uint32_t a = d->arc[s];
                        double cap = (d->len[a] / (avg_len > 0 ? avg_len : 1)) /
                                     (1.0 + (avg_ang_full > 0 ? k->ang[a] / avg_ang_full : 0.0));
                        if (bidx[j] != T2S_NONE) {
                            if (j > i) fe[ne++] = (t2s_flow_edge){ bidx[i], bidx[j], cap };
                        } else if (lab[j] == pi) { fe[ne++] = (t2s_flow_edge){ bidx[i], S, cap }; has_s = 1; }
                        else if (lab[j] == pj) { fe[ne++] = (t2s_flow_edge){ bidx[i], T, cap }; has_t = 1; }
                    }
                }
                if (!has_s || !has_t) continue; /* nothing to cut against: keep the fuzzy argmax */
                if ((st = t2s_min_cut(nb + 2, fe, (uint32_t)ne, S, T, side, NULL)) != T2S_OK) goto done;
                for (uint32_t i = 0; i < n; i++)
                    if (bidx[i] != T2S_NONE) lab[i] = side[bidx[i]] ? pi : pj;
            }
        /* weak boundaries: a boundary whose mean cut capacity (per unit length, concave
         * AngDist) is close to that of an arbitrary cut through smooth surface, and which is no
         * neck either (long against the smaller patch), separates nothing a person would call
         * a part (a cup's body cut in half); merge its two patches, weakest first. */
        {
            double *bl = calloc((size_t)kk * kk, sizeof(double)), *bc = calloc((size_t)kk * kk, sizeof(double));
            uint32_t ufp[64];
            if (!bl || !bc) { free(bl); free(bc); OOM(); }
            for (uint32_t i = 0; i < n; i++)
                for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
                    uint32_t j = k->local[d->nbr[s]];
                    if (j == T2S_NONE || j < i || lab[i] == lab[j]) continue;
                    uint32_t a = d->arc[s], x = lab[i] < lab[j] ? lab[i] : lab[j], y = lab[i] ^ lab[j] ^ x;
                    double c1 = 1.0 / (1.0 + (avg_str > 0 ? strength_ang(k, a) / avg_str : 0.0));
                    bl[x * kk + y] += d->len[a];
                    bc[x * kk + y] += d->len[a] * c1;
                }
            double parr[64] = { 0 };
            for (uint32_t i = 0; i < n; i++) parr[lab[i]] += d->area[F[i]];
            /* symmetric; then merge the weakest boundary first and re-measure the merged
             * patch's boundaries (sums of the two), until every boundary left is strong */
            for (uint32_t i = 0; i < kk; i++) {
                ufp[i] = i;
                for (uint32_t j = i + 1; j < kk; j++) {
                    bl[j * kk + i] = bl[i * kk + j];
                    bc[j * kk + i] = bc[i * kk + j];
                }
            }
            while (!nomerge) {
                double worst = 0;
                uint32_t wi = T2S_NONE, wj = T2S_NONE;
                for (uint32_t i = 0; i < kk; i++) {
                    if (ufp[i] != i) continue;
                    for (uint32_t j = i + 1; j < kk; j++) {
                        if (ufp[j] != j || bl[i * kk + j] <= 0) continue;
                        double mc = bc[i * kk + j] / bl[i * kk + j];
                        double neck = bl[i * kk + j] / sqrt(parr[i] < parr[j] ? parr[i] : parr[j]);
                        if (mc <= o->weak_cut || neck <= o->neck_cut) continue; /* a crease or a neck */
                        double score = mc * neck;
                        if (score > worst) { worst = score; wi = i; wj = j; }
                    }
                }
                if (wi == T2S_NONE) break;
                ufp[wj] = wi;
                parr[wi] += parr[wj];
                for (uint32_t q = 0; q < kk; q++) {
                    if (q == wi || q == wj) continue;
                    bl[wi * kk + q] += bl[wj * kk + q]; bl[q * kk + wi] = bl[wi * kk + q];
                    bc[wi * kk + q] += bc[wj * kk + q]; bc[q * kk + wi] = bc[wi * kk + q];
                    bl[wj * kk + q] = bl[q * kk + wj] = 0;
                }
                bl[wi * kk + wj] = bl[wj * kk + wi] = 0;
            }
            uint32_t nroots = 0;
            for (uint32_t i = 0; i < kk; i++) {
                uint32_t r = i;
                while (ufp[r] != r) r = ufp[r];
                ufp[i] = r;
                if (r == i) nroots++;
            }
            /* the merge stands only when a clear crease survives it; otherwise the joints are
             * smooth (remeshed models) and the plain Katz-Tal partition is kept */
            double strongest = 1.0;
            for (uint32_t i = 0; i < kk; i++)
                for (uint32_t j = i + 1; j < kk; j++)
                    if (ufp[i] == i && ufp[j] == j && bl[i * kk + j] > 0 && bc[i * kk + j] / bl[i * kk + j] < strongest)
                        strongest = bc[i * kk + j] / bl[i * kk + j];
            if (nroots >= 2 && strongest >= o->strong_cut) { nroots = kk; for (uint32_t i = 0; i < kk; i++) ufp[i] = i; }
            for (uint32_t i = 0; i < n; i++) lab[i] = ufp[lab[i]];
            free(bl); free(bc);
            if (nroots >= 2 || nomerge) break;
            if (kk >= nr || kk >= 64 || attempt + 1 >= o->k_attempts) {
                /* nothing but weak boundaries at any k. At the root the joints are smooth (a
                 * remeshed chair): keep the plain partition. Below it the patch is one part. */
                if (depth > 0) break;
                nomerge = 1;
                kk = kk0;
                continue;
            }
            kk++;
        }
        }
    }
    /* connected pieces of the new labels, each decomposed further */
    piece = malloc(sizeof(uint32_t) * n);
    queue = malloc(sizeof(uint32_t) * n);
    if (!piece || !queue) OOM();
    for (uint32_t i = 0; i < n; i++) piece[i] = T2S_NONE;
    uint32_t npieces = 0;
    uint32_t *order = bidx; /* reuse: faces grouped by piece */
    uint32_t *poffs = NULL;
    uint32_t total = 0;
    for (uint32_t s0 = 0; s0 < n; s0++) {
        if (piece[s0] != T2S_NONE) continue;
        uint32_t qh = 0, qt = 0;
        queue[qt++] = s0;
        piece[s0] = npieces;
        while (qh < qt) {
            uint32_t i = queue[qh++];
            order[total++] = i;
            for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
                uint32_t j = k->local[d->nbr[s]];
                if (j == T2S_NONE || piece[j] != T2S_NONE || lab[j] != lab[i]) continue;
                piece[j] = npieces;
                queue[qt++] = j;
            }
        }
        npieces++;
    }
    if (npieces < 2) { leaf = 1; goto done; }
    poffs = calloc((size_t)npieces + 1, sizeof(uint32_t));
    if (!poffs) OOM();
    for (uint32_t i = 0; i < n; i++) poffs[piece[i] + 1]++;
    for (uint32_t p = 0; p < npieces; p++) poffs[p + 1] += poffs[p];
    /* order[] lists faces piece by piece already (BFS order); translate to face ids */
    uint32_t *faces = malloc(sizeof(uint32_t) * n);
    if (!faces) { free(poffs); OOM(); }
    for (uint32_t i = 0; i < n; i++) faces[i] = F[order[i]];
    for (uint32_t i = 0; i < n; i++) k->local[F[i]] = T2S_NONE;
    /* free this level's scratch before recursing (keeps peak memory at one level) */
    free(g.off); free(g.nbr); free(g.w); free(g.dist); g = (pgraph){ 0 };
    free(cl); free(lab); free(reps); free(t1); free(t2); free(bandp); free(bidx); free(queue); free(piece);
    free(P); free(G); free(reps0); reps0 = NULL; free(W); W = NULL; free(parea); free(pcen); free(pnrm); free(pa); free(fuzzy); free(side); free(fe); free(angs);
    for (uint32_t p = 0; p < npieces && st == T2S_OK; p++)
        st = decompose(k, faces + poffs[p], poffs[p + 1] - poffs[p], depth + 1);
    free(faces);
    free(poffs);
    return st;

done:
    for (uint32_t i = 0; i < n; i++) k->local[F[i]] = T2S_NONE;
    if (st == T2S_OK && leaf) make_leaf(k, F, n);
    free(g.off); free(g.nbr); free(g.w); free(g.dist);
    free(cl); free(lab); free(reps); free(t1); free(t2); free(bandp); free(bidx); free(queue); free(piece);
    free(P); free(G); free(reps0); reps0 = NULL; free(W); W = NULL; free(parea); free(pcen); free(pnrm); free(pa); free(fuzzy); free(side); free(fe); free(angs);
    (void)poff; (void)pnbr; (void)pw;
    return st;
}

t2s_status t2s_seg_katz_run(const t2s_mesh *m, const t2s_dual *d, const uint32_t *comp, uint32_t ncomp,
                            const t2s_seg_opts *o, uint32_t *label)
{
    kctx k = { 0 };
    k.m = m; k.d = d; k.o = o; k.label = label;
    k.threads = o->threads > 0 ? o->threads : 2;
    uint32_t nf = d->nf;
    k.ang = malloc(sizeof(float) * (d->narc + 1));
    k.perim = calloc(nf, sizeof(float));
    k.local = malloc(sizeof(uint32_t) * nf);
    uint32_t *coff = calloc((size_t)ncomp + 1, sizeof(uint32_t)), *cf = malloc(sizeof(uint32_t) * nf);
    t2s_status st = T2S_OK;
    if (!k.ang || !k.perim || !k.local || !coff || !cf) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto out; }
    for (uint32_t a = 0; a < d->narc; a++)
        k.ang[a] = (float)((d->concave[a] ? o->eta_concave : o->eta_convex) * d->omc[a]);
    for (uint32_t f = 0; f < nf; f++) {
        k.local[f] = T2S_NONE;
        const uint32_t *t = m->tri + 3 * f;
        for (int q = 0; q < 3; q++) {
            const float *a = m->pos + 3 * t[q], *b = m->pos + 3 * t[(q + 1) % 3];
            k.perim[f] += sqrtf((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        }
    }
    for (uint32_t f = 0; f < nf; f++) coff[comp[f] + 1]++;
    for (uint32_t c = 0; c < ncomp; c++) coff[c + 1] += coff[c];
    {
        uint32_t *fill = malloc(sizeof(uint32_t) * (ncomp + 1));
        if (!fill) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto out; }
        memcpy(fill, coff, sizeof(uint32_t) * ncomp);
        for (uint32_t f = 0; f < nf; f++) cf[fill[comp[f]]++] = f;
        free(fill);
    }
    for (uint32_t c = 0; c < ncomp && st == T2S_OK; c++) {
        uint32_t *F = cf + coff[c], n = coff[c + 1] - coff[c];
        double lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
        k.comp_area = 0;
        for (uint32_t i = 0; i < n; i++) {
            k.comp_area += d->area[F[i]];
            for (int q = 0; q < 3; q++) {
                const float *p = m->pos + 3 * m->tri[3 * F[i] + q];
                for (int x = 0; x < 3; x++) { if (p[x] < lo[x]) lo[x] = p[x]; if (p[x] > hi[x]) hi[x] = p[x]; }
            }
        }
        k.comp_diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
        k.root_nf = n;
        st = decompose(&k, F, n, 0);
    }
out:
    free(k.ang); free(k.perim); free(k.local); free(coff); free(cf);
    return st;
}

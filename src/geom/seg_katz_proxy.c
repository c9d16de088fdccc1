/* Katz–Tal proxy: a patch with more faces than the proxy size is decomposed on clusters of its
 * faces (greedy, crease-aware: round clusters of similar area that straddle a crease only when
 * they must), so the all-pairs distances stay within n^2 of a few thousand. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/heap.h"
#include "geom/seg_katz.h"

typedef struct cadj { uint32_t c; float len, alen; } cadj;
typedef struct clist { cadj *e; uint32_t n, cap; } clist;
typedef struct cent { double cost; uint32_t a, b, va, vb; } cent;

/* Cheapest merge first; ties on the pair, then its versions (a total order, core/heap.h). The
 * versions never decide which merge happens: of the entries of one pair, at most one carries the
 * pair's current versions, and the others are skipped as stale whenever they come out. */
static int cent_before(const cent *x, const cent *y)
{
    if (x->cost != y->cost) return x->cost < y->cost;
    if (x->a != y->a) return x->a < y->a;
    if (x->b != y->b) return x->b < y->b;
    if (x->va != y->va) return x->va < y->va;
    return x->vb < y->vb;
}

T2S_HEAP_DEFINE(cent_heap, cent, cent_before)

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

uint32_t katz_cluster_faces(const katz_ctx *k, const uint32_t *F, uint32_t n, uint32_t P, uint32_t *cl)
{
    const t2s_dual *d = k->d;
    double *area = malloc(sizeof(double) * n), *per = malloc(sizeof(double) * n);
    uint32_t *ver = calloc(n, sizeof(uint32_t)), *par = malloc(sizeof(uint32_t) * n);
    clist *adj = calloc(n, sizeof(clist));
    cent_heap h = { 0 };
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
            if (cent_heap_push(&h, (cent){ c, i, j, 0, 0 })) goto out;
        }
    uint32_t count = n;
    while (count > P && h.n) {
        cent e = cent_heap_pop(&h);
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
            if (cent_heap_push(&h, (cent){ cost, x, y, ver[x], ver[y] })) goto out;
        }
        /* neighbours' other entries went stale through ver[c]++: refresh theirs too */
        for (uint32_t q = 0; q < adj[a].n; q++) {
            uint32_t c = adj[a].e[q].c;
            for (uint32_t r = 0; r < adj[c].n; r++) {
                uint32_t g = adj[c].e[r].c;
                if (g == a) continue;
                double cost = merge_cost(area[c], area[g], per[c], per[g], adj[c].e[r].len, adj[c].e[r].alen, target);
                uint32_t x = c < g ? c : g, y = c < g ? g : c;
                if (cent_heap_push(&h, (cent){ cost, x, y, ver[x], ver[y] })) goto out;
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
    free(adj); free(area); free(per); free(ver); free(par); cent_heap_free(&h);
    return result;
}

t2s_status katz_proxy_build(const katz_ctx *k, katz_patch *p)
{
    const t2s_dual *d = k->d;
    const uint32_t n = p->n, *F = p->F;
    /* the proxy shrinks with the patch: a deeper patch keeps its share of the root's proxy */
    uint32_t Pmax = k->o->proxy_faces;
    double scaled = (double)k->o->proxy_faces * n / k->root_nf;
    if (scaled < Pmax) Pmax = scaled < 600 ? 600 : (uint32_t)scaled;
    p->cl = malloc(sizeof(uint32_t) * n);
    if (!p->cl) return t2s_fail(T2S_E_RUNTIME, "segment: out of memory");
    p->identity = n <= Pmax;
    if (p->identity) {
        for (uint32_t i = 0; i < n; i++) p->cl[i] = i;
        p->np = n;
    } else if (!(p->np = katz_cluster_faces(k, F, n, Pmax, p->cl)))
        return t2s_fail(T2S_E_RUNTIME, "segment: out of memory");
    const uint32_t np = p->np;
    p->parea = calloc(np, sizeof(double));
    p->pcen = calloc(3 * (size_t)np, sizeof(double));
    p->pnrm = calloc(3 * (size_t)np, sizeof(double));
    if (!p->parea || !p->pcen || !p->pnrm) return t2s_fail(T2S_E_RUNTIME, "segment: out of memory");
    for (uint32_t i = 0; i < n; i++) {
        uint32_t f = F[i], c = p->cl[i];
        double a = d->area[f];
        p->parea[c] += a;
        for (int q = 0; q < 3; q++) {
            p->pcen[3 * c + q] += a * d->centroid[3 * f + q];
            p->pnrm[3 * c + q] += a * d->normal[3 * f + q];
        }
    }
    for (uint32_t c = 0; c < np; c++) {
        double *nr = p->pnrm + 3 * c, l = sqrt(nr[0] * nr[0] + nr[1] * nr[1] + nr[2] * nr[2]);
        for (int q = 0; q < 3; q++) {
            p->pcen[3 * c + q] /= p->parea[c] > 0 ? p->parea[c] : 1;
            nr[q] /= l > 0 ? l : 1;
        }
    }
    return T2S_OK;
}

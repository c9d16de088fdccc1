/* Katz–Tal distances: the dual graph of a patch's proxy, arc weight
 * delta * Geod/avg(Geod) + (1 - delta) * AngDist/avg(AngDist), and all-pairs shortest paths
 * (one Dijkstra per source, sources split over threads). */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "core/heap.h"
#include "geom/seg_katz.h"

typedef struct dj_job { katz_graph *g; int tid, nth; int ok; } dj_job;
typedef struct dj_entry { float d; uint32_t v; } dj_entry;

/* Ties on the vertex: a total order (core/heap.h); the distances do not depend on it, as
 * every settled vertex has its final distance whichever equal entry comes out first. */
static int dj_before(const dj_entry *x, const dj_entry *y)
{
    if (x->d != y->d) return x->d < y->d;
    return x->v < y->v;
}

T2S_HEAP_DEFINE(dj_heap, dj_entry, dj_before)

static void *dijkstra_worker(void *arg)
{
    dj_job *j = arg;
    katz_graph *g = j->g;
    uint32_t n = g->n;
    dj_heap h = { 0 }; /* one per thread, emptied per source */
    j->ok = 0;
    for (uint32_t s = (uint32_t)j->tid; s < n; s += (uint32_t)j->nth) {
        float *D = g->dist + (size_t)s * n;
        for (uint32_t v = 0; v < n; v++) D[v] = INFINITY;
        D[s] = 0;
        h.n = 0;
        if (dj_heap_push(&h, (dj_entry){ 0, s })) goto out;
        while (h.n) {
            dj_entry top = dj_heap_pop(&h);
            if (top.d > D[top.v]) continue; /* a stale entry: the vertex was reached shorter */
            for (uint32_t q = g->off[top.v]; q < g->off[top.v + 1]; q++) {
                uint32_t w = g->nbr[q];
                float nd = top.d + g->w[q];
                if (nd < D[w]) {
                    D[w] = nd;
                    if (dj_heap_push(&h, (dj_entry){ nd, w })) goto out;
                }
            }
        }
    }
    j->ok = 1;
out:
    dj_heap_free(&h);
    return NULL;
}

static int all_pairs(katz_graph *g)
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

/* one proxy arc per adjacent face pair; equal keys (node pairs) summed afterwards */
typedef struct parc { uint64_t key; float len, alen, clen; float geod; } parc;
static int parc_cmp(const void *x, const void *y)
{
    const parc *p = x, *q = y;
    return p->key < q->key ? -1 : p->key > q->key;
}

#define OOM() do { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto out; } while (0)

t2s_status katz_distances(const katz_ctx *k, katz_patch *p)
{
    const t2s_dual *d = k->d;
    const t2s_seg_opts *o = k->o;
    const uint32_t n = p->n, np = p->np, *F = p->F, *cl = p->cl;
    katz_graph *g = &p->g;
    t2s_status st = T2S_OK;
    float *pgeo = NULL, *pang = NULL;
    uint32_t *fill = NULL;
    parc *pa = malloc(sizeof(parc) * (p->n_arcs + 1));
    if (!pa) OOM();
    size_t npa = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE || j < i || cl[i] == cl[j]) continue;
            uint32_t a = d->arc[s], x = cl[i] < cl[j] ? cl[i] : cl[j], y = cl[i] < cl[j] ? cl[j] : cl[i];
            if (npa == p->n_arcs) break;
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
    /* Geod and AngDist per proxy arc: the faces' own across one face pair; between clusters
     * the centroid distance and the larger of the clusters' normal bend and their boundary's
     * mean AngDist (so a crease inside the boundary is not averaged away) */
    double sg = 0, sa = 0;
    pgeo = malloc(sizeof(float) * (nu + 1));
    pang = malloc(sizeof(float) * (nu + 1));
    if (!pgeo || !pang) OOM();
    for (size_t i = 0; i < nu; i++) {
        uint32_t x = (uint32_t)(pa[i].key >> 32), y = (uint32_t)pa[i].key;
        if (p->identity) {
            pgeo[i] = pa[i].geod;
            pang[i] = pa[i].alen / (pa[i].len > 0 ? pa[i].len : 1);
        } else {
            const double *cx = p->pcen + 3 * x, *cy = p->pcen + 3 * y, *nx = p->pnrm + 3 * x, *ny = p->pnrm + 3 * y;
            double dx = cx[0] - cy[0], dy = cx[1] - cy[1], dz = cx[2] - cy[2];
            pgeo[i] = (float)sqrt(dx * dx + dy * dy + dz * dz);
            double cs = nx[0] * ny[0] + nx[1] * ny[1] + nx[2] * ny[2];
            double eta = pa[i].clen > 0.5 * pa[i].len ? o->eta_concave : o->eta_convex;
            double a1 = eta * (1.0 - cs), a2 = pa[i].alen / (pa[i].len > 0 ? pa[i].len : 1);
            pang[i] = (float)(a1 > a2 ? a1 : a2);
        }
        sg += pgeo[i];
        sa += pang[i];
    }
    double avg_g = nu ? sg / nu : 1, avg_a = nu ? sa / nu : 0;
    g->n = np;
    g->threads = k->threads;
    g->off = calloc((size_t)np + 1, sizeof(uint32_t));
    g->nbr = malloc(sizeof(uint32_t) * (2 * nu + 1));
    g->w = malloc(sizeof(float) * (2 * nu + 1));
    g->dist = malloc(sizeof(float) * (size_t)np * np);
    fill = malloc(sizeof(uint32_t) * np);
    if (!g->off || !g->nbr || !g->w || !g->dist || !fill) OOM();
    for (size_t i = 0; i < nu; i++) { g->off[(pa[i].key >> 32) + 1]++; g->off[(uint32_t)pa[i].key + 1]++; }
    for (uint32_t c = 0; c < np; c++) g->off[c + 1] += g->off[c];
    memcpy(fill, g->off, sizeof(uint32_t) * np);
    for (size_t i = 0; i < nu; i++) {
        uint32_t x = (uint32_t)(pa[i].key >> 32), y = (uint32_t)pa[i].key;
        float w = (float)(o->delta * pgeo[i] / (avg_g > 0 ? avg_g : 1) +
                          (avg_a > 0 ? (1.0 - o->delta) * pang[i] / avg_a : 0.0));
        g->nbr[fill[x]] = y; g->w[fill[x]++] = w;
        g->nbr[fill[y]] = x; g->w[fill[y]++] = w;
    }
    if (!all_pairs(g)) OOM();
out:
    free(pa); free(pgeo); free(pang); free(fill);
    return st;
}

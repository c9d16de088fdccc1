/* Katz–Tal representatives: the first minimises the summed (area-weighted) distance to every
 * proxy node, each next one maximises its distance to the nearest chosen; k is where that
 * max-min distance G drops most (G(k) - G(k+1) largest). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/seg_katz.h"

void katz_reps_free(katz_reps *r)
{
    free(r->cand);
    free(r->G);
    memset(r, 0, sizeof *r);
}

t2s_status katz_representatives(const katz_ctx *k, const katz_patch *p, katz_reps *r, int *leaf)
{
    const uint32_t np = p->np;
    const float *dist = p->g.dist;
    memset(r, 0, sizeof *r);
    *leaf = 0;
    uint32_t kmax = k->o->kmax < 2 ? 2 : k->o->kmax > KATZ_MAX_K - 2 ? KATZ_MAX_K - 2 : k->o->kmax;
    if (kmax + 1 > np) kmax = np - 1;
    r->cand = malloc(sizeof(uint32_t) * (kmax + 2));
    r->G = malloc(sizeof(float) * (kmax + 2));
    float *mind = malloc(sizeof(float) * np);
    if (!r->cand || !r->G || !mind) {
        free(mind);
        return t2s_fail(T2S_E_RUNTIME, "segment: out of memory");
    }
    double best = INFINITY;
    for (uint32_t c = 0; c < np; c++) {
        double s = 0;
        const float *D = dist + (size_t)c * np;
        for (uint32_t q = 0; q < np; q++) s += p->parea[q] * D[q];
        if (s < best) { best = s; r->cand[0] = c; }
    }
    for (uint32_t q = 0; q < np; q++) mind[q] = dist[(size_t)r->cand[0] * np + q];
    uint32_t nr = 1;
    while (nr < kmax + 1) {
        uint32_t bi = 0;
        float bv = -1;
        for (uint32_t q = 0; q < np; q++) if (mind[q] > bv) { bv = mind[q]; bi = q; }
        if (bv <= 0) break;
        r->cand[nr] = bi;
        r->G[nr] = bv;
        nr++;
        for (uint32_t q = 0; q < np; q++) { float v = dist[(size_t)bi * np + q]; if (v < mind[q]) mind[q] = v; }
    }
    free(mind);
    r->nr = nr;
    if (nr < 2) { *leaf = 1; return T2S_OK; }
    /* one part when the two farthest representatives are geometrically close */
    const double *a = p->pcen + 3 * r->cand[0], *b = p->pcen + 3 * r->cand[1];
    double dd = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    if (dd < k->o->stop_dist * k->comp_diag) { *leaf = 1; return T2S_OK; }
    /* G index i holds candidate i (0-based), i.e. G(i+1) */
    uint32_t kk = 2;
    float bestdrop = -INFINITY;
    for (uint32_t q = 1; q + 1 < nr; q++) {
        float drop = r->G[q] - r->G[q + 1];
        if (drop > bestdrop) { bestdrop = drop; kk = q + 1; }
    }
    if (nr == 2) kk = 2;
    if (kk > kmax) kk = kmax;
    r->k = kk;
    return T2S_OK;
}

/* Katz–Tal fuzzy clustering: memberships P_i(f) ~ 1/d(f, rep_i); representatives re-chosen as
 * the medoids of the proxy nodes they own until they stay put (at most 10 rounds); a proxy node
 * whose two best memberships differ by less than 2 eps lies in the fuzzy band of that pair. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/seg_katz.h"

/* P[i * np + q] for the kk representatives */
static void memberships(const katz_graph *g, const uint32_t *reps, uint32_t kk, float *P)
{
    const uint32_t np = g->n;
    for (uint32_t q = 0; q < np; q++) {
        double s = 0;
        int hit = -1;
        for (uint32_t i = 0; i < kk; i++) {
            float dv = g->dist[(size_t)reps[i] * np + q];
            if (dv <= 0) { hit = (int)i; break; }
            s += 1.0 / dv;
        }
        for (uint32_t i = 0; i < kk; i++)
            P[(size_t)i * np + q] = hit >= 0 ? (hit == (int)i) : (float)((1.0 / g->dist[(size_t)reps[i] * np + q]) / s);
    }
}

/* Crisp weights: only the nodes a representative owns pull it. With the soft 1/d memberships
 * every far node keeps a sizeable share, and a small part's representative (a box on a slab, a
 * handle) drifts to the middle of the big one. Returns whether a representative moved.
 * W: 2 np + kk + 1 scratch. */
static int medoids(const katz_patch *p, const float *P, uint32_t kk, uint32_t *reps, uint32_t *W)
{
    const uint32_t np = p->np;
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
    int changed = 0;
    for (uint32_t i = 0; i < kk; i++) {
        double best = INFINITY;
        uint32_t bi = reps[i];
        const uint32_t *M = byown + ooff[i], nm = ooff[i + 1] - ooff[i];
        for (uint32_t x = 0; x < nm; x++) {
            const float *D = p->g.dist + (size_t)M[x] * np;
            double s = 0;
            for (uint32_t y = 0; y < nm; y++) s += p->parea[M[y]] * D[M[y]];
            if (s < best) { best = s; bi = M[x]; }
        }
        int dup = 0;
        for (uint32_t j = 0; j < kk; j++) if (j != i && reps[j] == bi) dup = 1;
        if (!dup && bi != reps[i]) { reps[i] = bi; changed = 1; }
    }
    return changed;
}

t2s_status katz_fuzzy_cluster(const katz_ctx *k, const katz_patch *p, const katz_reps *r, uint32_t kk,
                              uint32_t *lab, uint32_t *band)
{
    const uint32_t np = p->np, n = p->n;
    const katz_graph *g = &p->g;
    uint32_t *reps = malloc(sizeof(uint32_t) * (kk + 1));
    float *P = malloc(sizeof(float) * ((size_t)kk + 1) * np);
    uint32_t *W = malloc(sizeof(uint32_t) * (2 * (size_t)np + kk + 2));
    uint32_t *t1 = malloc(sizeof(uint32_t) * np), *t2 = malloc(sizeof(uint32_t) * np);
    uint8_t *fuzzy = calloc(np, 1);
    t2s_status st = T2S_OK;
    if (!reps || !P || !W || !t1 || !t2 || !fuzzy) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto out; }
    memcpy(reps, r->cand, sizeof(uint32_t) * kk);
    for (int iter = 0; iter < 10; iter++) {
        memberships(g, reps, kk, P);
        if (!medoids(p, P, kk, reps, W)) break;
    }
    /* top two memberships per proxy node; the fuzzy band */
    for (uint32_t q = 0; q < np; q++) {
        uint32_t a = 0, b = 1;
        if (P[(size_t)b * np + q] > P[(size_t)a * np + q]) { a = 1; b = 0; }
        for (uint32_t i = 2; i < kk; i++) {
            float v = P[(size_t)i * np + q];
            if (v > P[(size_t)a * np + q]) { b = a; a = i; }
            else if (v > P[(size_t)b * np + q]) b = i;
        }
        t1[q] = a; t2[q] = b;
        if (P[(size_t)a * np + q] - P[(size_t)b * np + q] < 2 * k->o->eps) fuzzy[q] = 1;
    }
    /* crisp proxy nodes on a crisp boundary join the band of that pair, so the cut can move
     * every boundary by at least one cluster */
    for (uint32_t q = 0; q < np; q++) {
        if (fuzzy[q]) continue;
        for (uint32_t s = g->off[q]; s < g->off[q + 1]; s++) {
            uint32_t o = g->nbr[s];
            if (t1[o] != t1[q]) {
                fuzzy[q] = 2;
                t2[q] = t1[o];
                break;
            }
        }
    }
    for (uint32_t i = 0; i < n; i++) {
        uint32_t c = p->cl[i];
        lab[i] = t1[c];
        if (fuzzy[c]) {
            uint32_t a = t1[c], b = t2[c];
            band[i] = a < b ? a * kk + b : b * kk + a;
        } else band[i] = T2S_NONE;
    }
out:
    free(reps); free(P); free(W); free(t1); free(t2); free(fuzzy);
    return st;
}

/* Katz–Tal refinement: the faces of each fuzzy band (pair a < b) are relabelled by a minimum
 * cut on their dual graph between the faces of patch a and of patch b around the band,
 * capacity len/avg(len) / (1 + AngDist/avg(AngDist)), so the boundary runs along short edges
 * with a strong bend. */
#include <stdlib.h>

#include "geom/maxflow.h"
#include "geom/seg_katz.h"

t2s_status katz_refine_cuts(const katz_ctx *k, const katz_patch *p, uint32_t kk, const uint32_t *band,
                            uint32_t *lab)
{
    const t2s_dual *d = k->d;
    const uint32_t n = p->n, *F = p->F;
    const double avg_len = p->avg_len > 0 ? p->avg_len : 1;
    size_t slots = 0; /* dual-graph slots of the patch: more than 3 per face at non-manifold edges */
    for (uint32_t i = 0; i < n; i++) slots += d->off[F[i] + 1] - d->off[F[i]];
    uint32_t *bidx = malloc(sizeof(uint32_t) * n);
    t2s_flow_edge *fe = malloc(sizeof(t2s_flow_edge) * (slots + 1));
    uint8_t *side = malloc((size_t)n + 2);
    t2s_status st = T2S_OK;
    if (!bidx || !fe || !side) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto out; }
    for (uint32_t pi = 0; pi < kk; pi++)
        for (uint32_t pj = pi + 1; pj < kk; pj++) {
            uint32_t key = pi * kk + pj, nb = 0;
            for (uint32_t i = 0; i < n; i++) bidx[i] = band[i] == key ? nb++ : T2S_NONE;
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
                    double cap = (d->len[a] / avg_len) / (1.0 + (p->avg_ang > 0 ? k->ang[a] / p->avg_ang : 0.0));
                    if (bidx[j] != T2S_NONE) {
                        if (j > i) fe[ne++] = (t2s_flow_edge){ bidx[i], bidx[j], cap };
                    } else if (lab[j] == pi) { fe[ne++] = (t2s_flow_edge){ bidx[i], S, cap }; has_s = 1; }
                    else if (lab[j] == pj) { fe[ne++] = (t2s_flow_edge){ bidx[i], T, cap }; has_t = 1; }
                }
            }
            if (!has_s || !has_t) continue; /* nothing to cut against: keep the fuzzy argmax */
            if ((st = t2s_min_cut(nb + 2, fe, (uint32_t)ne, S, T, side, NULL)) != T2S_OK) goto out;
            for (uint32_t i = 0; i < n; i++)
                if (bidx[i] != T2S_NONE) lab[i] = side[bidx[i]] ? pi : pj;
        }
out:
    free(bidx); free(fe); free(side);
    return st;
}

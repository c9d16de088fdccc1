/* Katz–Tal weak boundaries: a boundary whose mean cut capacity (per unit length, concave
 * AngDist) is close to that of an arbitrary cut through smooth surface, and which is no neck
 * either (long against the smaller patch), separates nothing a person would call a part (a
 * cup's body cut in half); its two patches merge, weakest first. */
#include <math.h>
#include <stdlib.h>

#include "core/union_find.h"
#include "geom/seg_katz.h"

t2s_status katz_merge_weak(const katz_ctx *k, const katz_patch *p, uint32_t kk, int nomerge, uint32_t *lab,
                           uint32_t *nroots)
{
    const t2s_dual *d = k->d;
    const t2s_seg_opts *o = k->o;
    const uint32_t n = p->n, *F = p->F;
    /* bl: boundary length per patch pair, bc: its capacity-weighted length */
    double *bl = calloc((size_t)kk * kk, sizeof(double)), *bc = calloc((size_t)kk * kk, sizeof(double));
    uint32_t ufp[KATZ_MAX_K];
    double parr[KATZ_MAX_K] = { 0 };
    if (!bl || !bc) { free(bl); free(bc); return t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); }
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE || j < i || lab[i] == lab[j]) continue;
            uint32_t a = d->arc[s], x = lab[i] < lab[j] ? lab[i] : lab[j], y = lab[i] ^ lab[j] ^ x;
            double c1 = 1.0 / (1.0 + (p->avg_str > 0 ? katz_strength_ang(k, a) / p->avg_str : 0.0));
            bl[x * kk + y] += d->len[a];
            bc[x * kk + y] += d->len[a] * c1;
        }
    for (uint32_t i = 0; i < n; i++) parr[lab[i]] += d->area[F[i]];
    /* symmetric; then merge the weakest boundary first and re-measure the merged patch's
     * boundaries (sums of the two), until every boundary left is strong */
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
        t2s_uf_link(ufp, wi, wj);
        parr[wi] += parr[wj];
        for (uint32_t q = 0; q < kk; q++) {
            if (q == wi || q == wj) continue;
            bl[wi * kk + q] += bl[wj * kk + q]; bl[q * kk + wi] = bl[wi * kk + q];
            bc[wi * kk + q] += bc[wj * kk + q]; bc[q * kk + wi] = bc[wi * kk + q];
            bl[wj * kk + q] = bl[q * kk + wj] = 0;
        }
        bl[wi * kk + wj] = bl[wj * kk + wi] = 0;
    }
    uint32_t roots = 0;
    for (uint32_t i = 0; i < kk; i++) {
        uint32_t r = t2s_uf_find(ufp, i);
        ufp[i] = r;
        if (r == i) roots++;
    }
    /* the merge stands only when a clear crease survives it; otherwise the joints are smooth
     * (remeshed models) and the plain Katz-Tal partition is kept */
    double strongest = 1.0;
    for (uint32_t i = 0; i < kk; i++)
        for (uint32_t j = i + 1; j < kk; j++)
            if (ufp[i] == i && ufp[j] == j && bl[i * kk + j] > 0 && bc[i * kk + j] / bl[i * kk + j] < strongest)
                strongest = bc[i * kk + j] / bl[i * kk + j];
    if (roots >= 2 && strongest >= o->strong_cut) {
        roots = kk;
        for (uint32_t i = 0; i < kk; i++) ufp[i] = i;
    }
    for (uint32_t i = 0; i < n; i++) lab[i] = ufp[lab[i]];
    free(bl); free(bc);
    *nroots = roots;
    return T2S_OK;
}

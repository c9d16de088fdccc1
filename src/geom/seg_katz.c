/* Katz–Tal hierarchical fuzzy decomposition (see segment.h for the outline and seg_katz.h for
 * the phases): per connected component, split a patch into k patches, then each connected piece
 * of those again, until a patch is small, smooth, one part, or `levels` deep. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/dual.h"
#include "geom/edges.h"
#include "geom/seg_katz.h"

static void make_leaf(katz_ctx *k, const uint32_t *F, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) k->label[F[i]] = k->next_label;
    k->next_label++;
}

/* Averages over the patch's inner arcs for the cut capacities; *smooth when no arc bends
 * more than stop_angle (or there is none). */
static void inner_arcs(const katz_ctx *k, katz_patch *p, int *smooth)
{
    const t2s_dual *d = k->d;
    size_t na = 0;
    double sum_len = 0, sum_ang = 0, sum_str = 0, max_ang = 0;
    for (uint32_t i = 0; i < p->n; i++)
        for (uint32_t s = d->off[p->F[i]]; s < d->off[p->F[i] + 1]; s++) {
            uint32_t j = k->local[d->nbr[s]];
            if (j == T2S_NONE || j < i) continue;
            uint32_t a = d->arc[s];
            na++;
            sum_len += d->len[a];
            sum_ang += k->ang[a];
            sum_str += katz_strength_ang(k, a);
            if (k->ang[a] > max_ang) max_ang = k->ang[a];
        }
    p->n_arcs = na;
    *smooth = na == 0 || max_ang < k->o->stop_angle;
    if (na) { p->avg_len = sum_len / na; p->avg_ang = sum_ang / na; p->avg_str = sum_str / na; }
}

static void patch_free(katz_patch *p)
{
    free(p->cl); free(p->parea); free(p->pcen); free(p->pnrm);
    free(p->g.off); free(p->g.nbr); free(p->g.w); free(p->g.dist);
    memset(p, 0, sizeof *p);
}

/* The k-way split of one patch into lab (patch per face, < KATZ_MAX_K): fuzzy clustering,
 * cuts, weak-boundary merges. When every boundary of k was weak, k grows (k_attempts in all);
 * when none is left at any k, the root keeps the plain partition of the first k and a deeper
 * patch stays whole. */
static t2s_status split_patch(const katz_ctx *k, const katz_patch *p, const katz_reps *r, uint32_t *lab)
{
    const t2s_seg_opts *o = k->o;
    uint32_t *band = malloc(sizeof(uint32_t) * p->n);
    if (!band) return t2s_fail(T2S_E_RUNTIME, "segment: out of memory");
    t2s_status st = T2S_OK;
    uint32_t kk = r->k;
    /* weak merges only in the top weak_levels: there they find the parts (a cup's handle, not
     * its body cut in half); below, every cut stays, as part discovery only merges */
    int nomerge = o->weak_cut >= 1.0 || p->depth >= o->weak_levels;
    for (uint32_t attempt = 0;; attempt++) {
        uint32_t nroots;
        if ((st = katz_fuzzy_cluster(k, p, r, kk, lab, band)) != T2S_OK) break;
        if ((st = katz_refine_cuts(k, p, kk, band, lab)) != T2S_OK) break;
        if ((st = katz_merge_weak(k, p, kk, nomerge, lab, &nroots)) != T2S_OK) break;
        if (nroots >= 2 || nomerge) break;
        if (kk >= r->nr || kk >= KATZ_MAX_K || attempt + 1 >= o->k_attempts) {
            if (p->depth > 0) break;
            nomerge = 1;
            kk = r->k;
            continue;
        }
        kk++;
    }
    free(band);
    return st;
}

/* Connected pieces of lab within the patch: order[] the patch's faces (ids) piece by piece,
 * poff[npieces + 1] their offsets. */
static t2s_status pieces_of(const katz_ctx *k, const katz_patch *p, const uint32_t *lab, uint32_t *order,
                            uint32_t **poff_out, uint32_t *npieces_out)
{
    const t2s_dual *d = k->d;
    const uint32_t n = p->n, *F = p->F;
    uint32_t *piece = malloc(sizeof(uint32_t) * n), *queue = malloc(sizeof(uint32_t) * n);
    if (!piece || !queue) { free(piece); free(queue); return t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); }
    for (uint32_t i = 0; i < n; i++) piece[i] = T2S_NONE;
    uint32_t npieces = 0, total = 0;
    for (uint32_t s0 = 0; s0 < n; s0++) {
        if (piece[s0] != T2S_NONE) continue;
        uint32_t qh = 0, qt = 0;
        queue[qt++] = s0;
        piece[s0] = npieces;
        while (qh < qt) {
            uint32_t i = queue[qh++];
            order[total++] = F[i];
            for (uint32_t s = d->off[F[i]]; s < d->off[F[i] + 1]; s++) {
                uint32_t j = k->local[d->nbr[s]];
                if (j == T2S_NONE || piece[j] != T2S_NONE || lab[j] != lab[i]) continue;
                piece[j] = npieces;
                queue[qt++] = j;
            }
        }
        npieces++;
    }
    uint32_t *poff = calloc((size_t)npieces + 1, sizeof(uint32_t));
    if (!poff) { free(piece); free(queue); return t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); }
    for (uint32_t i = 0; i < n; i++) poff[piece[i] + 1]++;
    for (uint32_t q = 0; q < npieces; q++) poff[q + 1] += poff[q];
    free(piece); free(queue);
    *poff_out = poff;
    *npieces_out = npieces;
    return T2S_OK;
}

static t2s_status decompose(katz_ctx *k, const uint32_t *F, uint32_t n, uint32_t depth)
{
    const t2s_dual *d = k->d;
    const t2s_seg_opts *o = k->o;
    double areaF = 0;
    for (uint32_t i = 0; i < n; i++) areaF += d->area[F[i]];
    /* small against its component, or a small component (a screw, a label) of a larger mesh:
     * its parts are too small for part discovery to tell apart */
    if (depth >= o->levels || n < 8 || (depth > 0 && areaF < o->stop_area * k->comp_area) ||
        areaF < o->stop_area * k->mesh_area) {
        make_leaf(k, F, n);
        return T2S_OK;
    }
    for (uint32_t i = 0; i < n; i++) k->local[F[i]] = i;
    katz_patch p = { .F = F, .n = n, .depth = depth };
    katz_reps r = { 0 };
    uint32_t *lab = NULL, *order = NULL, *poff = NULL, npieces = 0;
    int leaf = 0;
    t2s_status st = T2S_OK;
    inner_arcs(k, &p, &leaf);
    if (leaf) goto done;
    if ((st = katz_proxy_build(k, &p)) != T2S_OK) goto done;
    if (p.np < 3) { leaf = 1; goto done; }
    if ((st = katz_distances(k, &p)) != T2S_OK) goto done;
    if ((st = katz_representatives(k, &p, &r, &leaf)) != T2S_OK || leaf) goto done;
    lab = malloc(sizeof(uint32_t) * n);
    order = malloc(sizeof(uint32_t) * n);
    if (!lab || !order) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto done; }
    if ((st = split_patch(k, &p, &r, lab)) != T2S_OK) goto done;
    if ((st = pieces_of(k, &p, lab, order, &poff, &npieces)) != T2S_OK) goto done;
    if (npieces < 2) leaf = 1;
done:
    for (uint32_t i = 0; i < n; i++) k->local[F[i]] = T2S_NONE;
    /* this level's scratch goes before the recursion (peak memory of one level) */
    patch_free(&p);
    katz_reps_free(&r);
    free(lab);
    if (st == T2S_OK && leaf) make_leaf(k, F, n);
    else if (st == T2S_OK)
        for (uint32_t q = 0; q < npieces && st == T2S_OK; q++)
            st = decompose(k, order + poff[q], poff[q + 1] - poff[q], depth + 1);
    free(order);
    free(poff);
    return st;
}

t2s_status t2s_seg_katz_run(const t2s_mesh *m, const t2s_dual *d, const uint32_t *comp, uint32_t ncomp,
                            const t2s_seg_opts *o, uint32_t *label)
{
    katz_ctx k = { 0 };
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
    for (uint32_t f = 0; f < nf; f++) k.mesh_area += d->area[f];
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

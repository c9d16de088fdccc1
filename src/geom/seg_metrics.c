#include "geom/seg_metrics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/colour.h"
#include "geom/edges.h"
#include "geom/part_merge.h"

typedef struct pairw { uint64_t key; double w; } pairw;
static int pairw_cmp(const void *x, const void *y)
{
    const pairw *p = x, *q = y;
    return p->key < q->key ? -1 : p->key > q->key;
}

/* (a, b) label pairs with their summed weight, sorted by a then b; returns the pair count */
static uint32_t overlaps(const uint32_t *a, const uint32_t *b, uint32_t n, const double *w, pairw *k)
{
    for (uint32_t i = 0; i < n; i++) k[i] = (pairw){ (uint64_t)a[i] << 32 | b[i], w ? w[i] : 1.0 };
    qsort(k, n, sizeof(pairw), pairw_cmp);
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (m && k[m - 1].key == k[i].key) k[m - 1].w += k[i].w;
        else k[m++] = k[i];
    }
    return m;
}

t2s_status t2s_seg_asa(const uint32_t *seg, const uint32_t *human, uint32_t n, const double *w, double *asa)
{
    if (!n) { *asa = 1; return T2S_OK; }
    pairw *k = malloc(sizeof(pairw) * n);
    if (!k) return t2s_fail(T2S_E_RUNTIME, "segment accuracy: out of memory");
    uint32_t m = overlaps(seg, human, n, w, k);
    double total = 0, right = 0, best = 0;
    for (uint32_t i = 0; i < m; i++) {
        if (i && k[i].key >> 32 != k[i - 1].key >> 32) { right += best; best = 0; }
        if (k[i].w > best) best = k[i].w;
        total += k[i].w;
    }
    right += best;
    free(k);
    *asa = total > 0 ? right / total : 1;
    return T2S_OK;
}

t2s_status t2s_seg_boundary_recall(const t2s_clean *cl, const uint32_t *seg, const uint32_t *human, double *recall)
{
    const t2s_mesh *m = &cl->mesh;
    t2s_edges e;
    T2S_TRY(t2s_edges_build(m->tri, m->nf, &e));
    uint8_t *on = calloc(m->nv ? m->nv : 1, 1), *near = calloc(m->nv ? m->nv : 1, 1);
    if (!on || !near) {
        free(on); free(near); t2s_edges_free(&e);
        return t2s_fail(T2S_E_RUNTIME, "boundary recall: out of memory");
    }
    /* an edge differs in a labelling when two of its faces carry different labels */
#define DIFFERS(lab, ed, out)                                                                    \
    do {                                                                                         \
        out = 0;                                                                                 \
        for (uint32_t q = e.off[ed] + 1; q < e.off[ed + 1]; q++)                                 \
            if (lab[cl->face_map[e.face[q]]] != lab[cl->face_map[e.face[e.off[ed]]]]) out = 1;  \
    } while (0)
    for (uint32_t i = 0; i < e.n; i++) {
        int d;
        DIFFERS(seg, i, d);
        if (d) on[e.v[2 * i]] = on[e.v[2 * i + 1]] = 1;
    }
    for (uint32_t v = 0; v < m->nv; v++) near[v] = on[v];
    for (uint32_t i = 0; i < e.n; i++) {
        uint32_t a = e.v[2 * i], b = e.v[2 * i + 1];
        if (on[a]) near[b] = 1;
        if (on[b]) near[a] = 1;
    }
    double total = 0, hit = 0;
    for (uint32_t i = 0; i < e.n; i++) {
        int d;
        DIFFERS(human, i, d);
        if (!d) continue;
        const float *p = m->pos + 3 * e.v[2 * i], *q = m->pos + 3 * e.v[2 * i + 1];
        double len = sqrt((double)(p[0] - q[0]) * (p[0] - q[0]) + (double)(p[1] - q[1]) * (p[1] - q[1]) +
                          (double)(p[2] - q[2]) * (p[2] - q[2]));
        total += len;
        if (near[e.v[2 * i]] && near[e.v[2 * i + 1]]) hit += len;
    }
#undef DIFFERS
    free(on); free(near);
    t2s_edges_free(&e);
    *recall = total > 0 ? hit / total : 1;
    return T2S_OK;
}

t2s_status t2s_part_recovery(const uint32_t *parts, const uint32_t *human, uint32_t n, double *recovery)
{
    if (!n) { *recovery = 1; return T2S_OK; }
    uint32_t hmax = 0, pmax = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (human[i] > hmax) hmax = human[i];
        if (parts[i] > pmax) pmax = parts[i];
    }
    pairw *k = malloc(sizeof(pairw) * n);
    double *hs = calloc((size_t)hmax + 1, sizeof(double)), *ps = calloc((size_t)pmax + 1, sizeof(double));
    double *best = calloc((size_t)hmax + 1, sizeof(double));
    if (!k || !hs || !ps || !best) {
        free(k); free(hs); free(ps); free(best);
        return t2s_fail(T2S_E_RUNTIME, "part recovery: out of memory");
    }
    for (uint32_t i = 0; i < n; i++) { hs[human[i]] += 1; ps[parts[i]] += 1; }
    uint32_t m = overlaps(human, parts, n, NULL, k);
    for (uint32_t i = 0; i < m; i++) {
        uint32_t h = (uint32_t)(k[i].key >> 32), p = (uint32_t)k[i].key;
        double iou = k[i].w / (hs[h] + ps[p] - k[i].w);
        if (iou > best[h]) best[h] = iou;
    }
    uint32_t nh = 0, matched = 0;
    for (uint32_t h = 0; h <= hmax; h++) {
        if (hs[h] <= 0) continue;
        nh++;
        if (best[h] >= 0.5) matched++;
    }
    free(k); free(hs); free(ps); free(best);
    *recovery = nh ? (double)matched / nh : 1;
    return T2S_OK;
}

void t2s_oracle_opts_default(t2s_oracle_opts *o)
{
    o->delta_e = 3.0f;
    o->max_rounds = 3;
}

static double tri_area(const t2s_mesh *m, uint32_t f)
{
    const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1], *c = m->pos + 3 * m->tri[3 * f + 2];
    double u[3], v[3];
    for (int k = 0; k < 3; k++) { u[k] = (double)b[k] - a[k]; v[k] = (double)c[k] - a[k]; }
    double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

t2s_status t2s_oracle_merge(const t2s_mesh *in, const t2s_clean *cl, const uint32_t *seg, const uint32_t *human,
                            const t2s_oracle_opts *o, uint32_t *parts_out, uint32_t *nparts, double *recovery)
{
    const uint32_t nf = in->nf;
    t2s_oracle_opts def;
    if (!o) { t2s_oracle_opts_default(&def); o = &def; }
    uint32_t *label = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    double *area = malloc(sizeof(double) * (nf ? nf : 1));
    float *colours = NULL;
    double *acc = NULL;
    uint32_t *hcol = NULL;
    t2s_label_adj adj = { 0 };
    t2s_status st = T2S_OK;
    if (!label || !area) { st = t2s_fail(T2S_E_RUNTIME, "oracle merge: out of memory"); goto out; }
    /* dense labels by first face, as the style layer's labels are */
    uint32_t n = 0;
    {
        uint32_t smax = 0;
        for (uint32_t f = 0; f < nf; f++) if (seg[f] > smax) smax = seg[f];
        uint32_t *map = malloc(sizeof(uint32_t) * ((size_t)smax + 1));
        if (!map) { st = t2s_fail(T2S_E_RUNTIME, "oracle merge: out of memory"); goto out; }
        for (uint32_t i = 0; i <= smax; i++) map[i] = UINT32_MAX;
        for (uint32_t f = 0; f < nf; f++) {
            if (map[seg[f]] == UINT32_MAX) map[seg[f]] = n++;
            label[f] = map[seg[f]];
        }
        free(map);
    }
    for (uint32_t f = 0; f < nf; f++) area[f] = tri_area(in, f);
    /* colour index per human label: dense by first face, so the colours are the first of the
     * distinct sequence whatever the file's ids */
    {
        uint32_t hmax = 0, nh = 0;
        for (uint32_t f = 0; f < nf; f++) if (human[f] > hmax) hmax = human[f];
        hcol = malloc(sizeof(uint32_t) * ((size_t)hmax + 1));
        if (!hcol) { st = t2s_fail(T2S_E_RUNTIME, "oracle merge: out of memory"); goto out; }
        for (uint32_t i = 0; i <= hmax; i++) hcol[i] = UINT32_MAX;
        for (uint32_t f = 0; f < nf; f++) if (hcol[human[f]] == UINT32_MAX) hcol[human[f]] = nh++;
    }
    if ((st = t2s_label_adjacency(cl, label, &adj)) != T2S_OK) goto out;
    for (int round = 1; round <= o->max_rounds; round++) {
        /* the oracle's colours: area-weighted mean of the human labels' colours per segment */
        free(colours);
        free(acc);
        colours = malloc(sizeof(float) * 3 * (n ? n : 1));
        acc = calloc(4 * (size_t)(n ? n : 1), sizeof(double));
        if (!colours || !acc) { st = t2s_fail(T2S_E_RUNTIME, "oracle merge: out of memory"); goto out; }
        for (uint32_t f = 0; f < nf; f++) {
            float c[3];
            t2s_distinct_colour(hcol[human[f]], c);
            double a = area[f] > 0 ? area[f] : 1e-30;
            for (int k = 0; k < 3; k++) acc[4 * label[f] + k] += a * c[k];
            acc[4 * label[f] + 3] += a;
        }
        for (uint32_t i = 0; i < n; i++)
            for (int k = 0; k < 3; k++) colours[3 * i + k] = (float)(acc[4 * i + 3] > 0 ? acc[4 * i + k] / acc[4 * i + 3] : 0.5);
        uint32_t m = n;
        if ((st = t2s_merge_round(nf, label, &m, &adj, &colours, o->delta_e)) != T2S_OK) goto out;
        int stop = m >= n;
        n = m;
        if (stop) break;
    }
    if ((st = t2s_part_recovery(label, human, nf, recovery)) != T2S_OK) goto out;
    *nparts = n;
    if (parts_out) memcpy(parts_out, label, sizeof(uint32_t) * nf);
out:
    free(label); free(area); free(colours); free(acc); free(hcol);
    t2s_label_adj_free(&adj);
    return st;
}

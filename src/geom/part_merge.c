#include "geom/part_merge.h"

#include <stdlib.h>

#include "core/colour.h"
#include "core/union_find.h"
#include "geom/edges.h"

t2s_status t2s_label_adjacency(const t2s_clean *cl, const uint32_t *label_in, t2s_label_adj *adj)
{
    t2s_edges e;
    adj->a = adj->b = NULL;
    adj->n = 0;
    T2S_TRY(t2s_edges_build(cl->mesh.tri, cl->mesh.nf, &e));
    adj->a = malloc(sizeof(uint32_t) * (e.n + 1));
    adj->b = malloc(sizeof(uint32_t) * (e.n + 1));
    if (!adj->a || !adj->b) {
        t2s_edges_free(&e);
        t2s_label_adj_free(adj);
        return t2s_fail(T2S_E_RUNTIME, "label adjacency: out of memory");
    }
    for (uint32_t i = 0; i < e.n; i++)
        for (uint32_t k = e.off[i]; k + 1 < e.off[i + 1]; k++) {
            uint32_t la = label_in[cl->face_map[e.face[k]]], lb = label_in[cl->face_map[e.face[k + 1]]];
            if (la != lb) { adj->a[adj->n] = la; adj->b[adj->n] = lb; adj->n++; }
        }
    t2s_edges_free(&e);
    return T2S_OK;
}

void t2s_label_adj_free(t2s_label_adj *adj)
{
    free(adj->a);
    free(adj->b);
    adj->a = adj->b = NULL;
    adj->n = 0;
}

t2s_status t2s_merge_round(uint32_t nf, uint32_t *label, uint32_t *n_io, t2s_label_adj *adj, float **colours_io,
                           float delta_e)
{
    const uint32_t n = *n_io;
    const float *colours = *colours_io;
    uint32_t *parent = malloc(sizeof(uint32_t) * (n ? n : 1)), *map = malloc(sizeof(uint32_t) * (n ? n : 1));
    if (!parent || !map) { free(parent); free(map); return t2s_fail(T2S_E_RUNTIME, "merge: out of memory"); }
    t2s_uf_init(parent, n);
    for (uint32_t k = 0; k < adj->n; k++) {
        uint32_t a = adj->a[k], b = adj->b[k];
        if (t2s_delta_e76(colours + 3 * a, colours + 3 * b) < delta_e) t2s_uf_union(parent, a, b);
    }
    /* dense numbering by first face; a label with no face (none in practice) still gets one */
    for (uint32_t i = 0; i < n; i++) map[i] = UINT32_MAX;
    uint32_t m = 0;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t r = t2s_uf_find(parent, label[f]);
        if (map[r] == UINT32_MAX) map[r] = m++;
    }
    for (uint32_t i = 0; i < n; i++) {
        uint32_t r = t2s_uf_find(parent, i);
        if (map[r] == UINT32_MAX) map[r] = m++;
    }
    float *merged = calloc(3 * (size_t)(m ? m : 1), sizeof(float));
    uint32_t *cnt = calloc(m ? m : 1, sizeof(uint32_t));
    if (!merged || !cnt) {
        free(parent); free(map); free(merged); free(cnt);
        return t2s_fail(T2S_E_RUNTIME, "merge: out of memory");
    }
    for (uint32_t f = 0; f < nf; f++) label[f] = map[t2s_uf_find(parent, label[f])];
    uint32_t w = 0;
    for (uint32_t k = 0; k < adj->n; k++) {
        uint32_t a = map[t2s_uf_find(parent, adj->a[k])], b = map[t2s_uf_find(parent, adj->b[k])];
        if (a != b) adj->a[w] = a, adj->b[w] = b, w++;
    }
    adj->n = w;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t t = map[t2s_uf_find(parent, i)];
        for (int k = 0; k < 3; k++) merged[3 * t + k] += colours[3 * i + k];
        cnt[t]++;
    }
    for (uint32_t t = 0; t < m; t++)
        for (int k = 0; k < 3; k++) merged[3 * t + k] /= (float)(cnt[t] ? cnt[t] : 1);
    free(cnt); free(map); free(parent);
    free(*colours_io);
    *colours_io = merged;
    *n_io = m;
    return T2S_OK;
}

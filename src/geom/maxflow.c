#include "geom/maxflow.h"

#include <stdlib.h>
#include <string.h>

t2s_status t2s_min_cut(uint32_t n, const t2s_flow_edge *e, uint32_t ne, uint32_t s, uint32_t t, uint8_t *side,
                       double *flow_out)
{
    /* CSR of directed arcs; arc 2k and 2k+1 are the two directions of edge k (each other's reverse) */
    uint32_t *off = calloc((size_t)n + 1, sizeof(uint32_t));
    uint32_t *arc_at = malloc(sizeof(uint32_t) * (2 * (size_t)ne + 1));
    uint32_t *head = malloc(sizeof(uint32_t) * (2 * (size_t)ne + 1));
    double *res = malloc(sizeof(double) * (2 * (size_t)ne + 1));
    int32_t *level = malloc(sizeof(int32_t) * n);
    uint32_t *it = malloc(sizeof(uint32_t) * n);
    uint32_t *queue = malloc(sizeof(uint32_t) * n);
    uint32_t *stack = malloc(sizeof(uint32_t) * (n + 1)); /* arcs on the current path */
    if (!off || !arc_at || !head || !res || !level || !it || !queue || !stack) {
        free(off); free(arc_at); free(head); free(res); free(level); free(it); free(queue); free(stack);
        return t2s_fail(T2S_E_RUNTIME, "min-cut: out of memory for %u nodes", n);
    }
    for (uint32_t k = 0; k < ne; k++) {
        off[e[k].a + 1]++;
        off[e[k].b + 1]++;
        head[2 * k] = e[k].b;     /* arc a->b */
        head[2 * k + 1] = e[k].a; /* arc b->a */
        res[2 * k] = res[2 * k + 1] = e[k].cap > 0 ? e[k].cap : 0;
    }
    for (uint32_t v = 0; v < n; v++) off[v + 1] += off[v];
    uint32_t *fill = it;
    memcpy(fill, off, sizeof(uint32_t) * n);
    for (uint32_t k = 0; k < ne; k++) {
        arc_at[fill[e[k].a]++] = 2 * k;
        arc_at[fill[e[k].b]++] = 2 * k + 1;
    }
    double flow = 0;
    for (;;) {
        for (uint32_t v = 0; v < n; v++) level[v] = -1;
        uint32_t qh = 0, qt = 0;
        queue[qt++] = s;
        level[s] = 0;
        while (qh < qt) {
            uint32_t v = queue[qh++];
            for (uint32_t i = off[v]; i < off[v + 1]; i++) {
                uint32_t a = arc_at[i], w = head[a];
                if (res[a] > 1e-12 && level[w] < 0) { level[w] = level[v] + 1; queue[qt++] = w; }
            }
        }
        if (level[t] < 0) break;
        memcpy(it, off, sizeof(uint32_t) * n);
        /* blocking flow: walk forward along admissible arcs, retreat on dead ends */
        uint32_t depth = 0, v = s;
        for (;;) {
            if (v == t) {
                double b = 1e300;
                for (uint32_t i = 0; i < depth; i++) if (res[stack[i]] < b) b = res[stack[i]];
                uint32_t cut = depth;
                for (uint32_t i = 0; i < depth; i++) {
                    res[stack[i]] -= b;
                    res[stack[i] ^ 1] += b;
                    if (res[stack[i]] <= 1e-12 && cut == depth) cut = i;
                }
                flow += b;
                depth = cut;
                v = depth ? head[stack[depth - 1]] : s;
                continue;
            }
            int advanced = 0;
            for (; it[v] < off[v + 1]; it[v]++) {
                uint32_t a = arc_at[it[v]], w = head[a];
                if (res[a] > 1e-12 && level[w] == level[v] + 1) {
                    stack[depth++] = a;
                    v = w;
                    advanced = 1;
                    break;
                }
            }
            if (advanced) continue;
            if (v == s) break;
            level[v] = -1; /* dead end */
            depth--;
            v = depth ? head[stack[depth - 1]] : s;
            it[v]++;
        }
    }
    /* source side: reachable in the residual graph */
    memset(side, 0, n);
    uint32_t qh = 0, qt = 0;
    queue[qt++] = s;
    side[s] = 1;
    while (qh < qt) {
        uint32_t v = queue[qh++];
        for (uint32_t i = off[v]; i < off[v + 1]; i++) {
            uint32_t a = arc_at[i], w = head[a];
            if (res[a] > 1e-12 && !side[w]) { side[w] = 1; queue[qt++] = w; }
        }
    }
    if (flow_out) *flow_out = flow;
    free(off); free(arc_at); free(head); free(res); free(level); free(it); free(queue); free(stack);
    return T2S_OK;
}

#include "geom/subdivide.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/heap.h"
#include "geom/edges.h"

void t2s_subdiv_free(t2s_subdiv *s)
{
    t2s_mesh_free(&s->mesh);
    free(s->face_map);
    memset(s, 0, sizeof *s);
}

typedef struct hent { double len2; uint32_t a, b; } hent;

/* Ties broken by vertex indices so the result never depends on heap internals. */
static int hgt(const hent *x, const hent *y)
{
    if (x->len2 != y->len2) return x->len2 > y->len2;
    if (x->a != y->a) return x->a < y->a;
    return x->b < y->b;
}

T2S_HEAP_DEFINE(len_heap, hent, hgt)

static double len2(const float *pos, uint32_t a, uint32_t b)
{
    const float *p = pos + 3 * a, *q = pos + 3 * b;
    double dx = (double)p[0] - q[0], dy = (double)p[1] - q[1], dz = (double)p[2] - q[2];
    return dx * dx + dy * dy + dz * dz;
}

typedef struct ilist { uint32_t *f; uint32_t n, cap; } ilist;

static int il_add(ilist *l, uint32_t f)
{
    if (l->n == l->cap) {
        uint32_t nc = l->cap ? 2 * l->cap : 8;
        uint32_t *p = realloc(l->f, sizeof(uint32_t) * nc);
        if (!p) return 0;
        l->f = p;
        l->cap = nc;
    }
    l->f[l->n++] = f;
    return 1;
}

static void il_replace(ilist *l, uint32_t from, uint32_t to)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (l->f[i] == from) { l->f[i] = to; return; }
}

t2s_status t2s_geom_subdivide(const t2s_mesh *in, uint32_t target, t2s_subdiv *out)
{
    memset(out, 0, sizeof *out);
    T2S_TRY(t2s_mesh_validate(in, "subdivide"));
    uint32_t nf0 = in->nf, nv0 = in->nv;
    uint32_t fcap = target > nf0 ? target + 64 : nf0;
    /* every split adds one vertex and at least one face */
    uint32_t vcap = nv0 + (fcap - nf0) + 1;
    t2s_mesh *m = &out->mesh;
    m->pos = malloc(sizeof(float) * 3 * vcap);
    m->tri = malloc(sizeof(uint32_t) * 3 * fcap);
    out->face_map = malloc(sizeof(uint32_t) * fcap);
    if (in->nrm) m->nrm = malloc(sizeof(float) * 3 * vcap);
    if (in->uv) m->uv = malloc(sizeof(float) * 2 * vcap);
    if (in->col) m->col = malloc(sizeof(float) * 4 * vcap);
    if (in->face_group) m->face_group = malloc(sizeof(uint32_t) * fcap);
    ilist *inc = calloc(vcap, sizeof(ilist));
    len_heap h = { 0 };
    t2s_edges E = { 0 };
    t2s_status st = T2S_OK;
    if (!m->pos || !m->tri || !out->face_map || (in->nrm && !m->nrm) || (in->uv && !m->uv) || (in->col && !m->col) ||
        (in->face_group && !m->face_group) || !inc) {
        st = t2s_fail(T2S_E_RUNTIME, "subdivide: out of memory for %u faces", fcap);
        goto done;
    }
    memcpy(m->pos, in->pos, sizeof(float) * 3 * nv0);
    memcpy(m->tri, in->tri, sizeof(uint32_t) * 3 * nf0);
    if (m->nrm) memcpy(m->nrm, in->nrm, sizeof(float) * 3 * nv0);
    if (m->uv) memcpy(m->uv, in->uv, sizeof(float) * 2 * nv0);
    if (m->col) memcpy(m->col, in->col, sizeof(float) * 4 * nv0);
    if (m->face_group) memcpy(m->face_group, in->face_group, sizeof(uint32_t) * nf0);
    for (uint32_t f = 0; f < nf0; f++) out->face_map[f] = f;
    m->nv = nv0;
    m->nf = nf0;

#define LEN2(a, b) len2(m->pos, (a), (b))
    if ((st = t2s_edges_build(m->tri, nf0, &E)) != T2S_OK) goto done;
    double maxl = 0;
    for (uint32_t e = 0; e < E.n; e++) {
        double l2 = LEN2(E.v[2 * e], E.v[2 * e + 1]);
        if (l2 > maxl) maxl = l2;
        if (len_heap_push(&h, (hent){ l2, E.v[2 * e], E.v[2 * e + 1] })) { st = T2S_NOMEM("allocation"); goto done; }
    }
    out->max_edge_before = out->max_edge_after = (float)sqrt(maxl);
    t2s_edges_free(&E);
    for (uint32_t f = 0; f < nf0; f++)
        for (int k = 0; k < 3; k++)
            if (!il_add(&inc[m->tri[3 * f + k]], f)) { st = T2S_NOMEM("allocation"); goto done; }

    uint32_t around[64];
    while (m->nf < target && h.n) {
        hent top = len_heap_pop(&h);
        uint32_t a = top.a, b = top.b;
        /* faces that still have edge a-b (none: stale entry) */
        uint32_t na = 0;
        ilist *la = &inc[a];
        for (uint32_t i = 0; i < la->n && na < 64; i++) {
            const uint32_t *t = m->tri + 3 * la->f[i];
            if (t[0] == b || t[1] == b || t[2] == b) around[na++] = la->f[i];
        }
        if (!na) continue;
        if (m->nf + na > fcap) break; /* would overshoot the allocation: close enough to target */
        uint32_t mv = m->nv++;
        for (int k = 0; k < 3; k++) m->pos[3 * mv + k] = 0.5f * (m->pos[3 * a + k] + m->pos[3 * b + k]);
        if (m->nrm) {
            float n[3], l = 0;
            for (int k = 0; k < 3; k++) { n[k] = m->nrm[3 * a + k] + m->nrm[3 * b + k]; l += n[k] * n[k]; }
            l = l > 0 ? 1.0f / sqrtf(l) : 0.0f;
            for (int k = 0; k < 3; k++) m->nrm[3 * mv + k] = n[k] * l;
        }
        if (m->uv) for (int k = 0; k < 2; k++) m->uv[2 * mv + k] = 0.5f * (m->uv[2 * a + k] + m->uv[2 * b + k]);
        if (m->col) for (int k = 0; k < 4; k++) m->col[4 * mv + k] = 0.5f * (m->col[4 * a + k] + m->col[4 * b + k]);
        for (uint32_t i = 0; i < na; i++) {
            uint32_t f = around[i];
            uint32_t *t = m->tri + 3 * f;
            int k = 0;
            while (!((t[k] == a && t[(k + 1) % 3] == b) || (t[k] == b && t[(k + 1) % 3] == a))) k++;
            uint32_t x = t[k], y = t[(k + 1) % 3], c = t[(k + 2) % 3];
            uint32_t g = m->nf++;
            t[0] = x; t[1] = mv; t[2] = c;
            uint32_t *tg = m->tri + 3 * g;
            tg[0] = mv; tg[1] = y; tg[2] = c;
            out->face_map[g] = out->face_map[f];
            if (m->face_group) m->face_group[g] = m->face_group[f];
            il_replace(&inc[y], f, g);
            if (!il_add(&inc[mv], f) || !il_add(&inc[mv], g) || !il_add(&inc[c], g) ||
                len_heap_push(&h, (hent){ LEN2(mv, c), mv < c ? mv : c, mv < c ? c : mv })) {
                st = T2S_NOMEM("allocation");
                goto done;
            }
        }
        double half = LEN2(a, mv);
        if (len_heap_push(&h, (hent){ half, a < mv ? a : mv, a < mv ? mv : a }) ||
            len_heap_push(&h, (hent){ LEN2(mv, b), b < mv ? b : mv, b < mv ? mv : b })) {
            st = T2S_NOMEM("allocation");
            goto done;
        }
        out->splits++;
    }
    /* longest remaining edge */
    while (h.n) {
        hent top = len_heap_pop(&h);
        int live = 0;
        ilist *la = &inc[top.a];
        for (uint32_t i = 0; i < la->n && !live; i++) {
            const uint32_t *t = m->tri + 3 * la->f[i];
            if (t[0] == top.b || t[1] == top.b || t[2] == top.b) live = 1;
        }
        if (live) { out->max_edge_after = (float)sqrt(top.len2); break; }
    }
#undef LEN2

done:
    if (inc)
        for (uint32_t v = 0; v < vcap; v++) free(inc[v].f);
    free(inc);
    len_heap_free(&h);
    t2s_edges_free(&E);
    if (st != T2S_OK) t2s_subdiv_free(out);
    return st;
}

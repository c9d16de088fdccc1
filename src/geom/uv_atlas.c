/* UV atlas assembly (see uv_atlas.h): keep the file's layout when it is valid, else cut charts
 * (uv_charts.c), pack them (uv_pack.c) and write the split mesh; then measure it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"
#include "core/union_find.h"
#include "geom/uv_atlas.h"
#include "geom/uv_atlas_internal.h"

typedef struct weighted { double v, w; } weighted;

static int cmp_weighted(const void *pa, const void *pb)
{
    const weighted *a = pa, *b = pb;
    return a->v < b->v ? -1 : a->v > b->v;
}

/* density_spread and wasted_share of a finished atlas. */
static t2s_status measure(const t2s_mesh *in, t2s_uv_atlas *a)
{
    const t2s_mesh *m = &a->mesh;
    weighted *d = malloc(sizeof(weighted) * (m->nf ? m->nf : 1));
    if (!d) return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    double covered = 0, total = 0;
    uint32_t n = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        const float *p = in->pos + 3 * in->tri[3 * f], *q = in->pos + 3 * in->tri[3 * f + 1], *r = in->pos + 3 * in->tri[3 * f + 2];
        double e1[3], e2[3];
        for (int k = 0; k < 3; k++) e1[k] = (double)q[k] - p[k], e2[k] = (double)r[k] - p[k];
        double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
        double a3 = 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
        const float *u = m->uv + 2 * m->tri[3 * f], *v = m->uv + 2 * m->tri[3 * f + 1], *w = m->uv + 2 * m->tri[3 * f + 2];
        double a2 = 0.5 * fabs(((double)v[0] - u[0]) * ((double)w[1] - u[1]) - ((double)v[1] - u[1]) * ((double)w[0] - u[0]));
        covered += a2;
        if (a3 > 0) {
            d[n++] = (weighted){sqrt(a2 / a3) * a->texture_size, a3};
            total += a3;
        }
    }
    a->wasted_share = (float)fmax(0.0, 1.0 - covered);
    a->density_spread = 1.0f;
    if (n) {
        qsort(d, n, sizeof *d, cmp_weighted);
        double acc = 0, p5 = -1, p95 = d[n - 1].v;
        for (uint32_t i = 0; i < n; i++) {
            acc += d[i].w;
            if (p5 < 0 && acc >= 0.05 * total) p5 = d[i].v;
            if (acc >= 0.95 * total) {
                p95 = d[i].v;
                break;
            }
        }
        a->density_spread = p5 > 0 ? (float)(p95 / p5) : INFINITY;
    }
    free(d);
    return T2S_OK;
}

typedef struct corner_key { uint32_t vertex, part, face; } corner_key;

static int cmp_corner_key(const void *pa, const void *pb)
{
    const corner_key *a = pa, *b = pb;
    if (a->vertex != b->vertex) return a->vertex < b->vertex ? -1 : 1;
    if (a->part != b->part) return a->part < b->part ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

/* File layout kept: charts are the uv-connected pieces (faces sharing a vertex) of each part. */
static t2s_status keep_file_uvs(const t2s_mesh *in, const uint32_t *part, t2s_uv_atlas *a)
{
    T2S_TRY(t2s_mesh_copy(in, &a->mesh));
    a->from_file = 1;
    a->vertex_of = malloc(sizeof(uint32_t) * (in->nv ? in->nv : 1));
    a->chart_of_face = malloc(sizeof(uint32_t) * in->nf);
    uint32_t *uf = malloc(sizeof(uint32_t) * in->nf);
    if (!a->vertex_of || !a->chart_of_face || !uf) {
        free(uf);
        return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    }
    for (uint32_t v = 0; v < in->nv; v++) a->vertex_of[v] = v;
    t2s_uf_init(uf, in->nf);
    /* corners sorted by (vertex, part, face): faces of one part that share a vertex are joined */
    corner_key *ck = malloc(sizeof(corner_key) * 3 * (size_t)in->nf);
    if (!ck) {
        free(uf);
        return t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
    }
    for (uint32_t f = 0; f < in->nf; f++)
        for (int k = 0; k < 3; k++) ck[3 * f + k] = (corner_key){in->tri[3 * f + k], part ? part[f] : 0, f};
    qsort(ck, 3 * (size_t)in->nf, sizeof *ck, cmp_corner_key);
    for (size_t i = 1; i < 3 * (size_t)in->nf; i++)
        if (ck[i].vertex == ck[i - 1].vertex && ck[i].part == ck[i - 1].part) {
            t2s_uf_union(uf, ck[i].face, ck[i - 1].face);
        }
    free(ck);
    a->n_charts = 0;
    for (uint32_t f = 0; f < in->nf; f++) {
        uint32_t r = t2s_uf_find(uf, f);
        a->chart_of_face[f] = r == f ? a->n_charts++ : a->chart_of_face[r];
    }
    free(uf);
    return T2S_OK;
}

static t2s_status write_generated(const t2s_mesh *in, const t2s_uv_charts *cs, const t2s_uv_place *place,
                                  double scale, t2s_uv_atlas *a)
{
    const uint32_t nf = in->nf;
    t2s_mesh *m = &a->mesh;
    uint32_t *chart_vert_base = malloc(sizeof(uint32_t) * (cs->n + 1));
    uint32_t *face_slot = malloc(sizeof(uint32_t) * nf); /* index of the face inside its chart */
    t2s_hmap map = {0}; /* (global chart vertex, input vertex) -> atlas vertex */
    int map_ok = t2s_hmap_init(&map, sizeof(uint64_t), 3 * (size_t)nf) == T2S_OK;
    if (!map_ok) t2s_clear_error();
    uint32_t *src_vertex = malloc(sizeof(uint32_t) * 3 * (size_t)nf); /* per atlas vertex */
    uint32_t *src_chart_vert = malloc(sizeof(uint32_t) * 3 * (size_t)nf);
    a->chart_of_face = malloc(sizeof(uint32_t) * nf);
    m->tri = malloc(sizeof(uint32_t) * 3 * (size_t)nf);
    t2s_status st = T2S_OK;
    if (!chart_vert_base || !face_slot || !map_ok || !src_vertex || !src_chart_vert || !a->chart_of_face ||
        !m->tri) {
        st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        goto out;
    }
    chart_vert_base[0] = 0;
    for (uint32_t c = 0; c < cs->n; c++) {
        chart_vert_base[c + 1] = chart_vert_base[c] + cs->c[c].nv;
        for (uint32_t i = 0; i < cs->c[c].n_faces; i++) {
            a->chart_of_face[cs->c[c].faces[i]] = c;
            face_slot[cs->c[c].faces[i]] = i;
        }
    }
    /* atlas vertices numbered by first use in face order */
    uint32_t nv = 0;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t c = a->chart_of_face[f];
        for (int k = 0; k < 3; k++) {
            uint32_t local = cs->c[c].corner_vert[3 * face_slot[f] + k], input = in->tri[3 * f + k];
            uint64_t key = (uint64_t)(chart_vert_base[c] + local) << 32 | input;
            int added;
            uint32_t v;
            if ((st = t2s_hmap_get_or_put(&map, &key, 0, nv, &v, &added)) != T2S_OK) goto out;
            if (added) {
                src_vertex[nv] = input;
                src_chart_vert[nv] = chart_vert_base[c] + local;
                nv++;
            }
            m->tri[3 * f + k] = v;
        }
    }
    m->nv = nv;
    m->nf = nf;
    m->pos = malloc(sizeof(float) * 3 * (size_t)nv);
    m->uv = malloc(sizeof(float) * 2 * (size_t)nv);
    a->vertex_of = malloc(sizeof(uint32_t) * (nv ? nv : 1));
    if (in->nrm) m->nrm = malloc(sizeof(float) * 3 * (size_t)nv);
    if (in->col) m->col = malloc(sizeof(float) * 4 * (size_t)nv);
    if (in->face_group) m->face_group = malloc(sizeof(uint32_t) * nf);
    if (!m->pos || !m->uv || !a->vertex_of || (in->nrm && !m->nrm) || (in->col && !m->col) ||
        (in->face_group && !m->face_group)) {
        st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        goto out;
    }
    if (in->face_group) memcpy(m->face_group, in->face_group, sizeof(uint32_t) * nf);
    /* chart of each global chart vertex, by walking the bases */
    const double inv = 1.0 / a->texture_size;
    for (uint32_t v = 0, c = 0; v < nv; v++) {
        uint32_t g = src_chart_vert[v], s = src_vertex[v];
        /* binary search the chart owning global vertex g */
        uint32_t lo = 0, hi = cs->n;
        while (hi - lo > 1) {
            uint32_t mid = (lo + hi) / 2;
            if (chart_vert_base[mid] <= g) lo = mid;
            else hi = mid;
        }
        c = lo;
        const t2s_uv_chart *ch = &cs->c[c];
        const t2s_uv_place *p = &place[c];
        double k = ch->fixed_texels ? 1.0 : scale;
        double lu = ch->uv[2 * (g - chart_vert_base[c])] * k, lv = ch->uv[2 * (g - chart_vert_base[c]) + 1] * k;
        if (p->rotated) { /* a quarter turn keeps the winding: (u, v) -> (h - v, u) */
            double t = lu;
            lu = ch->h * k - lv;
            lv = t;
        }
        double u = (p->x + p->offset + lu) * inv, w = (p->y + p->offset + lv) * inv;
        m->uv[2 * v] = (float)fmin(1.0, fmax(0.0, u));
        m->uv[2 * v + 1] = (float)fmin(1.0, fmax(0.0, w));
        a->vertex_of[v] = s;
        memcpy(m->pos + 3 * v, in->pos + 3 * s, sizeof(float) * 3);
        if (m->nrm) memcpy(m->nrm + 3 * v, in->nrm + 3 * s, sizeof(float) * 3);
        if (m->col) memcpy(m->col + 4 * v, in->col + 4 * s, sizeof(float) * 4);
    }
    a->n_charts = cs->n;
out:
    free(chart_vert_base);
    free(face_slot);
    t2s_hmap_free(&map);
    free(src_vertex);
    free(src_chart_vert);
    return st;
}

void t2s_uv_atlas_free(t2s_uv_atlas *a)
{
    if (!a) return;
    t2s_mesh_free(&a->mesh);
    free(a->vertex_of);
    free(a->chart_of_face);
    memset(a, 0, sizeof *a);
}

t2s_status t2s_uv_atlas_build(const t2s_mesh *in, const uint32_t *part_of_face, const t2s_uv_atlas_opts *opts,
                              t2s_uv_atlas *out)
{
    memset(out, 0, sizeof *out);
    uint32_t size = opts && opts->texture_size ? opts->texture_size : 1024;
    if (size < 512 || size > 4096)
        return t2s_fail(T2S_E_USAGE, "uv atlas: texture size %u is outside 512..4096", size);
    uint32_t gutter = opts && opts->gutter_px ? opts->gutter_px : (4 * size + 1023) / 1024;
    if (gutter > size / 8) return t2s_fail(T2S_E_USAGE, "uv atlas: gutter %u is too wide for a %u texture", gutter, size);
    T2S_TRY(t2s_mesh_validate(in, "uv atlas input"));
    out->texture_size = size;
    out->gutter_px = gutter;
    t2s_status st = T2S_OK;
    if (!(opts && opts->ignore_file_uvs) && t2s_uv_layout_valid(in, size)) {
        st = keep_file_uvs(in, part_of_face, out);
    } else {
        t2s_uv_charts cs;
        st = t2s_uv_charts_build(in, part_of_face, &cs);
        if (st != T2S_OK) {
            t2s_uv_atlas_free(out);
            return st;
        }
        t2s_uv_place *place = malloc(sizeof(t2s_uv_place) * (cs.n ? cs.n : 1));
        double scale = 0;
        if (!place) st = t2s_fail(T2S_E_RUNTIME, "uv atlas: out of memory");
        if (st == T2S_OK) st = t2s_uv_pack(&cs, size, gutter, &scale, place);
        if (st == T2S_OK) st = write_generated(in, &cs, place, scale, out);
        free(place);
        t2s_uv_charts_free(&cs);
    }
    if (st == T2S_OK) st = measure(in, out);
    if (st != T2S_OK) {
        out->texture_size = 0;
        t2s_uv_atlas_free(out);
    }
    return st;
}

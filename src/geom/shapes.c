#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include "geom/shapes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"
#include "geom/clean.h"

static t2s_status alloc_mesh(t2s_mesh *m, uint32_t nv, uint32_t nf)
{
    memset(m, 0, sizeof *m);
    m->nv = nv;
    m->nf = nf;
    m->pos = malloc(sizeof(float) * 3 * nv);
    m->tri = malloc(sizeof(uint32_t) * 3 * nf);
    if (!m->pos || !m->tri) { t2s_mesh_free(m); return t2s_fail(T2S_E_RUNTIME, "out of memory for a shape"); }
    return T2S_OK;
}

t2s_status t2s_shape_icosphere(uint32_t level, t2s_mesh *out)
{
    const double t = (1.0 + sqrt(5.0)) / 2.0;
    const double v0[12][3] = { { -1, t, 0 }, { 1, t, 0 }, { -1, -t, 0 }, { 1, -t, 0 }, { 0, -1, t }, { 0, 1, t },
                               { 0, -1, -t }, { 0, 1, -t }, { t, 0, -1 }, { t, 0, 1 }, { -t, 0, -1 }, { -t, 0, 1 } };
    const uint32_t f0[20][3] = { { 0, 11, 5 }, { 0, 5, 1 }, { 0, 1, 7 }, { 0, 7, 10 }, { 0, 10, 11 },
                                 { 1, 5, 9 }, { 5, 11, 4 }, { 11, 10, 2 }, { 10, 7, 6 }, { 7, 1, 8 },
                                 { 3, 9, 4 }, { 3, 4, 2 }, { 3, 2, 6 }, { 3, 6, 8 }, { 3, 8, 9 },
                                 { 4, 9, 5 }, { 2, 4, 11 }, { 6, 2, 10 }, { 8, 6, 7 }, { 9, 8, 1 } };
    uint32_t nf = 20u << (2 * level), nv = 10u * (1u << (2 * level)) + 2;
    T2S_TRY(alloc_mesh(out, nv, nf));
    double *p = malloc(sizeof(double) * 3 * nv);
    uint32_t *tri = malloc(sizeof(uint32_t) * 3 * nf), *tmp = malloc(sizeof(uint32_t) * 3 * nf);
    t2s_hmap mids = {0}; /* edge (low << 32 | high vertex) -> its midpoint vertex, per level */
    if (!p || !tri || !tmp || t2s_hmap_init(&mids, sizeof(uint64_t), 2 * (size_t)nf) != T2S_OK) {
        free(p); free(tri); free(tmp); t2s_hmap_free(&mids);
        t2s_mesh_free(out);
        t2s_clear_error();
        return T2S_NOMEM("allocation");
    }
    for (int i = 0; i < 12; i++) {
        double l = sqrt(v0[i][0] * v0[i][0] + v0[i][1] * v0[i][1] + v0[i][2] * v0[i][2]);
        for (int k = 0; k < 3; k++) p[3 * i + k] = v0[i][k] / l;
    }
    memcpy(tri, f0, sizeof f0);
    uint32_t cv = 12, cf = 20;
    for (uint32_t L = 0; L < level; L++) {
        t2s_hmap_free(&mids);
        if (t2s_hmap_init(&mids, sizeof(uint64_t), 3 * (size_t)cf / 2) != T2S_OK) {
            free(p); free(tri); free(tmp);
            t2s_mesh_free(out);
            return T2S_NOMEM("allocation");
        }
        uint32_t nf2 = 0;
        for (uint32_t f = 0; f < cf; f++) {
            uint32_t v[3] = { tri[3 * f], tri[3 * f + 1], tri[3 * f + 2] }, mid[3];
            for (int k = 0; k < 3; k++) {
                uint32_t a = v[k], b = v[(k + 1) % 3];
                uint64_t key = a < b ? ((uint64_t)a << 32 | b) : ((uint64_t)b << 32 | a);
                int added;
                if (t2s_hmap_get_or_put(&mids, &key, 0, cv, &mid[k], &added) != T2S_OK) {
                    free(p); free(tri); free(tmp); t2s_hmap_free(&mids);
                    t2s_mesh_free(out);
                    return T2S_NOMEM("allocation");
                }
                if (added) {
                    double q[3], l = 0;
                    for (int d = 0; d < 3; d++) { q[d] = 0.5 * (p[3 * a + d] + p[3 * b + d]); l += q[d] * q[d]; }
                    l = sqrt(l);
                    for (int d = 0; d < 3; d++) p[3 * cv + d] = q[d] / l;
                    cv++;
                }
            }
            uint32_t nt[4][3] = { { v[0], mid[0], mid[2] }, { v[1], mid[1], mid[0] }, { v[2], mid[2], mid[1] },
                                  { mid[0], mid[1], mid[2] } };
            memcpy(tmp + 3 * nf2, nt, sizeof nt);
            nf2 += 4;
        }
        memcpy(tri, tmp, sizeof(uint32_t) * 3 * nf2);
        cf = nf2;
    }
    for (uint32_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) out->pos[3 * i + k] = (float)p[3 * i + k];
    memcpy(out->tri, tri, sizeof(uint32_t) * 3 * nf);
    free(p); free(tri); free(tmp); t2s_hmap_free(&mids);
    return T2S_OK;
}

t2s_status t2s_shape_grid(uint32_t n, float w, t2s_mesh *out)
{
    T2S_TRY(alloc_mesh(out, (n + 1) * (n + 1), 2 * n * n));
    for (uint32_t j = 0; j <= n; j++)
        for (uint32_t i = 0; i <= n; i++) {
            float *q = out->pos + 3 * (j * (n + 1) + i);
            q[0] = w * i / n; q[1] = w * j / n; q[2] = 0;
        }
    uint32_t f = 0;
    for (uint32_t j = 0; j < n; j++)
        for (uint32_t i = 0; i < n; i++) {
            uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
            uint32_t *t = out->tri + 6 * f++;
            if ((i + j) & 1) { t[0] = a; t[1] = b; t[2] = d; t[3] = a; t[4] = d; t[5] = c; }
            else { t[0] = a; t[1] = b; t[2] = c; t[3] = b; t[4] = d; t[5] = c; }
        }
    return T2S_OK;
}

t2s_status t2s_shape_rect(const float p0[3], const float u[3], const float v[3], uint32_t nu, uint32_t nv, t2s_mesh *out)
{
    T2S_TRY(alloc_mesh(out, (nu + 1) * (nv + 1), 2 * nu * nv));
    for (uint32_t j = 0; j <= nv; j++)
        for (uint32_t i = 0; i <= nu; i++)
            for (int k = 0; k < 3; k++) out->pos[3 * (j * (nu + 1) + i) + k] = p0[k] + u[k] * i / nu + v[k] * j / nv;
    uint32_t f = 0;
    for (uint32_t j = 0; j < nv; j++)
        for (uint32_t i = 0; i < nu; i++) {
            uint32_t a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
            uint32_t *t = out->tri + 6 * f++;
            t[0] = a; t[1] = b; t[2] = d; t[3] = a; t[4] = d; t[5] = c;
        }
    return T2S_OK;
}

t2s_status t2s_shape_torus(uint32_t nu, uint32_t nv, float R, float r, t2s_mesh *out)
{
    T2S_TRY(alloc_mesh(out, nu * nv, 2 * nu * nv));
    for (uint32_t i = 0; i < nu; i++)
        for (uint32_t j = 0; j < nv; j++) {
            double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
            float *q = out->pos + 3 * (i * nv + j);
            q[0] = (float)((R + r * cos(v)) * cos(u));
            q[1] = (float)((R + r * cos(v)) * sin(u));
            q[2] = (float)(r * sin(v));
        }
    for (uint32_t i = 0; i < nu; i++)
        for (uint32_t j = 0; j < nv; j++) {
            uint32_t a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = i * nv + (j + 1) % nv,
                     d = ((i + 1) % nu) * nv + (j + 1) % nv;
            uint32_t *t = out->tri + 6 * (i * nv + j);
            t[0] = a; t[1] = b; t[2] = d; t[3] = a; t[4] = d; t[5] = c;
        }
    return T2S_OK;
}

t2s_status t2s_shape_append(t2s_mesh *a, const t2s_mesh *b)
{
    float *p = realloc(a->pos, sizeof(float) * 3 * (a->nv + b->nv));
    if (!p) return T2S_NOMEM("allocation");
    a->pos = p;
    uint32_t *t = realloc(a->tri, sizeof(uint32_t) * 3 * (a->nf + b->nf));
    if (!t) return T2S_NOMEM("allocation");
    a->tri = t;
    memcpy(a->pos + 3 * a->nv, b->pos, sizeof(float) * 3 * b->nv);
    for (uint32_t i = 0; i < 3 * b->nf; i++) a->tri[3 * a->nf + i] = b->tri[i] + a->nv;
    a->nv += b->nv;
    a->nf += b->nf;
    return T2S_OK;
}

t2s_status t2s_shape_box(const float lo[3], const float hi[3], uint32_t n, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    /* six grids mapped onto the faces, then welded */
    t2s_mesh acc = { 0 };
    for (int face = 0; face < 6; face++) {
        t2s_mesh g;
        T2S_TRY(t2s_shape_grid(n, 1.0f, &g));
        int ax = face / 2, s = face % 2; /* normal axis, side */
        int u = (ax + 1) % 3, v = (ax + 2) % 3;
        for (uint32_t i = 0; i < g.nv; i++) {
            float a = g.pos[3 * i], b = g.pos[3 * i + 1];
            float q[3];
            q[ax] = s ? hi[ax] : lo[ax];
            q[u] = lo[u] + a * (hi[u] - lo[u]);
            q[v] = lo[v] + b * (hi[v] - lo[v]);
            memcpy(g.pos + 3 * i, q, sizeof q);
        }
        if (!s) /* the low side faces -axis: flip */
            for (uint32_t f = 0; f < g.nf; f++) { uint32_t x = g.tri[3 * f + 1]; g.tri[3 * f + 1] = g.tri[3 * f + 2]; g.tri[3 * f + 2] = x; }
        t2s_status st = acc.nv ? t2s_shape_append(&acc, &g) : T2S_OK;
        if (!acc.nv) acc = g; else t2s_mesh_free(&g);
        if (st != T2S_OK) { t2s_mesh_free(&acc); return st; }
    }
    t2s_clean_opts o;
    t2s_clean_opts_default(&o);
    o.no_orient = 1;
    t2s_clean c;
    t2s_status st = t2s_geom_clean(&acc, &o, &c);
    t2s_mesh_free(&acc);
    if (st != T2S_OK) return st;
    *out = c.mesh;
    memset(&c.mesh, 0, sizeof c.mesh);
    t2s_clean_free(&c);
    return T2S_OK;
}

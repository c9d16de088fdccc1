#include "style/services/relief.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void stz_barycentric(const float *a, const float *b, const float *c, const float *q, double l[3])
{
    double v0[3], v1[3], v2[3];
    for (int k = 0; k < 3; k++) v0[k] = b[k] - a[k], v1[k] = c[k] - a[k], v2[k] = q[k] - a[k];
    double d00 = 0, d01 = 0, d11 = 0, d20 = 0, d21 = 0;
    for (int k = 0; k < 3; k++) {
        d00 += v0[k] * v0[k], d01 += v0[k] * v1[k], d11 += v1[k] * v1[k];
        d20 += v2[k] * v0[k], d21 += v2[k] * v1[k];
    }
    const double den = d00 * d11 - d01 * d01;
    if (!(fabs(den) > 0)) { l[0] = 1, l[1] = l[2] = 0; return; }
    l[1] = (d11 * d20 - d01 * d21) / den;
    l[2] = (d00 * d21 - d01 * d20) / den;
    l[0] = 1.0 - l[1] - l[2];
}

static void cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1], o[1] = a[2] * b[0] - a[0] * b[2], o[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void stz_relief_offsets(const t2s_mesh *sub, const float *n, const t2s_mesh *displaced, float *offset)
{
    for (uint32_t v = 0; v < sub->nv; v++) {
        double d[3], s = 0, l = 0;
        for (int k = 0; k < 3; k++) {
            d[k] = (double)displaced->pos[3 * v + k] - sub->pos[3 * v + k];
            s += d[k] * n[3 * v + k], l += d[k] * d[k];
        }
        offset[v] = (float)(s < 0 ? -sqrt(l) : sqrt(l));
    }
}

/* grad d per vertex of sub: the per-triangle gradients (exact for d linear on the triangle),
 * area-weighted over the vertex's triangles. */
static double *vertex_gradients(const t2s_mesh *sub, const float *offset)
{
    double *g = calloc(4 * (size_t)(sub->nv ? sub->nv : 1), sizeof(double)); /* xyz, area */
    if (!g) return NULL;
    for (uint32_t t = 0; t < sub->nf; t++) {
        const uint32_t *tr = sub->tri + 3 * t;
        const float *p0 = sub->pos + 3 * tr[0], *p1 = sub->pos + 3 * tr[1], *p2 = sub->pos + 3 * tr[2];
        double e1[3], e2[3], n[3], a[3], b[3];
        for (int k = 0; k < 3; k++) e1[k] = (double)p1[k] - p0[k], e2[k] = (double)p2[k] - p0[k];
        cross3(e1, e2, n);
        const double nn = dot3(n, n);
        if (!(nn > 0)) continue;
        /* grad d = (dd1 (e2 x n) + dd2 (n x e1)) / |n|^2: its dot with e1 is dd1, with e2 dd2 */
        const double dd1 = (double)offset[tr[1]] - offset[tr[0]], dd2 = (double)offset[tr[2]] - offset[tr[0]];
        cross3(e2, n, a), cross3(n, e1, b);
        const double area = 0.5 * sqrt(nn);
        for (int c = 0; c < 3; c++) {
            double *gv = g + 4 * (size_t)tr[c];
            for (int k = 0; k < 3; k++) gv[k] += area * (dd1 * a[k] + dd2 * b[k]) / nn;
            gv[3] += area;
        }
    }
    for (uint32_t v = 0; v < sub->nv; v++)
        if (g[4 * v + 3] > 0)
            for (int k = 0; k < 3; k++) g[4 * v + k] /= g[4 * v + 3];
    return g;
}

t2s_status stz_relief_corner_normals(const t2s_mesh *atlas, const t2s_mesh *sub, const uint32_t *face_map,
                                     const float *offset, float *rgba)
{
    if (!atlas->uv) return t2s_fail(T2S_E_USAGE, "relief normals: the atlas mesh has no uv");
    float *n = t2s_mesh_unit_normals(atlas), *t = n ? t2s_mesh_unit_tangents(atlas, n) : NULL;
    double *g = vertex_gradients(sub, offset);
    if (!n || !t || !g) {
        free(n), free(t), free(g);
        return t2s_fail(T2S_E_RUNTIME, "relief normals: out of memory (%u vertices)", sub->nv);
    }
    for (uint32_t s = 0; s < sub->nf; s++) {
        const uint32_t f = face_map[s], *at = atlas->tri + 3 * f;
        for (int c = 0; c < 3; c++) {
            const uint32_t v = sub->tri[3 * s + c];
            double l[3], N[3] = {0, 0, 0}, T[3] = {0, 0, 0}, B[3];
            stz_barycentric(atlas->pos + 3 * at[0], atlas->pos + 3 * at[1], atlas->pos + 3 * at[2], sub->pos + 3 * v, l);
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++) N[k] += l[j] * n[3 * at[j] + k], T[k] += l[j] * t[4 * at[j] + k];
            double ln = sqrt(dot3(N, N));
            if (!(ln > 0)) N[0] = n[3 * at[0]], N[1] = n[3 * at[0] + 1], N[2] = n[3 * at[0] + 2], ln = 1;
            for (int k = 0; k < 3; k++) N[k] /= ln;
            const double tn = dot3(T, N);
            for (int k = 0; k < 3; k++) T[k] -= tn * N[k];
            double lt = sqrt(dot3(T, T));
            if (!(lt > 1e-12)) T[0] = t[4 * at[0]], T[1] = t[4 * at[0] + 1], T[2] = t[4 * at[0] + 2], lt = 1;
            for (int k = 0; k < 3; k++) T[k] /= lt;
            cross3(N, T, B);
            for (int k = 0; k < 3; k++) B[k] *= t[4 * at[0] + 3];
            const double *gv = g + 4 * (size_t)v;
            double x = -dot3(gv, T), y = -dot3(gv, B), len = sqrt(x * x + y * y + 1);
            float *o = rgba + 4 * (3 * (size_t)s + (size_t)c);
            o[0] = (float)(0.5 + 0.5 * x / len), o[1] = (float)(0.5 + 0.5 * y / len), o[2] = (float)(0.5 + 0.5 / len);
            o[3] = 1.0f;
        }
    }
    free(n), free(t), free(g);
    return T2S_OK;
}

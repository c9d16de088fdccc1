/* The shading frame the glb exporter writes (NORMAL, TANGENT), for whoever bakes a tangent-space
 * map that must agree with it (the objects' displacement normal maps). */
#include <math.h>
#include <stdlib.h>

#include "io/mesh.h"

/* Unit normals: the mesh's where usable, else the area-weighted face normal, else +z. */
float *t2s_mesh_unit_normals(const t2s_mesh *m)
{
    float *n = malloc(sizeof(float) * 3 * m->nv);
    float *acc = calloc(3 * (size_t)m->nv, sizeof(float));
    if (!n || !acc) { free(n); free(acc); return NULL; }
    for (uint32_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        const float *a = m->pos + 3 * t[0], *b = m->pos + 3 * t[1], *c = m->pos + 3 * t[2];
        float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        float x[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++) acc[3 * t[k] + j] += x[j];
    }
    for (uint32_t i = 0; i < m->nv; i++) {
        const float *src[2] = {m->nrm ? m->nrm + 3 * (size_t)i : NULL, acc + 3 * (size_t)i};
        int done = 0;
        for (int s = 0; s < 2 && !done; s++) {
            if (!src[s]) continue;
            double l = sqrt((double)src[s][0] * src[s][0] + (double)src[s][1] * src[s][1] + (double)src[s][2] * src[s][2]);
            if (!(l > 1e-20) || !isfinite(l)) continue;
            for (int k = 0; k < 3; k++) n[3 * i + k] = (float)(src[s][k] / l);
            done = 1;
        }
        if (!done) { n[3 * i] = 0; n[3 * i + 1] = 0; n[3 * i + 2] = 1; }
    }
    free(acc);
    return n;
}

/* Unit tangents (xyz) with handedness (w = +-1) from the uv: per triangle dP/du and dP/dv,
 * summed per vertex, Gram-Schmidt against the unit normal n; w = +1 when cross(n, t) points
 * against dP/dv (glTF's bitangent runs up the image, against v). A vertex without a usable
 * direction gets any unit vector perpendicular to n. */
float *t2s_mesh_unit_tangents(const t2s_mesh *m, const float *n)
{
    float *t = malloc(sizeof(float) * 4 * m->nv);
    double *su = calloc(6 * (size_t)m->nv, sizeof(double));
    if (!t || !su) { free(t); free(su); return NULL; }
    double *sv = su + 3 * (size_t)m->nv;
    for (uint32_t f = 0; f < m->nf; f++) {
        const uint32_t *tr = m->tri + 3 * f;
        const float *p0 = m->pos + 3 * tr[0], *p1 = m->pos + 3 * tr[1], *p2 = m->pos + 3 * tr[2];
        const float *w0 = m->uv + 2 * tr[0], *w1 = m->uv + 2 * tr[1], *w2 = m->uv + 2 * tr[2];
        double e1[3], e2[3], s1 = w1[0] - w0[0], t1 = w1[1] - w0[1], s2 = w2[0] - w0[0], t2 = w2[1] - w0[1];
        for (int k = 0; k < 3; k++) e1[k] = p1[k] - p0[k], e2[k] = p2[k] - p0[k];
        double det = s1 * t2 - s2 * t1;
        if (!(fabs(det) > 1e-20)) continue;
        double r = 1.0 / det;
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) {
                su[3 * tr[c] + k] += (e1[k] * t2 - e2[k] * t1) * r;
                sv[3 * tr[c] + k] += (e2[k] * s1 - e1[k] * s2) * r;
            }
    }
    for (uint32_t i = 0; i < m->nv; i++) {
        const float *nn = n + 3 * (size_t)i;
        double *u = su + 3 * (size_t)i, *v = sv + 3 * (size_t)i;
        double dn = u[0] * nn[0] + u[1] * nn[1] + u[2] * nn[2], x[3];
        for (int k = 0; k < 3; k++) x[k] = u[k] - dn * nn[k];
        double l = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        if (!(l > 1e-12) || !isfinite(l)) {
            /* any perpendicular: n x (the axis least aligned with n) */
            int a = fabsf(nn[0]) < fabsf(nn[1]) ? (fabsf(nn[0]) < fabsf(nn[2]) ? 0 : 2) : (fabsf(nn[1]) < fabsf(nn[2]) ? 1 : 2);
            double e[3] = { a == 0, a == 1, a == 2 };
            x[0] = nn[1] * e[2] - nn[2] * e[1], x[1] = nn[2] * e[0] - nn[0] * e[2], x[2] = nn[0] * e[1] - nn[1] * e[0];
            l = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        }
        for (int k = 0; k < 3; k++) t[4 * i + k] = (float)(x[k] / l);
        double b[3] = { nn[1] * x[2] - nn[2] * x[1], nn[2] * x[0] - nn[0] * x[2], nn[0] * x[1] - nn[1] * x[0] };
        t[4 * i + 3] = b[0] * v[0] + b[1] * v[1] + b[2] * v[2] > 0 ? -1.0f : 1.0f;
    }
    free(su);
    return t;
}

#include "geom/dual.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/edges.h"

void t2s_dual_free(t2s_dual *d)
{
    free(d->arc_f); free(d->geod); free(d->omc); free(d->concave); free(d->len);
    free(d->off); free(d->nbr); free(d->arc); free(d->normal); free(d->centroid); free(d->area);
    memset(d, 0, sizeof *d);
}

/* Distance between two face centroids after unfolding face b into a's plane about the shared
 * edge p0-p1: along-edge offsets subtract, distances from the edge line add. */
static double unfolded(const double *p0, const double *p1, const float *ca, const float *cb)
{
    double e[3], l = 0;
    for (int k = 0; k < 3; k++) { e[k] = p1[k] - p0[k]; l += e[k] * e[k]; }
    l = sqrt(l);
    if (!(l > 0)) l = 1;
    for (int k = 0; k < 3; k++) e[k] /= l;
    double ta = 0, tb = 0, ha = 0, hb = 0;
    for (int k = 0; k < 3; k++) { ta += (ca[k] - p0[k]) * e[k]; tb += (cb[k] - p0[k]) * e[k]; }
    for (int k = 0; k < 3; k++) {
        double ra = ca[k] - p0[k] - ta * e[k], rb = cb[k] - p0[k] - tb * e[k];
        ha += ra * ra; hb += rb * rb;
    }
    ha = sqrt(ha); hb = sqrt(hb);
    return sqrt((ta - tb) * (ta - tb) + (ha + hb) * (ha + hb));
}

t2s_status t2s_dual_build(const t2s_mesh *m, t2s_dual *d)
{
    memset(d, 0, sizeof *d);
    uint32_t nf = m->nf;
    t2s_edges E;
    T2S_TRY(t2s_edges_build(m->tri, nf, &E));
    size_t narc = 0;
    for (uint32_t e = 0; e < E.n; e++) {
        size_t k = E.off[e + 1] - E.off[e];
        narc += k * (k - 1) / 2;
    }
    d->nf = nf;
    d->narc = (uint32_t)narc;
    d->arc_f = malloc(sizeof(uint32_t) * 2 * (narc + 1));
    d->geod = malloc(sizeof(float) * (narc + 1));
    d->omc = malloc(sizeof(float) * (narc + 1));
    d->concave = malloc(narc + 1);
    d->len = malloc(sizeof(float) * (narc + 1));
    d->off = calloc((size_t)nf + 1, sizeof(uint32_t));
    d->nbr = malloc(sizeof(uint32_t) * (2 * narc + 1));
    d->arc = malloc(sizeof(uint32_t) * (2 * narc + 1));
    d->normal = malloc(sizeof(float) * 3 * nf);
    d->centroid = malloc(sizeof(float) * 3 * nf);
    d->area = malloc(sizeof(float) * nf);
    if (!d->arc_f || !d->geod || !d->omc || !d->concave || !d->len || !d->off || !d->nbr || !d->arc ||
        !d->normal || !d->centroid || !d->area) {
        t2s_edges_free(&E);
        t2s_dual_free(d);
        return t2s_fail(T2S_E_RUNTIME, "out of memory building the dual graph of %u faces", nf);
    }
    for (uint32_t f = 0; f < nf; f++) {
        const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1],
                    *c = m->pos + 3 * m->tri[3 * f + 2];
        double u[3], v[3], n[3];
        for (int k = 0; k < 3; k++) { u[k] = (double)b[k] - a[k]; v[k] = (double)c[k] - a[k]; }
        n[0] = u[1] * v[2] - u[2] * v[1]; n[1] = u[2] * v[0] - u[0] * v[2]; n[2] = u[0] * v[1] - u[1] * v[0];
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        d->area[f] = (float)(0.5 * l);
        for (int k = 0; k < 3; k++) {
            d->normal[3 * f + k] = l > 0 ? (float)(n[k] / l) : 0.f;
            d->centroid[3 * f + k] = (float)(((double)a[k] + b[k] + c[k]) / 3.0);
        }
    }
    uint32_t ai = 0;
    for (uint32_t e = 0; e < E.n; e++) {
        double p0[3], p1[3];
        for (int k = 0; k < 3; k++) { p0[k] = m->pos[3 * E.v[2 * e] + k]; p1[k] = m->pos[3 * E.v[2 * e + 1] + k]; }
        double el = sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) +
                         (p1[2] - p0[2]) * (p1[2] - p0[2]));
        for (uint32_t i = E.off[e]; i < E.off[e + 1]; i++)
            for (uint32_t j = i + 1; j < E.off[e + 1]; j++) {
                uint32_t fa = E.face[i], fb = E.face[j];
                const float *na = d->normal + 3 * fa, *nb = d->normal + 3 * fb;
                const float *ca = d->centroid + 3 * fa, *cb = d->centroid + 3 * fb;
                double cosang = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
                if (cosang > 1) cosang = 1;
                if (cosang < -1) cosang = -1;
                /* concave when b's centroid lies above a's plane (outward normals assumed) */
                double h = 0;
                for (int k = 0; k < 3; k++) h += (cb[k] - ca[k]) * 0.5 * ((double)na[k] - nb[k]);
                d->arc_f[2 * ai] = fa;
                d->arc_f[2 * ai + 1] = fb;
                d->geod[ai] = (float)unfolded(p0, p1, ca, cb);
                d->omc[ai] = (float)(1.0 - cosang);
                d->concave[ai] = h > 0;
                d->len[ai] = (float)el;
                d->off[fa + 1]++;
                d->off[fb + 1]++;
                ai++;
            }
    }
    for (uint32_t f = 0; f < nf; f++) d->off[f + 1] += d->off[f];
    uint32_t *fill = malloc(sizeof(uint32_t) * (nf + 1));
    if (!fill) { t2s_edges_free(&E); t2s_dual_free(d); return T2S_NOMEM("allocation"); }
    memcpy(fill, d->off, sizeof(uint32_t) * nf);
    for (uint32_t a = 0; a < d->narc; a++) {
        uint32_t fa = d->arc_f[2 * a], fb = d->arc_f[2 * a + 1];
        d->nbr[fill[fa]] = fb; d->arc[fill[fa]++] = a;
        d->nbr[fill[fb]] = fa; d->arc[fill[fb]++] = a;
    }
    free(fill);
    t2s_edges_free(&E);
    return T2S_OK;
}

#include "style/services/util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"

t2s_status stz_split_by_group(const t2s_mesh *m, const uint32_t *gof, t2s_mesh *out, uint32_t **gov_out)
{
    memset(out, 0, sizeof *out);
    *gov_out = NULL;
    t2s_hmap split; /* (input vertex, group) -> output vertex */
    int split_ok = t2s_hmap_init(&split, 2 * sizeof(uint32_t), 3 * (size_t)m->nf) == T2S_OK;
    if (!split_ok) t2s_clear_error();
    uint32_t *tri = malloc(sizeof(uint32_t) * 3 * m->nf);
    uint32_t *src = malloc(sizeof(uint32_t) * 3 * m->nf); /* output vertex -> input vertex */
    uint32_t *gov = malloc(sizeof(uint32_t) * 3 * m->nf);
    uint32_t *fg = malloc(sizeof(uint32_t) * (m->nf ? m->nf : 1));
    if (!split_ok || !tri || !src || !gov || !fg) {
        t2s_hmap_free(&split), free(tri), free(src), free(gov), free(fg);
        return t2s_fail(T2S_E_RUNTIME, "out of memory splitting a mesh of %u faces", m->nf);
    }
    uint32_t nv = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        uint32_t g = gof[f];
        fg[f] = g;
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->tri[3 * f + k];
            uint32_t key[2] = {v, g};
            int added;
            t2s_status s = t2s_hmap_get_or_put(&split, key, 0, nv, &tri[3 * f + k], &added);
            if (s != T2S_OK) {
                t2s_hmap_free(&split), free(tri), free(src), free(gov), free(fg);
                return s;
            }
            if (added) {
                src[nv] = v;
                gov[nv] = g;
                nv++;
            }
        }
    }
    t2s_hmap_free(&split);
    out->nv = nv;
    out->nf = m->nf;
    out->tri = tri;
    out->face_group = fg;
    out->pos = malloc(sizeof(float) * 3 * nv);
    if (m->nrm) out->nrm = malloc(sizeof(float) * 3 * nv);
    if (m->uv) out->uv = malloc(sizeof(float) * 2 * nv);
    if (m->col) out->col = malloc(sizeof(float) * 4 * nv);
    if (!out->pos || (m->nrm && !out->nrm) || (m->uv && !out->uv) || (m->col && !out->col)) {
        free(src), free(gov);
        t2s_mesh_free(out); /* also tri and face_group, which it owns now */
        return T2S_NOMEM("malloc(split mesh attributes)");
    }
    for (uint32_t i = 0; i < nv; i++) {
        memcpy(out->pos + 3 * i, m->pos + 3 * src[i], 12);
        if (m->nrm) memcpy(out->nrm + 3 * i, m->nrm + 3 * src[i], 12);
        if (m->uv) memcpy(out->uv + 2 * i, m->uv + 2 * src[i], 8);
        if (m->col) memcpy(out->col + 4 * i, m->col + 4 * src[i], 16);
    }
    free(src);
    /* shrinking: when realloc cannot, the larger block serves as well */
    uint32_t *shrunk = realloc(gov, sizeof(uint32_t) * (nv ? nv : 1));
    *gov_out = shrunk ? shrunk : gov;
    return T2S_OK;
}

void stz_mesh_frame(const t2s_mesh *m, float center[3], float *radius)
{
    float lo[3], hi[3];
    t2s_mesh_bounds(m, lo, hi);
    float d2 = 0;
    for (int k = 0; k < 3; k++) {
        center[k] = 0.5f * (lo[k] + hi[k]);
        d2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    }
    *radius = 0.5f * sqrtf(d2);
    if (!(*radius > 0)) *radius = 1e-3f;
}

/* Per-face planar UVs (the face's dominant axis), one texture tile per `tile` metres; faces
 * get their own vertices so neighbouring faces on other planes keep their own UVs. */
t2s_status stz_planar_uv_mesh(const t2s_mesh *in, float tile, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    out->nv = 3 * in->nf;
    out->nf = in->nf;
    out->pos = malloc(sizeof(float) * 9 * in->nf);
    out->nrm = malloc(sizeof(float) * 9 * in->nf);
    out->uv = malloc(sizeof(float) * 6 * in->nf);
    out->tri = malloc(sizeof(uint32_t) * 3 * in->nf);
    if (!out->pos || !out->nrm || !out->uv || !out->tri) { t2s_mesh_free(out); return T2S_NOMEM("allocation"); }
    for (uint32_t f = 0; f < in->nf; f++) {
        const float *p[3];
        for (int k = 0; k < 3; k++) p[k] = in->pos + 3 * in->tri[3 * f + k];
        float e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) e1[k] = p[1][k] - p[0][k], e2[k] = p[2][k] - p[0][k];
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; k++) n[k] = len > 0 ? n[k] / len : (k == 1);
        int ax = fabsf(n[0]) > fabsf(n[1]) ? (fabsf(n[0]) > fabsf(n[2]) ? 0 : 2) : (fabsf(n[1]) > fabsf(n[2]) ? 1 : 2);
        int ua = ax == 0 ? 2 : 0, va = ax == 1 ? 2 : 1;
        for (int k = 0; k < 3; k++) {
            uint32_t v = 3 * f + (uint32_t)k;
            memcpy(out->pos + 3 * v, p[k], 12);
            memcpy(out->nrm + 3 * v, n, 12);
            out->uv[2 * v] = p[k][ua] / tile;
            out->uv[2 * v + 1] = -p[k][va] / tile;
            out->tri[v] = v;
        }
    }
    return T2S_OK;
}


t2s_status stz_subdivide_by_part(const t2s_mesh *m, const uint32_t *part_of_face, uint32_t faces, t2s_subdiv *out)
{
    t2s_mesh sm;
    uint32_t *gov;
    T2S_TRY(stz_split_by_group(m, part_of_face, &sm, &gov));
    free(gov);
    t2s_status s = t2s_geom_subdivide(&sm, faces, out);
    t2s_mesh_free(&sm);
    return s;
}

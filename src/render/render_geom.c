/* Geometry upload for the rasterizer and host-side vertex normals. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/render.h"

void t2s_mesh_vertex_normals(const t2s_mesh *m, float *nrm)
{
    memset(nrm, 0, (size_t)m->nv * 3 * sizeof *nrm);
    for (uint32_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * (size_t)f;
        const float *a = m->pos + 3 * (size_t)t[0], *b = m->pos + 3 * (size_t)t[1], *c = m->pos + 3 * (size_t)t[2];
        float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        /* the unnormalised cross product weights each face by its area */
        float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++)
            for (int i = 0; i < 3; i++) nrm[3 * (size_t)t[k] + i] += n[i];
    }
    for (uint32_t v = 0; v < m->nv; v++) {
        float *n = nrm + 3 * (size_t)v;
        float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (l > 0) { n[0] /= l; n[1] /= l; n[2] /= l; }
        else { n[0] = 0; n[1] = 1; n[2] = 0; } /* isolated vertex: any unit vector */
    }
}

void t2s_render_geom_free(gpu_ctx *g, t2s_render_geom *geom)
{
    gpu_free(g, &geom->pos);
    gpu_free(g, &geom->nrm);
    gpu_free(g, &geom->tri);
    geom->nv = geom->nf = 0;
}

t2s_status t2s_render_geom_upload(gpu_ctx *g, const t2s_mesh *m, t2s_render_geom *out)
{
    memset(out, 0, sizeof *out);
    if (!m->nv || !m->nf) return t2s_fail(T2S_E_INPUT, "render: mesh has no triangles");
    uint64_t vbytes = (uint64_t)m->nv * 12, tbytes = (uint64_t)m->nf * 12;
    const gpu_profile *p = gpu_get_profile(g);
    /* every shading kernel reads any triangle and vertex by index: one binding each (docs/requirements.md) */
    if (vbytes > p->max_storage_range || tbytes > p->max_storage_range)
        return t2s_fail(T2S_E_RUNTIME, "render: a mesh of %u vertices / %u triangles needs %llu MiB buffers, more than the "
                        "device's maxStorageBufferRange %llu MiB: simplify it below %llu vertices and triangles", m->nv,
                        m->nf, (unsigned long long)((vbytes > tbytes ? vbytes : tbytes) >> 20),
                        (unsigned long long)(p->max_storage_range >> 20), (unsigned long long)(p->max_storage_range / 12));
    float *nrm = NULL;
    if (!m->nrm) {
        nrm = malloc(vbytes);
        if (!nrm) return t2s_fail(T2S_E_RUNTIME, "render: out of memory");
        t2s_mesh_vertex_normals(m, nrm);
    }
    t2s_status s = gpu_alloc(g, vbytes, &out->pos);
    if (!s) s = gpu_alloc(g, vbytes, &out->nrm);
    if (!s) s = gpu_alloc(g, tbytes, &out->tri);
    if (!s) s = gpu_upload(g, out->pos, 0, m->pos, vbytes);
    if (!s) s = gpu_upload(g, out->nrm, 0, m->nrm ? m->nrm : nrm, vbytes);
    if (!s) s = gpu_upload(g, out->tri, 0, m->tri, tbytes);
    free(nrm);
    if (s) { t2s_render_geom_free(g, out); return s; }
    out->nv = m->nv;
    out->nf = m->nf;
    return T2S_OK;
}

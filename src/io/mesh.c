#include "io/mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void t2s_mesh_free(t2s_mesh *m)
{
    if (!m) return;
    free(m->pos);
    free(m->nrm);
    free(m->uv);
    free(m->col);
    free(m->tri);
    free(m->face_group);
    memset(m, 0, sizeof *m);
}

static void *dup_array(const void *src, size_t bytes, int *ok)
{
    if (!src) return NULL;
    void *p = malloc(bytes ? bytes : 1);
    if (!p) { *ok = 0; return NULL; }
    memcpy(p, src, bytes);
    return p;
}

t2s_status t2s_mesh_copy(const t2s_mesh *s, t2s_mesh *d)
{
    int ok = 1;
    memset(d, 0, sizeof *d);
    d->nv = s->nv;
    d->nf = s->nf;
    d->pos = dup_array(s->pos, sizeof(float) * 3 * s->nv, &ok);
    d->nrm = dup_array(s->nrm, sizeof(float) * 3 * s->nv, &ok);
    d->uv = dup_array(s->uv, sizeof(float) * 2 * s->nv, &ok);
    d->col = dup_array(s->col, sizeof(float) * 4 * s->nv, &ok);
    d->tri = dup_array(s->tri, sizeof(uint32_t) * 3 * s->nf, &ok);
    d->face_group = dup_array(s->face_group, sizeof(uint32_t) * s->nf, &ok);
    if (!ok) {
        t2s_mesh_free(d);
        return t2s_fail(T2S_E_RUNTIME, "out of memory copying a mesh of %u vertices", s->nv);
    }
    return T2S_OK;
}

t2s_status t2s_mesh_validate(const t2s_mesh *m, const char *what)
{
    if (m->nf == 0 || !m->tri) return t2s_fail(T2S_E_INPUT, "%s: mesh has no triangles", what);
    if (m->nv == 0 || !m->pos) return t2s_fail(T2S_E_INPUT, "%s: mesh has no vertices", what);
    for (uint32_t i = 0; i < 3 * m->nv; i++)
        if (!isfinite(m->pos[i]))
            return t2s_fail(T2S_E_INPUT, "%s: vertex %u has a non-finite position", what, i / 3);
    for (uint32_t i = 0; i < 3 * m->nf; i++)
        if (m->tri[i] >= m->nv)
            return t2s_fail(T2S_E_INPUT, "%s: triangle %u uses vertex %u but there are only %u vertices", what,
                            i / 3, m->tri[i], m->nv);
    return T2S_OK;
}

void t2s_mesh_bounds(const t2s_mesh *m, float lo[3], float hi[3])
{
    for (int k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
    for (uint32_t i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) {
            float v = m->pos[3 * i + k];
            if (v < lo[k]) lo[k] = v;
            if (v > hi[k]) hi[k] = v;
        }
}

/* OBJ: tinyobjloader parses (io/obj_adapter.cpp); this turns its separate position / normal /
 * texcoord index streams into one vertex list and checks every index. */
#include "io/obj.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "io/image.h"
#include "io/obj_raw.h"

/* open-addressing map from a (v, n, t) triple to an output vertex */
typedef struct vmap { int64_t *keys; uint32_t *vals; size_t cap; } vmap;

static uint64_t mix(uint64_t x)
{
    x ^= x >> 33; x *= 0xff51afd7ed558ccdULL; x ^= x >> 33; x *= 0xc4ceb9fe1a85ec53ULL; x ^= x >> 33;
    return x;
}

static t2s_status build(const char *path, const t2s_objraw *r, t2s_mesh *m)
{
    int any_n = 0, any_t = 0;
    for (size_t i = 0; i < r->ntri * 3; i++) {
        const int *c = r->corner + 3 * i;
        if (c[0] < 0 || (size_t)c[0] >= r->nv)
            return t2s_fail(T2S_E_INPUT, "%s: face %zu uses vertex %d, out of range (%zu vertices)", path, i / 3, c[0] + 1, r->nv);
        if (c[1] >= 0 && (size_t)c[1] >= r->nn)
            return t2s_fail(T2S_E_INPUT, "%s: face %zu uses normal %d, out of range (%zu normals)", path, i / 3, c[1] + 1, r->nn);
        if (c[2] >= 0 && (size_t)c[2] >= r->nt)
            return t2s_fail(T2S_E_INPUT, "%s: face %zu uses texture coordinate %d, out of range (%zu)", path, i / 3, c[2] + 1, r->nt);
        any_n |= c[1] >= 0;
        any_t |= c[2] >= 0;
    }
    if (r->ntri == 0) return t2s_fail(T2S_E_INPUT, "%s: no faces", path);
    if (r->ntri > UINT32_MAX / 3 || r->nv > UINT32_MAX / 4) return t2s_fail(T2S_E_INPUT, "%s: too many faces", path);
    for (size_t i = 0; i < 3 * r->nv; i++)
        if (!isfinite(r->v[i])) return t2s_fail(T2S_E_INPUT, "%s: vertex %zu has a non-finite position", path, i / 3 + 1);

    m->nf = (uint32_t)r->ntri;
    m->tri = malloc(sizeof(uint32_t) * 3 * r->ntri);
    m->face_group = malloc(sizeof(uint32_t) * r->ntri);
    if (!m->tri || !m->face_group) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    for (size_t f = 0; f < r->ntri; f++) m->face_group[f] = r->shape[f];

    /* which source corner each output vertex comes from */
    size_t nout = 0, cap;
    int *src;  /* nout × (v, n, t) */
    if (!any_n && !any_t) {
        /* positions only: keep the file's vertex numbering (unreferenced vertices too) */
        nout = r->nv;
        src = malloc(sizeof(int) * 3 * (nout + 1));
        if (!src) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        for (size_t i = 0; i < nout; i++) { src[3 * i] = (int)i; src[3 * i + 1] = src[3 * i + 2] = -1; }
        for (size_t i = 0; i < 3 * r->ntri; i++) m->tri[i] = (uint32_t)r->corner[3 * i];
    } else {
        cap = 16;
        while (cap < 6 * r->ntri) cap *= 2;
        vmap h = {malloc(sizeof(int64_t) * cap * 2), malloc(sizeof(uint32_t) * cap), cap};
        src = malloc(sizeof(int) * 9 * r->ntri);
        if (!h.keys || !h.vals || !src) {
            free(h.keys); free(h.vals); free(src);
            return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        memset(h.keys, 0xff, sizeof(int64_t) * cap * 2);  /* -1: empty */
        for (size_t i = 0; i < 3 * r->ntri; i++) {
            const int *c = r->corner + 3 * i;
            int64_t k0 = c[0], k1 = ((int64_t)(c[1] + 1) << 32) | (uint32_t)(c[2] + 1);
            size_t slot = mix((uint64_t)k0 * 0x9E3779B97F4A7C15ULL ^ (uint64_t)k1) & (cap - 1);
            while (h.keys[2 * slot] != -1 && (h.keys[2 * slot] != k0 || h.keys[2 * slot + 1] != k1)) slot = (slot + 1) & (cap - 1);
            if (h.keys[2 * slot] == -1) {
                h.keys[2 * slot] = k0; h.keys[2 * slot + 1] = k1; h.vals[slot] = (uint32_t)nout;
                memcpy(src + 3 * nout, c, 3 * sizeof(int));
                nout++;
            }
            m->tri[i] = h.vals[slot];
        }
        free(h.keys); free(h.vals);
    }
    m->nv = (uint32_t)nout;
    m->pos = malloc(sizeof(float) * 3 * (nout + 1));
    if (any_n) m->nrm = calloc(3 * nout + 1, sizeof(float));
    if (any_t) m->uv = calloc(2 * nout + 1, sizeof(float));
    if (r->c) m->col = malloc(sizeof(float) * 4 * (nout + 1));
    if (!m->pos || (any_n && !m->nrm) || (any_t && !m->uv) || (r->c && !m->col)) {
        free(src);
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    }
    for (size_t i = 0; i < nout; i++) {
        const int *c = src + 3 * i;
        memcpy(m->pos + 3 * i, r->v + 3 * (size_t)c[0], 3 * sizeof(float));
        if (any_n && c[1] >= 0) memcpy(m->nrm + 3 * i, r->n + 3 * (size_t)c[1], 3 * sizeof(float));
        if (any_t && c[2] >= 0) memcpy(m->uv + 2 * i, r->t + 2 * (size_t)c[2], 2 * sizeof(float));
        if (r->c) {
            for (int k = 0; k < 3; k++) m->col[4 * i + k] = t2s_srgb_to_linear(r->c[3 * (size_t)c[0] + k]);
            m->col[4 * i + 3] = 1.0f;
        }
    }
    free(src);
    return T2S_OK;
}

t2s_status t2s_obj_load(const char *path, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    t2s_objraw *r;
    T2S_TRY(t2s_objraw_parse(path, &r));
    if (r->warnings) {
        const char *nl = strchr(r->warnings, '\n');
        T2S_WARN("%s: %.*s", path, nl ? (int)(nl - r->warnings) : (int)strlen(r->warnings), r->warnings);
    }
    t2s_status s = build(path, r, out);
    t2s_objraw_free(r);
    if (!s) s = t2s_mesh_validate(out, path);
    if (s) t2s_mesh_free(out);
    return s;
}

/* OBJ: tinyobjloader parses (io/obj_adapter.cpp); this turns its separate position / normal /
 * texcoord index streams into one vertex list and checks every index, and reads the vertex
 * lines' numbers itself first: tinyobjloader reads "nan", "inf" or any other word as 0. */
#define _POSIX_C_SOURCE 200809L
#include "io/obj.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"
#include "core/log.h"
#include "io/image.h"
#include "io/obj_raw.h"

/* The numbers of the v / vn / vt lines, as text: a word that is not a finite number fails with
 * the file's line number. Only words with a character beyond digits, sign and point go through
 * strtod (exponents, nan, inf, anything else), so the common file costs one byte scan. */
static t2s_status check_numbers(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open (%s)", path, strerror(errno));
    char *line = NULL;
    size_t cap = 0, lineno = 0;
    ssize_t len;
    t2s_status s = T2S_OK;
    while (s == T2S_OK && (len = getline(&line, &cap, f)) >= 0) {
        lineno++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (p[0] != 'v') continue;
        const char *what = p[1] == 'n' ? "normal" : p[1] == 't' ? "texture coordinate" : "position";
        p += p[1] == 'n' || p[1] == 't' ? 2 : 1;
        if (*p != ' ' && *p != '\t') continue; /* vp, or a word beginning with v */
        for (;;) {
            while (*p == ' ' || *p == '\t') p++;
            if (!*p || *p == '\r' || *p == '\n' || *p == '#') break;
            char *w = p;
            int plain = 1;
            for (; *p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n'; p++)
                plain &= (*p >= '0' && *p <= '9') || *p == '.' || *p == '-' || *p == '+';
            if (plain) continue;
            char *end;
            double x = strtod(w, &end);
            /* hexadecimal (0x1p3) is strtod's, not OBJ's: tinyobjloader reads its leading 0 */
            if (end == p && isfinite(x) && !memchr(w, 'x', (size_t)(p - w)) && !memchr(w, 'X', (size_t)(p - w))) continue;
            s = t2s_fail(T2S_E_INPUT, "%s:%zu: vertex %s '%.*s' is not a finite number", path, lineno, what,
                         (int)(p - w > 40 ? 40 : p - w), w);
            break;
        }
    }
    if (s == T2S_OK && ferror(f)) s = t2s_fail(T2S_E_INPUT, "%s: read error", path);
    free(line);
    fclose(f);
    return s;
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
    size_t nout = 0;
    int *src;  /* nout × (v, n, t) */
    if (!any_n && !any_t) {
        /* positions only: keep the file's vertex numbering (unreferenced vertices too) */
        nout = r->nv;
        src = malloc(sizeof(int) * 3 * (nout + 1));
        if (!src) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        for (size_t i = 0; i < nout; i++) { src[3 * i] = (int)i; src[3 * i + 1] = src[3 * i + 2] = -1; }
        for (size_t i = 0; i < 3 * r->ntri; i++) m->tri[i] = (uint32_t)r->corner[3 * i];
    } else {
        /* (v, n, t) corner triple -> output vertex */
        t2s_hmap h;
        src = malloc(sizeof(int) * 9 * r->ntri);
        if (!src || t2s_hmap_init(&h, 3 * sizeof(int), 3 * r->ntri) != T2S_OK) {
            free(src);
            t2s_clear_error();
            return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        for (size_t i = 0; i < 3 * r->ntri; i++) {
            const int *c = r->corner + 3 * i;
            int added;
            if (t2s_hmap_get_or_put(&h, c, 0, (uint32_t)nout, &m->tri[i], &added) != T2S_OK) {
                t2s_hmap_free(&h);
                free(src);
                t2s_clear_error();
                return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
            }
            if (added) memcpy(src + 3 * nout++, c, 3 * sizeof(int));
        }
        t2s_hmap_free(&h);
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

static t2s_status copy_group_names(const char *path, const t2s_objraw *r, const t2s_mesh *m, char ***names_out,
                                   uint32_t *n_out)
{
    uint32_t ng = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        if (m->face_group[f] + 1 > ng) ng = m->face_group[f] + 1;
    char **names = calloc(ng ? ng : 1, sizeof *names);
    if (!names) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    for (uint32_t i = 0; i < ng; i++) {
        const char *n = i < r->nshapes && r->shape_names[i] ? r->shape_names[i] : "";
        names[i] = strdup(n);
        if (!names[i]) {
            for (uint32_t k = 0; k < i; k++) free(names[k]);
            free(names);
            return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
    }
    *names_out = names;
    *n_out = ng;
    return T2S_OK;
}

t2s_status t2s_obj_load_groups(const char *path, t2s_mesh *out, char ***group_names, uint32_t *n_groups)
{
    memset(out, 0, sizeof *out);
    if (group_names) *group_names = NULL;
    if (n_groups) *n_groups = 0;
    t2s_objraw *r;
    T2S_TRY(t2s_objraw_parse(path, &r));
    t2s_status c = check_numbers(path);
    if (c != T2S_OK) {
        t2s_objraw_free(r);
        return c;
    }
    if (r->warnings) {
        const char *nl = strchr(r->warnings, '\n');
        T2S_WARN("%s: %.*s", path, nl ? (int)(nl - r->warnings) : (int)strlen(r->warnings), r->warnings);
    }
    t2s_status s = build(path, r, out);
    if (!s) s = t2s_mesh_validate(out, path);
    if (!s && group_names) s = copy_group_names(path, r, out, group_names, n_groups);
    t2s_objraw_free(r);
    if (s) t2s_mesh_free(out);
    return s;
}

t2s_status t2s_obj_load(const char *path, t2s_mesh *out) { return t2s_obj_load_groups(path, out, NULL, NULL); }

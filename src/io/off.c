#include "io/off.h"

#include <ctype.h>
#include <stdarg.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"

/* Line reader over a NUL-terminated buffer: strips '#' comments and skips blank lines, so the
 * line number in an error is the one an editor shows. */
typedef struct off_reader {
    const char *path;
    char *p;       /* next unread byte */
    int line;      /* 1-based number of the line last returned */
} off_reader;

static char *next_line(off_reader *r)
{
    while (*r->p) {
        char *s = r->p;
        char *e = s;
        while (*e && *e != '\n') e++;
        r->p = *e ? e + 1 : e;
        *e = 0;
        r->line++;
        char *hash = strchr(s, '#');
        if (hash) *hash = 0;
        while (*s && isspace((unsigned char)*s)) s++;
        if (*s) return s;
    }
    return NULL;
}

static int parse_doubles(char *s, double *out, int max)
{
    int n = 0;
    while (n < max) {
        while (*s && isspace((unsigned char)*s)) s++;
        if (!*s) break;
        char *end;
        errno = 0;
        double v = strtod(s, &end);
        if (end == s) return -1;
        if (*end && !isspace((unsigned char)*end)) return -1;
        out[n++] = v;
        s = end;
    }
    while (*s && isspace((unsigned char)*s)) s++;
    if (*s) return -2; /* more numbers than max */
    return n;
}

static float srgb_to_linear(double c)
{
    if (c <= 0.04045) return (float)(c / 12.92);
    return (float)pow((c + 0.055) / 1.055, 2.4);
}

static double linear_to_srgb(double c)
{
    if (c <= 0.0) return 0.0;
    if (c >= 1.0) return 1.0;
    if (c <= 0.0031308) return 12.92 * c;
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

t2s_status t2s_off_load(const char *path, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    char *data = NULL;
    size_t size = 0;
    T2S_TRY(t2s_read_file(path, &data, &size));
    off_reader r = { path, data, 0 };
    t2s_status st = T2S_OK;
    t2s_mesh m = { 0 };
    uint32_t *tris = NULL, *groups = NULL;

    char *line = next_line(&r);
    if (!line) { st = t2s_fail(T2S_E_INPUT, "%s: empty file, expected an OFF header", path); goto done; }
    /* Header keyword: [ST][C][N]OFF (the common subset of the Geomview variants). */
    int has_st = 0, has_c = 0, has_n = 0;
    char *kw = line;
    if (!strncmp(kw, "ST", 2)) { has_st = 1; kw += 2; }
    if (*kw == 'C') { has_c = 1; kw++; }
    if (*kw == 'N') { has_n = 1; kw++; }
    if (strncmp(kw, "OFF", 3) || (kw[3] && !isspace((unsigned char)kw[3]))) {
        if (!strncmp(kw, "4OFF", 4) || !strncmp(kw, "nOFF", 4))
            st = t2s_fail(T2S_E_INPUT, "%s:%d: only 3-D OFF is supported (header '%s')", path, r.line, line);
        else
            st = t2s_fail(T2S_E_INPUT, "%s:%d: not an OFF file (header '%.20s', expected OFF or COFF)", path,
                          r.line, line);
        goto done;
    }
    char *counts = kw + 3;
    while (*counts && isspace((unsigned char)*counts)) counts++;
    if (!*counts) {
        counts = next_line(&r);
        if (!counts) { st = t2s_fail(T2S_E_INPUT, "%s:%d: missing vertex/face counts", path, r.line); goto done; }
    }
    double cnt[3];
    int nc = parse_doubles(counts, cnt, 3);
    if (nc < 2 || cnt[0] < 0 || cnt[1] < 0 || cnt[0] != floor(cnt[0]) || cnt[1] != floor(cnt[1]) ||
        cnt[0] > 2e9 || cnt[1] > 2e9) {
        st = t2s_fail(T2S_E_INPUT, "%s:%d: bad counts line, expected 'vertices faces edges'", path, r.line);
        goto done;
    }
    uint32_t nv = (uint32_t)cnt[0], nface = (uint32_t)cnt[1];
    if (nv == 0 || nface == 0) {
        st = t2s_fail(T2S_E_INPUT, "%s:%d: mesh has %u vertices and %u faces (need at least one triangle)", path,
                      r.line, nv, nface);
        goto done;
    }
    if ((size_t)nv * 6 > size + 16) { /* every vertex needs at least "0 0 0\n" */
        st = t2s_fail(T2S_E_INPUT, "%s:%d: header says %u vertices but the file is only %zu bytes", path, r.line,
                      nv, size);
        goto done;
    }
    if ((size_t)nface * 7 > size + 16) { /* every face needs at least "3 0 1 2" */
        st = t2s_fail(T2S_E_INPUT, "%s:%d: header says %u faces but the file is only %zu bytes", path, r.line,
                      nface, size);
        goto done;
    }
    m.nv = nv;
    m.pos = malloc(sizeof(float) * 3 * nv);
    if (has_n) m.nrm = malloc(sizeof(float) * 3 * nv);
    if (has_c) m.col = malloc(sizeof(float) * 4 * nv);
    if (has_st) m.uv = malloc(sizeof(float) * 2 * nv);
    if (!m.pos || (has_n && !m.nrm) || (has_c && !m.col) || (has_st && !m.uv)) {
        st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory for %u vertices", path, nv);
        goto done;
    }
    int colour_bytes = -1; /* decided on the first coloured vertex: 1 = 0-255 integers */
    for (uint32_t i = 0; i < nv; i++) {
        line = next_line(&r);
        if (!line) {
            st = t2s_fail(T2S_E_INPUT, "%s:%d: file ends after %u of %u vertices", path, r.line, i, nv);
            goto done;
        }
        double v[16];
        int n = parse_doubles(line, v, 16);
        int need = 3 + 3 * has_n + 3 * has_c + 2 * has_st;
        if (n < 0 || n < need || n > need + (has_c ? 1 : 0)) {
            st = t2s_fail(T2S_E_INPUT, "%s:%d: vertex %u: expected %d numbers%s", path, r.line, i, need,
                          n == -1 ? " (found a non-number)" : "");
            goto done;
        }
        for (int k = 0; k < 3; k++) {
            if (!isfinite(v[k])) {
                st = t2s_fail(T2S_E_INPUT, "%s:%d: vertex %u has a non-finite coordinate", path, r.line, i);
                goto done;
            }
            m.pos[3 * i + k] = (float)v[k];
        }
        int o = 3;
        if (has_n) { for (int k = 0; k < 3; k++) m.nrm[3 * i + k] = (float)v[o + k]; o += 3; }
        if (has_c) {
            int nch = n - o - 2 * has_st; /* 3 or 4 */
            if (colour_bytes < 0) {
                colour_bytes = 0;
                for (int k = 0; k < nch; k++)
                    if (v[o + k] > 1.0) colour_bytes = 1;
            }
            double scale = colour_bytes ? 1.0 / 255.0 : 1.0;
            for (int k = 0; k < 4; k++) {
                double c = k < nch ? v[o + k] * scale : 1.0;
                if (!(c >= 0.0 && c <= 1.0 + 1e-6)) {
                    st = t2s_fail(T2S_E_INPUT, "%s:%d: vertex %u: colour component %g out of range", path, r.line,
                                  i, v[o + k]);
                    goto done;
                }
                if (c > 1.0) c = 1.0;
                m.col[4 * i + k] = k < 3 ? srgb_to_linear(c) : (float)c;
            }
            o += nch;
        }
        if (has_st) { m.uv[2 * i] = (float)v[o]; m.uv[2 * i + 1] = (float)v[o + 1]; }
    }
    size_t cap = (size_t)nface + 16, nt = 0;
    tris = malloc(sizeof(uint32_t) * 3 * cap);
    groups = malloc(sizeof(uint32_t) * cap);
    if (!tris || !groups) { st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory for %u faces", path, nface); goto done; }
    for (uint32_t f = 0; f < nface; f++) {
        line = next_line(&r);
        if (!line) {
            st = t2s_fail(T2S_E_INPUT, "%s:%d: file ends after %u of %u faces", path, r.line, f, nface);
            goto done;
        }
        char *s = line, *end;
        errno = 0;
        long k = strtol(s, &end, 10);
        if (end == s || k < 3 || k > 1000000) {
            st = t2s_fail(T2S_E_INPUT, "%s:%d: face %u: expected a vertex count >= 3", path, r.line, f);
            goto done;
        }
        s = end;
        uint32_t first = 0, prev = 0;
        for (long j = 0; j < k; j++) {
            long idx = strtol(s, &end, 10);
            if (end == s || (*end && !isspace((unsigned char)*end))) {
                st = t2s_fail(T2S_E_INPUT, "%s:%d: face %u: expected %ld vertex indices", path, r.line, f, k);
                goto done;
            }
            if (idx < 0 || idx >= (long)nv) {
                st = t2s_fail(T2S_E_INPUT, "%s:%d: face %u uses vertex %ld but there are %u vertices", path, r.line,
                              f, idx, nv);
                goto done;
            }
            s = end;
            if (j == 0) first = (uint32_t)idx;
            else if (j >= 2) {
                if (nt == cap) {
                    cap *= 2;
                    uint32_t *t2 = realloc(tris, sizeof(uint32_t) * 3 * cap);
                    if (!t2) { st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); goto done; }
                    tris = t2;
                    uint32_t *g2 = realloc(groups, sizeof(uint32_t) * cap);
                    if (!g2) { st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); goto done; }
                    groups = g2;
                }
                tris[3 * nt] = first;
                tris[3 * nt + 1] = prev;
                tris[3 * nt + 2] = (uint32_t)idx;
                groups[nt] = f;
                nt++;
            }
            prev = (uint32_t)idx;
        }
        /* Anything after the indices is an optional face colour: must be numbers. */
        double fc[5];
        if (parse_doubles(s, fc, 5) < 0) {
            st = t2s_fail(T2S_E_INPUT, "%s:%d: face %u: unexpected text after %ld vertex indices", path, r.line, f, k);
            goto done;
        }
    }
    m.nf = (uint32_t)nt;
    m.tri = tris;
    m.face_group = groups;
    tris = groups = NULL;
    st = t2s_mesh_validate(&m, path);

done:
    free(data);
    free(tris);
    free(groups);
    if (st != T2S_OK) t2s_mesh_free(&m);
    else *out = m;
    return st;
}

/* Growable text buffer for the writer. */
typedef struct tbuf { char *p; size_t n, cap; int oom; } tbuf;

static void tb_printf(tbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void tb_printf(tbuf *b, const char *fmt, ...)
{
    if (b->oom) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->p + b->n, b->cap - b->n, fmt, ap);
        va_end(ap);
        if (k < 0) { b->oom = 1; return; }
        if ((size_t)k < b->cap - b->n) { b->n += (size_t)k; return; }
        size_t nc = b->cap * 2 + (size_t)k + 64;
        char *q = realloc(b->p, nc);
        if (!q) { b->oom = 1; return; }
        b->p = q;
        b->cap = nc;
    }
}

t2s_status t2s_off_write(const char *path, const t2s_mesh *m)
{
    T2S_TRY(t2s_mesh_validate(m, path));
    tbuf b = { malloc(1 << 16), 0, 1 << 16, 0 };
    if (!b.p) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    tb_printf(&b, "%s\n# written by text2scene\n%u %u 0\n", m->col ? "COFF" : "OFF", m->nv, m->nf);
    for (uint32_t i = 0; i < m->nv; i++) {
        const float *p = m->pos + 3 * i;
        tb_printf(&b, "%.9g %.9g %.9g", p[0], p[1], p[2]);
        if (m->col) {
            const float *c = m->col + 4 * i;
            for (int k = 0; k < 4; k++) {
                double v = k < 3 ? linear_to_srgb(c[k]) : (c[k] < 0 ? 0 : c[k] > 1 ? 1 : c[k]);
                tb_printf(&b, " %d", (int)lround(v * 255.0));
            }
        }
        tb_printf(&b, "\n");
    }
    for (uint32_t f = 0; f < m->nf; f++)
        tb_printf(&b, "3 %u %u %u\n", m->tri[3 * f], m->tri[3 * f + 1], m->tri[3 * f + 2]);
    if (b.oom) { free(b.p); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory writing OFF", path); }
    t2s_status st = t2s_write_file_atomic(path, b.p, b.n);
    free(b.p);
    return st;
}

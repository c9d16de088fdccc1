#define _POSIX_C_SOURCE 200809L
#include "geom/segment.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/algo_versions.h"
#include "core/clock.h"
#include "core/fs.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/union_find.h"
#include "geom/dual.h"
#include "geom/edges.h"

void t2s_seg_opts_default(t2s_seg_opts *o, t2s_seg_method method)
{
    memset(o, 0, sizeof *o);
    o->method = method;
    o->levels = 3;
    o->delta = 0.8;
    o->eta_concave = 1.0;
    o->eta_convex = 0.2;
    o->eps = 0.25;
    o->proxy_faces = 2000;
    o->kmax = 10;
    o->stop_area = 0.02;
    o->stop_angle = 0.02;
    o->stop_dist = 0.05;
    o->weak_cut = 0.3;
    o->weak_levels = 1;
    o->neck_cut = 0.35;
    o->strong_cut = 0.2;
    o->k_attempts = 4;
    o->graph_scale = 2e-5;
    o->min_segment_area = 0.002;
    o->threads = 0;
    o->respect_groups = 0;
}

void t2s_seg_free(t2s_seg *s)
{
    free(s->label);
    memset(s, 0, sizeof *s);
}

typedef struct nb { uint32_t piece; double len; } nb;

t2s_status t2s_seg_finish(const t2s_dual *d, const uint32_t *comp, uint32_t *label, double min_area, uint32_t *nseg)
{
    uint32_t nf = d->nf;
    uint32_t *p = malloc(sizeof(uint32_t) * nf);
    double *carea = NULL, *parea = NULL;
    if (!p) return T2S_NOMEM("allocation");
    /* connected pieces of equal label */
    t2s_uf_init(p, nf);
    for (uint32_t a = 0; a < d->narc; a++) {
        uint32_t x = d->arc_f[2 * a], y = d->arc_f[2 * a + 1];
        if (label[x] != label[y]) continue;
        t2s_uf_union(p, x, y);
    }
    uint32_t ncomp = 0;
    for (uint32_t f = 0; f < nf; f++) if (comp[f] + 1 > ncomp) ncomp = comp[f] + 1;
    carea = calloc(ncomp, sizeof(double));
    parea = calloc(nf, sizeof(double));
    if (!carea || !parea) { free(p); free(carea); free(parea); return T2S_NOMEM("allocation"); }
    for (uint32_t f = 0; f < nf; f++) { carea[comp[f]] += d->area[f]; parea[t2s_uf_find(p, f)] += d->area[f]; }
    /* merge small pieces, smallest first, into the neighbour with the longest shared boundary;
     * repeat until nothing is small (a few passes; each pass merges every small piece once) */
    for (int pass = 0; pass < 8; pass++) {
        int merged = 0;
        for (uint32_t f = 0; f < nf; f++) p[f] = t2s_uf_find(p, f);
        /* for each small root, find best neighbour root */
        uint32_t *best = malloc(sizeof(uint32_t) * nf);
        double *bestlen = calloc(nf, sizeof(double));
        if (!best || !bestlen) { free(best); free(bestlen); break; }
        for (uint32_t f = 0; f < nf; f++) best[f] = T2S_NONE;
        /* accumulate shared lengths per (small root, neighbour root) via a sort-free scan: use
         * per-arc accumulation into a small hash per root is overkill; pieces are small, so a
         * scan over the arcs of small pieces with a scratch map suffices */
        uint32_t *scratch_root = malloc(sizeof(uint32_t) * nf);
        double *scratch_len = calloc(nf, sizeof(double));
        uint32_t *touched = malloc(sizeof(uint32_t) * nf);
        uint32_t *members_off = calloc((size_t)nf + 1, sizeof(uint32_t));
        uint32_t *members = malloc(sizeof(uint32_t) * nf);
        if (!scratch_root || !scratch_len || !touched || !members_off || !members) {
            free(best); free(bestlen); free(scratch_root); free(scratch_len); free(touched); free(members_off); free(members);
            break;
        }
        for (uint32_t f = 0; f < nf; f++) members_off[t2s_uf_find(p, f) + 1]++;
        for (uint32_t f = 0; f < nf; f++) members_off[f + 1] += members_off[f];
        uint32_t *fillp = scratch_root;
        memcpy(fillp, members_off, sizeof(uint32_t) * nf);
        for (uint32_t f = 0; f < nf; f++) members[fillp[p[f]]++] = f;
        for (uint32_t r = 0; r < nf; r++) {
            if (p[r] != r) continue;
            if (parea[r] >= min_area * carea[comp[r]]) continue;
            uint32_t nt = 0;
            for (uint32_t i = members_off[r]; i < members_off[r + 1]; i++) {
                uint32_t f = members[i];
                for (uint32_t s = d->off[f]; s < d->off[f + 1]; s++) {
                    uint32_t g = d->nbr[s], rg = p[g];
                    if (rg == r || comp[g] != comp[f]) continue; /* never across a named group */
                    if (scratch_len[rg] == 0) touched[nt++] = rg;
                    scratch_len[rg] += d->len[d->arc[s]] + 1e-30;
                }
            }
            double bl = 0;
            uint32_t b = T2S_NONE;
            for (uint32_t i = 0; i < nt; i++) {
                uint32_t q = touched[i];
                if (scratch_len[q] > bl || (scratch_len[q] == bl && q < b)) { bl = scratch_len[q]; b = q; }
                scratch_len[q] = 0;
            }
            best[r] = b;
            bestlen[r] = bl;
        }
        /* apply merges (into the neighbour's root; chains resolve through union-find) */
        for (uint32_t r = 0; r < nf; r++) {
            if (best[r] == T2S_NONE) continue;
            uint32_t a = t2s_uf_find(p, r), b = t2s_uf_find(p, best[r]);
            if (a == b) continue;
            double ar = parea[a] + parea[b];
            parea[t2s_uf_union(p, a, b)] = ar;
            merged = 1;
        }
        for (uint32_t f = 0; f < nf; f++) p[f] = t2s_uf_find(p, f);
        free(best); free(bestlen); free(scratch_root); free(scratch_len); free(touched); free(members_off); free(members);
        if (!merged) break;
    }
    /* relabel by first face */
    uint32_t n = 0;
    uint32_t *map = malloc(sizeof(uint32_t) * nf);
    if (!map) { free(p); free(carea); free(parea); return T2S_NOMEM("allocation"); }
    for (uint32_t f = 0; f < nf; f++) map[f] = T2S_NONE;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t r = t2s_uf_find(p, f);
        if (map[r] == T2S_NONE) map[r] = n++;
        label[f] = map[r];
    }
    *nseg = n;
    free(map); free(p); free(carea); free(parea);
    return T2S_OK;
}

/* ---- Felzenszwalb–Huttenlocher on the dual graph ---- */

typedef struct warc { float w; uint32_t a; } warc;
static int warc_cmp(const void *x, const void *y)
{
    const warc *p = x, *q = y;
    if (p->w != q->w) return p->w < q->w ? -1 : 1;
    return p->a < q->a ? -1 : p->a > q->a;
}

t2s_status t2s_seg_graph_run(const t2s_dual *d, const uint32_t *comp, const t2s_seg_opts *o, uint32_t *label)
{
    uint32_t nf = d->nf;
    warc *w = malloc(sizeof(warc) * (d->narc + 1));
    uint32_t *p = malloc(sizeof(uint32_t) * nf);
    double *size = malloc(sizeof(double) * nf), *inner = calloc(nf, sizeof(double));
    if (!w || !p || !size || !inner) {
        free(w); free(p); free(size); free(inner);
        return t2s_fail(T2S_E_RUNTIME, "graph segmentation: out of memory");
    }
    double total = 0;
    for (uint32_t f = 0; f < nf; f++) total += d->area[f];
    if (!(total > 0)) total = 1;
    for (uint32_t f = 0; f < nf; f++) { p[f] = f; size[f] = d->area[f] / total; }
    for (uint32_t a = 0; a < d->narc; a++) {
        float x = d->omc[a];
        w[a] = (warc){ d->concave[a] ? x : x * x, a };
    }
    qsort(w, d->narc, sizeof(warc), warc_cmp);
    double k = o->graph_scale;
    int lv = (int)o->levels;
    for (int l = lv; l < 3; l++) k *= 4;
    for (int l = 3; l < lv; l++) k /= 4;
    for (uint32_t i = 0; i < d->narc; i++) {
        uint32_t fa = d->arc_f[2 * w[i].a], fb = d->arc_f[2 * w[i].a + 1];
        if (comp[fa] != comp[fb]) continue;
        uint32_t a = t2s_uf_find(p, fa), b = t2s_uf_find(p, fb);
        if (a == b) continue;
        double ta = inner[a] + k / (size[a] + 1e-12), tb = inner[b] + k / (size[b] + 1e-12);
        if (w[i].w <= (ta < tb ? ta : tb)) {
            uint32_t r = a < b ? a : b, s = a < b ? b : a;
            t2s_uf_link(p, r, s);
            size[r] += size[s];
            inner[r] = w[i].w; /* arcs come sorted: the merging arc is the largest MST weight */
        }
    }
    for (uint32_t f = 0; f < nf; f++) label[f] = t2s_uf_find(p, f);
    free(w); free(p); free(size); free(inner);
    return T2S_OK;
}

/* ---- dispatch ---- */

t2s_status t2s_segment(const t2s_mesh *m, const t2s_seg_opts *opts, t2s_seg *out)
{
    memset(out, 0, sizeof *out);
    t2s_seg_opts o;
    if (opts) o = *opts; else t2s_seg_opts_default(&o, T2S_SEG_KATZ);
    if (o.levels < 1) return t2s_fail(T2S_E_USAGE, "segment: levels must be at least 1");
    T2S_TRY(t2s_mesh_validate(m, "segment"));
    double t0 = t2s_now_s();
    t2s_dual d;
    T2S_TRY(t2s_dual_build(m, &d));
    uint32_t nf = m->nf;
    uint32_t *comp = malloc(sizeof(uint32_t) * nf), *p = malloc(sizeof(uint32_t) * nf);
    out->label = malloc(sizeof(uint32_t) * nf);
    t2s_status st = T2S_OK;
    if (!comp || !p || !out->label) { st = t2s_fail(T2S_E_RUNTIME, "segment: out of memory"); goto done; }
    /* components: edge-connected faces (of one named group with respect_groups), so no segment
     * crosses a part boundary that the file itself states */
    t2s_uf_init(p, nf);
    for (uint32_t a = 0; a < d.narc; a++) {
        uint32_t fa = d.arc_f[2 * a], fb = d.arc_f[2 * a + 1];
        if (o.respect_groups && m->face_group && m->face_group[fa] != m->face_group[fb]) continue;
        t2s_uf_union(p, fa, fb);
    }
    uint32_t nc = 0;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t r = t2s_uf_find(p, f);
        comp[f] = r == f ? nc++ : comp[r];
    }
    out->ncomp = nc;
    if (o.method == T2S_SEG_GRAPH) st = t2s_seg_graph_run(&d, comp, &o, out->label);
    else st = t2s_seg_katz_run(m, &d, comp, nc, &o, out->label);
    if (st != T2S_OK) goto done;
    st = t2s_seg_finish(&d, comp, out->label, o.min_segment_area, &out->nseg);
    out->nf = nf;

done:
    free(comp); free(p);
    t2s_dual_free(&d);
    if (st != T2S_OK) t2s_seg_free(out);
    else out->seconds = t2s_now_s() - t0;
    return st;
}

/* the file layout; the key carries the algorithm version (T2S_ALGO_SEGMENT, a hash of the
 * sources that segment), so a changed algorithm misses every older entry */
#define SEG_MAGIC "T2SSEG04"

t2s_status t2s_segment_cached(const t2s_mesh *m, const t2s_seg_opts *opts, t2s_seg *out, int *from_cache)
{
    t2s_seg_opts o;
    if (opts) o = *opts; else t2s_seg_opts_default(&o, T2S_SEG_KATZ);
    if (from_cache) *from_cache = 0;
    T2S_TRY(t2s_mesh_validate(m, "segment"));
    char dir[1024], path[1200];
    int have = t2s_cache_dir("geom", dir, sizeof dir);
    if (have) {
        uint64_t h = t2s_hash64(t2s_cache_key("segment", T2S_ALGO_SEGMENT), SEG_MAGIC, 8);
        h = t2s_hash64(h, &m->nv, sizeof m->nv);
        h = t2s_hash64(h, &m->nf, sizeof m->nf);
        h = t2s_hash64(h, m->pos, sizeof(float) * 3 * m->nv);
        h = t2s_hash64(h, m->tri, sizeof(uint32_t) * 3 * m->nf);
        /* the named groups bound the segments: the same geometry grouped otherwise is another key */
        uint8_t grouped = o.respect_groups && m->face_group;
        h = t2s_hash64(h, &grouped, 1);
        if (grouped) h = t2s_hash64(h, m->face_group, sizeof(uint32_t) * m->nf);
        /* options field by field (struct padding is not hashed); threads do not change results */
        double dv[] = { o.delta, o.eta_concave, o.eta_convex, o.eps, o.stop_area, o.stop_angle, o.stop_dist,
                        o.graph_scale, o.min_segment_area, o.weak_cut, o.neck_cut, o.strong_cut };
        uint32_t uv[] = { (uint32_t)o.method, o.levels, o.proxy_faces, o.kmax, o.k_attempts, o.weak_levels,
                          (uint32_t)o.respect_groups };
        h = t2s_hash64(h, dv, sizeof dv);
        h = t2s_hash64(h, uv, sizeof uv);
        snprintf(path, sizeof path, "%s/seg-%016llx.bin", dir, (unsigned long long)h);
        FILE *f = fopen(path, "rb");
        if (f) {
            fclose(f);
            char *data = NULL;
            size_t size = 0;
            if (t2s_read_file(path, &data, &size) == T2S_OK && size == 8 + 12 + 4 * (size_t)m->nf &&
                !memcmp(data, SEG_MAGIC, 8)) {
                uint32_t hdr[3];
                memcpy(hdr, data + 8, 12);
                memset(out, 0, sizeof *out);
                out->label = malloc(sizeof(uint32_t) * m->nf);
                if (out->label && hdr[0] == m->nf) {
                    out->nf = hdr[0]; out->nseg = hdr[1]; out->ncomp = hdr[2];
                    memcpy(out->label, data + 20, 4 * (size_t)m->nf);
                    free(data);
                    if (from_cache) *from_cache = 1;
                    return T2S_OK;
                }
                t2s_seg_free(out);
            }
            free(data);
            T2S_WARN("segment: ignoring unreadable cache file %s", path);
        }
    }
    T2S_TRY(t2s_segment(m, &o, out));
    if (have) {
        size_t size = 20 + 4 * (size_t)m->nf;
        char *buf = malloc(size);
        if (buf) {
            uint32_t hdr[3] = { out->nf, out->nseg, out->ncomp };
            memcpy(buf, SEG_MAGIC, 8);
            memcpy(buf + 8, hdr, 12);
            memcpy(buf + 20, out->label, 4 * (size_t)m->nf);
            if (t2s_write_file_atomic(path, buf, size) != T2S_OK)
                T2S_WARN("segment: could not write cache %s: %s", path, t2s_last_error());
            free(buf);
        }
    }
    return T2S_OK;
}

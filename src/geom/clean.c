#include "geom/clean.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/hmap.h"
#include "core/union_find.h"
#include "geom/edges.h"

void t2s_clean_opts_default(t2s_clean_opts *o)
{
    o->weld_tol = 1e-6;
    o->area_eps = 1e-14;
    o->no_orient = 0;
}

void t2s_clean_free(t2s_clean *c)
{
    t2s_mesh_free(&c->mesh);
    free(c->face_map);
    free(c->input_face);
    free(c->vertex_map);
    free(c->component);
    memset(c, 0, sizeof *c);
}

/* Weld: uniform grid with cell = tolerance; every vertex looks in the 27 cells around it for an
 * earlier representative within the tolerance (so the lowest input index wins, deterministic). */
static t2s_status weld(const t2s_mesh *m, double tol, uint32_t *rep)
{
    uint32_t nv = m->nv;
    t2s_hmap head; /* grid cell -> its latest vertex; next[] chains a cell's earlier ones */
    uint32_t *next = malloc(sizeof(uint32_t) * (nv ? nv : 1));
    if (!next || t2s_hmap_init(&head, 3 * sizeof(int64_t), nv) != T2S_OK) {
        free(next);
        t2s_clear_error();
        return t2s_fail(T2S_E_RUNTIME, "out of memory welding %u vertices", nv);
    }
    double h = tol > 0 ? tol : 1.0;
    double tol2 = tol * tol;
    t2s_status st = T2S_OK;
    for (uint32_t i = 0; i < nv && st == T2S_OK; i++) {
        const float *p = m->pos + 3 * i;
        int64_t c[3];
        for (int k = 0; k < 3; k++) c[k] = (int64_t)floor(p[k] / h);
        uint32_t found = T2S_NONE;
        int r = tol > 0 ? 1 : 0;
        for (int dx = -r; dx <= r && found == T2S_NONE; dx++)
            for (int dy = -r; dy <= r && found == T2S_NONE; dy++)
                for (int dz = -r; dz <= r && found == T2S_NONE; dz++) {
                    int64_t q[3] = { c[0] + dx, c[1] + dy, c[2] + dz };
                    for (uint32_t j = t2s_hmap_get(&head, q, 0); j != T2S_NONE; j = next[j]) {
                        const float *pj = m->pos + 3 * j;
                        double d2 = 0;
                        for (int k = 0; k < 3; k++) d2 += ((double)p[k] - pj[k]) * ((double)p[k] - pj[k]);
                        if (d2 <= tol2 && (found == T2S_NONE || j < found)) found = j;
                    }
                }
        if (found != T2S_NONE) { rep[i] = found; continue; }
        rep[i] = i;
        next[i] = t2s_hmap_get(&head, c, 0);
        st = t2s_hmap_put(&head, c, 0, i);
    }
    t2s_hmap_free(&head);
    free(next);
    return st;
}

typedef struct fkey { uint32_t a, b, c, face; } fkey;

static int fkey_cmp(const void *x, const void *y)
{
    const fkey *p = x, *q = y;
    if (p->a != q->a) return p->a < q->a ? -1 : 1;
    if (p->b != q->b) return p->b < q->b ? -1 : 1;
    if (p->c != q->c) return p->c < q->c ? -1 : 1;
    return p->face < q->face ? -1 : p->face > q->face;
}

t2s_status t2s_geom_clean(const t2s_mesh *in, const t2s_clean_opts *opts, t2s_clean *out)
{
    memset(out, 0, sizeof *out);
    t2s_clean_opts o;
    if (opts) o = *opts; else t2s_clean_opts_default(&o);
    T2S_TRY(t2s_mesh_validate(in, "cleanup"));
    t2s_status st = T2S_OK;
    uint32_t nv = in->nv, nf = in->nf;
    t2s_clean_stats *S = &out->stats;
    S->input_vertices = nv;
    S->input_faces = nf;
    float lo[3], hi[3];
    t2s_mesh_bounds(in, lo, hi);
    double diag = sqrt(((double)hi[0] - lo[0]) * (hi[0] - lo[0]) + ((double)hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       ((double)hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(diag > 0)) diag = 1;

    uint32_t *rep = malloc(sizeof(uint32_t) * nv);
    fkey *keys = malloc(sizeof(fkey) * nf);
    uint32_t *ftri = malloc(sizeof(uint32_t) * 3 * nf);
    uint32_t *keep = malloc(sizeof(uint32_t) * nf); /* input face -> kept input face (itself, dup src) or NONE */
    out->input_face = malloc(sizeof(uint32_t) * nf);
    out->vertex_map = malloc(sizeof(uint32_t) * nv);
    t2s_edges E = { 0 };
    uint32_t *parent = NULL, *queue = NULL;
    int8_t *orient = NULL;
    if (!rep || !keys || !ftri || !keep || !out->input_face || !out->vertex_map) {
        st = t2s_fail(T2S_E_RUNTIME, "out of memory cleaning a mesh of %u faces", nf);
        goto done;
    }
    if ((st = weld(in, o.weld_tol * diag, rep)) != T2S_OK) goto done;
    for (uint32_t i = 0; i < nv; i++)
        if (rep[i] != i) S->welded_vertices++;

    /* Degenerate faces, then duplicates by sorted vertex triple. */
    uint32_t nk = 0;
    double area_min = o.area_eps * diag * diag;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t a = rep[in->tri[3 * f]], b = rep[in->tri[3 * f + 1]], c = rep[in->tri[3 * f + 2]];
        ftri[3 * f] = a; ftri[3 * f + 1] = b; ftri[3 * f + 2] = c;
        keep[f] = T2S_NONE;
        if (a == b || b == c || a == c) { S->degenerate_faces++; continue; }
        const float *pa = in->pos + 3 * a, *pb = in->pos + 3 * b, *pc = in->pos + 3 * c;
        double u[3], v[3];
        for (int k = 0; k < 3; k++) { u[k] = (double)pb[k] - pa[k]; v[k] = (double)pc[k] - pa[k]; }
        double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
        double area = 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
        if (!(area > area_min)) { S->degenerate_faces++; continue; }
        uint32_t s[3] = { a, b, c };
        if (s[0] > s[1]) { uint32_t t = s[0]; s[0] = s[1]; s[1] = t; }
        if (s[1] > s[2]) { uint32_t t = s[1]; s[1] = s[2]; s[2] = t; }
        if (s[0] > s[1]) { uint32_t t = s[0]; s[0] = s[1]; s[1] = t; }
        keys[nk++] = (fkey){ s[0], s[1], s[2], f };
    }
    qsort(keys, nk, sizeof(fkey), fkey_cmp);
    for (uint32_t i = 0; i < nk; i++) {
        if (i > 0 && keys[i].a == keys[i - 1].a && keys[i].b == keys[i - 1].b && keys[i].c == keys[i - 1].c) {
            keep[keys[i].face] = keep[keys[i - 1].face];
            S->duplicate_faces++;
        } else {
            keep[keys[i].face] = keys[i].face;
        }
    }
    uint32_t nout = 0;
    for (uint32_t f = 0; f < nf; f++)
        if (keep[f] == f) nout++;
    if (nout == 0) {
        st = t2s_fail(T2S_E_INPUT, "cleanup: all %u faces are degenerate (zero area or repeated vertices)", nf);
        goto done;
    }
    /* Compact faces (input order) and vertices (input order of representatives). */
    out->face_map = malloc(sizeof(uint32_t) * nout);
    out->component = malloc(sizeof(uint32_t) * nout);
    t2s_mesh *m = &out->mesh;
    m->tri = malloc(sizeof(uint32_t) * 3 * nout);
    if (!out->face_map || !out->component || !m->tri) { st = T2S_NOMEM("allocation"); goto done; }
    for (uint32_t i = 0; i < nv; i++) out->vertex_map[i] = T2S_NONE;
    uint32_t *newidx = out->input_face; /* reuse: first the kept face's new index */
    uint32_t j = 0;
    for (uint32_t f = 0; f < nf; f++) {
        newidx[f] = T2S_NONE;
        if (keep[f] != f) continue;
        out->face_map[j] = f;
        for (int k = 0; k < 3; k++) m->tri[3 * j + k] = ftri[3 * f + k];
        newidx[f] = j++;
    }
    for (uint32_t f = 0; f < nf; f++)
        if (keep[f] != T2S_NONE && keep[f] != f) newidx[f] = newidx[keep[f]];
    /* vertices referenced by kept faces, numbered in input order */
    uint8_t *used = calloc(nv, 1);
    if (!used) { st = T2S_NOMEM("allocation"); goto done; }
    for (uint32_t t = 0; t < 3 * nout; t++) used[m->tri[t]] = 1;
    uint32_t nvo = 0;
    for (uint32_t i = 0; i < nv; i++)
        if (used[i]) out->vertex_map[i] = nvo++;
    for (uint32_t i = 0; i < nv; i++)
        if (rep[i] != i) out->vertex_map[i] = out->vertex_map[rep[i]];
    for (uint32_t i = 0; i < nv; i++)
        if (rep[i] == i && !used[i]) S->unreferenced_vertices++;
    m->nv = nvo;
    m->nf = nout;
    m->pos = malloc(sizeof(float) * 3 * nvo);
    if (in->uv) m->uv = malloc(sizeof(float) * 2 * nvo);
    if (in->col) m->col = malloc(sizeof(float) * 4 * nvo);
    if (in->nrm) m->nrm = malloc(sizeof(float) * 3 * nvo);
    if (in->face_group) m->face_group = malloc(sizeof(uint32_t) * nout);
    if (!m->pos || (in->uv && !m->uv) || (in->col && !m->col) || (in->nrm && !m->nrm) ||
        (in->face_group && !m->face_group)) {
        free(used);
        st = T2S_NOMEM("allocation");
        goto done;
    }
    for (uint32_t i = 0; i < nv; i++) {
        if (!used[i]) continue;
        uint32_t d = out->vertex_map[i];
        memcpy(m->pos + 3 * d, in->pos + 3 * i, sizeof(float) * 3);
        if (m->uv) memcpy(m->uv + 2 * d, in->uv + 2 * i, sizeof(float) * 2);
        if (m->col) memcpy(m->col + 4 * d, in->col + 4 * i, sizeof(float) * 4);
        if (m->nrm) memcpy(m->nrm + 3 * d, in->nrm + 3 * i, sizeof(float) * 3);
    }
    free(used);
    for (uint32_t t = 0; t < 3 * nout; t++) m->tri[t] = out->vertex_map[m->tri[t]];
    if (m->face_group)
        for (uint32_t f = 0; f < nout; f++) m->face_group[f] = in->face_group[out->face_map[f]];

    /* Edges, components, orientation. */
    if ((st = t2s_edges_build(m->tri, nout, &E)) != T2S_OK) goto done;
    parent = malloc(sizeof(uint32_t) * nout);
    queue = malloc(sizeof(uint32_t) * nout);
    orient = calloc(nout, 1);
    if (!parent || !queue || !orient) { st = T2S_NOMEM("allocation"); goto done; }
    t2s_uf_init(parent, nout);
    for (uint32_t e = 0; e < E.n; e++) {
        uint32_t k = E.off[e + 1] - E.off[e];
        if (k == 1) S->boundary_edges++;
        if (k > 2) S->nonmanifold_edges++;
        for (uint32_t i = E.off[e] + 1; i < E.off[e + 1]; i++) t2s_uf_union(parent, E.face[E.off[e]], E.face[i]);
    }
    uint32_t ncomp = 0;
    for (uint32_t f = 0; f < nout; f++) {
        uint32_t r = t2s_uf_find(parent, f);
        if (r == f) out->component[f] = ncomp++;
        else out->component[f] = out->component[r];
    }
    S->components = ncomp;

    if (!o.no_orient) {
        /* BFS over manifold edges: each face gets a sign so neighbours traverse their shared
         * edge in opposite directions. Each BFS tree ("patch") is then flipped as a whole so
         * its signed volume about the component centroid is positive (outward normals). */
        double *cen = calloc(4 * (size_t)ncomp, sizeof(double));
        uint32_t *patch = malloc(sizeof(uint32_t) * nout);
        double *pvol = NULL;
        if (!cen || !patch) { free(cen); free(patch); st = T2S_NOMEM("allocation"); goto done; }
        for (uint32_t f = 0; f < nout; f++) {
            const uint32_t *t = m->tri + 3 * f;
            double *c = cen + 4 * out->component[f];
            for (int k = 0; k < 3; k++)
                for (int d = 0; d < 3; d++) c[d] += m->pos[3 * t[k] + d];
            c[3] += 3;
        }
        uint32_t npatch = 0;
        for (uint32_t s = 0; s < nout; s++) {
            if (orient[s]) continue;
            orient[s] = 1;
            patch[s] = npatch;
            uint32_t qh = 0, qt = 0;
            queue[qt++] = s;
            while (qh < qt) {
                uint32_t f = queue[qh++];
                for (int k = 0; k < 3; k++) {
                    uint32_t e = E.fe[3 * f + k];
                    if (E.off[e + 1] - E.off[e] != 2) continue;
                    uint32_t g = E.face[E.off[e]] == f ? E.face[E.off[e] + 1] : E.face[E.off[e]];
                    uint32_t a = E.v[2 * e], b = E.v[2 * e + 1];
                    int want = -orient[f] * t2s_tri_edge_dir(m->tri + 3 * f, a, b) * t2s_tri_edge_dir(m->tri + 3 * g, a, b);
                    if (!orient[g]) {
                        orient[g] = (int8_t)want;
                        patch[g] = npatch;
                        queue[qt++] = g;
                    }
                }
            }
            npatch++;
        }
        pvol = calloc(npatch, sizeof(double));
        if (!pvol) { free(cen); free(patch); st = T2S_NOMEM("allocation"); goto done; }
        for (uint32_t f = 0; f < nout; f++) {
            const uint32_t *t = m->tri + 3 * f;
            const double *c = cen + 4 * out->component[f];
            double p[3][3];
            for (int k = 0; k < 3; k++)
                for (int d = 0; d < 3; d++) p[k][d] = m->pos[3 * t[k] + d] - c[d] / c[3];
            double vol = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                         p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                         p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
            pvol[patch[f]] += orient[f] * vol;
        }
        for (uint32_t f = 0; f < nout; f++) {
            int sgn = orient[f] * (pvol[patch[f]] < 0 ? -1 : 1);
            if (sgn < 0) {
                uint32_t *t = m->tri + 3 * f;
                uint32_t x = t[1]; t[1] = t[2]; t[2] = x;
                S->flipped_faces++;
            }
        }
        free(cen); free(patch); free(pvol);
        for (uint32_t e = 0; e < E.n; e++) {
            if (E.off[e + 1] - E.off[e] != 2) continue;
            uint32_t f = E.face[E.off[e]], g = E.face[E.off[e] + 1];
            if (t2s_tri_edge_dir(m->tri + 3 * f, E.v[2 * e], E.v[2 * e + 1]) ==
                t2s_tri_edge_dir(m->tri + 3 * g, E.v[2 * e], E.v[2 * e + 1]))
                S->orientation_conflicts++;
        }
        if (S->flipped_faces && m->nrm) { free(m->nrm); m->nrm = NULL; }
    }

done:
    t2s_edges_free(&E);
    free(rep); free(keys); free(ftri); free(keep); free(parent); free(queue); free(orient);
    if (st != T2S_OK) t2s_clean_free(out);
    return st;
}

void t2s_clean_labels_to_input(const t2s_clean *c, const t2s_mesh *in, const uint32_t *labels,
                               uint32_t fallback, uint32_t *out)
{
    /* a cleaned face around every cleaned vertex, for degenerate input faces */
    uint32_t *vface = malloc(sizeof(uint32_t) * (c->mesh.nv ? c->mesh.nv : 1));
    if (vface) {
        for (uint32_t v = 0; v < c->mesh.nv; v++) vface[v] = T2S_NONE;
        for (uint32_t f = 0; f < c->mesh.nf; f++)
            for (int k = 0; k < 3; k++)
                if (vface[c->mesh.tri[3 * f + k]] == T2S_NONE) vface[c->mesh.tri[3 * f + k]] = f;
    }
    for (uint32_t f = 0; f < in->nf; f++) {
        uint32_t g = c->input_face[f];
        if (g != T2S_NONE) { out[f] = labels[g]; continue; }
        out[f] = fallback;
        for (int k = 0; k < 3 && vface; k++) {
            uint32_t v = c->vertex_map[in->tri[3 * f + k]];
            if (v != T2S_NONE && vface[v] != T2S_NONE) { out[f] = labels[vface[v]]; break; }
        }
    }
    free(vface);
}

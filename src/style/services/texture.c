#include "style/services/texture.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/clock.h"
#include "core/log.h"
#include "geom/subdivide.h"
#include "geom/uv_atlas.h"
#include "render/uv_bake.h"
#include "style/services/util.h"

/* Barycentric coordinates of q (on the plane of a, b, c) in triangle abc. */
static void barycentric(const float *a, const float *b, const float *c, const float *q, double l[3])
{
    double v0[3], v1[3], v2[3];
    for (int k = 0; k < 3; k++) v0[k] = b[k] - a[k], v1[k] = c[k] - a[k], v2[k] = q[k] - a[k];
    double d00 = 0, d01 = 0, d11 = 0, d20 = 0, d21 = 0;
    for (int k = 0; k < 3; k++) {
        d00 += v0[k] * v0[k], d01 += v0[k] * v1[k], d11 += v1[k] * v1[k];
        d20 += v2[k] * v0[k], d21 += v2[k] * v1[k];
    }
    const double den = d00 * d11 - d01 * d01;
    if (!(fabs(den) > 0)) { l[0] = 1, l[1] = l[2] = 0; return; }
    l[1] = (d11 * d20 - d01 * d21) / den;
    l[2] = (d00 * d21 - d01 * d20) / den;
    l[0] = 1.0 - l[1] - l[2];
}

/* The bake source when the detail stage ran: every triangle of the subdivided mesh with its own
 * three corners, uv from the atlas face it lies in, colour from the trained detail mesh. The
 * subdivision is made again exactly as the detail stage made it (same input, deterministic),
 * undisplaced, to know which input face each small triangle came from. */
static t2s_status detail_soup(stz_ctx *c, uint32_t oi, const t2s_uv_atlas *at, t2s_mesh *soup)
{
    const stz_object *so = &c->objects[oi];
    const t2s_mesh *om = so->rest.nv ? &so->rest : &c->scene.objects[oi].mesh;
    memset(soup, 0, sizeof *soup);
    t2s_subdiv sd;
    T2S_TRY(stz_subdivide_by_part(om, so->part_of_face, (uint32_t)c->S->subdivide_faces, &sd));
    if (sd.mesh.nv != so->detail.nv || sd.mesh.nf != so->detail.nf) {
        t2s_subdiv_free(&sd);
        return t2s_fail(T2S_E_RUNTIME, "texture export: object '%s': the detail mesh (%u vertices) does not match its "
                        "subdivision (%u)", c->scene.objects[oi].id, so->detail.nv, sd.mesh.nv);
    }
    const uint32_t nf = sd.mesh.nf;
    soup->nv = 3 * nf, soup->nf = nf;
    soup->pos = malloc(sizeof(float) * 9 * nf);
    soup->uv = malloc(sizeof(float) * 6 * nf);
    soup->col = malloc(sizeof(float) * 12 * nf);
    soup->tri = malloc(sizeof(uint32_t) * 3 * nf);
    if (!soup->pos || !soup->uv || !soup->col || !soup->tri) {
        t2s_subdiv_free(&sd);
        t2s_mesh_free(soup);
        return t2s_fail(T2S_E_RUNTIME, "texture export: out of memory (%u faces)", nf);
    }
    for (uint32_t t = 0; t < nf; t++) {
        const uint32_t f = sd.face_map[t];
        const float *P[3], *U[3];
        for (int j = 0; j < 3; j++) {
            P[j] = om->pos + 3 * om->tri[3 * f + j];
            U[j] = at->mesh.uv + 2 * at->mesh.tri[3 * f + j];
        }
        for (int k = 0; k < 3; k++) {
            const uint32_t v = sd.mesh.tri[3 * t + k], w = 3 * t + (uint32_t)k;
            double l[3];
            barycentric(P[0], P[1], P[2], sd.mesh.pos + 3 * v, l);
            for (int d = 0; d < 2; d++) soup->uv[2 * w + d] = (float)(l[0] * U[0][d] + l[1] * U[1][d] + l[2] * U[2][d]);
            memcpy(soup->pos + 3 * w, sd.mesh.pos + 3 * v, 12);
            memcpy(soup->col + 4 * w, so->detail.col + 4 * v, 16);
            soup->tri[w] = w;
        }
    }
    t2s_subdiv_free(&sd);
    return T2S_OK;
}

/* The bake source without detail: the atlas mesh itself, each vertex in the colour of its part
 * (charts never cross parts, so every atlas vertex has one). */
static t2s_status parts_source(stz_ctx *c, uint32_t oi, const t2s_uv_atlas *at, t2s_mesh *src)
{
    const stz_object *so = &c->objects[oi];
    T2S_TRY(t2s_mesh_copy(&at->mesh, src));
    free(src->col);
    src->col = malloc(sizeof(float) * 4 * (src->nv ? src->nv : 1));
    if (!src->col) { t2s_mesh_free(src); return t2s_fail(T2S_E_RUNTIME, "texture export: out of memory"); }
    for (uint32_t v = 0; v < src->nv; v++) src->col[4 * v] = src->col[4 * v + 1] = src->col[4 * v + 2] = 0.5f;
    for (uint32_t f = 0; f < src->nf; f++)
        for (int k = 0; k < 3; k++) {
            float *cv = src->col + 4 * src->tri[3 * f + k];
            for (int d = 0; d < 3; d++) cv[d] = so->part_color ? so->part_color[3 * so->part_of_face[f] + d] : 0.5f;
            cv[3] = 1.0f;
        }
    return T2S_OK;
}

t2s_status stz_object_textured(stz_ctx *c, uint32_t oi, t2s_mesh *mesh, t2s_image *tex)
{
    stz_object *so = &c->objects[oi];
    const double t0 = t2s_now_ms();
    const uint32_t size = (uint32_t)c->S->texture_size;
    memset(mesh, 0, sizeof *mesh);
    memset(tex, 0, sizeof *tex);
    memset(&so->tex, 0, sizeof so->tex);
    /* a learned displacement lives only on the subdivided mesh: export that shape, textured */
    const int displaced = so->detail_done && c->S->displacement;
    /* laid out and baked where the object was loaded, placed afterwards (edits keep the bytes) */
    const int placed = !displaced && so->rest.nv;
    const t2s_mesh *base = displaced ? &so->detail : placed ? &so->rest : &c->scene.objects[oi].mesh;
    uint32_t *part = displaced ? so->detail.face_group : so->part_of_face;
    t2s_uv_atlas_opts ao = {.texture_size = size};
    t2s_uv_atlas at;
    T2S_TRY(t2s_uv_atlas_build(base, part, &ao, &at));
    t2s_mesh src;
    t2s_status s = displaced ? t2s_mesh_copy(&at.mesh, &src)
                   : so->detail_done ? detail_soup(c, oi, &at, &src)
                                     : parts_source(c, oi, &at, &src);
    if (!s && displaced) { /* the atlas copies positions only: carry the detail colours over */
        free(src.col);
        src.col = malloc(sizeof(float) * 4 * src.nv);
        if (!src.col) s = t2s_fail(T2S_E_RUNTIME, "texture export: out of memory");
        for (uint32_t v = 0; !s && v < src.nv; v++) memcpy(src.col + 4 * v, so->detail.col + 4 * at.vertex_of[v], 16);
    }
    float covered = 0;
    if (!s) s = t2s_uv_bake_colors(c->gpu, &src, size, size / 64 + 2, tex, &covered);
    t2s_mesh_free(&src);
    if (!s) {
        *mesh = at.mesh;
        at.mesh = (t2s_mesh){0};
        free(mesh->col), mesh->col = NULL;
        if (!mesh->nrm) { /* smooth across the uv seams: the welded mesh's normals, copied */
            float *bn = malloc(sizeof(float) * 3 * base->nv);
            mesh->nrm = malloc(sizeof(float) * 3 * mesh->nv);
            if (!bn || !mesh->nrm) s = t2s_fail(T2S_E_RUNTIME, "texture export: out of memory");
            else {
                t2s_mesh_vertex_normals(base, bn);
                for (uint32_t v = 0; v < mesh->nv; v++) memcpy(mesh->nrm + 3 * v, bn + 3 * at.vertex_of[v], 12);
            }
            free(bn);
        }
        for (uint32_t k = 0; !s && placed && k < so->n_placements; k++) t2s_mesh_place(mesh, &so->placements[k]);
        so->tex = (stz_texture_stats){.done = 1, .subdivided = displaced, .from_file = at.from_file,
                                      .charts = at.n_charts, .faces = mesh->nf, .density_spread = at.density_spread,
                                      .wasted_share = at.wasted_share, .seconds = (float)((t2s_now_ms() - t0) / 1e3)};
    }
    t2s_uv_atlas_free(&at);
    if (s) t2s_image_free(tex), t2s_mesh_free(mesh), memset(&so->tex, 0, sizeof so->tex);
    return s;
}

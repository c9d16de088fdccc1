#include "style/services/texture.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/clock.h"
#include "core/log.h"
#include "geom/subdivide.h"
#include "geom/uv_atlas.h"
#include "render/uv_bake.h"
#include "style/services/part_pbr.h"
#include "style/services/relief.h"
#include "style/services/util.h"

/* The soup's colours for the normal map (per corner, the soup's order): the learned offset of
 * every subdivided vertex is the distance of the detail mesh's vertex from the same vertex
 * undisplaced, placed as the object was (edits move the detail mesh with it). */
static t2s_status relief_colours(const stz_object *so, const t2s_subdiv *sd, const t2s_mesh *atlas, float **out)
{
    t2s_mesh placed;
    *out = NULL;
    T2S_TRY(t2s_mesh_copy(&sd->mesh, &placed));
    for (uint32_t k = 0; k < so->n_placements; k++) t2s_mesh_place(&placed, &so->placements[k]);
    float *n = malloc(sizeof(float) * 3 * (placed.nv ? placed.nv : 1)), *off = malloc(sizeof(float) * (placed.nv ? placed.nv : 1));
    float *rgba = malloc(sizeof(float) * 12 * (sd->mesh.nf ? sd->mesh.nf : 1));
    t2s_status s = n && off && rgba ? T2S_OK : t2s_fail(T2S_E_RUNTIME, "texture export: out of memory (%u faces)", sd->mesh.nf);
    if (!s) {
        t2s_mesh_vertex_normals(&placed, n);
        stz_relief_offsets(&placed, n, &so->detail, off);
        s = stz_relief_corner_normals(atlas, &sd->mesh, sd->face_map, off, rgba);
    }
    t2s_mesh_free(&placed);
    free(n), free(off);
    if (s) free(rgba);
    else *out = rgba;
    return s;
}

/* The bake source when the detail stage ran: every triangle of the subdivided mesh with its own
 * three corners, uv from the atlas face it lies in, colour from the trained detail mesh. The
 * subdivision is made again exactly as the detail stage made it (same input, deterministic),
 * undisplaced, to know which input face each small triangle came from. */
static t2s_status detail_soup(stz_ctx *c, uint32_t oi, const t2s_uv_atlas *at, t2s_mesh *soup, float **relief)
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
            stz_barycentric(P[0], P[1], P[2], sd.mesh.pos + 3 * v, l);
            for (int d = 0; d < 2; d++) soup->uv[2 * w + d] = (float)(l[0] * U[0][d] + l[1] * U[1][d] + l[2] * U[2][d]);
            memcpy(soup->pos + 3 * w, sd.mesh.pos + 3 * v, 12);
            memcpy(soup->col + 4 * w, so->detail.col + 4 * v, 16);
            soup->tri[w] = w;
        }
    }
    t2s_status s = relief ? relief_colours(so, &sd, &at->mesh, relief) : T2S_OK;
    t2s_subdiv_free(&sd);
    if (s) t2s_mesh_free(soup);
    return s;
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

void stz_object_pbr_free(stz_object_pbr *p)
{
    t2s_image_free(&p->normal);
    t2s_image_free(&p->mr);
}

/* Per-vertex data (not colour) of a mesh with uv baked like the base colour, written as it is. */
static t2s_status bake_data(stz_ctx *c, const t2s_mesh *like, float *col, uint32_t size, t2s_image *out)
{
    t2s_mesh m = {.nv = like->nv, .nf = like->nf, .pos = like->pos, .uv = like->uv, .tri = like->tri, .col = col};
    t2s_status s = t2s_uv_bake_colors(c->gpu, &m, size, size / 64 + 2, out, NULL);
    if (!s) out->srgb = 1;
    return s;
}

/* The parts' roughness and metallic: factors when they all agree, else a map over the atlas
 * (charts never cross parts, so each chart is one part's flat values). Fills the stats. */
static t2s_status part_maps(stz_ctx *c, uint32_t oi, const t2s_mesh *atlas, uint32_t size, stz_object_pbr *pbr)
{
    stz_object *so = &c->objects[oi];
    const uint32_t np = so->n_parts ? so->n_parts : 1;
    t2s_partmat_pick *pk = malloc(sizeof *pk * np);
    if (!pk) return T2S_NOMEM("part materials");
    t2s_status s = stz_part_pbr(c, oi, pk);
    int same = 1;
    for (uint32_t p = 1; !s && p < np; p++) same &= pk[p].roughness == pk[0].roughness && pk[p].metallic == pk[0].metallic;
    pbr->roughness = pk[0].roughness, pbr->metallic = pk[0].metallic;
    if (!s && !same) {
        float *col = malloc(sizeof(float) * 4 * (atlas->nv ? atlas->nv : 1));
        if (!col) s = T2S_NOMEM("metallic-roughness map");
        for (uint32_t f = 0; !s && f < atlas->nf; f++)
            for (int k = 0; k < 3; k++) {
                const t2s_partmat_pick *q = &pk[so->part_of_face[f] < np ? so->part_of_face[f] : 0];
                float *cv = col + 4 * atlas->tri[3 * f + k];
                cv[0] = 1.0f, cv[1] = q->roughness, cv[2] = q->metallic, cv[3] = 1.0f;
            }
        if (!s) s = bake_data(c, atlas, col, size, &pbr->mr);
        free(col);
        pbr->roughness = pbr->metallic = 1.0f; /* the factors multiply the map */
    }
    if (!s) { /* "wood (name) x2, fabric (class) x1": each distinct pick, in part order */
        stz_texture_stats *t = &so->tex;
        t->mr_map = !same, t->roughness = pbr->roughness, t->metallic = pbr->metallic;
        size_t w = 0;
        for (uint32_t p = 0; p < np; p++) {
            int seen = 0, count = 0;
            for (uint32_t q = 0; q < np; q++) {
                const int eq = pk[q].material == pk[p].material && pk[q].from == pk[p].from;
                seen |= eq && q < p, count += eq;
            }
            if (seen || w + 1 >= sizeof t->materials) continue;
            const t2s_partmat *r = t2s_partmat_row(pk[p].material);
            w += (size_t)snprintf(t->materials + w, sizeof t->materials - w, "%s%s (%s) x%d", w ? ", " : "",
                                  r ? r->name : "unknown", t2s_partmat_from_name(pk[p].from), count);
            if (w >= sizeof t->materials) w = sizeof t->materials - 1;
        }
    }
    free(pk);
    return s;
}

t2s_status stz_object_textured(stz_ctx *c, uint32_t oi, t2s_mesh *mesh, t2s_image *tex, stz_object_pbr *pbr)
{
    stz_object *so = &c->objects[oi];
    const double t0 = t2s_now_ms();
    const uint32_t size = (uint32_t)c->S->texture_size;
    memset(mesh, 0, sizeof *mesh);
    memset(tex, 0, sizeof *tex);
    if (pbr) memset(pbr, 0, sizeof *pbr);
    memset(&so->tex, 0, sizeof so->tex);
    /* laid out and baked where the object was loaded, placed afterwards (edits keep the bytes) */
    const int placed = so->rest.nv > 0;
    const t2s_mesh *base = placed ? &so->rest : &c->scene.objects[oi].mesh;
    /* a learned displacement stays off the shape: a normal map over the same atlas carries it */
    const int relief = pbr && so->detail_done && c->S->displacement;
    t2s_uv_atlas_opts ao = {.texture_size = size};
    t2s_uv_atlas at;
    T2S_TRY(t2s_uv_atlas_build(base, so->part_of_face, &ao, &at));
    t2s_status s = T2S_OK;
    if (!at.mesh.nrm) { /* smooth across the uv seams: the welded mesh's normals, copied */
        float *bn = malloc(sizeof(float) * 3 * base->nv);
        at.mesh.nrm = malloc(sizeof(float) * 3 * at.mesh.nv);
        if (!bn || !at.mesh.nrm) s = t2s_fail(T2S_E_RUNTIME, "texture export: out of memory");
        else {
            t2s_mesh_vertex_normals(base, bn);
            for (uint32_t v = 0; v < at.mesh.nv; v++) memcpy(at.mesh.nrm + 3 * v, bn + 3 * at.vertex_of[v], 12);
        }
        free(bn);
    }
    t2s_mesh src = {0};
    float *relief_col = NULL, covered = 0;
    if (!s) s = so->detail_done ? detail_soup(c, oi, &at, &src, relief ? &relief_col : NULL) : parts_source(c, oi, &at, &src);
    if (!s) s = t2s_uv_bake_colors(c->gpu, &src, size, size / 64 + 2, tex, &covered);
    if (!s && relief) s = bake_data(c, &src, relief_col, size, &pbr->normal);
    free(relief_col);
    t2s_mesh_free(&src);
    if (!s && pbr) s = part_maps(c, oi, &at.mesh, size, pbr);
    if (!s) {
        *mesh = at.mesh;
        at.mesh = (t2s_mesh){0};
        free(mesh->col), mesh->col = NULL;
        for (uint32_t k = 0; placed && k < so->n_placements; k++) t2s_mesh_place(mesh, &so->placements[k]);
        stz_texture_stats *t = &so->tex;
        t->done = 1, t->normal_map = relief, t->from_file = at.from_file, t->charts = at.n_charts, t->faces = mesh->nf;
        t->density_spread = at.density_spread, t->wasted_share = at.wasted_share;
        t->seconds = (float)((t2s_now_ms() - t0) / 1e3);
    }
    t2s_uv_atlas_free(&at);
    if (s) {
        t2s_image_free(tex), t2s_mesh_free(mesh), memset(&so->tex, 0, sizeof so->tex);
        if (pbr) stz_object_pbr_free(pbr);
    }
    return s;
}

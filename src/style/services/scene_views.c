/* The scene's views (services/views.h): poses inside the room, and the scene as one mesh to render
 * from them. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/camera.h"
#include "style/services/room.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stylize_internal.h"

/* Append b to a (positions, triangles; other attributes dropped). */
static t2s_status append_mesh(t2s_mesh *a, const t2s_mesh *b)
{
    float *pos = realloc(a->pos, sizeof(float) * 3 * (a->nv + b->nv));
    uint32_t *tri = realloc(a->tri, sizeof(uint32_t) * 3 * (a->nf + b->nf));
    if (!pos || !tri) { if (pos) a->pos = pos; if (tri) a->tri = tri; return T2S_NOMEM("allocation"); }
    memcpy(pos + 3 * a->nv, b->pos, sizeof(float) * 3 * b->nv);
    for (uint32_t i = 0; i < 3 * b->nf; i++) tri[3 * a->nf + i] = b->tri[i] + a->nv;
    a->pos = pos;
    a->tri = tri;
    a->nv += b->nv;
    a->nf += b->nf;
    return T2S_OK;
}

t2s_status stz_scene_views(stz_ctx *c, uint64_t key, uint32_t n, t2s_render_view *views)
{
    float lo[3], hi[3];
    if (c->scene.n_structure) {
        t2s_mesh_bounds(&c->scene.structure[0].mesh, lo, hi);
        for (uint32_t i = 1; i < c->scene.n_structure; i++) {
            float l[3], h[3];
            t2s_mesh_bounds(&c->scene.structure[i].mesh, l, h);
            for (int k = 0; k < 3; k++) lo[k] = l[k] < lo[k] ? l[k] : lo[k], hi[k] = h[k] > hi[k] ? h[k] : hi[k];
        }
    } else {
        t2s_scene_bounds(&c->scene, lo, hi);
    }
    t2s_camera *cams = malloc(n * sizeof *cams);
    if (!cams) return T2S_NOMEM("allocation");
    t2s_status s = t2s_cameras_scene(key, lo, hi, n, 1.0471976f, cams);
    float diag = 0;
    for (int k = 0; k < 3; k++) diag += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    for (uint32_t i = 0; s == T2S_OK && i < n; i++) {
        t2s_render_view_from_camera(&cams[i], 1.0f, 0.02f, 4.0f * sqrtf(diag) + 1.0f, &views[i]);
        t2s_render_view_bg_solid(&views[i], 1, 1, 1);
    }
    free(cams);
    return s;
}

t2s_status stz_build_scene_mesh(stz_ctx *c, int with_structure, t2s_mesh *scene, uint32_t **idx_out,
                                uint32_t *n_parts_out, float **fixed_out, uint32_t *n_fixed_out)
{
    memset(scene, 0, sizeof *scene);
    uint32_t *idx = NULL, n_idx = 0, part_base = 0;
    float *fixed = NULL;
    uint32_t n_fixed = 0;
    t2s_status s = T2S_OK;
    for (uint32_t oi = 0; s == T2S_OK && oi < c->scene.n_objects; oi++) {
        t2s_mesh sm;
        uint32_t *gov;
        if ((s = stz_split_by_group(&c->scene.objects[oi].mesh, c->objects[oi].part_of_face, &sm, &gov)) != T2S_OK) break;
        uint32_t *grown = realloc(idx, sizeof(uint32_t) * (n_idx + sm.nv ? n_idx + sm.nv : 1));
        if (!grown) { free(gov), t2s_mesh_free(&sm); s = T2S_NOMEM("realloc(idx)"); break; }
        idx = grown;
        for (uint32_t v = 0; v < sm.nv; v++) idx[n_idx + v] = part_base + gov[v];
        n_idx += sm.nv;
        part_base += c->objects[oi].n_parts;
        s = append_mesh(scene, &sm);
        free(gov);
        t2s_mesh_free(&sm);
    }
    for (uint32_t j = 0; with_structure && s == T2S_OK && j < c->scene.n_structure; j++) {
        t2s_mesh bm;
        float *col;
        if ((s = stz_structure_baked(c, j, &bm, &col)) != T2S_OK) break;
        uint32_t *grown = realloc(idx, sizeof(uint32_t) * (n_idx + bm.nv ? n_idx + bm.nv : 1));
        if (grown) idx = grown;
        float *more = grown ? realloc(fixed, sizeof(float) * 3 * (n_fixed + bm.nv ? n_fixed + bm.nv : 1)) : NULL;
        if (more) fixed = more;
        if (!grown || !more) { free(col), t2s_mesh_free(&bm); s = T2S_NOMEM("realloc(structure rows)"); break; }
        memcpy(fixed + 3 * n_fixed, col, sizeof(float) * 3 * bm.nv);
        for (uint32_t v = 0; v < bm.nv; v++) idx[n_idx + v] = part_base + n_fixed + v;
        n_idx += bm.nv;
        n_fixed += bm.nv;
        s = append_mesh(scene, &bm);
        free(col);
        t2s_mesh_free(&bm);
    }
    if (s != T2S_OK) { free(idx); free(fixed); t2s_mesh_free(scene); return s; }
    *idx_out = idx;
    *n_parts_out = part_base;
    *fixed_out = fixed;
    *n_fixed_out = n_fixed;
    return T2S_OK;
}

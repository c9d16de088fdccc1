/* Renderer timings: a 120k-triangle object at 224^2 (8 views, 2x2 supersampling) and a
 * 20-object room at 512^2 (4 views, 2x2), visibility vs shading vs backward separately, and the
 * plain C reference rasterizer + shading (render/render_ref.c) on the same input. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/bench.h"
#include "core/clock.h"
#include "core/rng.h"
#include "io/mesh.h"
#include "render/camera.h"
#include "render/render.h"
#include "render/render_ref.h"

/* wavy UV sphere: rings x segs quads -> about 2*rings*segs triangles of similar size */
static int sphere(t2s_mesh *m, float r, float cx, float cy, float cz, uint32_t rings, uint32_t segs)
{
    uint32_t nv = (rings + 1) * segs, nf = 2 * rings * (segs);
    memset(m, 0, sizeof *m);
    m->nv = nv; m->nf = nf;
    m->pos = malloc((size_t)nv * 12);
    m->tri = malloc((size_t)nf * 12);
    if (!m->pos || !m->tri) return 1;
    for (uint32_t i = 0; i <= rings; i++)
        for (uint32_t j = 0; j < segs; j++) {
            float th = 3.14159265f * (0.001f + 0.998f * i / rings), ph = 6.2831853f * j / segs;
            float rr = r * (1.0f + 0.05f * sinf(7 * th) * cosf(5 * ph));
            float *p = m->pos + 3 * ((size_t)i * segs + j);
            p[0] = cx + rr * sinf(th) * sinf(ph); p[1] = cy + rr * cosf(th); p[2] = cz + rr * sinf(th) * cosf(ph);
        }
    uint32_t f = 0;
    for (uint32_t i = 0; i < rings; i++)
        for (uint32_t j = 0; j < segs; j++) {
            uint32_t a = i * segs + j, b = i * segs + (j + 1) % segs, c = a + segs, d = b + segs;
            uint32_t t[6] = {a, c, b, b, c, d};
            memcpy(m->tri + 3 * (size_t)f, t, 24);
            f += 2;
        }
    return 0;
}

static int append(t2s_mesh *dst, const t2s_mesh *src)
{
    float *p = realloc(dst->pos, ((size_t)dst->nv + src->nv) * 12);
    uint32_t *t = realloc(dst->tri, ((size_t)dst->nf + src->nf) * 12);
    if (p) dst->pos = p;
    if (t) dst->tri = t;
    if (!p || !t) return 1;
    memcpy(dst->pos + 3 * (size_t)dst->nv, src->pos, (size_t)src->nv * 12);
    for (size_t i = 0; i < (size_t)src->nf * 3; i++) dst->tri[3 * (size_t)dst->nf + i] = src->tri[i] + dst->nv;
    dst->nv += src->nv;
    dst->nf += src->nf;
    return 0;
}

/* a 5 x 2.7 x 6 m room (6 big quads) with 20 objects (spheres of 1-3k triangles) */
static int scene(t2s_mesh *m)
{
    memset(m, 0, sizeof *m);
    const float X = 2.5f, Y = 2.7f, Z = 3.0f;
    float box[8][3];
    for (int i = 0; i < 8; i++) { box[i][0] = i & 1 ? X : -X; box[i][1] = i & 2 ? Y : 0; box[i][2] = i & 4 ? Z : -Z; }
    static const uint32_t q[36] = {0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1,
                                   2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3};
    t2s_mesh room = {8, 12, (float *)box, NULL, NULL, NULL, (uint32_t *)q, NULL};
    if (append(m, &room)) return 1;
    t2s_rng r;
    t2s_rng_init(&r, 77);
    for (int i = 0; i < 20; i++) {
        t2s_mesh s;
        float rad = 0.2f + 0.3f * t2s_rng_uniform(&r);
        if (sphere(&s, rad, -2 + 4 * t2s_rng_uniform(&r), rad, -2.5f + 5 * t2s_rng_uniform(&r), 20 + i, 40)) return 1;
        int e = append(m, &s);
        t2s_mesh_free(&s);
        if (e) return 1;
    }
    return 0;
}

static int bench_case(bench_ctx *b, const char *what, const t2s_mesh *m, const t2s_render_view *views, uint32_t nview,
                      uint32_t W, uint32_t ss, float near)
{
    gpu_ctx *g = b->gpu;
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.near = near;
    t2s_render_geom geom;
    t2s_viewset vs;
    float *col = malloc((size_t)m->nv * 12), *nrm = malloc((size_t)m->nv * 12);
    if (!col || !nrm) return 1;
    for (size_t i = 0; i < (size_t)m->nv * 3; i++) col[i] = 0.2f + 0.6f * (float)((i * 2654435761u) % 1000) / 1000;
    t2s_mesh_vertex_normals(m, nrm);
    t2s_mesh mm = *m;
    mm.nrm = nrm;
    if (t2s_render_geom_upload(g, &mm, &geom) || t2s_viewset_create(g, nview, W, W, ss, &vs) ||
        t2s_viewset_set_views(&vs, views) || t2s_render_visibility(&vs, &geom, &o))
        return 1;
    size_t npx = (size_t)nview * 3 * W * W;
    gpu_buf colb, img, mask, gimg, gcol;
    t2s_render_grad gr;
    if (gpu_alloc(g, (uint64_t)m->nv * 12, &colb) || gpu_upload(g, colb, 0, col, (uint64_t)m->nv * 12) ||
        gpu_alloc(g, npx * 4, &img) || gpu_alloc(g, npx / 3 * 4, &mask) || gpu_alloc(g, npx * 4, &gimg) ||
        gpu_fill(g, gimg, 0x3c23d70a /* 0.01f */) || gpu_alloc(g, (uint64_t)m->nv * 12, &gcol) ||
        t2s_render_grad_alloc(g, m->nv, 0, &gr))
        return 1;
    gpu_seq *sv, *ssh, *sb;
    if (gpu_seq_create(g, &sv) || gpu_seq_create(g, &ssh) || gpu_seq_create(g, &sb)) return 1;
    t2s_render_record_visibility(sv, &vs, &geom, &o);
    t2s_render_record_shade(ssh, &vs, &geom, colb, (gpu_buf){0}, img, mask, &o);
    t2s_render_record_backward(sb, &vs, &geom, colb, (gpu_buf){0}, gimg, &gr, gcol, (gpu_buf){0}, &o);
    gpu_seq *seqs[3] = {sv, ssh, sb};
    const char *names[3] = {"visibility", "shade", "backward (colour)"};
    char shape[96];
    snprintf(shape, sizeof shape, "%u tris, %u x %u^2, ss %u", m->nf, nview, W, ss);
    double vis_shade = 0;
    for (int k = 0; k < 3; k++) {
        if (gpu_seq_run(seqs[k])) return 1; /* warm-up: pipelines */
        double t0 = t2s_now_ms();
        if (gpu_seq_run(seqs[k])) return 1;
        double est = t2s_now_ms() - t0;
        int reps = bench_reps(b, est);
        t0 = t2s_now_ms();
        for (int r = 0; r < reps; r++)
            if (gpu_seq_run(seqs[k])) return 1;
        double ms = (t2s_now_ms() - t0) / reps;
        if (k < 2) vis_shade += ms;
        char name[64];
        snprintf(name, sizeof name, "%s %s", what, names[k]);
        bench_add(b, name, shape, ms, 0, "", -1, -1);
    }
    /* the C reference does visibility + shading in one go: compare with their GPU sum */
    double ref_ms = -1;
    float *ref = malloc(npx * 4);
    t2s_ref_geom rg = {m->nv, m->nf, m->pos, nrm, col, m->tri};
    if (ref) {
        double t0 = t2s_now_ms();
        if (t2s_render_ref(&rg, views, nview, W, W, ss, &o, NULL, ref, NULL)) return 1;
        ref_ms = t2s_now_ms() - t0;
    }
    char name[64];
    snprintf(name, sizeof name, "%s render (vis + shade)", what);
    bench_add(b, name, shape, vis_shade, 0, "", ref_ms, -1);
    free(ref);
    gpu_seq_destroy(sv); gpu_seq_destroy(ssh); gpu_seq_destroy(sb);
    gpu_free(g, &colb); gpu_free(g, &img); gpu_free(g, &mask); gpu_free(g, &gimg); gpu_free(g, &gcol);
    t2s_render_grad_free(g, &gr);
    t2s_viewset_destroy(&vs);
    t2s_render_geom_free(g, &geom);
    free(col);
    free(nrm);
    return 0;
}

int bench_render(bench_ctx *b)
{
    /* object: ~120k triangles in the unit box, 8 views on the hemisphere */
    t2s_mesh obj;
    if (sphere(&obj, 0.5f, 0, 0, 0, 200, 300)) return 1;
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    t2s_camera cams[20];
    t2s_cameras_object(t2s_rng_key(1, 2, 3), 8, &vo, cams);
    t2s_render_view views[20];
    for (int i = 0; i < 8; i++) t2s_render_view_from_camera(&cams[i], 1, 0.01f, 100, &views[i]);
    int e = bench_case(b, "object", &obj, views, 8, 224, 2, 0.01f);
    t2s_mesh_free(&obj);
    if (e) return 1;
    /* scene: 20 objects in a room, 4 views from inside at 512^2 */
    t2s_mesh sc;
    if (scene(&sc)) return 1;
    float lo[3] = {-2.5f, 0, -3}, hi[3] = {2.5f, 2.7f, 3};
    if (t2s_cameras_scene(5, lo, hi, 4, 1.0472f, cams)) return 1;
    for (int i = 0; i < 4; i++) t2s_render_view_from_camera(&cams[i], 1, 0.05f, 100, &views[i]);
    e = bench_case(b, "scene", &sc, views, 4, 512, 2, 0.05f);
    t2s_mesh_free(&sc);
    return e;
}

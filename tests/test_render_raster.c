/* Rasterizer: coverage and depth of a quad, a cube and a floor crossing the eye plane against
 * analytic ray casts; perspective-correct interpolation; GPU shading vs the C reference;
 * the PBR pass against the same; large-triangle chunk overflow recovery; planar texture sampling; views
 * split into groups. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "render_testmesh.h"

typedef struct gpu_render {
    t2s_render_geom geom;
    t2s_viewset vs;
    gpu_buf col, img, mask;
} gpu_render;

static void gr_setup(gpu_render *r, const t2s_mesh *m, const float *col3, const t2s_render_view *views, uint32_t nview,
                     uint32_t w, uint32_t h, uint32_t ss, const t2s_render_opts *o)
{
    assert_int_equal(t2s_render_geom_upload(tu_gpu, m, &r->geom), T2S_OK);
    assert_int_equal(t2s_viewset_create(tu_gpu, nview, w, h, ss, &r->vs), T2S_OK);
    assert_int_equal(t2s_viewset_set_views(&r->vs, views), T2S_OK);
    assert_int_equal(t2s_render_visibility(&r->vs, &r->geom, o), T2S_OK);
    r->col = tu_upload(col3, (size_t)m->nv * 3);
    r->img = tu_alloc((size_t)nview * 3 * w * h);
    r->mask = tu_alloc((size_t)nview * w * h);
}

static void gr_shade(gpu_render *r, const t2s_render_opts *o, float *img, float *mask)
{
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_render_record_shade(s, &r->vs, &r->geom, r->col, (gpu_buf){0}, r->img, r->mask, o);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    size_t plane = (size_t)r->vs.w * r->vs.h;
    if (img) assert_int_equal(gpu_download(tu_gpu, r->img, 0, img, r->vs.n_view * plane * 12), T2S_OK);
    if (mask) assert_int_equal(gpu_download(tu_gpu, r->mask, 0, mask, r->vs.n_view * plane * 4), T2S_OK);
}

static void gr_free(gpu_render *r)
{
    t2s_render_geom_free(tu_gpu, &r->geom);
    t2s_viewset_destroy(&r->vs);
    gpu_free(tu_gpu, &r->col);
    gpu_free(tu_gpu, &r->img);
    gpu_free(tu_gpu, &r->mask);
}

/* depth (float) and triangle of every sample of group 0 */
static void gr_keys(gpu_render *r, float *depth, uint32_t *tri)
{
    size_t n = (size_t)r->vs.group_views * r->vs.w * r->vs.h * r->vs.ss * r->vs.ss;
    uint64_t *k = malloc(n * 8);
    assert_int_equal(gpu_download(tu_gpu, r->vs.vis[0], 0, k, n * 8), T2S_OK);
    for (size_t i = 0; i < n; i++) {
        uint32_t hi = (uint32_t)(k[i] >> 32);
        memcpy(&depth[i], &hi, 4);
        tri[i] = k[i] == UINT64_MAX ? UINT32_MAX : (uint32_t)k[i];
    }
    free(k);
}

static float *const_colours(uint32_t nv, float v)
{
    float *c = malloc((size_t)nv * 12);
    for (size_t i = 0; i < (size_t)nv * 3; i++) c[i] = v;
    return c;
}

/* ray / AABB: entry distance or -1 */
static float ray_box(const float o[3], const float d[3], float s)
{
    float t0 = -INFINITY, t1 = INFINITY;
    for (int a = 0; a < 3; a++) {
        float ta = (-s - o[a]) / d[a], tb = (s - o[a]) / d[a];
        if (ta > tb) { float t = ta; ta = tb; tb = t; }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
    }
    return (t0 <= t1 && t0 > 0) ? t0 : -1.0f;
}

static void test_quad_coverage_depth(void **state)
{
    enum { W = 64 };
    t2s_mesh m;
    tm_quad(&m, 0.5f, 0.0f);
    t2s_render_view v;
    tm_view(&v, 0, 0, 2, 60, 0.01f);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    float *col = const_colours(m.nv, 0.5f);
    gpu_render r;
    gr_setup(&r, &m, col, &v, 1, W, W, 1, &o);
    float depth[W * W], mask[W * W];
    uint32_t tri[W * W];
    gr_keys(&r, depth, tri);
    gr_shade(&r, &o, NULL, mask);
    float eye[3] = {0, 0, 2}, tgt[3] = {0, 0, 0};
    int checked = 0;
    for (uint32_t y = 0; y < W; y++)
        for (uint32_t x = 0; x < W; x++) {
            float d[3], f[3];
            tm_ray(eye, 60, tgt, x, y, W, W, d, f);
            float t = 2.0f / -d[2], hx = t * d[0], hy = t * d[1];
            float edge = fminf(fabsf(fabsf(hx) - 0.5f), fabsf(fabsf(hy) - 0.5f));
            if (edge < 0.01f) continue; /* pixel centre within 1% of the quad edge: either is right */
            int inside = fabsf(hx) < 0.5f && fabsf(hy) < 0.5f;
            size_t i = (size_t)y * W + x;
            assert_int_equal(tri[i] != UINT32_MAX, inside);
            assert_true(mask[i] == (inside ? 1.0f : 0.0f));
            if (inside) assert_float_equal(depth[i], 2.0f, 1e-5f); /* view depth of the plane */
            checked++;
        }
    assert_true(checked > W * W * 9 / 10);
    gr_free(&r);
    free(col);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

static void test_cube_coverage_depth_interpolation(void **state)
{
    enum { W = 96, SS = 1 };
    t2s_mesh m;
    tm_cube(&m, 0.5f);
    t2s_render_view v;
    float eye[3] = {1.6f, 1.2f, 2.0f}, tgt[3] = {0, 0, 0};
    tm_view(&v, eye[0], eye[1], eye[2], 50, 0.01f);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.ambient = 1.0f; /* no lighting: the image is the interpolated colour */
    o.diffuse = 0.0f;
    float col[24];
    for (int i = 0; i < 24; i++) col[i] = m.pos[i] + 0.5f; /* colour = position: a linear attribute */
    gpu_render r;
    gr_setup(&r, &m, col, &v, 1, W, W, SS, &o);
    float depth[W * W], *img = malloc(3 * W * W * 4);
    uint32_t tri[W * W];
    gr_keys(&r, depth, tri);
    gr_shade(&r, &o, img, NULL);
    int checked = 0;
    double max_derr = 0, max_cerr = 0;
    for (uint32_t y = 0; y < W; y++)
        for (uint32_t x = 0; x < W; x++) {
            float d[3], f[3];
            tm_ray(eye, 50, tgt, x, y, W, W, d, f);
            float t = ray_box(eye, d, 0.5f), tin = ray_box(eye, d, 0.49f), tout = ray_box(eye, d, 0.51f);
            if ((tin > 0) != (tout > 0)) continue; /* near the silhouette */
            size_t i = (size_t)y * W + x;
            assert_int_equal(tri[i] != UINT32_MAX, t > 0);
            checked++;
            if (t <= 0) {
                for (int c = 0; c < 3; c++) assert_true(fabsf(img[c * W * W + i] - 1.0f) < 1e-6f); /* white background */
                continue;
            }
            /* dir has unit forward component, so the view depth is t */
            max_derr = fmax(max_derr, fabs(depth[i] - t) / t);
            for (int c = 0; c < 3; c++) {
                float expect = eye[c] + t * d[c] + 0.5f;
                float got = t2s_srgb_to_linear(img[c * W * W + i]);
                max_cerr = fmax(max_cerr, fabs(got - expect));
            }
        }
    assert_true(checked > W * W * 8 / 10);
    printf("cube: max relative depth error %.3g, max interpolation error %.3g\n", max_derr, max_cerr);
    assert_true(max_derr < 1e-4);
    assert_true(max_cerr < 1e-3); /* perspective-correct: affine interpolation would be off by ~1e-2 */
    gr_free(&r);
    free(img);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

static void test_floor_crossing_eye_plane(void **state)
{
    enum { W = 64 };
    t2s_mesh m;
    tm_alloc(&m, 4, 2);
    float p[12] = {-20, -0.5f, -20, 20, -0.5f, -20, 20, -0.5f, 20, -20, -0.5f, 20};
    uint32_t t[6] = {0, 2, 1, 0, 3, 2};
    memcpy(m.pos, p, sizeof p);
    memcpy(m.tri, t, sizeof t);
    float eye[3] = {0, 0, 0}, tgt[3] = {0, -0.6f, -1};
    t2s_camera c;
    memset(&c, 0, sizeof c);
    memcpy(c.target, tgt, sizeof tgt);
    c.up[1] = 1;
    c.fov_y = 90 * (float)M_PI / 180;
    t2s_render_view v;
    t2s_render_view_from_camera(&c, 1, 0.05f, 100, &v);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.near = 0.05f;
    float *col = const_colours(4, 0.3f);
    gpu_render r;
    gr_setup(&r, &m, col, &v, 1, W, W, 1, &o);
    float depth[W * W];
    uint32_t tri[W * W];
    gr_keys(&r, depth, tri);
    int hits = 0;
    for (uint32_t y = 0; y < W; y++)
        for (uint32_t x = 0; x < W; x++) {
            float d[3], f[3];
            tm_ray(eye, 90, tgt, x, y, W, W, d, f);
            size_t i = (size_t)y * W + x;
            float fl = sqrtf(tgt[0] * tgt[0] + tgt[1] * tgt[1] + tgt[2] * tgt[2]);
            (void)fl;
            if (fabsf(d[1]) < 1e-3f) continue;
            float tt = -0.5f / d[1];
            float hx = tt * d[0], hz = tt * d[2];
            int hit = tt > 0 && fabsf(hx) < 20 && fabsf(hz) < 20;
            if (hit && (fabsf(fabsf(hx) - 20) < 0.5f || fabsf(fabsf(hz) - 20) < 0.5f)) continue;
            assert_int_equal(tri[i] != UINT32_MAX, hit);
            if (hit) { assert_true(fabsf(depth[i] - tt) / tt < 1e-4f); hits++; }
        }
    assert_true(hits > W * W / 4);
    gr_free(&r);
    free(col);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

static void test_shading_matches_reference(void **state)
{
    enum { W = 48, SS = 2, NV = 3 };
    t2s_mesh m;
    tm_sphere(&m, 0.5f, 12, 24);
    float *col = malloc((size_t)m.nv * 12), *nrm = malloc((size_t)m.nv * 12);
    tu_fill_uniform(col, (size_t)m.nv * 3, 0.05f, 0.95f, 11);
    t2s_mesh_vertex_normals(&m, nrm);
    t2s_render_view v[NV];
    tm_view(&v[0], 0, 0.3f, 1.8f, 60, 0.01f);
    tm_view(&v[1], 1.2f, 1.0f, -1.0f, 60, 0.01f);
    tm_view(&v[2], -0.4f, -1.5f, 0.6f, 60, 0.01f);
    float ca[3] = {0.9f, 0.2f, 0.1f}, cb[3] = {0.1f, 0.3f, 0.8f};
    t2s_render_view_bg_checker(&v[1], ca, cb, 5);
    t2s_render_view_bg_noise(&v[2], 0.5f, 0.25f, 1234);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    gpu_render r;
    gr_setup(&r, &m, col, v, NV, W, W, SS, &o);
    size_t n = (size_t)NV * 3 * W * W;
    float *img = malloc(n * 4), *ref = malloc(n * 4), *mask = malloc(NV * W * W * 4), *rmask = malloc(NV * W * W * 4);
    gr_shade(&r, &o, img, mask);
    t2s_ref_geom g = tm_ref_geom(&m, nrm, col);
    assert_int_equal(t2s_render_ref(&g, v, NV, W, W, SS, &o, NULL, ref, rmask), T2S_OK);
    tu_assert_nmse("shade vs C reference", img, ref, n, TU_NMSE_TOL);
    tu_assert_nmse("coverage vs C reference", mask, rmask, NV * W * W, TU_NMSE_TOL);
    gr_free(&r);
    free(img); free(ref); free(mask); free(rmask); free(col); free(nrm);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

/* The PBR pass (normal and roughness maps, highlight) against the C reference; the highlight
 * must show (the image differs from the plain shading). */
static void test_pbr_shading_matches_reference(void **state)
{
    enum { W = 48, SS = 2, NV = 2 };
    t2s_mesh m;
    tm_sphere(&m, 0.5f, 12, 24);
    float *col = malloc((size_t)m.nv * 12), *nrm = malloc((size_t)m.nv * 12);
    tu_fill_uniform(col, (size_t)m.nv * 3, 0.05f, 0.7f, 12);
    t2s_mesh_vertex_normals(&m, nrm);
    t2s_render_view v[NV];
    tm_view(&v[0], 0, 0.3f, 1.8f, 60, 0.01f);
    tm_view(&v[1], 1.2f, 1.0f, -1.0f, 60, 0.01f);
    t2s_render_view_bg_noise(&v[1], 0.5f, 0.25f, 77);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    tm_pbr pb;
    tm_pbr_make(&pb, m.nf, 0.0f, 0.8f, 3); /* below rough_min too: the floor is part of the op */
    gpu_render r;
    gr_setup(&r, &m, col, v, NV, W, W, SS, &o);
    size_t n = (size_t)NV * 3 * W * W;
    float *plain = malloc(n * 4), *img = malloc(n * 4), *ref = malloc(n * 4);
    gr_shade(&r, &o, plain, NULL);
    gpu_buf tb = tu_upload((const float *)pb.tri_pbr, m.nf), mb = tu_upload((const float *)pb.mats, 24),
            xb = tu_upload(pb.texels, 2 * 4 * TM_PBR_W * TM_PBR_H);
    assert_int_equal(t2s_viewset_enable_pbr(&r.vs), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_render_record_pbr(s, &r.vs, &r.geom, tb, mb, xb, &o);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    gr_shade(&r, &o, img, NULL);
    t2s_ref_geom g = tm_ref_geom(&m, nrm, col);
    g.tri_pbr = pb.tri_pbr, g.pbr_mats = pb.mats, g.pbr_texels = pb.texels;
    assert_int_equal(t2s_render_ref(&g, v, NV, W, W, SS, &o, NULL, ref, NULL), T2S_OK);
    tu_assert_nmse("pbr shade vs C reference", img, ref, n, TU_NMSE_TOL);
    double moved = 0;
    for (size_t i = 0; i < n; i++) moved = fmax(moved, fabs(img[i] - plain[i]));
    printf("pbr shading: largest change from the plain shading %.3f\n", moved);
    assert_true(moved > 0.1);
    gpu_free(tu_gpu, &tb); gpu_free(tu_gpu, &mb); gpu_free(tu_gpu, &xb);
    gr_free(&r);
    free(plain); free(img); free(ref); free(col); free(nrm); free(pb.tri_pbr);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

static void test_chunk_overflow_regrows(void **state)
{
    enum { W = 80 };
    t2s_mesh m;
    tm_quad(&m, 0.9f, 0.0f);
    t2s_render_view v[2];
    tm_view(&v[0], 0, 0, 1.5f, 60, 0.01f);
    tm_view(&v[1], 0.3f, 0.2f, 1.4f, 60, 0.01f);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    t2s_render_geom geom;
    t2s_viewset vs;
    assert_int_equal(t2s_render_geom_upload(tu_gpu, &m, &geom), T2S_OK);
    assert_int_equal(t2s_viewset_create(tu_gpu, 2, W, W, 2, &vs), T2S_OK);
    assert_int_equal(t2s_viewset_set_views(&vs, v), T2S_OK);
    uint32_t cap0 = vs.chunk_cap;
    vs.chunk_cap = 3; /* far too few for two near-fullscreen triangles per view */
    assert_int_equal(t2s_render_visibility(&vs, &geom, &o), T2S_OK);
    assert_true(vs.chunk_cap > 3);
    uint32_t needed;
    assert_int_equal(t2s_render_chunk_overflow(&vs, &needed), T2S_OK);
    assert_int_equal(needed, 0);
    (void)cap0;
    size_t ns = (size_t)2 * (2 * W) * (2 * W);
    uint32_t *gt = malloc(ns * 4), *rt = malloc(ns * 4), (*bary)[4] = malloc(ns * 16);
    assert_int_equal(gpu_download(tu_gpu, vs.bary[0], 0, bary, ns * 16), T2S_OK);
    for (size_t i = 0; i < ns; i++) gt[i] = bary[i][0];
    float *nrm = malloc(48), *col = const_colours(4, 0.5f);
    t2s_mesh_vertex_normals(&m, nrm);
    t2s_ref_geom g = tm_ref_geom(&m, nrm, col);
    assert_int_equal(t2s_render_ref_visibility(&g, v, 2, W, W, 2, &o, rt, NULL), T2S_OK);
    size_t diff = 0, covered = 0;
    for (size_t i = 0; i < ns; i++) { diff += (gt[i] != UINT32_MAX) != (rt[i] != UINT32_MAX); covered += rt[i] != UINT32_MAX; }
    assert_true(covered > ns / 2);
    assert_int_equal(diff, 0);
    free(gt); free(rt); free(bary); free(nrm); free(col);
    t2s_render_geom_free(tu_gpu, &geom);
    t2s_viewset_destroy(&vs);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

static float tex_ref(const float *tx, int w, int h, float u, float v, int c)
{
    float x = (u - floorf(u)) * w - 0.5f, y = (v - floorf(v)) * h - 0.5f;
    float fx = floorf(x), fy = floorf(y), ax = x - fx, ay = y - fy;
    int x0 = (((int)fx % w) + w) % w, y0 = (((int)fy % h) + h) % h, x1 = (x0 + 1) % w, y1 = (y0 + 1) % h;
#define T(xx, yy) tx[3 * ((yy) * w + (xx)) + c]
    return (1 - ay) * ((1 - ax) * T(x0, y0) + ax * T(x1, y0)) + ay * ((1 - ax) * T(x0, y1) + ax * T(x1, y1));
#undef T
}

static void test_planar_texture(void **state)
{
    enum { W = 48, TW = 3, TH = 2 };
    t2s_mesh m;
    tm_quad(&m, 0.5f, 0.0f);
    t2s_render_view v;
    tm_view(&v, 0, 0, 2, 60, 0.01f);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.ambient = 1.0f;
    o.diffuse = 0.0f;
    float *col = const_colours(m.nv, 0.5f);
    gpu_render r;
    gr_setup(&r, &m, col, &v, 1, W, W, 1, &o);
    float texels[TW * TH * 3];
    tu_fill_uniform(texels, TW * TH * 3, 0.05f, 0.95f, 21);
    /* u = 2x + 0.25, v = -1.5y + 0.5: the texture repeats twice across the quad */
    t2s_render_material mat = {0, TW, TH, 0, {2, 0, 0, 0.25f}, {0, -1.5f, 0, 0.5f}};
    uint32_t tri_mat[2] = {0, 0};
    gpu_buf tm = tu_upload((const float *)tri_mat, 2), mb = tu_upload((const float *)&mat, 12),
            tb = tu_upload(texels, TW * TH * 3);
    assert_int_equal(t2s_viewset_enable_textures(&r.vs), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_render_record_textures(s, &r.vs, &r.geom, tm, mb, tb);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    float *img = malloc(3 * W * W * 4);
    gr_shade(&r, &o, img, NULL);
    float eye[3] = {0, 0, 2}, tgt[3] = {0, 0, 0};
    double worst = 0;
    int checked = 0;
    for (uint32_t y = 0; y < W; y++)
        for (uint32_t x = 0; x < W; x++) {
            float d[3], f[3];
            tm_ray(eye, 60, tgt, x, y, W, W, d, f);
            float t = 2.0f / -d[2], hx = t * d[0], hy = t * d[1];
            if (fabsf(hx) > 0.48f || fabsf(hy) > 0.48f) continue;
            for (int c = 0; c < 3; c++) {
                float e = tex_ref(texels, TW, TH, 2 * hx + 0.25f, -1.5f * hy + 0.5f, c);
                worst = fmax(worst, fabs(t2s_srgb_to_linear(img[c * W * W + y * W + x]) - e));
            }
            checked++;
        }
    printf("planar texture: %d pixels, worst error %.3g\n", checked, worst);
    assert_true(checked > 300);
    assert_true(worst < 1e-4);
    /* textured triangles have no colour gradient */
    t2s_render_grad gr;
    assert_int_equal(t2s_render_grad_alloc(tu_gpu, m.nv, 0, &gr), T2S_OK);
    gpu_buf gimg = tu_alloc(3 * W * W), gcol = tu_alloc(m.nv * 3);
    assert_int_equal(gpu_fill(tu_gpu, gimg, 0x3f800000u), T2S_OK);
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_render_record_backward(s, &r.vs, &r.geom, r.col, (gpu_buf){0}, gimg, &gr, gcol, (gpu_buf){0}, &o);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    float g[12];
    assert_int_equal(gpu_download(tu_gpu, gcol, 0, g, sizeof g), T2S_OK);
    for (int i = 0; i < 12; i++) assert_true(g[i] == 0.0f);
    t2s_render_grad_free(tu_gpu, &gr);
    gpu_free(tu_gpu, &gimg); gpu_free(tu_gpu, &gcol); gpu_free(tu_gpu, &tm); gpu_free(tu_gpu, &mb); gpu_free(tu_gpu, &tb);
    gr_free(&r);
    free(img);
    free(col);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

/* Views split into groups (bound at unaligned offsets) give bit-identical images and gradients. */
static void test_view_groups(void **state)
{
    enum { W = 21, SS = 2, NV = 5 };
    t2s_mesh m;
    tm_sphere(&m, 0.5f, 9, 16);
    float *col = malloc((size_t)m.nv * 12);
    tu_fill_uniform(col, (size_t)m.nv * 3, 0.1f, 0.9f, 31);
    t2s_render_view v[NV];
    for (int i = 0; i < NV; i++) tm_view(&v[i], 1.8f * sinf(1.3f * i), 0.4f * i - 0.8f, 1.8f * cosf(1.3f * i), 60, 0.01f);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    t2s_render_geom geom;
    assert_int_equal(t2s_render_geom_upload(tu_gpu, &m, &geom), T2S_OK);
    gpu_buf cb = tu_upload(col, (size_t)m.nv * 3);
    size_t npx = (size_t)NV * 3 * W * W;
    float *gw = malloc(npx * 4);
    tu_fill_uniform(gw, npx, -1, 1, 32);
    gpu_buf gimg = tu_upload(gw, npx);
    float *img[2], *gc[2];
    for (int k = 0; k < 2; k++) {
        t2s_viewset vs;
        assert_int_equal(t2s_viewset_create_grouped(tu_gpu, NV, W, W, SS, k ? 2 : 0, &vs), T2S_OK);
        assert_int_equal(vs.n_groups, k ? 3u : 1u);
        assert_int_equal(t2s_viewset_set_views(&vs, v), T2S_OK);
        assert_int_equal(t2s_render_visibility(&vs, &geom, &o), T2S_OK);
        gpu_buf ib = tu_alloc(npx), mk = tu_alloc(npx / 3), gcb = tu_alloc((size_t)m.nv * 3);
        t2s_render_grad gr;
        assert_int_equal(t2s_render_grad_alloc(tu_gpu, m.nv, 0, &gr), T2S_OK);
        gpu_seq *s;
        assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
        t2s_render_record_shade(s, &vs, &geom, cb, (gpu_buf){0}, ib, mk, &o);
        t2s_render_record_backward(s, &vs, &geom, cb, (gpu_buf){0}, gimg, &gr, gcb, (gpu_buf){0}, &o);
        assert_int_equal(gpu_seq_run(s), T2S_OK);
        gpu_seq_destroy(s);
        img[k] = tu_download(ib, npx);
        gc[k] = tu_download(gcb, (size_t)m.nv * 3);
        t2s_render_grad_free(tu_gpu, &gr);
        gpu_free(tu_gpu, &ib); gpu_free(tu_gpu, &mk); gpu_free(tu_gpu, &gcb);
        t2s_viewset_destroy(&vs);
    }
    assert_memory_equal(img[0], img[1], npx * 4);
    assert_memory_equal(gc[0], gc[1], (size_t)m.nv * 12);
    for (int k = 0; k < 2; k++) { free(img[k]); free(gc[k]); }
    gpu_free(tu_gpu, &cb); gpu_free(tu_gpu, &gimg);
    t2s_render_geom_free(tu_gpu, &geom);
    free(col); free(gw);
    t2s_mesh_free(&m);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quad_coverage_depth),
        cmocka_unit_test(test_cube_coverage_depth_interpolation),
        cmocka_unit_test(test_floor_crossing_eye_plane),
        cmocka_unit_test(test_shading_matches_reference),
        cmocka_unit_test(test_pbr_shading_matches_reference),
        cmocka_unit_test(test_chunk_overflow_regrows),
        cmocka_unit_test(test_planar_texture),
        cmocka_unit_test(test_view_groups),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

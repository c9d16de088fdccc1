/* Render backward: dL/d(vertex colour) and dL/d(vertex offset along the normal) against central
 * finite differences of the GPU forward, on pixels whose samples keep their triangles (the
 * gradients hold the visibility fixed); the colour gradient also through the PBR shading (normal
 * and roughness maps, highlight); bit-identical results across runs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "render_testmesh.h"

enum { W = 24, SS = 2, NVIEW = 2 };
#define NPIX ((size_t)NVIEW * W * W)
#define NSAMP ((size_t)NVIEW * W * W * SS * SS)

typedef struct fixture {
    t2s_mesh m;
    float *p0, *nrm, *col;
    t2s_render_geom geom;
    t2s_viewset vs;
    t2s_render_view views[NVIEW];
    t2s_render_opts o;
    gpu_buf col_buf, img, mask, gimg, gcol, goff;
    t2s_render_grad grad;
    int pbr;              /* the PBR pass after every visibility pass */
    tm_pbr pb;
    gpu_buf tri_pbr, pbr_mats, pbr_texels;
} fixture;

static void fx_init(fixture *f, int pbr)
{
    tm_sphere(&f->m, 0.5f, 8, 14);
    f->nrm = malloc((size_t)f->m.nv * 12);
    f->col = malloc((size_t)f->m.nv * 12);
    f->p0 = malloc((size_t)f->m.nv * 12);
    memcpy(f->p0, f->m.pos, (size_t)f->m.nv * 12);
    t2s_mesh_vertex_normals(&f->m, f->nrm);
    f->m.nrm = f->nrm;
    tu_fill_uniform(f->col, (size_t)f->m.nv * 3, 0.15f, 0.8f, 5);
    tm_view(&f->views[0], 0.2f, 0.5f, 1.6f, 60, 0.01f);
    tm_view(&f->views[1], -1.3f, 0.4f, -0.9f, 60, 0.01f);
    t2s_render_view_bg_noise(&f->views[1], 0.5f, 0.2f, 99);
    t2s_render_opts_default(&f->o);
    assert_int_equal(t2s_render_geom_upload(tu_gpu, &f->m, &f->geom), T2S_OK);
    assert_int_equal(t2s_viewset_create(tu_gpu, NVIEW, W, W, SS, &f->vs), T2S_OK);
    assert_int_equal(t2s_viewset_set_views(&f->vs, f->views), T2S_OK);
    f->col_buf = tu_upload(f->col, (size_t)f->m.nv * 3);
    f->img = tu_alloc(NPIX * 3);
    f->mask = tu_alloc(NPIX);
    f->gimg = tu_alloc(NPIX * 3);
    f->gcol = tu_alloc((size_t)f->m.nv * 3);
    f->goff = tu_alloc(f->m.nv);
    assert_int_equal(t2s_render_grad_alloc(tu_gpu, f->m.nv, !pbr, &f->grad), T2S_OK);
    f->pbr = pbr;
    if (pbr) {
        /* roughness 0.5..0.9: highlights up to ~0.1, so colour + highlight stays below the clamp */
        tm_pbr_make(&f->pb, f->m.nf, 0.5f, 0.9f, 9);
        f->tri_pbr = tu_upload((const float *)f->pb.tri_pbr, f->m.nf);
        f->pbr_mats = tu_upload((const float *)f->pb.mats, 24);
        f->pbr_texels = tu_upload(f->pb.texels, 2 * 4 * TM_PBR_W * TM_PBR_H);
        assert_int_equal(t2s_viewset_enable_pbr(&f->vs), T2S_OK);
    }
}

static void fx_free(fixture *f)
{
    gpu_free(tu_gpu, &f->col_buf); gpu_free(tu_gpu, &f->img); gpu_free(tu_gpu, &f->mask);
    gpu_free(tu_gpu, &f->gimg); gpu_free(tu_gpu, &f->gcol); gpu_free(tu_gpu, &f->goff);
    t2s_render_grad_free(tu_gpu, &f->grad);
    if (f->pbr) {
        gpu_free(tu_gpu, &f->tri_pbr); gpu_free(tu_gpu, &f->pbr_mats); gpu_free(tu_gpu, &f->pbr_texels);
        free(f->pb.tri_pbr);
    }
    t2s_render_geom_free(tu_gpu, &f->geom);
    t2s_viewset_destroy(&f->vs);
    f->m.nrm = NULL;
    free(f->nrm); free(f->col); free(f->p0);
    t2s_mesh_free(&f->m);
}

/* Positions p0 + off_k * n_k for one vertex; visibility; shading; returns the image and the
 * triangle of every sample. */
static void fx_forward(fixture *f, int vk, float off, const float *col, float *img, uint32_t *tri)
{
    float *p = malloc((size_t)f->m.nv * 12);
    memcpy(p, f->p0, (size_t)f->m.nv * 12);
    if (vk >= 0)
        for (int c = 0; c < 3; c++) p[3 * vk + c] += off * f->nrm[3 * vk + c];
    assert_int_equal(gpu_upload(tu_gpu, f->geom.pos, 0, p, (size_t)f->m.nv * 12), T2S_OK);
    assert_int_equal(gpu_upload(tu_gpu, f->col_buf, 0, col, (size_t)f->m.nv * 12), T2S_OK);
    assert_int_equal(t2s_render_visibility(&f->vs, &f->geom, &f->o), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    if (f->pbr) t2s_render_record_pbr(s, &f->vs, &f->geom, f->tri_pbr, f->pbr_mats, f->pbr_texels, &f->o);
    t2s_render_record_shade(s, &f->vs, &f->geom, f->col_buf, (gpu_buf){0}, f->img, f->mask, &f->o);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    assert_int_equal(gpu_download(tu_gpu, f->img, 0, img, NPIX * 12), T2S_OK);
    if (tri) {
        uint32_t (*b)[4] = malloc(NSAMP * 16);
        assert_int_equal(gpu_download(tu_gpu, f->vs.bary[0], 0, b, NSAMP * 16), T2S_OK);
        for (size_t i = 0; i < NSAMP; i++) tri[i] = b[i][0];
        free(b);
    }
    free(p);
}

static void fx_backward(fixture *f, const float *w, float *gcol, float *goff)
{
    assert_int_equal(gpu_upload(tu_gpu, f->gimg, 0, w, NPIX * 12), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_render_record_backward(s, &f->vs, &f->geom, f->col_buf, (gpu_buf){0}, f->gimg, &f->grad, f->gcol, f->goff, &f->o);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    assert_int_equal(gpu_download(tu_gpu, f->gcol, 0, gcol, (size_t)f->m.nv * 12), T2S_OK);
    if (!f->pbr) assert_int_equal(gpu_download(tu_gpu, f->goff, 0, goff, (size_t)f->m.nv * 4), T2S_OK);
}

static double dot_loss(const float *w, const float *img)
{
    double l = 0;
    for (size_t i = 0; i < NPIX * 3; i++) l += (double)w[i] * img[i];
    return l;
}

/* pixel p (view, y, x) keeps every sample's triangle between a and b */
static int same_pixel(const uint32_t *a, const uint32_t *b, size_t p)
{
    size_t v = p / (W * W), y = (p / W) % W, x = p % W;
    for (int j = 0; j < SS; j++)
        for (int i = 0; i < SS; i++) {
            size_t s = (v * W * SS + y * SS + j) * (W * SS) + x * SS + i;
            if (a[s] != b[s]) return 0;
        }
    return 1;
}

static void colour_gradient_fd(int pbr)
{
    fixture f;
    fx_init(&f, pbr);
    float *img = malloc(NPIX * 12), *w = malloc(NPIX * 12);
    float *gcol = malloc((size_t)f.m.nv * 12), *goff = malloc((size_t)f.m.nv * 4);
    tu_fill_uniform(w, NPIX * 3, -1, 1, 3);
    fx_forward(&f, -1, 0, f.col, img, NULL);
    fx_backward(&f, w, gcol, goff);
    if (pbr) { /* the highlights are there (the check goes through them) */
        float *sp = malloc(NSAMP * 4), top = 0;
        assert_int_equal(gpu_download(tu_gpu, f.vs.spec[0], 0, sp, NSAMP * 4), T2S_OK);
        for (size_t i = 0; i < NSAMP; i++) top = fmaxf(top, sp[i]);
        printf("largest highlight %.3f\n", top);
        assert_true(top > 0.02f && top < 0.2f);
        free(sp);
    }
    /* colour -> image is smooth where no clamp is active (colours < 0.8, light <= 1.05) */
    const float h = 1e-2f;
    int tested = 0;
    double worst = 0;
    float *c = malloc((size_t)f.m.nv * 12);
    for (uint32_t v = 0; v < f.m.nv; v += 3)
        for (int ch = 0; ch < 3; ch += 2) {
            memcpy(c, f.col, (size_t)f.m.nv * 12);
            c[3 * v + ch] += h;
            fx_forward(&f, -1, 0, c, img, NULL);
            double lp = dot_loss(w, img);
            c[3 * v + ch] -= 2 * h;
            fx_forward(&f, -1, 0, c, img, NULL);
            double fd = (lp - dot_loss(w, img)) / (2 * h), an = gcol[3 * v + ch];
            double err = fabs(fd - an) / fmax(fabs(fd), 0.05);
            if (err > worst) worst = err;
            /* tolerance: 1% relative (sRGB curvature over h and fp32 image noise), 5e-4 absolute */
            if (!(fabs(fd - an) <= 1e-2 * fabs(fd) + 5e-4)) fail_msg("vertex %u ch %d: analytic %g, FD %g", v, ch, an, fd);
            tested += fd != 0;
        }
    printf("colour gradient%s: %d nonzero checks, worst relative error %.3g\n", pbr ? " (pbr)" : "", tested, worst);
    assert_true(tested >= 10);
    free(c); free(img); free(w); free(gcol); free(goff);
    fx_free(&f);
    tu_assert_no_validation_messages();
}

static void test_colour_gradient_fd(void **state) { colour_gradient_fd(0); }
static void test_colour_gradient_pbr_fd(void **state) { colour_gradient_fd(1); }

static void test_offset_gradient_fd(void **state)
{
    fixture f;
    fx_init(&f, 0);
    float *img = malloc(NPIX * 12), *w = malloc(NPIX * 12), *wm = malloc(NPIX * 12);
    float *gcol = malloc((size_t)f.m.nv * 12), *goff = malloc((size_t)f.m.nv * 4);
    uint32_t *t0 = malloc(NSAMP * 4), *tp = malloc(NSAMP * 4), *tn = malloc(NSAMP * 4);
    float *imp = malloc(NPIX * 12), *imn = malloc(NPIX * 12);
    tu_fill_uniform(w, NPIX * 3, -1, 1, 4);
    fx_forward(&f, -1, 0, f.col, img, t0);
    const float h = 1e-3f;
    int tested = 0;
    double worst = 0;
    for (uint32_t v = 1; v < f.m.nv; v += 4) {
        fx_forward(&f, (int)v, h, f.col, imp, tp);
        fx_forward(&f, (int)v, -h, f.col, imn, tn);
        /* only pixels whose samples keep their triangle: the gradient holds visibility fixed */
        for (size_t p = 0; p < NPIX; p++) {
            int keep = same_pixel(t0, tp, p) && same_pixel(t0, tn, p);
            for (int c = 0; c < 3; c++) {
                size_t i = (p / (W * W)) * 3 * W * W + c * W * W + p % (W * W);
                wm[i] = keep ? w[i] : 0;
            }
        }
        fx_forward(&f, -1, 0, f.col, img, NULL); /* restore p0 for the backward */
        fx_backward(&f, wm, gcol, goff);
        double fd = (dot_loss(wm, imp) - dot_loss(wm, imn)) / (2 * h), an = goff[v];
        double err = fabs(fd - an) / fmax(fabs(fd), 1e-2);
        if (err > worst) worst = err;
        /* tolerance: 2% relative (second-order terms over h, fp32) + 2e-2 absolute */
        if (!(fabs(fd - an) <= 2e-2 * fabs(fd) + 2e-2)) fail_msg("vertex %u: analytic %g, FD %g", v, an, fd);
        tested += fabs(fd) > 0.1;
    }
    printf("offset gradient: %d significant checks, worst relative error %.3g\n", tested, worst);
    assert_true(tested >= 5);
    free(img); free(w); free(wm); free(gcol); free(goff); free(t0); free(tp); free(tn); free(imp); free(imn);
    fx_free(&f);
    tu_assert_no_validation_messages();
}

static void test_deterministic(void **state)
{
    fixture f;
    fx_init(&f, 0);
    float *img1 = malloc(NPIX * 12), *img2 = malloc(NPIX * 12), *w = malloc(NPIX * 12);
    size_t nv = f.m.nv;
    float *g1 = malloc(nv * 12), *g2 = malloc(nv * 12), *o1 = malloc(nv * 4), *o2 = malloc(nv * 4);
    uint32_t *t1 = malloc(NSAMP * 4), *t2 = malloc(NSAMP * 4);
    tu_fill_normal(w, NPIX * 3, 1.0f, 8);
    fx_forward(&f, -1, 0, f.col, img1, t1);
    fx_backward(&f, w, g1, o1);
    fx_forward(&f, -1, 0, f.col, img2, t2);
    fx_backward(&f, w, g2, o2);
    assert_memory_equal(t1, t2, NSAMP * 4);
    assert_memory_equal(img1, img2, NPIX * 12);
    assert_memory_equal(g1, g2, nv * 12);
    assert_memory_equal(o1, o2, nv * 4);
    double s = 0;
    for (size_t i = 0; i < nv * 3; i++) s += fabs(g1[i]);
    assert_true(s > 0);
    free(img1); free(img2); free(w); free(g1); free(g2); free(o1); free(o2); free(t1); free(t2);
    fx_free(&f);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_colour_gradient_fd),
        cmocka_unit_test(test_colour_gradient_pbr_fd),
        cmocka_unit_test(test_offset_gradient_fd),
        cmocka_unit_test(test_deterministic),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

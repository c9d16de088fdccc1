/* The kernels for devices without 64-bit integers or 64-bit buffer atomics (gpu_profile.fixed_words,
 * the *_w32 variants; forced with T2S_NO_INT64=1) against the 64-bit kernels on the same device,
 * bit for bit: the fixed-point scatter and its conversion (also against exact host integer sums
 * and the host's int64 -> float rounding), the rasterizer's visibility keys with exact depth ties
 * (the lowest triangle id wins, as the C reference says), the shading and its backward pass (colour
 * and offset gradients), and the augmentation backward. Skips where the device has only one path. */
#define _POSIX_C_SOURCE 200809L /* setenv */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "render_testmesh.h"
#include "core/rng.h"
#include "nn/ops.h"
#include "render/augment.h"

static gpu_ctx *words_ctx; /* T2S_NO_INT64=1: the *_w32 kernels; tu_gpu runs the 64-bit ones */

static int setup(void **state)
{
    if (tu_gpu_setup(state)) return -1;
    setenv("T2S_NO_INT64", "1", 1);
    gpu_options opt = {.device = NULL, .validate = gpu_validation_enabled(tu_gpu), .profile = 0};
    t2s_status s = gpu_create(&opt, &words_ctx);
    unsetenv("T2S_NO_INT64");
    if (s != T2S_OK) {
        fprintf(stderr, "cannot create the T2S_NO_INT64 context: %s\n", t2s_last_error());
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    uint32_t n = gpu_validation_messages(words_ctx);
    gpu_destroy(words_ctx);
    if (n) fprintf(stderr, "%u validation messages on the T2S_NO_INT64 context\n", n);
    return tu_gpu_teardown(state) || n ? -1 : 0;
}

/* 1 when the two contexts run different paths (else the test skips) */
static int two_paths(void)
{
    const gpu_profile *a = gpu_get_profile(tu_gpu), *b = gpu_get_profile(words_ctx);
    assert_true(b->fixed_words);
    assert_false(b->int64);
    if (a->fixed_words) {
        tu_skip_note(0, "%s has no 64-bit atomics: only the 32-bit path exists here", a->device_name);
        return 0;
    }
    return 1;
}

static gpu_buf up(gpu_ctx *g, const void *x, size_t bytes)
{
    gpu_buf b;
    assert_int_equal(gpu_alloc(g, bytes, &b), T2S_OK);
    assert_int_equal(gpu_upload(g, b, 0, x, bytes), T2S_OK);
    return b;
}

static void *down(gpu_ctx *g, gpu_buf b, size_t bytes)
{
    void *x = malloc(bytes);
    assert_int_equal(gpu_download(g, b, 0, x, bytes), T2S_OK);
    return x;
}

static void run(gpu_seq *s)
{
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
}

/* ---- the fixed-point scatter: wraps of the low word, negative sums, many colliding adds ---- */

enum { FN = 6000, FC = 3, FV = 7 };

static void scatter(gpu_ctx *g, const float *src, const int32_t *idx, int64_t *acc_out, float *out)
{
    nn_tensor ts, ti, to, acc;
    assert_int_equal(nn_tensor_alloc(g, 2, (uint32_t[]){FN, FC}, &ts), T2S_OK);
    assert_int_equal(nn_tensor_alloc(g, 1, (uint32_t[]){FN}, &ti), T2S_OK);
    assert_int_equal(nn_tensor_alloc(g, 2, (uint32_t[]){FV, FC}, &to), T2S_OK);
    assert_int_equal(nn_tensor_alloc_i64(g, 2, (uint32_t[]){FV, FC}, &acc), T2S_OK);
    assert_int_equal(gpu_upload(g, ts.buf, 0, src, sizeof(float) * FN * FC), T2S_OK);
    assert_int_equal(gpu_upload(g, ti.buf, 0, idx, sizeof(int32_t) * FN), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(g, &s), T2S_OK);
    nn_fixed_zero(s, &acc);
    nn_fixed_scatter_add(s, &ti, &ts, &acc, NN_FIXED_SCALE);
    nn_fixed_to_float(s, &acc, NN_FIXED_SCALE, &to, 0);
    run(s);
    assert_int_equal(gpu_download(g, acc.buf, 0, acc_out, sizeof(int64_t) * FV * FC), T2S_OK);
    assert_int_equal(gpu_download(g, to.buf, 0, out, sizeof(float) * FV * FC), T2S_OK);
    nn_tensor_free(g, &ts), nn_tensor_free(g, &ti), nn_tensor_free(g, &to), nn_tensor_free(g, &acc);
}

static void test_fixed_scatter_same_bits(void **state)
{
    if (!two_paths()) skip();
    float *src = malloc(sizeof(float) * FN * FC);
    int32_t *idx = malloc(sizeof(int32_t) * FN);
    t2s_rng r;
    t2s_rng_init(&r, 23);
    /* 20-bit mantissas scaled by 2^-8 .. 2^19, so x * 2^32 is an integer (the host sum is exact)
     * up to 2^52 (the low word wraps on most adds; about 1000 terms per sum stay inside int64),
     * both signs; column 2 of row 0 only negative terms. Row FV-1 gets nothing (a zero sum). */
    for (uint32_t i = 0; i < FN; i++) {
        idx[i] = (int32_t)(t2s_rng_below(&r, FV - 1));
        for (uint32_t c = 0; c < FC; c++) {
            float m = ldexpf(1.0f + (float)t2s_rng_below(&r, 1u << 20) / (float)(1u << 20), (int)t2s_rng_below(&r, 28) - 8);
            int neg = (idx[i] == 0 && c == 2) || t2s_rng_below(&r, 2);
            src[i * FC + c] = neg ? -m : m;
        }
    }
    int64_t a64[FV * FC], a32[FV * FC];
    float f64[FV * FC], f32[FV * FC];
    scatter(tu_gpu, src, idx, a64, f64);
    scatter(words_ctx, src, idx, a32, f32);
    tu_assert_no_validation_messages();
    assert_int_equal(gpu_validation_messages(words_ctx), 0);
    __int128 exact[FV * FC] = {0};
    for (uint32_t i = 0; i < FN; i++)
        for (uint32_t c = 0; c < FC; c++) exact[idx[i] * FC + c] += (__int128)ldexp(src[i * FC + c], 32);
    for (uint32_t k = 0; k < FV * FC; k++) {
        /* the 64-bit path wraps modulo 2^64 too; the sums here stay well inside int64 */
        assert_true(exact[k] == (__int128)(int64_t)exact[k]);
        if (a64[k] != (int64_t)exact[k] || a32[k] != a64[k])
            fail_msg("accumulator %u: exact %lld, int64 kernels %lld, 32-bit words %lld", k, (long long)exact[k],
                     (long long)a64[k], (long long)a32[k]);
        float want = (float)a64[k] / NN_FIXED_SCALE; /* the host's int64 -> float: round to nearest even */
        if (memcmp(&f64[k], &want, 4) || memcmp(&f32[k], &f64[k], 4))
            fail_msg("output %u: host %.9g, int64 kernels %.9g, 32-bit words %.9g", k, want, f64[k], f32[k]);
    }
    assert_true(exact[2] < 0);
    free(src), free(idx);
}

/* int64 -> float at the rounding boundaries: values with exactly 25 significant bits (ties),
 * ties plus one low bit (sticky), all-ones tails, each sign, as single-term sums through the
 * scatter (x * 2^32 chosen so the accumulator holds the value v) */
static void test_fixed_to_float_rounding(void **state)
{
    if (!two_paths()) skip();
    float *src = calloc((size_t)FN * FC, sizeof(float));
    int32_t *idx = malloc(sizeof(int32_t) * FN);
    for (uint32_t i = 0; i < FN; i++) idx[i] = -1; /* skipped rows */
    /* one contribution per accumulator: accumulators are rows 0..FV-1, columns 0..FC-1; values
     * x = v / 2^32 must be floats, so v has <= 24 significant bits: sums of two or three terms
     * give the 25+-bit patterns */
    static const double terms[FV * FC][3] = {
        {0x1p40, 0x1p16, 0}, {0x1p40, 0x1p16, 1}, {0x1p40, 0x3p15, 0}, {-0x1p40, -0x1p16, 0}, {-0x1p40, -0x1p16, -1},
        {0x1p60, 0x1p36, 0x1p0}, {0x1p61, 0x1p37, -0x1p0}, {0x1p33, 0x1p9, 0}, {0x1p33, 0x3p8, 0}, {0x1p33, 0x1p9, 0x1p0},
        {0x1p31, 0x1p7, 0}, {-0x1p31, -0x1p7, 0}, {0x1p32, -0x1p0, 0}, {0x1p56, -0x1p0, 0}, {-0x1p56, 0x1p0, 0},
        {0x1p24, 0x1p0, 0}, {0x1p45, 0x1p21, 0x1p20}, {0x1p45, 0x1p21, -0x1p0}, {0x1p62, 0x1p61, -0x1p62}, {0, 0, 0},
        {0x1p50, 0x1p26, 0x1p25}};
    uint32_t row = 0;
    for (uint32_t k = 0; k < FV * FC; k++)
        for (int t = 0; t < 3; t++) {
            if (terms[k][t] == 0) continue;
            idx[row] = (int32_t)(k / FC);
            src[row * FC + k % FC] = (float)ldexp(terms[k][t], -32);
            assert_true((double)src[row * FC + k % FC] == ldexp(terms[k][t], -32));
            row++;
        }
    int64_t a64[FV * FC], a32[FV * FC];
    float f64[FV * FC], f32[FV * FC];
    scatter(tu_gpu, src, idx, a64, f64);
    scatter(words_ctx, src, idx, a32, f32);
    for (uint32_t k = 0; k < FV * FC; k++) {
        int64_t v = (int64_t)terms[k][0] + (int64_t)terms[k][1] + (int64_t)terms[k][2];
        assert_true(a64[k] == v && a32[k] == v);
        float want = (float)v / NN_FIXED_SCALE;
        if (memcmp(&f64[k], &want, 4) || memcmp(&f32[k], &want, 4))
            fail_msg("value %lld: host %a, int64 kernels %a, 32-bit words %a", (long long)v, want, f64[k], f32[k]);
    }
    free(src), free(idx);
}

/* ---- the rasterizer and the render backward ---- */

enum { RW = 40, RSS = 2, RNV = 2 };
#define RSAMP ((size_t)RNV * RW * RW * RSS * RSS)
#define RPIX ((size_t)RNV * RW * RW)

/* a quad, the same quad again under later triangle ids (exact depth ties everywhere it covers),
 * and a sphere cutting through both */
static void tie_scene(t2s_mesh *m, float **nrm, float **col)
{
    t2s_mesh q, sp;
    tm_quad(&q, 0.6f, 0.0f);
    tm_sphere(&sp, 0.35f, 8, 12);
    tm_alloc(m, 2 * q.nv + sp.nv, 2 * q.nf + sp.nf);
    for (uint32_t copy = 0; copy < 2; copy++) {
        memcpy(m->pos + 3 * copy * q.nv, q.pos, (size_t)q.nv * 12);
        for (uint32_t i = 0; i < 3 * q.nf; i++) m->tri[3 * copy * q.nf + i] = q.tri[i] + copy * q.nv;
    }
    memcpy(m->pos + 3 * 2 * q.nv, sp.pos, (size_t)sp.nv * 12);
    for (uint32_t i = 0; i < 3 * sp.nf; i++) m->tri[3 * 2 * q.nf + i] = sp.tri[i] + 2 * q.nv;
    *nrm = malloc((size_t)m->nv * 12);
    *col = malloc((size_t)m->nv * 12);
    t2s_mesh_vertex_normals(m, *nrm);
    m->nrm = *nrm;
    tu_fill_uniform(*col, (size_t)m->nv * 3, 0.1f, 0.9f, 31);
    t2s_mesh_free(&q);
    t2s_mesh_free(&sp);
}

typedef struct render_out {
    uint64_t *vis;
    uint32_t (*bary)[4];
    float *img, *gcol, *goff;
} render_out;

static void render_all(gpu_ctx *g, const t2s_mesh *m, const float *col, const t2s_render_view *views, const float *w,
                       render_out *out)
{
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.cull_backfaces = 0;
    t2s_render_geom geom;
    t2s_viewset vs;
    t2s_render_grad gr;
    assert_int_equal(t2s_render_geom_upload(g, m, &geom), T2S_OK);
    assert_int_equal(t2s_viewset_create(g, RNV, RW, RW, RSS, &vs), T2S_OK);
    assert_int_equal(vs.n_groups, 1);
    assert_int_equal(t2s_viewset_set_views(&vs, views), T2S_OK);
    assert_int_equal(t2s_render_visibility(&vs, &geom, &o), T2S_OK);
    assert_int_equal(t2s_render_grad_alloc(g, m->nv, 1, &gr), T2S_OK);
    gpu_buf cb = up(g, col, (size_t)m->nv * 12), wb = up(g, w, RPIX * 12), img, mask, gcol, goff;
    assert_int_equal(gpu_alloc(g, RPIX * 12, &img), T2S_OK);
    assert_int_equal(gpu_alloc(g, RPIX * 4, &mask), T2S_OK);
    assert_int_equal(gpu_alloc(g, (size_t)m->nv * 12, &gcol), T2S_OK);
    assert_int_equal(gpu_alloc(g, (size_t)m->nv * 4, &goff), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(g, &s), T2S_OK);
    t2s_render_record_shade(s, &vs, &geom, cb, (gpu_buf){0}, img, mask, &o);
    t2s_render_record_backward(s, &vs, &geom, cb, (gpu_buf){0}, wb, &gr, gcol, goff, &o);
    run(s);
    out->vis = down(g, vs.vis[0], RSAMP * 8);
    out->bary = down(g, vs.bary[0], RSAMP * 16);
    out->img = down(g, img, RPIX * 12);
    out->gcol = down(g, gcol, (size_t)m->nv * 12);
    out->goff = down(g, goff, (size_t)m->nv * 4);
    gpu_free(g, &cb), gpu_free(g, &wb), gpu_free(g, &img), gpu_free(g, &mask), gpu_free(g, &gcol), gpu_free(g, &goff);
    t2s_render_grad_free(g, &gr);
    t2s_render_geom_free(g, &geom);
    t2s_viewset_destroy(&vs);
}

static void render_out_free(render_out *r) { free(r->vis), free(r->bary), free(r->img), free(r->gcol), free(r->goff); }

static void test_render_same_bits(void **state)
{
    if (!two_paths()) skip();
    t2s_mesh m;
    float *nrm, *col;
    tie_scene(&m, &nrm, &col);
    t2s_render_view views[RNV];
    tm_view(&views[0], 0.3f, 0.4f, 1.7f, 60, 0.01f);
    tm_view(&views[1], -0.2f, -0.3f, -1.5f, 70, 0.01f); /* from behind: the quads' back faces */
    float *w = malloc(RPIX * 12);
    tu_fill_uniform(w, RPIX * 3, -1.0f, 1.0f, 32);
    render_out a, b;
    render_all(tu_gpu, &m, col, views, w, &a);
    render_all(words_ctx, &m, col, views, w, &b);
    tu_assert_no_validation_messages();
    assert_int_equal(gpu_validation_messages(words_ctx), 0);
    assert_memory_equal(a.vis, b.vis, RSAMP * 8);
    assert_memory_equal(a.bary, b.bary, RSAMP * 16);
    assert_memory_equal(a.img, b.img, RPIX * 12);
    assert_memory_equal(a.gcol, b.gcol, (size_t)m.nv * 12);
    assert_memory_equal(a.goff, b.goff, (size_t)m.nv * 4);
    /* the ties: the first quad (triangles 0, 1) wins every sample the quads take; the C reference agrees */
    uint32_t *ref_tri = malloc(RSAMP * 4);
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    o.cull_backfaces = 0;
    t2s_ref_geom rg = tm_ref_geom(&m, nrm, col);
    assert_int_equal(t2s_render_ref_visibility(&rg, views, RNV, RW, RW, RSS, &o, ref_tri, NULL), T2S_OK);
    size_t on_quad = 0, differ = 0;
    for (size_t i = 0; i < RSAMP; i++) {
        uint32_t t = a.bary[i][0];
        assert_true(t != 2 && t != 3);
        on_quad += t < 2;
        differ += t != ref_tri[i];
    }
    assert_true(on_quad > RSAMP / 8);
    /* the reference's float arithmetic may settle a few edge samples differently; ties never */
    if (differ > RSAMP / 200) fail_msg("%zu of %zu samples differ from the C reference", differ, RSAMP);
    for (size_t i = 0; i < RSAMP; i++)
        if (ref_tri[i] == 2 || ref_tri[i] == 3) fail_msg("the reference gives sample %zu to the second quad", i);
    render_out_free(&a), render_out_free(&b);
    free(ref_tri), free(w);
    m.nrm = NULL;
    free(nrm), free(col);
    t2s_mesh_free(&m);
}

/* ---- the augmentation backward ---- */

enum { ASW = 40, ASH = 36, ANSRC = 2, AS = 24, AN = 5 };

static void augment_bwd(gpu_ctx *g, const t2s_augment_params *p, const float *gout, float *gsrc)
{
    size_t ns = (size_t)ANSRC * 3 * ASW * ASH, no = (size_t)AN * 3 * AS * AS;
    gpu_buf pb = up(g, p, sizeof *p * AN), gb = up(g, gout, no * 4), fx, sb;
    assert_int_equal(gpu_alloc(g, ns * 8, &fx), T2S_OK);
    assert_int_equal(gpu_alloc(g, ns * 4, &sb), T2S_OK);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(g, &s), T2S_OK);
    t2s_augment_record_bwd(s, gb, pb, AN, ANSRC, ASW, ASH, AS, fx, sb, 4294967296.0f);
    run(s);
    assert_int_equal(gpu_download(g, sb, 0, gsrc, ns * 4), T2S_OK);
    gpu_free(g, &pb), gpu_free(g, &gb), gpu_free(g, &fx), gpu_free(g, &sb);
}

static void test_augment_bwd_same_bits(void **state)
{
    if (!two_paths()) skip();
    t2s_augment_params p[AN];
    t2s_augment_opts o;
    t2s_augment_opts_default(&o);
    o.p_perspective = 1.0f;
    t2s_rng r;
    t2s_rng_init(&r, 77);
    for (int b = 0; b < AN; b++) t2s_augment_random(&r, ASW, ASH, AS, b % ANSRC, &o, &p[b]);
    size_t ns = (size_t)ANSRC * 3 * ASW * ASH, no = (size_t)AN * 3 * AS * AS;
    float *gout = malloc(no * 4), *g64 = malloc(ns * 4), *g32 = malloc(ns * 4);
    tu_fill_uniform(gout, no, -1.0f, 1.0f, 78);
    augment_bwd(tu_gpu, p, gout, g64);
    augment_bwd(words_ctx, p, gout, g32);
    tu_assert_no_validation_messages();
    assert_int_equal(gpu_validation_messages(words_ctx), 0);
    assert_memory_equal(g64, g32, ns * 4);
    size_t nonzero = 0;
    for (size_t i = 0; i < ns; i++) nonzero += g64[i] != 0;
    assert_true(nonzero > ns / 50);
    free(gout), free(g64), free(g32);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fixed_scatter_same_bits),
        cmocka_unit_test(test_fixed_to_float_rounding),
        cmocka_unit_test(test_render_same_bits),
        cmocka_unit_test(test_augment_bwd_same_bits),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

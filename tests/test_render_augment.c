/* Augmentation (crop + perspective warp + bilinear resize): forward against the C reference
 * (nmse <= 1e-7), backward against finite differences of the (linear) forward, determinism. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "render/augment.h"

enum { SW = 40, SH = 36, NSRC = 2, S = 24, N = 5 };
#define NS ((size_t)NSRC * 3 * SW * SH)
#define NO ((size_t)N * 3 * S * S)

static void make_params(t2s_augment_params *p)
{
    t2s_augment_opts o;
    t2s_augment_opts_default(&o);
    o.p_perspective = 1.0f;
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(42, 7, 0));
    t2s_augment_identity(SW, SH, S, 0, &p[0]);
    for (int b = 1; b < N; b++) t2s_augment_random(&r, SW, SH, S, b % NSRC, &o, &p[b]);
    o.p_perspective = 0.0f;
    t2s_augment_random(&r, SW, SH, S, 1, &o, &p[N - 1]); /* crop only */
}

static void run_fwd(gpu_buf src, gpu_buf par, gpu_buf out)
{
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    t2s_augment_record(s, src, par, N, SW, SH, S, out);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
}

static void test_params(void **state)
{
    t2s_augment_params p[N];
    make_params(p);
    for (int b = 1; b < N; b++) {
        float frac = p[b].cw * p[b].ch / (SW * SH);
        assert_true(frac >= 0.1f - 1e-4f && frac <= 0.2f + 1e-4f);
        assert_true(p[b].x0 >= 0 && p[b].x0 + p[b].cw <= SW + 1e-3f);
        assert_true(p[b].y0 >= 0 && p[b].y0 + p[b].ch <= SH + 1e-3f);
    }
    /* the warp maps its moved corners onto the unit square */
    float from[8] = {0, 0, 1, 0, 1, 1, 0, 1}, to[8] = {0.1f, 0.2f, 0.9f, 0.05f, 1.0f, 0.8f, 0.0f, 1.1f}, H[9];
    assert_true(t2s_homography(from, to, H));
    for (int i = 0; i < 4; i++) {
        float x = from[2 * i], y = from[2 * i + 1], z = H[6] * x + H[7] * y + H[8];
        assert_float_equal((H[0] * x + H[1] * y + H[2]) / z, to[2 * i], 1e-5);
        assert_float_equal((H[3] * x + H[4] * y + H[5]) / z, to[2 * i + 1], 1e-5);
    }
}

static void test_forward_matches_reference(void **state)
{
    float *src = malloc(NS * 4), *out = malloc(NO * 4), *ref = malloc(NO * 4);
    tu_fill_uniform(src, NS, 0, 1, 1);
    t2s_augment_params p[N];
    make_params(p);
    gpu_buf sb = tu_upload(src, NS), pb = tu_upload((const float *)p, sizeof p / 4), ob = tu_alloc(NO);
    run_fwd(sb, pb, ob);
    assert_int_equal(gpu_download(tu_gpu, ob, 0, out, NO * 4), T2S_OK);
    t2s_augment_ref(src, p, N, SW, SH, S, ref);
    tu_assert_nmse("augment forward", out, ref, NO, TU_NMSE_TOL);
    /* the perspective warp leaves white fill somewhere */
    int fill = 0;
    for (size_t i = (size_t)3 * S * S; i < NO; i++) fill += ref[i] == 1.0f;
    assert_true(fill > 0);
    gpu_free(tu_gpu, &sb); gpu_free(tu_gpu, &pb); gpu_free(tu_gpu, &ob);
    free(src); free(out); free(ref);
    tu_assert_no_validation_messages();
}

static void test_backward_fd_and_determinism(void **state)
{
    float *src = malloc(NS * 4), *w = malloc(NO * 4), *out = malloc(NO * 4), *g = malloc(NS * 4), *g2 = malloc(NS * 4);
    tu_fill_uniform(src, NS, 0, 1, 2);
    tu_fill_uniform(w, NO, -1, 1, 3);
    t2s_augment_params p[N];
    make_params(p);
    gpu_buf pb = tu_upload((const float *)p, sizeof p / 4), wb = tu_upload(w, NO), gb = tu_alloc(NS), fx;
    assert_int_equal(gpu_alloc(tu_gpu, NS * 8, &fx), T2S_OK);
    for (int run = 0; run < 2; run++) {
        gpu_seq *s;
        assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
        t2s_augment_record_bwd(s, wb, pb, N, NSRC, SW, SH, S, fx, gb, 4294967296.0f);
        assert_int_equal(gpu_seq_run(s), T2S_OK);
        gpu_seq_destroy(s);
        assert_int_equal(gpu_download(tu_gpu, gb, 0, run ? g2 : g, NS * 4), T2S_OK);
    }
    assert_memory_equal(g, g2, NS * 4);
    /* the forward is linear in src: a unit FD step of the C reference gives the exact adjoint */
    float *s2 = malloc(NS * 4);
    t2s_rng r;
    t2s_rng_init(&r, 5);
    double worst = 0;
    for (int k = 0; k < 200; k++) {
        size_t i = t2s_rng_below(&r, (uint32_t)NS);
        memcpy(s2, src, NS * 4);
        t2s_augment_ref(s2, p, N, SW, SH, S, out);
        double l0 = 0, l1 = 0;
        for (size_t j = 0; j < NO; j++) l0 += (double)w[j] * out[j];
        s2[i] += 1.0f;
        t2s_augment_ref(s2, p, N, SW, SH, S, out);
        for (size_t j = 0; j < NO; j++) l1 += (double)w[j] * out[j];
        double fd = l1 - l0;
        worst = fmax(worst, fabs(fd - g[i]));
        /* tolerance: fp32 rounding of the reference sums (~1e-5) */
        if (!(fabs(fd - g[i]) <= 1e-4 + 1e-4 * fabs(fd))) fail_msg("src %zu: analytic %g, FD %g", i, g[i], fd);
    }
    printf("augment backward: worst abs error %.3g\n", worst);
    gpu_free(tu_gpu, &pb); gpu_free(tu_gpu, &wb); gpu_free(tu_gpu, &gb); gpu_free(tu_gpu, &fx);
    free(src); free(w); free(out); free(g); free(g2); free(s2);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params),
        cmocka_unit_test(test_forward_matches_reference),
        cmocka_unit_test(test_backward_fd_and_determinism),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

/* matmul / gemm against a double-precision C reference: every kernel variant (the profile picks
 * one; the others are forced so lavapipe also checks the GPU kernel), every transpose mode, odd
 * shapes (1, 7, 33, 50, 257), bias + activations, accumulation, strided batches.
 * Tolerance: normalised MSE <= 1e-7 (TU_NMSE_TOL). */
#include <stdio.h>

#include "core/half.h"
#include "nn/ops_internal.h"
#include "nn_ops_common.h"

/* cpu4t / cpu4v stand for their 16-lane builds on a 16-lane device (nn_gemm picks by subgroup size;
 * the *_lanes16 ctest entries run this file at 16 lanes) */
static const gpu_op variants[] = {GPU_OP_nn_matmul_cpu, GPU_OP_nn_matmul_cpu4t, GPU_OP_nn_matmul_cpu4v,
                                  GPU_OP_nn_matmul_cpu4v5, GPU_OP_nn_matmul_gpu};

static double act_ref(nn_act a, double x)
{
    if (a == NN_ACT_RELU) return x > 0 ? x : 0;
    if (a == NN_ACT_TANH) return tanh(x);
    if (a == NN_ACT_QUICKGELU) return x / (1 + exp(-1.702 * x));
    return x;
}

/* op(A)(i,p) from storage */
static double aval(const float *a, int ta, int m, int k, int i, int p) { return ta ? a[(size_t)p * m + i] : a[(size_t)i * k + p]; }
static double bval(const float *b, int tb, int k, int n, int p, int j) { return tb ? b[(size_t)j * k + p] : b[(size_t)p * n + j]; }

/* 1: B is uploaded as fp16 (nn_tensor_from_host_f16) and the reference uses the rounded halves,
 * so the kernels are held to the fp32 tolerance on what they were given. */
static int b_f16;
/* 1: B is stored in 32-column slabs (nn_tensor_from_host_slab, as the CLIP weights) */
static int b_slab;

static void check_matmul(int m, int n, int k, int flags, nn_act act, int with_bias, int force)
{
    int ta = flags & NN_TRANS_A, tb = flags & NN_TRANS_B, acc = flags & NN_ACCUMULATE;
    float *a = nt_rand((size_t)m * k, -1, 1, 11 + m), *b = nt_rand((size_t)k * n, -1, 1, 12 + n);
    if (b_f16)
        for (size_t i = 0; i < (size_t)k * n; i++) b[i] = t2s_f16_to_f32(t2s_f32_to_f16(b[i]));
    float *bias = nt_rand(n, -1, 1, 13), *c0 = nt_rand((size_t)m * n, -1, 1, 14), *ref = malloc(sizeof(float) * m * n);
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) {
            double s = 0;
            for (int p = 0; p < k; p++) s += aval(a, ta, m, k, i, p) * bval(b, tb, k, n, p, j);
            if (with_bias) s += bias[j];
            if (acc) s += c0[(size_t)i * n + j];
            ref[(size_t)i * n + j] = (float)act_ref(act, s);
        }
    nn_tensor ta_ = ta ? nt_upload2(a, k, m) : nt_upload2(a, m, k);
    nn_tensor tb_;
    if (b_slab) {
        if (nn_tensor_from_host_slab(tu_gpu, tb ? n : k, tb ? k : n, b, b_f16, &tb_) != T2S_OK)
            fail_msg("%s", t2s_last_error());
    } else if (b_f16) {
        if (nn_tensor_from_host_f16(tu_gpu, 2, tb ? (uint32_t[]){n, k} : (uint32_t[]){k, n}, b, &tb_) != T2S_OK)
            fail_msg("%s", t2s_last_error());
    } else {
        tb_ = tb ? nt_upload2(b, n, k) : nt_upload2(b, k, n);
    }
    nn_tensor tbias = nt_upload(bias, 1, (uint32_t[]){n}), tc = nt_upload2(c0, m, n);
    gpu_seq *s = nt_seq();
    nn_gemm_force_op = force;
    nn_matmul(s, &ta_, &tb_, with_bias ? &tbias : NULL, &tc, flags, act);
    nn_gemm_force_op = -1;
    nt_run(s);
    float *got = nt_download(&tc);
    char what[128];
    snprintf(what, sizeof what, "matmul m=%d n=%d k=%d flags=%d act=%d bias=%d variant=%d%s%s", m, n, k, flags, act,
             with_bias, force, b_f16 ? " fp16 B" : "", b_slab ? " slab B" : "");
    tu_assert_nmse(what, got, ref, (size_t)m * n, TU_NMSE_TOL);
    free(a), free(b), free(bias), free(c0), free(ref), free(got);
    nn_tensor_free(tu_gpu, &ta_), nn_tensor_free(tu_gpu, &tb_), nn_tensor_free(tu_gpu, &tbias), nn_tensor_free(tu_gpu, &tc);
}

static void test_shapes_all_variants(void **state)
{
    static const int dims[][3] = {{1, 1, 1}, {7, 7, 7}, {33, 50, 7}, {50, 33, 257}, {257, 7, 33},
                                  {64, 64, 64}, {36, 40, 44}, {1, 257, 50}, {100, 96, 12}};
    for (size_t v = 0; v < sizeof variants / sizeof variants[0]; v++)
        for (size_t d = 0; d < sizeof dims / sizeof dims[0]; d++)
            for (int f = 0; f < 4; f++) check_matmul(dims[d][0], dims[d][1], dims[d][2], f, NN_ACT_NONE, 0, (int)variants[v]);
}

/* fp16 weight storage: every kernel (the texel ones read R16 views, the others give way to
 * the float16_t storage kernel), every transpose
 * mode, odd and aligned shapes, bias + activation. */
static void test_f16_b(void **state)
{
    if (!nn_gemm_f16_supported(gpu_get_profile(tu_gpu))) skip();
    static const int dims[][3] = {{1, 1, 1}, {7, 7, 7}, {33, 50, 7}, {50, 33, 257}, {64, 64, 64}, {36, 40, 44}, {100, 96, 12}};
    b_f16 = 1;
    for (size_t v = 0; v < sizeof variants / sizeof variants[0]; v++) {
        for (size_t d = 0; d < sizeof dims / sizeof dims[0]; d++)
            for (int f = 0; f < 4; f++) check_matmul(dims[d][0], dims[d][1], dims[d][2], f, NN_ACT_NONE, 0, (int)variants[v]);
        check_matmul(40, 44, 36, NN_TRANS_B, NN_ACT_QUICKGELU, 1, (int)variants[v]);
    }
    for (int f = 0; f < 4; f++) check_matmul(64, 96, 128, f, NN_ACT_NONE, 1, -1);
    b_f16 = 0;
    /* a value beyond the fp16 range is refused, not silently made infinite */
    float big[4] = {1.0f, -70000.0f, 0.5f, 2.0f};
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host_f16(tu_gpu, 1, (uint32_t[]){4}, big, &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "fp16 range"));
}

/* B in 32-column slabs: every kernel, every transpose mode, fp32 and fp16, shapes whose stored
 * columns are and are not multiples of 32 (padded last slab) and K tails. */
static void test_slab_b(void **state)
{
    static const int dims[][3] = {{1, 1, 1}, {7, 7, 7}, {33, 50, 7}, {50, 33, 257}, {64, 64, 64},
                                  {36, 40, 44}, {100, 96, 12}, {40, 96, 130}, {9, 100, 64}};
    b_slab = 1;
    for (int half = 0; half < 2; half++) {
        if (half && !nn_gemm_f16_supported(gpu_get_profile(tu_gpu))) continue;
        b_f16 = half;
        for (size_t v = 0; v < sizeof variants / sizeof variants[0]; v++) {
            for (size_t d = 0; d < sizeof dims / sizeof dims[0]; d++)
                for (int f = 0; f < 4; f++) check_matmul(dims[d][0], dims[d][1], dims[d][2], f, NN_ACT_NONE, 0, (int)variants[v]);
            check_matmul(40, 44, 36, NN_TRANS_B, NN_ACT_QUICKGELU, 1, (int)variants[v]);
            check_matmul(40, 44, 36, NN_ACCUMULATE, NN_ACT_NONE, 1, (int)variants[v]);
        }
        for (int f = 0; f < 4; f++) check_matmul(64, 96, 128, f, NN_ACT_NONE, 1, -1);
    }
    b_slab = b_f16 = 0;
    /* the layout: element (r, c) at (c / 32) * ld + r * 32 + c % 32 */
    float w[3 * 40];
    for (int i = 0; i < 3 * 40; i++) w[i] = (float)i;
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host_slab(tu_gpu, 3, 40, w, 0, &t), T2S_OK);
    assert_int_equal(t.ld, 3 * 32);
    assert_true(t.slab32);
    float got[2 * 3 * 32];
    assert_int_equal(gpu_download(tu_gpu, t.buf, 0, got, sizeof got), T2S_OK);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 64; c++) assert_true(got[(c / 32) * 96 + r * 32 + c % 32] == (c < 40 ? w[r * 40 + c] : 0.0f));
    nn_tensor_free(tu_gpu, &t);
    float big[4] = {1.0f, -70000.0f, 0.5f, 2.0f};
    assert_int_equal(nn_tensor_from_host_slab(tu_gpu, 2, 2, big, 1, &t), T2S_E_INPUT);
}

static void test_profile_choice(void **state)
{
    /* whatever the profile picks, including the vec4 path at aligned shapes */
    for (int f = 0; f < 4; f++) {
        check_matmul(64, 96, 128, f, NN_ACT_NONE, 0, -1);
        check_matmul(33, 50, 7, f, NN_ACT_NONE, 0, -1);
    }
}

static void test_bias_act_accumulate(void **state)
{
    for (size_t v = 0; v < sizeof variants / sizeof variants[0]; v++) {
        for (int a = 0; a < 4; a++) {
            check_matmul(33, 52, 20, 0, (nn_act)a, 1, (int)variants[v]);
            check_matmul(40, 44, 36, NN_TRANS_B, (nn_act)a, 1, (int)variants[v]);
        }
        check_matmul(40, 44, 36, NN_ACCUMULATE, NN_ACT_NONE, 1, (int)variants[v]);
        check_matmul(7, 50, 33, NN_ACCUMULATE | NN_TRANS_A, NN_ACT_NONE, 0, (int)variants[v]);
    }
}

/* Strided batch: 2 x 3 heads taken from [B*T, H*D] layouts, as attention uses them. */
static void test_batched_strided(void **state)
{
    const int B = 2, H = 3, T = 9, D = 8;
    float *q = nt_rand(B * T * H * D, -1, 1, 21), *k = nt_rand(B * T * H * D, -1, 1, 22);
    float *ref = malloc(sizeof(float) * B * H * T * T);
    for (int b = 0; b < B; b++)
        for (int h = 0; h < H; h++)
            for (int i = 0; i < T; i++)
                for (int j = 0; j < T; j++) {
                    double s = 0;
                    for (int p = 0; p < D; p++)
                        s += (double)q[(b * T + i) * H * D + h * D + p] * k[(b * T + j) * H * D + h * D + p];
                    ref[((b * H + h) * T + i) * T + j] = (float)(0.5 * s);
                }
    nn_tensor tq = nt_upload2(q, B * T, H * D), tk = nt_upload2(k, B * T, H * D), ts = nt_alloc2(B * H * T, T);
    for (size_t v = 0; v < sizeof variants / sizeof variants[0]; v++) {
        gpu_seq *s = nt_seq();
        nn_gemm_desc d = {.m = T, .n = T, .k = D, .batch = B * H, .batch_inner = H,
                          .a = {&tq, H * D, T * H * D, D}, .b = {&tk, H * D, T * H * D, D},
                          .c = {&ts, T, H * T * T, T * T}, .alpha = 0.5f, .flags = NN_TRANS_B};
        nn_gemm_force_op = (int)variants[v];
        nn_gemm(s, &d);
        nn_gemm_force_op = -1;
        nt_run(s);
        float *got = nt_download(&ts);
        tu_assert_nmse("batched strided gemm", got, ref, B * H * T * T, TU_NMSE_TOL);
        free(got);
    }
    free(q), free(k), free(ref);
    nn_tensor_free(tu_gpu, &tq), nn_tensor_free(tu_gpu, &tk), nn_tensor_free(tu_gpu, &ts);
}

/* Column views (ld > cols) as inputs and output. */
static void test_strided_views(void **state)
{
    const int M = 33, K = 20, N = 12;
    float *big = nt_rand(M * 3 * K, -1, 1, 31), *w = nt_rand(K * N, -1, 1, 32), *ref = malloc(sizeof(float) * M * N);
    for (int i = 0; i < M; i++)
        for (int j = 0; j < N; j++) {
            double s = 0;
            for (int p = 0; p < K; p++) s += (double)big[i * 3 * K + K + p] * w[p * N + j];
            ref[i * N + j] = (float)s;
        }
    nn_tensor tbig = nt_upload2(big, M, 3 * K), tw = nt_upload2(w, K, N), tout = nt_alloc2(M, 2 * N);
    nn_tensor a = nn_view_cols(&tbig, K, K), c = nn_view_cols(&tout, N, N);
    gpu_seq *s = nt_seq();
    nn_matmul(s, &a, &tw, NULL, &c, 0, NN_ACT_NONE);
    nt_run(s);
    float *got = nt_download(&c);
    tu_assert_nmse("matmul on column views", got, ref, M * N, TU_NMSE_TOL);
    free(big), free(w), free(ref), free(got);
    nn_tensor_free(tu_gpu, &tbig), nn_tensor_free(tu_gpu, &tw), nn_tensor_free(tu_gpu, &tout);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shapes_all_variants), cmocka_unit_test(test_profile_choice),
        cmocka_unit_test(test_bias_act_accumulate), cmocka_unit_test(test_batched_strided),
        cmocka_unit_test(test_strided_views), cmocka_unit_test(test_f16_b),
        cmocka_unit_test(test_slab_b),
    };
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

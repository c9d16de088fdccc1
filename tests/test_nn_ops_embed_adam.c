/* Embedding gather + deterministic fixed-point scatter-add backward (bit-identical across runs,
 * vs a double reference: nmse <= 1e-7), and Adam over several recorded-once steps with lr/step in
 * a buffer vs a C loop (nmse <= 1e-7). */
#include "nn_ops_common.h"

static void test_embedding(void **state)
{
    const uint32_t V = 33, C = 7, N = 257;
    float *table = nt_rand(V * C, -1, 1, 110), *dout = nt_rand(N * C, -1, 1, 111);
    int32_t idx[257];
    t2s_rng r;
    t2s_rng_init(&r, 5);
    for (uint32_t i = 0; i < N; i++) idx[i] = (int32_t)t2s_rng_below(&r, V + 2) - 1; /* includes -1 and V: skipped */
    nn_tensor tt = nt_upload2(table, V, C), tdo = nt_upload2(dout, N, C), tout = nt_alloc2(N, C), tdt = nt_alloc2(V, C);
    nn_tensor tidx = nt_upload((const float *)idx, 1, &N);
    nn_tensor acc;
    assert_int_equal(nn_tensor_alloc_i64(tu_gpu, 2, (uint32_t[]){V, C}, &acc), T2S_OK);
    gpu_seq *s = nt_seq();
    nn_embedding_fwd(s, &tt, &tidx, &tout);
    nn_embedding_bwd(s, &tidx, &tdo, &acc, &tdt, 0);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    float *out = nt_download(&tout), *dt1 = nt_download(&tdt);
    assert_int_equal(gpu_seq_run(s), T2S_OK); /* the same recorded sequence again: bit-identical */
    float *dt2 = nt_download(&tdt);
    gpu_seq_destroy(s);
    tu_assert_no_validation_messages();
    assert_memory_equal(dt1, dt2, V * C * sizeof(float));
    float ref[257 * 7];
    double dref[33 * 7] = {0};
    float dreff[33 * 7];
    for (uint32_t i = 0; i < N; i++)
        for (uint32_t c = 0; c < C; c++) {
            int ok = idx[i] >= 0 && idx[i] < (int32_t)V;
            ref[i * C + c] = ok ? table[idx[i] * C + c] : 0;
            if (ok) dref[idx[i] * C + c] += dout[i * C + c];
        }
    for (uint32_t i = 0; i < V * C; i++) dreff[i] = (float)dref[i];
    tu_assert_nmse("embedding fwd", out, ref, N * C, TU_NMSE_TOL);
    tu_assert_nmse("embedding bwd (fixed-point scatter)", dt1, dreff, V * C, TU_NMSE_TOL);
    free(table), free(dout), free(out), free(dt1), free(dt2);
    nn_tensor *ts[] = {&tt, &tdo, &tout, &tdt, &tidx, &acc};
    for (int i = 0; i < 6; i++) nn_tensor_free(tu_gpu, ts[i]);
}

/* Many colliding adds of values of mixed magnitude: any float-atomic order would show. */
static void test_scatter_determinism(void **state)
{
    const uint32_t N = 20000, C = 3, V = 5;
    float *src = nt_rand(N * C, -1, 1, 120);
    for (uint32_t i = 0; i < N * C; i += 7) src[i] *= 1000.0f;
    int32_t *idx = malloc(4 * N);
    for (uint32_t i = 0; i < N; i++) idx[i] = (int32_t)(i * 2654435761u % V);
    nn_tensor ts = nt_upload2(src, N, C), ti = nt_upload((const float *)idx, 1, &N), to = nt_alloc2(V, C), acc;
    assert_int_equal(nn_tensor_alloc_i64(tu_gpu, 2, (uint32_t[]){V, C}, &acc), T2S_OK);
    float *runs[2];
    for (int k = 0; k < 2; k++) {
        gpu_seq *s = nt_seq();
        nn_fixed_zero(s, &acc);
        nn_fixed_scatter_add(s, &ti, &ts, &acc, NN_FIXED_SCALE);
        nn_fixed_to_float(s, &acc, NN_FIXED_SCALE, &to, 0);
        nt_run(s);
        runs[k] = nt_download(&to);
    }
    assert_memory_equal(runs[0], runs[1], V * C * sizeof(float));
    double ref[15] = {0};
    float reff[15];
    for (uint32_t i = 0; i < N; i++)
        for (uint32_t c = 0; c < C; c++) ref[idx[i] * C + c] += src[i * C + c];
    for (int i = 0; i < 15; i++) reff[i] = (float)ref[i];
    tu_assert_nmse("fixed-point scatter sum", runs[0], reff, V * C, TU_NMSE_TOL);
    free(src), free(idx), free(runs[0]), free(runs[1]);
    nn_tensor_free(tu_gpu, &ts), nn_tensor_free(tu_gpu, &ti), nn_tensor_free(tu_gpu, &to), nn_tensor_free(tu_gpu, &acc);
}

static void test_adam(void **state)
{
    const uint32_t n = 257;
    const int steps = 7;
    float *p = nt_rand(n, -1, 1, 130), *zero = calloc(n, 4), *g[7];
    float hyper[4] = {0.01f, 1, 0.5f, 3}; /* lr 0.01, t = 1, x0.5 every 3 steps */
    nn_tensor tp = nt_upload(p, 1, &n), tg = nt_upload(zero, 1, &n), tm = nt_upload(zero, 1, &n), tv = nt_upload(zero, 1, &n);
    nn_tensor th = nt_upload(hyper, 1, (uint32_t[]){4});
    gpu_seq *s = nt_seq();
    nn_adam_step(s, NULL, &th, &tp, &tg, &tm, &tv);
    nn_adam_advance(s, &th);
    double pr[257], m[257] = {0}, v[257] = {0};
    for (uint32_t i = 0; i < n; i++) pr[i] = p[i];
    for (int t = 1; t <= steps; t++) {
        g[t - 1] = nt_rand(n, -1, 1, 140 + t);
        assert_int_equal(nn_tensor_upload(tu_gpu, &tg, g[t - 1]), T2S_OK);
        assert_int_equal(gpu_seq_run(s), T2S_OK); /* recorded once, resubmitted unchanged */
        double lr = 0.01 * pow(0.5, floor((t - 1) / 3.0));
        for (uint32_t i = 0; i < n; i++) {
            m[i] = 0.9 * m[i] + 0.1 * g[t - 1][i];
            v[i] = 0.999 * v[i] + 0.001 * g[t - 1][i] * g[t - 1][i];
            pr[i] -= lr * (m[i] / (1 - pow(0.9, t))) / (sqrt(v[i] / (1 - pow(0.999, t))) + 1e-8);
        }
        free(g[t - 1]);
    }
    gpu_seq_destroy(s);
    tu_assert_no_validation_messages();
    float *got = nt_download(&tp), ref[257], *h = nt_download(&th);
    for (uint32_t i = 0; i < n; i++) ref[i] = (float)pr[i];
    tu_assert_nmse("adam after 7 steps", got, ref, n, TU_NMSE_TOL);
    assert_true(h[1] == 1.0f + steps);
    free(p), free(zero), free(got), free(h);
    nn_tensor *ts[] = {&tp, &tg, &tm, &tv, &th};
    for (int i = 0; i < 5; i++) nn_tensor_free(tu_gpu, ts[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_embedding), cmocka_unit_test(test_scatter_determinism),
                                       cmocka_unit_test(test_adam)};
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

/* Elementwise ops, copies and activations against C references (nmse <= 1e-7), activation
 * backward passes against 4-point finite differences (nmse <= NN_FD_TOL = 1e-6). */
#include "nn_ops_common.h"
#include "nn/ops_internal.h" /* nn_texel_reads */

static const uint32_t sizes[] = {1, 7, 33, 50, 257};

static void test_binary(void **state)
{
    for (size_t si = 0; si < 5; si++) {
        uint32_t n = sizes[si] * 3, nb = sizes[si];
        float *a = nt_rand(n, -2, 2, 1), *b = nt_rand(n, -2, 2, 2), *ref = malloc(4 * n + 4);
        nn_tensor ta = nt_upload(a, 1, &n), tb = nt_upload(b, 1, &n), tbr = nt_upload(b, 1, &nb);
        nn_tensor to = nt_upload(a, 1, &n);
        for (int op = 0; op < 6; op++) {
            gpu_seq *s = nt_seq();
            nn_tensor tmp = nt_upload(a, 1, &n); /* fresh y for axpy / in-place */
            switch (op) {
            case 0: nn_add(s, &ta, &tb, &to); for (uint32_t i = 0; i < n; i++) ref[i] = a[i] + b[i]; break;
            case 1: nn_mul(s, &ta, &tbr, &to); for (uint32_t i = 0; i < n; i++) ref[i] = a[i] * b[i % nb]; break;
            case 2: nn_scale(s, &ta, -0.7f, &to); for (uint32_t i = 0; i < n; i++) ref[i] = -0.7f * a[i]; break;
            case 3:
                nn_axpy(s, 0.3f, &tb, &tmp);
                nn_copy(s, &tmp, &to);
                for (uint32_t i = 0; i < n; i++) ref[i] = a[i] + 0.3f * b[i];
                break;
            case 4: /* in place, broadcast */
                nn_add(s, &tmp, &tbr, &tmp);
                nn_copy(s, &tmp, &to);
                for (uint32_t i = 0; i < n; i++) ref[i] = a[i] + b[i % nb];
                break;
            case 5: nn_copy(s, &tb, &to); for (uint32_t i = 0; i < n; i++) ref[i] = b[i]; break;
            }
            nt_run(s);
            float *got = nt_download(&to);
            tu_assert_nmse("eltwise", got, ref, n, TU_NMSE_TOL);
            free(got);
            nn_tensor_free(tu_gpu, &tmp);
        }
        free(a), free(b), free(ref);
        nn_tensor_free(tu_gpu, &ta), nn_tensor_free(tu_gpu, &tb), nn_tensor_free(tu_gpu, &tbr), nn_tensor_free(tu_gpu, &to);
    }
}

static void test_copy_2d(void **state)
{
    float *x = nt_rand(33 * 50, -1, 1, 3);
    nn_tensor tx = nt_upload2(x, 33, 50), td = nt_alloc2(33, 20);
    nn_tensor src = nn_view_cols(&tx, 7, 20);
    gpu_seq *s = nt_seq();
    nn_copy_2d(s, &src, &td);
    nt_run(s);
    float *got = nt_download(&td), ref[33 * 20];
    for (int r = 0; r < 33; r++)
        for (int c = 0; c < 20; c++) ref[r * 20 + c] = x[r * 50 + 7 + c];
    tu_assert_nmse("copy_2d", got, ref, 33 * 20, TU_NMSE_TOL);
    free(x), free(got);
    nn_tensor_free(tu_gpu, &tx), nn_tensor_free(tu_gpu, &td);
}

static double act_d(int a, double x)
{
    if (a == NN_ACT_RELU) return x > 0 ? x : 0;
    if (a == NN_ACT_TANH) return tanh(x);
    if (a == NN_ACT_QUICKGELU) return x / (1 + exp(-1.702 * x));
    return x;
}
typedef struct { int act; size_t n; } act_ctx;
static void act_fwd_ref(void *c, const double *x, double *y)
{
    act_ctx *a = c;
    for (size_t i = 0; i < a->n; i++) y[i] = act_d(a->act, x[i]);
}

static void test_activations(void **state)
{
    /* both read paths: texel views where the device allows them (llvmpipe), storage buffers */
    for (int texel = 1; texel >= 0; texel--) {
        nn_texel_reads = texel;
        for (size_t si = 0; si < 5; si++) {
            uint32_t n = sizes[si];
            float *x = nt_rand(n, -3, 3, 40 + si), *w = nt_rand(n, -1, 1, 50 + si), *ref = malloc(4 * n), *fd = malloc(4 * n);
            for (uint32_t i = 0; i < n; i++) if (fabsf(x[i]) < 0.01f) x[i] = 0.5f; /* keep relu's kink out of FD reach */
            nn_tensor tx = nt_upload(x, 1, &n), tw = nt_upload(w, 1, &n), ty = nt_upload(x, 1, &n), tdx = nt_upload(x, 1, &n);
            for (int a = 1; a <= 3; a++) {
                act_ctx c = {a, n};
                gpu_seq *s = nt_seq();
                nn_act_fwd(s, (nn_act)a, &tx, &ty);
                nn_act_bwd(s, (nn_act)a, a == NN_ACT_QUICKGELU ? &tx : &ty, &tw, &tdx, 0);
                nt_run(s);
                float *y = nt_download(&ty), *dx = nt_download(&tdx);
                nt_ref(act_fwd_ref, &c, x, n, ref, n);
                tu_assert_nmse("act fwd", y, ref, n, TU_NMSE_TOL);
                nt_fd_grad(act_fwd_ref, &c, x, n, w, n, 1e-3, fd);
                tu_assert_nmse("act bwd vs finite differences", dx, fd, n, NN_FD_TOL);
                free(y), free(dx);
            }
            free(x), free(w), free(ref), free(fd);
            nn_tensor_free(tu_gpu, &tx), nn_tensor_free(tu_gpu, &tw), nn_tensor_free(tu_gpu, &ty), nn_tensor_free(tu_gpu, &tdx);
        }
    }
    nn_texel_reads = 1;
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_binary), cmocka_unit_test(test_copy_2d),
                                       cmocka_unit_test(test_activations)};
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

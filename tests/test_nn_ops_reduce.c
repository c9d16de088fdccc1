/* Reductions (sum, mean, column sums, row L2 norm, cosine similarity): forward vs C reference
 * (nmse <= 1e-7), backward vs 4-point finite differences (nmse <= NN_FD_TOL = 1e-6). */
#include "nn_ops_common.h"

typedef struct { uint32_t rows, cols, b_rows; int kind; const float *other; } rc;
/* kind 0 sum, 1 mean, 2 col sums, 3 row l2, 4 cosine wrt a (b = other), 5 cosine wrt b (a = other) */
static void red_ref(void *c_, const double *x, double *y)
{
    rc *c = c_;
    uint32_t R = c->rows, C = c->cols;
    if (c->kind <= 1) {
        double s = 0;
        for (size_t i = 0; i < (size_t)R * C; i++) s += x[i];
        y[0] = c->kind ? s / ((double)R * C) : s;
    } else if (c->kind == 2) {
        for (uint32_t j = 0; j < C; j++) { double s = 0; for (uint32_t r = 0; r < R; r++) s += x[r * C + j]; y[j] = s; }
    } else if (c->kind == 3) {
        for (uint32_t r = 0; r < R; r++) { double s = 0; for (uint32_t j = 0; j < C; j++) s += x[r * C + j] * x[r * C + j]; y[r] = sqrt(s); }
    } else {
        for (uint32_t r = 0; r < R; r++) {
            double ab = 0, aa = 0, bb = 0;
            for (uint32_t j = 0; j < C; j++) {
                uint32_t br = c->b_rows == 1 ? 0 : r;
                double a = c->kind == 4 ? x[r * C + j] : c->other[r * C + j];
                double b = c->kind == 4 ? c->other[br * C + j] : x[br * C + j];
                ab += a * b, aa += a * a, bb += b * b;
            }
            y[r] = ab / (fmax(sqrt(aa), 1e-8) * fmax(sqrt(bb), 1e-8));
        }
    }
}

static void test_reductions(void **state)
{
    static const uint32_t shapes[][2] = {{1, 1}, {7, 7}, {33, 50}, {2, 257}, {257, 3}};
    for (size_t k = 0; k < 5; k++) {
        uint32_t R = shapes[k][0], C = shapes[k][1], n = R * C;
        float *x = nt_rand(n, -1, 2, 80 + k), *ref = malloc(4 * n + 4), *fd = malloc(4 * n + 4);
        float *w = nt_rand(n > 1 ? n : 1, -1, 1, 81);
        nn_tensor tx = nt_upload2(x, R, C), tout = nt_alloc2(1, n), tdx = nt_alloc2(R, C), tw = nt_upload2(w, 1, R > C ? R : C);
        for (int kind = 0; kind <= 3; kind++) {
            rc c = {R, C, 0, kind, NULL};
            uint32_t ny = kind <= 1 ? 1 : kind == 2 ? C : R;
            nn_tensor o = nn_view_rows(&tout, 0, 1);
            o = nn_reshape_2d(&(nn_tensor){o.buf, o.off, ny, 2, {1, ny}}, 1, ny);
            nn_tensor wv = nn_reshape_2d(&(nn_tensor){tw.buf, tw.off, ny, 2, {1, ny}}, 1, ny);
            gpu_seq *s = nt_seq();
            if (kind <= 1) { nn_reduce_fwd(s, (nn_reduce)kind, &tx, &o); nn_reduce_bwd(s, (nn_reduce)kind, &wv, &tdx, 0); }
            else if (kind == 2) nn_sum_rows(s, &tx, &o, 0);
            else { nn_l2norm_fwd(s, &tx, &o); nn_l2norm_bwd(s, &tx, &o, &wv, &tdx); }
            nt_run(s);
            float *y = nt_download(&o);
            nt_ref(red_ref, &c, x, n, ref, ny);
            tu_assert_nmse("reduction fwd", y, ref, ny, TU_NMSE_TOL);
            if (kind != 2) {
                float *dx = nt_download(&tdx);
                nt_fd_grad(red_ref, &c, x, n, w, ny, 1e-3, fd);
                tu_assert_nmse("reduction bwd vs finite differences", dx, fd, n, NN_FD_TOL);
                free(dx);
            }
            free(y);
        }
        free(x), free(ref), free(fd), free(w);
        nn_tensor_free(tu_gpu, &tx), nn_tensor_free(tu_gpu, &tout), nn_tensor_free(tu_gpu, &tdx), nn_tensor_free(tu_gpu, &tw);
    }
}

static void test_cosine(void **state)
{
    static const uint32_t shapes[][3] = {{1, 7, 1}, {7, 33, 7}, {33, 50, 1}, {3, 257, 3}};
    for (size_t k = 0; k < 4; k++) {
        uint32_t R = shapes[k][0], C = shapes[k][1], BR = shapes[k][2];
        float *a = nt_rand(R * C, -1, 1, 90 + k), *b = nt_rand(BR * C, -1, 1, 91 + k), *w = nt_rand(R, -1, 1, 92);
        float *ref = malloc(4 * R), *fa = malloc(4 * R * C), *fb = malloc(4 * BR * C);
        nn_tensor ta = nt_upload2(a, R, C), tb = nt_upload2(b, BR, C), tw = nt_upload2(w, 1, R);
        nn_tensor to = nt_alloc2(1, R), tda = nt_alloc2(R, C), tdb = nt_alloc2(BR, C);
        gpu_seq *s = nt_seq();
        nn_cosine_fwd(s, &ta, &tb, &to);
        nn_cosine_bwd(s, &ta, &tb, &tw, &tda, &tdb);
        nt_run(s);
        float *y = nt_download(&to), *da = nt_download(&tda), *db = nt_download(&tdb);
        rc c = {R, C, BR, 4, b};
        nt_ref(red_ref, &c, a, R * C, ref, R);
        tu_assert_nmse("cosine fwd", y, ref, R, TU_NMSE_TOL);
        nt_fd_grad(red_ref, &c, a, R * C, w, R, 1e-3, fa);
        tu_assert_nmse("cosine da vs finite differences", da, fa, R * C, NN_FD_TOL);
        rc cb = {R, C, BR, 5, a};
        nt_fd_grad(red_ref, &cb, b, BR * C, w, R, 1e-3, fb);
        tu_assert_nmse("cosine db vs finite differences", db, fb, BR * C, NN_FD_TOL);
        free(a), free(b), free(w), free(ref), free(fa), free(fb), free(y), free(da), free(db);
        nn_tensor *ts[] = {&ta, &tb, &tw, &to, &tda, &tdb};
        for (int i = 0; i < 6; i++) nn_tensor_free(tu_gpu, ts[i]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_reductions), cmocka_unit_test(test_cosine)};
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

/* LayerNorm and row softmax: forward vs C reference (nmse <= 1e-7), backward vs 4-point finite
 * differences (nmse <= NN_FD_TOL = 1e-6), odd shapes. */
#include "nn_ops_common.h"
#include "nn/ops_internal.h" /* nn_texel_reads */

typedef struct { uint32_t rows, cols; const float *g, *b; } ln_ctx;
static void ln_ref(void *c_, const double *x, double *y)
{
    ln_ctx *c = c_;
    for (uint32_t r = 0; r < c->rows; r++) {
        const double *xr = x + (size_t)r * c->cols;
        double mu = 0, v = 0;
        for (uint32_t i = 0; i < c->cols; i++) mu += xr[i];
        mu /= c->cols;
        for (uint32_t i = 0; i < c->cols; i++) v += (xr[i] - mu) * (xr[i] - mu);
        double rs = 1 / sqrt(v / c->cols + 1e-5);
        for (uint32_t i = 0; i < c->cols; i++) y[(size_t)r * c->cols + i] = (xr[i] - mu) * rs * c->g[i] + c->b[i];
    }
}
/* loss as a function of gamma (x fixed) */
typedef struct { ln_ctx *c; const float *x; int which; } lnw_ctx;
static void ln_ref_w(void *c_, const double *p, double *y)
{
    lnw_ctx *c = c_;
    size_t n = (size_t)c->c->rows * c->c->cols;
    float *g = malloc(4 * c->c->cols);
    for (uint32_t i = 0; i < c->c->cols; i++) g[i] = (float)p[i];
    double *x = malloc(8 * n);
    for (size_t i = 0; i < n; i++) x[i] = c->x[i];
    ln_ctx cc = *c->c;
    /* exact in double: feed p through as gamma/beta without rounding */
    for (uint32_t r = 0; r < cc.rows; r++) {
        double mu = 0, v = 0;
        for (uint32_t i = 0; i < cc.cols; i++) mu += x[r * cc.cols + i];
        mu /= cc.cols;
        for (uint32_t i = 0; i < cc.cols; i++) v += (x[r * cc.cols + i] - mu) * (x[r * cc.cols + i] - mu);
        double rs = 1 / sqrt(v / cc.cols + 1e-5);
        for (uint32_t i = 0; i < cc.cols; i++) {
            double xh = (x[r * cc.cols + i] - mu) * rs;
            y[r * cc.cols + i] = c->which == 0 ? xh * p[i] + cc.b[i] : xh * cc.g[i] + p[i];
        }
    }
    free(g), free(x);
}

static void test_layernorm(void **state)
{
    static const uint32_t shapes[][2] = {{1, 7}, {7, 33}, {33, 50}, {3, 257}, {50, 1}};
    /* both read paths: texel views where the device allows them (llvmpipe), storage buffers */
    for (int texel = 1; texel >= 0; texel--) {
        nn_texel_reads = texel;
        for (size_t k = 0; k < 5; k++) {
            uint32_t R = shapes[k][0], C = shapes[k][1], n = R * C;
            float *x = nt_rand(n, -2, 3, 60 + k), *g = nt_rand(C, 0.5f, 1.5f, 61), *b = nt_rand(C, -1, 1, 62);
            float *w = nt_rand(n, -1, 1, 63), *ref = malloc(4 * n), *fd = malloc(4 * n);
            ln_ctx c = {R, C, g, b};
            nn_tensor tx = nt_upload2(x, R, C), tg = nt_upload(g, 1, &C), tb = nt_upload(b, 1, &C), tw = nt_upload2(w, R, C);
            nn_tensor ty = nt_alloc2(R, C), tdx = nt_alloc2(R, C), tm = nt_alloc2(1, R), trs = nt_alloc2(1, R);
            nn_tensor tdg = nt_alloc2(1, C), tdb = nt_alloc2(1, C);
            gpu_seq *s = nt_seq();
            nn_layernorm_fwd(s, &tx, &tg, &tb, &ty, &tm, &trs);
            nn_layernorm_bwd(s, &tx, &tg, &tm, &trs, &tw, &tdx, &tdg, &tdb, 0);
            nt_run(s);
            float *y = nt_download(&ty), *dx = nt_download(&tdx), *dg = nt_download(&tdg), *db = nt_download(&tdb);
            nt_ref(ln_ref, &c, x, n, ref, n);
            tu_assert_nmse("layernorm fwd", y, ref, n, TU_NMSE_TOL);
            if (C > 1) { /* C = 1: y = beta whatever x, dx = 0 exactly: FD is 0 too (nmse of zeros skipped) */
                nt_fd_grad(ln_ref, &c, x, n, w, n, 1e-3, fd);
                tu_assert_nmse("layernorm dx vs finite differences", dx, fd, n, NN_FD_TOL);
                lnw_ctx cw = {&c, x, 0};
                float *fdg = malloc(4 * C);
                nt_fd_grad(ln_ref_w, &cw, g, C, w, n, 1e-3, fdg);
                tu_assert_nmse("layernorm dgamma vs finite differences", dg, fdg, C, NN_FD_TOL);
                cw.which = 1;
                nt_fd_grad(ln_ref_w, &cw, b, C, w, n, 1e-3, fdg);
                tu_assert_nmse("layernorm dbeta vs finite differences", db, fdg, C, NN_FD_TOL);
                free(fdg);
            }
            free(x), free(g), free(b), free(w), free(ref), free(fd), free(y), free(dx), free(dg), free(db);
            nn_tensor *ts[] = {&tx, &tg, &tb, &tw, &ty, &tdx, &tm, &trs, &tdg, &tdb};
            for (int i = 0; i < 10; i++) nn_tensor_free(tu_gpu, ts[i]);
        }
    }
    nn_texel_reads = 1;
}

typedef struct { uint32_t rows, cols, causal; float scale; } sm_ctx;
static void sm_ref(void *c_, const double *x, double *y)
{
    sm_ctx *c = c_;
    for (uint32_t r = 0; r < c->rows; r++) {
        uint32_t lim = c->causal ? (r % c->causal) + 1 : c->cols;
        if (lim > c->cols) lim = c->cols;
        double mx = -1e300, s = 0;
        for (uint32_t i = 0; i < lim; i++) mx = fmax(mx, c->scale * x[r * c->cols + i]);
        for (uint32_t i = 0; i < lim; i++) s += exp(c->scale * x[r * c->cols + i] - mx);
        for (uint32_t i = 0; i < c->cols; i++)
            y[r * c->cols + i] = i < lim ? exp(c->scale * x[r * c->cols + i] - mx) / s : 0;
    }
}

static void test_softmax(void **state)
{
    static const uint32_t shapes[][3] = {{1, 1, 0}, {7, 7, 7}, {33, 50, 0}, {2 * 50, 50, 50}, {3, 257, 0}};
    for (size_t k = 0; k < 5; k++) {
        uint32_t R = shapes[k][0], C = shapes[k][1], n = R * C;
        sm_ctx c = {R, C, shapes[k][2], 0.8f};
        float *x = nt_rand(n, -4, 4, 70 + k), *w = nt_rand(n, -1, 1, 71), *ref = malloc(4 * n), *fd = malloc(4 * n);
        nn_tensor tx = nt_upload2(x, R, C), tw = nt_upload2(w, R, C), ty = nt_alloc2(R, C), tdx = nt_alloc2(R, C);
        gpu_seq *s = nt_seq();
        nn_softmax_fwd(s, &tx, c.scale, c.causal, &ty);
        nn_softmax_bwd(s, &ty, &tw, c.scale, &tdx);
        nt_run(s);
        float *y = nt_download(&ty), *dx = nt_download(&tdx);
        nt_ref(sm_ref, &c, x, n, ref, n);
        tu_assert_nmse("softmax fwd", y, ref, n, TU_NMSE_TOL);
        if (C > 1 && n <= 5000) {
            nt_fd_grad(sm_ref, &c, x, n, w, n, 1e-3, fd);
            tu_assert_nmse("softmax bwd vs finite differences", dx, fd, n, NN_FD_TOL);
        }
        free(x), free(w), free(ref), free(fd), free(y), free(dx);
        nn_tensor_free(tu_gpu, &tx), nn_tensor_free(tu_gpu, &tw), nn_tensor_free(tu_gpu, &ty), nn_tensor_free(tu_gpu, &tdx);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_layernorm), cmocka_unit_test(test_softmax)};
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

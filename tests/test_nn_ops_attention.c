/* Multi-head attention on a fused QKV activation (strided column views), causal and not,
 * through both implementations (the fused kernels for head dim 64, the gemm + softmax path):
 * forward vs C reference (nmse <= 1e-7), dq/dk/dv vs 4-point finite differences
 * (nmse <= NN_FD_TOL = 1e-6); on an 8-lane shuffle device (llvmpipe) the fused kernels must
 * take the head-dim-64 shapes. */
#include <stdio.h>

#include "nn_ops_common.h"
#include "nn/ops_internal.h" /* nn_profile, nn_attention_impl */

typedef struct { uint32_t B, T, H, D; int causal; const float *qkv; int wrt; } at_ctx;
/* y = attention output [B*T, H*D] as a function of q (wrt 0), k (1) or v (2), given as x [B*T, H*D] */
static void at_ref(void *c_, const double *x, double *y)
{
    at_ctx *c = c_;
    uint32_t W = c->H * c->D, L = 3 * W;
    double sc = 1 / sqrt((double)c->D), *p = malloc(sizeof(double) * c->T);
#define QKV(which, row, col) (c->wrt == (which) ? x[(row) * W + (col)] : (double)c->qkv[(row) * L + (which) * W + (col)])
    for (uint32_t b = 0; b < c->B; b++)
        for (uint32_t h = 0; h < c->H; h++)
            for (uint32_t i = 0; i < c->T; i++) {
                uint32_t lim = c->causal ? i + 1 : c->T;
                double mx = -1e300, s = 0;
                for (uint32_t j = 0; j < lim; j++) {
                    double d = 0;
                    for (uint32_t e = 0; e < c->D; e++) d += QKV(0, b * c->T + i, h * c->D + e) * QKV(1, b * c->T + j, h * c->D + e);
                    p[j] = d * sc;
                    mx = fmax(mx, p[j]);
                }
                for (uint32_t j = 0; j < lim; j++) s += (p[j] = exp(p[j] - mx));
                for (uint32_t e = 0; e < c->D; e++) {
                    double o = 0;
                    for (uint32_t j = 0; j < lim; j++) o += p[j] / s * QKV(2, b * c->T + j, h * c->D + e);
                    y[(b * c->T + i) * W + h * c->D + e] = o;
                }
            }
#undef QKV
    free(p);
}

static void check(uint32_t B, uint32_t T, uint32_t H, uint32_t D, int causal, int fused)
{
    nn_attention_impl = fused ? NN_ATTN_FUSED : NN_ATTN_GEMM; /* fused also under T2S_PROFILE_KIND=gpu */
    uint32_t W = H * D, N = B * T;
    float *qkv = nt_rand(N * 3 * W, -1, 1, 100 + T), *w = nt_rand(N * W, -1, 1, 101);
    nn_tensor tqkv = nt_upload2(qkv, N, 3 * W), tdo = nt_upload2(w, N, W), tout = nt_alloc2(N, W);
    nn_tensor tdqkv = nt_alloc2(N, 3 * W), tp = nt_alloc2(B * H * T, T), tdp = nt_alloc2(B * H * T, T);
    nn_tensor q = nn_view_cols(&tqkv, 0, W), k = nn_view_cols(&tqkv, W, W), v = nn_view_cols(&tqkv, 2 * W, W);
    nn_tensor dq = nn_view_cols(&tdqkv, 0, W), dk = nn_view_cols(&tdqkv, W, W), dv = nn_view_cols(&tdqkv, 2 * W, W);
    nn_attn_shape sh = {B, T, H, D, causal};
    gpu_seq *s = nt_seq();
    if (fused) { /* the fused kernels must take this shape on an 8-lane shuffle device (llvmpipe) */
        const gpu_profile *prof = nn_profile(s);
        int expect = D == 64 && prof->subgroup_shuffle && prof->subgroup_size == 8;
        gpu_seq *probe = nt_seq();
        assert_int_equal(nn_attention_fused_fwd(probe, &sh, &q, &k, &v, &tp, &tout), expect);
        gpu_seq_destroy(probe);
        if (D == 64 && !expect) fprintf(stderr, "note: fused attention does not run here (head dim %u, subgroup %u)\n", D,
                             prof->subgroup_size);
    }
    nn_attention_fwd(s, &sh, &q, &k, &v, &tp, &tout);
    nn_attention_bwd(s, &sh, &q, &k, &v, &tp, &tdo, &tdp, &dq, &dk, &dv);
    nt_run(s);
    float *out = nt_download(&tout), *ref = malloc(4 * N * W), *x = malloc(4 * N * W), *fd = malloc(4 * N * W);
    at_ctx c = {B, T, H, D, causal, qkv, 0};
    for (uint32_t r = 0; r < N; r++) memcpy(x + r * W, qkv + r * 3 * W, 4 * W);
    nt_ref(at_ref, &c, x, N * W, ref, N * W);
    tu_assert_nmse("attention fwd", out, ref, N * W, TU_NMSE_TOL);
    nn_tensor *grads[3] = {&dq, &dk, &dv};
    static const char *names[3] = {"attention dq vs finite differences", "attention dk vs finite differences",
                                   "attention dv vs finite differences"};
    for (int which = 0; which < 3; which++) {
        c.wrt = which;
        for (uint32_t r = 0; r < N; r++) memcpy(x + r * W, qkv + r * 3 * W + which * W, 4 * W);
        nt_fd_grad(at_ref, &c, x, N * W, w, N * W, 1e-3, fd);
        float *g = nt_download(grads[which]);
        tu_assert_nmse(names[which], g, fd, N * W, NN_FD_TOL);
        free(g);
    }
    free(qkv), free(w), free(out), free(ref), free(x), free(fd);
    nn_tensor *ts[] = {&tqkv, &tdo, &tout, &tdqkv, &tp, &tdp};
    for (int i = 0; i < 6; i++) nn_tensor_free(tu_gpu, ts[i]);
    nn_attention_impl = NN_ATTN_AUTO;
}

static void test_attention(void **state)
{
    for (int fused = 1; fused >= 0; fused--) {
        check(1, 1, 1, 4, 0, fused);
        check(2, 7, 2, 8, 1, fused);   /* text-tower style causal */
        check(1, 50, 2, 4, 0, fused);  /* image tower sequence length */
        check(2, 9, 3, 5, 0, fused);   /* odd head dim */
        check(1, 20, 2, 64, 0, fused); /* CLIP's head dim: the fused kernels, 3 row blocks, edge lanes */
        check(2, 9, 1, 64, 1, fused);  /* fused, causal */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_attention)};
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

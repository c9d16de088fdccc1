/* Binding without VK_KHR_push_descriptor: with T2S_DESCRIPTORS=sets every dispatch gets a
 * descriptor set from its sequence's pools (written through an update template). The same
 * program on the same device gives the same bytes both ways: a representative set of ops
 * (storage and texel bindings, every matmul kernel, fused attention and its backward, the
 * fixed-point scatter, a sequence of more dispatches than one pool holds, resubmitted and
 * re-recorded), and a tiny stylize of the demo. The validation layer stays silent on both. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "nn/ops.h"
#include "nn/ops_internal.h" /* nn_gemm_force_op, nn_attention_impl */
#include "testutil.h"

static gpu_ctx *create(const char *descriptors)
{
    gpu_options opt = {.validate = 1, .profile = -1, .descriptors = descriptors};
    if (getenv("T2S_VALIDATE") && !strcmp(getenv("T2S_VALIDATE"), "0")) opt.validate = 0;
    gpu_ctx *g = NULL;
    if (gpu_create(&opt, &g) != T2S_OK) fail_msg("gpu_create(descriptors=%s): %s", descriptors, t2s_last_error());
    return g;
}

static nn_tensor up2(gpu_ctx *g, uint32_t r, uint32_t c, uint64_t seed)
{
    float *x = malloc((size_t)r * c * sizeof *x);
    tu_fill_uniform(x, (size_t)r * c, -1, 1, seed);
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host(g, 2, (uint32_t[]){r, c}, x, &t), T2S_OK);
    free(x);
    return t;
}

static nn_tensor alloc2(gpu_ctx *g, uint32_t r, uint32_t c)
{
    nn_tensor t;
    assert_int_equal(nn_tensor_alloc_2d(g, r, c, &t), T2S_OK);
    return t;
}

enum { N_OUT = 12, N_IOTA = 300 };
typedef struct program {
    nn_tensor a, b, bias, c[5], x, gamma, beta, y, mean, rstd, sm, qkv, dout, att, probs, dprobs, dqkv, idx, src, acc,
        scat;
    gpu_buf iota;
} program;

typedef struct { uint32_t n; float step; } iota_push;

static void record(gpu_seq *s, program *p)
{
    static const gpu_op kernels[5] = {GPU_OP_nn_matmul_cpu, GPU_OP_nn_matmul_cpu4t, GPU_OP_nn_matmul_cpu4v,
                                      GPU_OP_nn_matmul_cpu4v5, GPU_OP_nn_matmul_gpu};
    for (int k = 0; k < 5; k++) { /* storage-buffer and texel-buffer bindings, specialisation constants */
        nn_gemm_force_op = (int)kernels[k];
        nn_matmul(s, &p->a, &p->b, &p->bias, &p->c[k], 0, NN_ACT_QUICKGELU);
    }
    nn_gemm_force_op = -1;
    nn_layernorm_fwd(s, &p->x, &p->gamma, &p->beta, &p->y, &p->mean, &p->rstd);
    nn_softmax_fwd(s, &p->y, 0.5f, 0, &p->sm);
    const uint32_t W = 128;
    nn_tensor q = nn_view_cols(&p->qkv, 0, W), k = nn_view_cols(&p->qkv, W, W), v = nn_view_cols(&p->qkv, 2 * W, W);
    nn_tensor dq = nn_view_cols(&p->dqkv, 0, W), dk = nn_view_cols(&p->dqkv, W, W), dv = nn_view_cols(&p->dqkv, 2 * W, W);
    nn_attn_shape sh = {1, 20, 2, 64, 1};
    nn_attention_impl = NN_ATTN_FUSED; /* the fused kernels where the device has them, else the gemms */
    nn_attention_fwd(s, &sh, &q, &k, &v, &p->probs, &p->att);
    nn_attention_bwd(s, &sh, &q, &k, &v, &p->probs, &p->dout, &p->dprobs, &dq, &dk, &dv);
    nn_attention_impl = NN_ATTN_AUTO;
    nn_fixed_zero(s, &p->acc);
    nn_fixed_scatter_add(s, &p->idx, &p->src, &p->acc, NN_FIXED_SCALE);
    nn_fixed_to_float(s, &p->acc, NN_FIXED_SCALE, &p->scat, 0);
    /* more dispatches than the first descriptor pool has sets (64): the pools grow */
    for (uint32_t i = 0; i < N_IOTA; i++) {
        gpu_buf b = gpu_view(p->iota, (uint64_t)i * 256, 256);
        iota_push pc = {64, (float)i};
        gpu_cmd_dispatch(s, GPU_OP_fill_iota, &b, 1, &pc, sizeof pc, 64, 1, 1);
    }
}

/* All outputs one after the other, as bytes */
static unsigned char *results(gpu_ctx *g, program *p, size_t *n)
{
    nn_tensor *outs[N_OUT] = {&p->c[0], &p->c[1], &p->c[2], &p->c[3], &p->c[4], &p->y, &p->sm, &p->att, &p->dqkv,
                              &p->scat, &p->mean, &p->rstd};
    size_t total = (size_t)N_IOTA * 256;
    for (int i = 0; i < N_OUT; i++) total += nn_numel(outs[i]) * 4;
    unsigned char *buf = malloc(total), *at = buf;
    for (int i = 0; i < N_OUT; i++) {
        assert_int_equal(nn_tensor_download(g, outs[i], (float *)at), T2S_OK);
        at += nn_numel(outs[i]) * 4;
    }
    assert_int_equal(gpu_download(g, p->iota, 0, at, (uint64_t)N_IOTA * 256), T2S_OK);
    *n = total;
    return buf;
}

/* Runs the program: recorded once, submitted three times (the sets stay valid for the
 * sequence's life), re-recorded into the same sequence (its pools reset and reused) and run
 * again; every run gives the same bytes. Returns them. */
static unsigned char *run_program(gpu_ctx *g, size_t *n)
{
    program p;
    memset(&p, 0, sizeof p);
    p.a = up2(g, 70, 48, 1), p.b = up2(g, 48, 40, 2), p.bias = up2(g, 1, 40, 3);
    for (int k = 0; k < 5; k++) p.c[k] = alloc2(g, 70, 40);
    p.x = up2(g, 50, 96, 4), p.gamma = up2(g, 1, 96, 5), p.beta = up2(g, 1, 96, 6);
    p.y = alloc2(g, 50, 96), p.mean = alloc2(g, 1, 50), p.rstd = alloc2(g, 1, 50), p.sm = alloc2(g, 50, 96);
    p.qkv = up2(g, 20, 384, 7), p.dout = up2(g, 20, 128, 8);
    p.att = alloc2(g, 20, 128), p.probs = alloc2(g, 40, 20), p.dprobs = alloc2(g, 40, 20), p.dqkv = alloc2(g, 20, 384);
    int32_t idx[100];
    for (int i = 0; i < 100; i++) idx[i] = (int32_t)((i * 2654435761u) % 30);
    assert_int_equal(nn_tensor_from_host(g, 1, (uint32_t[]){100}, (const float *)idx, &p.idx), T2S_OK);
    p.src = up2(g, 100, 16, 9), p.scat = alloc2(g, 30, 16);
    assert_int_equal(nn_tensor_alloc_i64(g, 2, (uint32_t[]){30, 16}, &p.acc), T2S_OK);
    assert_int_equal(gpu_alloc(g, (uint64_t)N_IOTA * 256, &p.iota), T2S_OK);

    gpu_seq *s;
    assert_int_equal(gpu_seq_create(g, &s), T2S_OK);
    record(s, &p);
    unsigned char *first = NULL;
    size_t n_first = 0;
    for (int round = 0; round < 4; round++) {
        if (round == 3) { /* re-record: the pools of the first recording are reset and reused */
            assert_int_equal(gpu_seq_reset(s), T2S_OK);
            record(s, &p);
        }
        assert_int_equal(gpu_fill(g, p.iota, 0x7fc00000u), T2S_OK); /* NaN: every run writes it anew */
        assert_int_equal(gpu_seq_run(s), T2S_OK);
        size_t nb;
        unsigned char *bytes = results(g, &p, &nb);
        if (!first) first = bytes, n_first = nb;
        else {
            assert_int_equal(nb, n_first);
            if (memcmp(bytes, first, nb)) fail_msg("submission %d differs from the first", round + 1);
            free(bytes);
        }
    }
    gpu_seq_destroy(s);
    nn_tensor *ts[] = {&p.a, &p.b, &p.bias, &p.c[0], &p.c[1], &p.c[2], &p.c[3], &p.c[4], &p.x, &p.gamma, &p.beta,
                       &p.y, &p.mean, &p.rstd, &p.sm, &p.qkv, &p.dout, &p.att, &p.probs, &p.dprobs, &p.dqkv, &p.idx,
                       &p.src, &p.acc, &p.scat};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++) nn_tensor_free(g, ts[i]);
    gpu_free(g, &p.iota);
    *n = n_first;
    return first;
}

static void test_ops_same_bytes_push_and_sets(void **state)
{
    gpu_ctx *sets = create("sets");
    assert_false(gpu_get_profile(sets)->push_descriptors);
    size_t n_sets, n_push;
    unsigned char *by_sets = run_program(sets, &n_sets);
    /* the iota rows, against their definition */
    const float *iota = (const float *)(by_sets + n_sets - (size_t)N_IOTA * 256);
    for (uint32_t i = 0; i < N_IOTA; i++)
        for (uint32_t j = 0; j < 64; j++)
            if (iota[i * 64 + j] != (float)i * (float)j) fail_msg("iota row %u element %u: %g", i, j, iota[i * 64 + j]);
    assert_int_equal(gpu_validation_messages(sets), 0);
    gpu_destroy(sets);

    gpu_options probe = {.validate = 0, .profile = 0, .descriptors = "push"};
    gpu_ctx *push = NULL;
    if (gpu_create(&probe, &push) != T2S_OK) {
        tu_skip_note(0, "the device has no VK_KHR_push_descriptor: nothing to compare the sets with (%s)", t2s_last_error());
        free(by_sets);
        return;
    }
    gpu_destroy(push);
    push = create("push");
    assert_true(gpu_get_profile(push)->push_descriptors);
    unsigned char *by_push = run_program(push, &n_push);
    assert_int_equal(gpu_validation_messages(push), 0);
    gpu_destroy(push);
    assert_int_equal(n_sets, n_push);
    for (size_t i = 0; i < n_sets; i++)
        if (by_sets[i] != by_push[i]) fail_msg("descriptor sets and push descriptors differ at byte %zu of %zu", i, n_sets);
    free(by_sets);
    free(by_push);
}

/* The environment variable, as the tool reads it */
static void test_env_selects_binding(void **state)
{
    const char *old = getenv("T2S_DESCRIPTORS");
    char *saved = old ? strdup(old) : NULL;
    gpu_options opt = {.validate = 0, .profile = 0};
    gpu_ctx *g = NULL;
    setenv("T2S_DESCRIPTORS", "sets", 1);
    assert_int_equal(gpu_create(&opt, &g), T2S_OK);
    assert_false(gpu_get_profile(g)->push_descriptors);
    gpu_destroy(g);
    setenv("T2S_DESCRIPTORS", "bogus", 1);
    assert_int_equal(gpu_create(&opt, &g), T2S_E_USAGE);
    assert_non_null(strstr(t2s_last_error(), "T2S_DESCRIPTORS=bogus"));
    if (saved) setenv("T2S_DESCRIPTORS", saved, 1);
    else unsetenv("T2S_DESCRIPTORS");
    free(saved);
}

static void test_tiny_stylize_same_bytes(void **state)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return; }
    char tmp[512], args[4096], out[2][700], err[4096];
    tu_tmpdir(tmp, sizeof tmp);
    static const char *env[2] = {NULL, "T2S_DESCRIPTORS=sets"}; /* the default: push where the device has it */
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/run_%s", tmp, k ? "sets" : "push");
        snprintf(args, sizeof args,
                 "stylize %s/assets/demo/scene.json --target %s/assets/demo/target.png --style mid-century --preset tiny "
                 "--seed 7 --out %s", T2S_SOURCE_DIR, T2S_SOURCE_DIR, out[k]);
        int rc = tu_run_tool(env[k], args, err, sizeof err);
        if (rc != 0) fail_msg("stylize with %s failed (%d): %s", k ? env[k] : "the default binding", rc, err);
        /* T2S_VALIDATE=1 (the test environment): a validation message would have made it exit 1 */
        assert_null(strstr(err, "vulkan validation"));
    }
    char a[800], b[800], *x, *y;
    size_t nx, ny;
    snprintf(a, sizeof a, "%s/scene.glb", out[0]);
    snprintf(b, sizeof b, "%s/scene.glb", out[1]);
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    assert_int_equal(t2s_read_file(b, &y, &ny), T2S_OK);
    if (nx != ny || memcmp(x, y, nx)) fail_msg("scene.glb differs between push descriptors and descriptor sets");
    free(x), free(y);
    tu_rmtree(tmp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ops_same_bytes_push_and_sets),
        cmocka_unit_test(test_env_selects_binding),
        cmocka_unit_test(test_tiny_stylize_same_bytes),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* Descriptors of matmul / gemm (tests/op_harness/op_harness.h), one per kernel variant and
 * weight storage: every variant (the profile picks one; the others are forced with
 * nn_gemm_force_op so lavapipe also checks the GPU kernel; a forced variant a shape cannot use
 * falls back as in nn_gemm), every transpose mode, odd shapes (1, 7, 33, 50, 257), bias +
 * activations, accumulation, B as fp16 and in 32-column slabs, strided batches and column views.
 * cpu4t / cpu4v / cpu4v5 / cpu4vi / cpu4vi5 / cpul stand for their 16-lane builds on a 16-lane device (nn_gemm picks by subgroup
 * size; the test_nn_ops_matmul_lanes16 ctest entry runs these descriptors at 16 lanes).
 * Backward: matmul has no backward op of its own (a gradient is a matmul with other transposes);
 * the plain descriptors check dA and dB made that way, with the same variant forced, against
 * finite differences on the shapes small enough for them (the others: fwd_only). */
#include <math.h>
#include <string.h>

#include "core/half.h"
#include "nn/ops_internal.h" /* nn_gemm_force_op */
#include "op_harness.h"
#include "testutil.h"

/* c->mode: NN_TRANS_A | NN_TRANS_B | NN_ACCUMULATE, the activation in bits 4-5, a bias */
#define MM_ACT(a) ((uint32_t)(a) << 4)
#define MM_BIAS 0x100u
#define MM_FLAGS(c) ((int)((c)->mode & 7u))
#define MM_ACT_OF(c) ((nn_act)(((c)->mode >> 4) & 3u))

/* desc->param: the variant forced (-1: the profile's pick) and how B is stored */
enum { MM_PLAIN = 0, MM_HALF = 1, MM_SLAB = 2 };
typedef struct mm_param {
    int force;
    int storage;
} mm_param;

/* rows x cols = M x N, extra = K. in: A, B (stored as the transposes say), bias [N], C0 [M, N]
 * (C starts as C0: accumulating cases add to it, the others must overwrite it). */
static void mm_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    uint32_t m = c->rows, n = c->cols, k = c->extra;
    in[0] = c->mode & NN_TRANS_A ? (oh_shape){k, m} : (oh_shape){m, k};
    in[1] = c->mode & NN_TRANS_B ? (oh_shape){n, k} : (oh_shape){k, n};
    in[2] = (oh_shape){1, n};
    in[3] = out[0] = (oh_shape){m, n};
}

static double act_ref(nn_act a, double x)
{
    if (a == NN_ACT_RELU) return x > 0 ? x : 0;
    if (a == NN_ACT_TANH) return tanh(x);
    if (a == NN_ACT_QUICKGELU) return x / (1 + exp(-1.702 * x));
    return x;
}

static void mm_ref(const oh_case *c, const double *const *in, double *y)
{
    uint32_t m = c->rows, n = c->cols, k = c->extra;
    int ta = (c->mode & NN_TRANS_A) != 0, tb = (c->mode & NN_TRANS_B) != 0;
    const double *a = in[0], *b = in[1];
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t j = 0; j < n; j++) {
            double s = 0;
            for (uint32_t p = 0; p < k; p++) {
                double av = ta ? a[(size_t)p * m + i] : a[(size_t)i * k + p];
                s += av * (tb ? b[(size_t)j * k + p] : b[(size_t)p * n + j]);
            }
            if (c->mode & MM_BIAS) s += in[2][j];
            if (c->mode & NN_ACCUMULATE) s += in[3][(size_t)i * n + j];
            y[(size_t)i * n + j] = act_ref(MM_ACT_OF(c), s);
        }
}

static void mm_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    const mm_param *p = c->param;
    nn_copy(s, &in[3], &out[0]);
    nn_gemm_force_op = p->force;
    nn_matmul(s, &in[0], &in[1], c->mode & MM_BIAS ? &in[2] : NULL, &out[0], MM_FLAGS(c), MM_ACT_OF(c));
    nn_gemm_force_op = -1;
}

/* dA and dB of L = sum(w * C) for act none: matmuls of dC = w with A and B, through the same
 * variant (op(X) is X as the transposes say) */
static void mm_bwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                   nn_tensor *din)
{
    const mm_param *p = c->param;
    int ta = (c->mode & NN_TRANS_A) != 0, tb = (c->mode & NN_TRANS_B) != 0;
    nn_gemm_force_op = p->force;
    if (ta) /* A stored K x M: dA = op(B) dCᵀ */
        nn_matmul(s, &in[1], dout, NULL, &din[0], (tb ? NN_TRANS_A : 0) | NN_TRANS_B, NN_ACT_NONE);
    else /* dA = dC op(B)ᵀ */
        nn_matmul(s, dout, &in[1], NULL, &din[0], tb ? 0 : NN_TRANS_B, NN_ACT_NONE);
    if (tb) /* B stored N x K: dB = dCᵀ op(A) */
        nn_matmul(s, dout, &in[0], NULL, &din[1], NN_TRANS_A | (ta ? NN_TRANS_B : 0), NN_ACT_NONE);
    else /* dB = op(A)ᵀ dC */
        nn_matmul(s, &in[0], dout, NULL, &din[1], ta ? 0 : NN_TRANS_A, NN_ACT_NONE);
    nn_gemm_force_op = -1;
}

/* fp16 B: the reference uses the rounded halves, so the kernels are held to the fp32 tolerance
 * on what they were given */
static void mm_prepare(const oh_case *c, float *const *in)
{
    const mm_param *p = c->param;
    if (!(p->storage & MM_HALF)) return;
    for (size_t i = 0; i < (size_t)c->extra * c->cols; i++) in[1][i] = t2s_f16_to_f32(t2s_f32_to_f16(in[1][i]));
}

static void mm_upload(const oh_case *c, int i, const float *x, oh_shape sh, nn_tensor *t)
{
    const mm_param *p = c->param;
    t2s_status st;
    if (i != 1 || p->storage == MM_PLAIN)
        st = nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){sh.rows, sh.cols}, x, t);
    else if (p->storage & MM_SLAB) /* as the CLIP weights */
        st = nn_tensor_from_host_slab(tu_gpu, sh.rows, sh.cols, x, p->storage & MM_HALF, t);
    else
        st = nn_tensor_from_host_f16(tu_gpu, 2, (uint32_t[]){sh.rows, sh.cols}, x, t);
    if (st != T2S_OK) fail_msg("%s", t2s_last_error());
}

static const char *mm_unsupported(const void *param)
{
    const mm_param *p = param;
    if ((p->storage & MM_HALF) && !nn_gemm_f16_supported(gpu_get_profile(tu_gpu)))
        return "fp16 B needs fp16 texel buffers or 16-bit storage, which this device lacks";
    return NULL;
}

/* The four transpose modes of one shape (fo: forward only) */
#define MM_MODES(m, n, k, fo, more)                                                                      \
    {m, n, k, fo, (more)}, {m, n, k, fo, (more) | NN_TRANS_A}, {m, n, k, fo, (more) | NN_TRANS_B}, \
        {m, n, k, fo, (more) | NN_TRANS_A | NN_TRANS_B}

/* fp32 B, each variant: odd shapes in every mode (finite differences up to 33 x 50 x 7), each
 * activation with a bias (plain and x·Wᵀ), accumulation */
static const oh_case mm_cases[] = {
    MM_MODES(1, 1, 1, 0, 0),       MM_MODES(7, 7, 7, 0, 0),     MM_MODES(33, 50, 7, 0, 0),
    MM_MODES(50, 33, 257, 1, 0),   MM_MODES(257, 7, 33, 1, 0),  MM_MODES(64, 64, 64, 1, 0),
    MM_MODES(36, 40, 44, 1, 0),    MM_MODES(1, 257, 50, 1, 0),  MM_MODES(100, 96, 12, 1, 0),
    {33, 52, 20, 1, MM_BIAS | MM_ACT(NN_ACT_NONE)},
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_NONE) | NN_TRANS_B},
    {33, 52, 20, 1, MM_BIAS | MM_ACT(NN_ACT_RELU)},
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_RELU) | NN_TRANS_B},
    {33, 52, 20, 1, MM_BIAS | MM_ACT(NN_ACT_TANH)},
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_TANH) | NN_TRANS_B},
    {33, 52, 20, 1, MM_BIAS | MM_ACT(NN_ACT_QUICKGELU)},
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_QUICKGELU) | NN_TRANS_B},
    {40, 44, 36, 1, MM_BIAS | NN_ACCUMULATE},
    {7, 50, 33, 0, NN_ACCUMULATE | NN_TRANS_A},
};
/* fp16 B (the texel kernels read R16 views, the others give way to the float16_t storage
 * kernel): odd and aligned shapes in every mode, bias + activation */
static const oh_case mm_f16_cases[] = {
    MM_MODES(1, 1, 1, 1, 0),     MM_MODES(7, 7, 7, 1, 0),    MM_MODES(33, 50, 7, 1, 0),  MM_MODES(50, 33, 257, 1, 0),
    MM_MODES(64, 64, 64, 1, 0),  MM_MODES(36, 40, 44, 1, 0), MM_MODES(100, 96, 12, 1, 0),
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_QUICKGELU) | NN_TRANS_B},
};
/* B in 32-column slabs (fp32 and fp16): stored columns that are and are not multiples of 32
 * (a padded last slab), K tails, bias + activation, accumulation */
static const oh_case mm_slab_cases[] = {
    MM_MODES(1, 1, 1, 1, 0),     MM_MODES(7, 7, 7, 1, 0),    MM_MODES(33, 50, 7, 1, 0),   MM_MODES(50, 33, 257, 1, 0),
    MM_MODES(64, 64, 64, 1, 0),  MM_MODES(36, 40, 44, 1, 0), MM_MODES(100, 96, 12, 1, 0), MM_MODES(40, 96, 130, 1, 0),
    MM_MODES(9, 100, 64, 1, 0),
    {40, 44, 36, 1, MM_BIAS | MM_ACT(NN_ACT_QUICKGELU) | NN_TRANS_B},
    {40, 44, 36, 1, MM_BIAS | NN_ACCUMULATE},
};
/* the profile's pick, including the vec4 path at aligned shapes */
static const oh_case mm_auto_cases[] = {MM_MODES(64, 96, 128, 1, 0), MM_MODES(33, 50, 7, 0, 0)};
static const oh_case mm_auto_bias_cases[] = {MM_MODES(64, 96, 128, 1, MM_BIAS)};
#define N_OF(a) (int)(sizeof(a) / sizeof((a)[0]))

/* Strided batch as attention uses it: rows = T, cols = D, extra = H heads, batch = B; Q and K
 * [B*T, H*D]; out [B*H*T, T] = 0.5 Q_h K_hᵀ for each of the B x H heads. */
static const oh_case batched_cases[] = {{9, 8, 3, 1, 0, 2}};
static void batched_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = in[1] = (oh_shape){c->batch * c->rows, c->extra * c->cols};
    out[0] = (oh_shape){c->batch * c->extra * c->rows, c->rows};
}
static void batched_ref(const oh_case *c, const double *const *in, double *y)
{
    uint32_t B = c->batch, H = c->extra, T = c->rows, D = c->cols;
    for (uint32_t b = 0; b < B; b++)
        for (uint32_t h = 0; h < H; h++)
            for (uint32_t i = 0; i < T; i++)
                for (uint32_t j = 0; j < T; j++) {
                    const double *q = in[0] + (size_t)(b * T + i) * H * D + h * D;
                    const double *k = in[1] + (size_t)(b * T + j) * H * D + h * D;
                    double s = 0;
                    for (uint32_t p = 0; p < D; p++) s += q[p] * k[p];
                    y[((size_t)(b * H + h) * T + i) * T + j] = 0.5 * s;
                }
}
static void batched_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    const mm_param *p = c->param;
    uint32_t H = c->extra, T = c->rows, D = c->cols;
    nn_gemm_desc d = {.m = T, .n = T, .k = D, .batch = c->batch * H, .batch_inner = H,
                      .a = {&in[0], H * D, T * H * D, D}, .b = {&in[1], H * D, T * H * D, D},
                      .c = {&out[0], T, H * T * T, T * T}, .alpha = 0.5f, .flags = NN_TRANS_B};
    nn_gemm_force_op = p->force;
    nn_gemm(s, &d);
    nn_gemm_force_op = -1;
}

/* Column views (ld > cols) as input and output: rows x cols = M x N, extra = K; A is columns
 * K .. 2K-1 of an M x 3K tensor, C columns N .. 2N-1 of an M x 2N one (out[1]), copied into out[0]. */
static const oh_case views_cases[] = {{33, 12, 20, 1}};
static void views_shapes(const oh_case *c, oh_shape *in, oh_shape *out)
{
    in[0] = (oh_shape){c->rows, 3 * c->extra};
    in[1] = (oh_shape){c->extra, c->cols};
    out[0] = (oh_shape){c->rows, c->cols};
    out[1] = (oh_shape){c->rows, 2 * c->cols};
}
static void views_ref(const oh_case *c, const double *const *in, double *y)
{
    uint32_t M = c->rows, N = c->cols, K = c->extra;
    for (uint32_t i = 0; i < M; i++)
        for (uint32_t j = 0; j < N; j++) {
            double s = 0;
            for (uint32_t p = 0; p < K; p++) s += in[0][(size_t)i * 3 * K + K + p] * in[1][(size_t)p * N + j];
            y[(size_t)i * N + j] = s;
        }
}
static void views_fwd(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out)
{
    nn_tensor a = nn_view_cols(&in[0], c->extra, c->extra), cv = nn_view_cols(&out[1], c->cols, c->cols);
    nn_matmul(s, &a, &in[1], NULL, &cv, 0, NN_ACT_NONE);
    nn_copy_2d(s, &cv, &out[0]);
}

static const mm_param p_cpu = {GPU_OP_nn_matmul_cpu, MM_PLAIN}, p_cpu_h = {GPU_OP_nn_matmul_cpu, MM_HALF},
                      p_cpu_s = {GPU_OP_nn_matmul_cpu, MM_SLAB}, p_cpu_sh = {GPU_OP_nn_matmul_cpu, MM_SLAB | MM_HALF};
static const mm_param p_4t = {GPU_OP_nn_matmul_cpu4t, MM_PLAIN}, p_4t_h = {GPU_OP_nn_matmul_cpu4t, MM_HALF},
                      p_4t_s = {GPU_OP_nn_matmul_cpu4t, MM_SLAB}, p_4t_sh = {GPU_OP_nn_matmul_cpu4t, MM_SLAB | MM_HALF};
static const mm_param p_4v = {GPU_OP_nn_matmul_cpu4v, MM_PLAIN}, p_4v_h = {GPU_OP_nn_matmul_cpu4v, MM_HALF},
                      p_4v_s = {GPU_OP_nn_matmul_cpu4v, MM_SLAB}, p_4v_sh = {GPU_OP_nn_matmul_cpu4v, MM_SLAB | MM_HALF};
static const mm_param p_4v5 = {GPU_OP_nn_matmul_cpu4v5, MM_PLAIN}, p_4v5_h = {GPU_OP_nn_matmul_cpu4v5, MM_HALF},
                      p_4v5_s = {GPU_OP_nn_matmul_cpu4v5, MM_SLAB},
                      p_4v5_sh = {GPU_OP_nn_matmul_cpu4v5, MM_SLAB | MM_HALF};
static const mm_param p_4vi = {GPU_OP_nn_matmul_cpu4vi, MM_PLAIN}, p_4vi_h = {GPU_OP_nn_matmul_cpu4vi, MM_HALF},
                      p_4vi_s = {GPU_OP_nn_matmul_cpu4vi, MM_SLAB},
                      p_4vi_sh = {GPU_OP_nn_matmul_cpu4vi, MM_SLAB | MM_HALF};
static const mm_param p_4vi5 = {GPU_OP_nn_matmul_cpu4vi5, MM_PLAIN}, p_4vi5_h = {GPU_OP_nn_matmul_cpu4vi5, MM_HALF},
                      p_4vi5_s = {GPU_OP_nn_matmul_cpu4vi5, MM_SLAB},
                      p_4vi5_sh = {GPU_OP_nn_matmul_cpu4vi5, MM_SLAB | MM_HALF};
static const mm_param p_l = {GPU_OP_nn_matmul_cpul, MM_PLAIN}, p_l_h = {GPU_OP_nn_matmul_cpul, MM_HALF},
                      p_l_s = {GPU_OP_nn_matmul_cpul, MM_SLAB}, p_l_sh = {GPU_OP_nn_matmul_cpul, MM_SLAB | MM_HALF};
static const mm_param p_gpu = {GPU_OP_nn_matmul_gpu, MM_PLAIN}, p_gpu_h = {GPU_OP_nn_matmul_gpu, MM_HALF},
                      p_gpu_s = {GPU_OP_nn_matmul_gpu, MM_SLAB}, p_gpu_sh = {GPU_OP_nn_matmul_gpu, MM_SLAB | MM_HALF};
static const mm_param p_auto = {-1, MM_PLAIN}, p_auto_h = {-1, MM_HALF}, p_auto_s = {-1, MM_SLAB},
                      p_auto_sh = {-1, MM_SLAB | MM_HALF};

/* One descriptor of the main op: name, cases, param; matmul reads nothing through nn_texel_reads
 * (its kernels check their own texel views), so it runs once */
#define MM_DESC(name, cases, grad, param)                                                                       \
    {name, 4, {-1, -1, -1, -1}, {1, 1, 1, 1}, 1, (grad) ? 0x3u : 0u, cases, N_OF(cases), mm_shapes, mm_prepare, \
     mm_ref, mm_fwd, (grad) ? mm_bwd : NULL, &(param), mm_upload, mm_unsupported, 1}
#define MM_VARIANT(v, p)                                                                                      \
    MM_DESC("matmul " v, mm_cases, 1, p), MM_DESC("matmul " v " fp16 B", mm_f16_cases, 0, p##_h),             \
        MM_DESC("matmul " v " slab B", mm_slab_cases, 0, p##_s),                                             \
        MM_DESC("matmul " v " slab fp16 B", mm_slab_cases, 0, p##_sh),                                       \
    {                                                                                                         \
        "matmul " v " batched strided", 2, {-1, -1}, {1, 1}, 1, 0, batched_cases, 1, batched_shapes, NULL,    \
            batched_ref, batched_fwd, NULL, &(p), NULL, NULL, 1                                               \
    }

const oh_desc oh_ops_matmul[] = {
    MM_VARIANT("cpu", p_cpu),
    MM_VARIANT("cpu4t", p_4t),
    MM_VARIANT("cpu4v", p_4v),
    MM_VARIANT("cpu4v5", p_4v5),
    MM_VARIANT("cpu4vi", p_4vi),
    MM_VARIANT("cpu4vi5", p_4vi5),
    MM_VARIANT("cpul", p_l),
    MM_VARIANT("gpu", p_gpu),
    MM_DESC("matmul auto", mm_auto_cases, 1, p_auto),
    MM_DESC("matmul auto fp16 B", mm_auto_bias_cases, 0, p_auto_h),
    MM_DESC("matmul auto slab B", mm_auto_bias_cases, 0, p_auto_s),
    MM_DESC("matmul auto slab fp16 B", mm_auto_bias_cases, 0, p_auto_sh),
    {"matmul auto column views", 2, {-1, -1}, {1, 1}, 2, 0, views_cases, 1, views_shapes, NULL, views_ref, views_fwd,
     NULL, NULL, NULL, NULL, 1},
    {NULL},
};

/* A value beyond the fp16 range is refused, not silently made infinite (fp16 and slab uploads). */
void oh_matmul_f16_range(void **state)
{
    (void)state;
    float big[4] = {1.0f, -70000.0f, 0.5f, 2.0f};
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host_f16(tu_gpu, 1, (uint32_t[]){4}, big, &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "fp16 range"));
    assert_int_equal(nn_tensor_from_host_slab(tu_gpu, 2, 2, big, 1, &t), T2S_E_INPUT);
}

/* The slab layout: element (r, c) at (c / 32) * ld + r * 32 + c % 32, the last slab padded with 0 */
void oh_matmul_slab_layout(void **state)
{
    (void)state;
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
}

/* `text2scene bench ops`: nn ops at the shapes the pipeline runs them (CLIP ViT-B/32 at batch 8
 * = 400 tokens; the LNSF MLP over 60000 points), each timed on the device, as the plain C
 * reference in the same run, and (matmul) as OpenBLAS cblas_sgemm when it is installed. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "app/bench.h"
#include "core/clock.h"
#include "core/cpu.h"
#include "core/rng.h"
#include "nn/ops.h"
#include "nn/ops_internal.h"
#include "style/field/lnsf.h"
#ifdef T2S_HAVE_OPENBLAS
#include <cblas.h>
#endif

static float *rand_host(size_t n, uint64_t seed)
{
    float *x = malloc(n * sizeof *x);
    if (!x) return NULL;
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 77, 0));
    for (size_t i = 0; i < n; i++) x[i] = t2s_rng_uniform(&r) - 0.5f;
    return x;
}

/* Plain C reference, i-k-j order so the inner loop streams rows of B and C (what a careful
 * programmer writes without BLAS; the compiler vectorises the inner loop). */
static void ref_matmul(const float *a, const float *b, float *c, int m, int n, int k, int trans_b)
{
    if (!trans_b) {
        for (int i = 0; i < m; i++) {
            float *ci = c + (size_t)i * n;
            memset(ci, 0, sizeof(float) * n);
            for (int p = 0; p < k; p++) {
                float av = a[(size_t)i * k + p];
                const float *bp = b + (size_t)p * n;
                for (int j = 0; j < n; j++) ci[j] += av * bp[j];
            }
        }
    } else {
        for (int i = 0; i < m; i++)
            for (int j = 0; j < n; j++) {
                float s = 0;
                for (int p = 0; p < k; p++) s += a[(size_t)i * k + p] * b[(size_t)j * k + p];
                c[(size_t)i * n + j] = s;
            }
    }
}

/* Time a recorded sequence: one warm-up run, then samples of enough repetitions each for about
 * the bench budget over all; the median into *ms, the spread into *spread (when not NULL). */
static int time_seq(bench_ctx *b, gpu_seq *s, double *ms, bench_spread *spread)
{
    double t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) return 1;
    double est = t2s_now_ms() - t0;
    int reps = bench_reps(b, est);
    if (reps > 20 && b->quick) reps = 20;
    enum { SAMPLES = 5 };
    int per = reps / SAMPLES;
    if (per < 1) per = 1;
    double sample[SAMPLES];
    for (int i = 0; i < SAMPLES; i++) {
        t0 = t2s_now_ms();
        for (int r = 0; r < per; r++)
            if (gpu_seq_run(s) != T2S_OK) return 1;
        sample[i] = (t2s_now_ms() - t0) / per;
    }
    bench_spread sp = bench_spread_of(sample, SAMPLES);
    *ms = sp.median;
    if (spread) *spread = sp;
    return 0;
}

/* weight: also B in the CLIP weights' slabs; cold: also B evicted from the caches; row_pad: B's
 * rows that many floats longer than its columns (the LNSF's weights, T2S_LNSF_ROW_PAD) */
typedef struct mm_shape { const char *what; int m, n, k, trans_b, weight, cold, row_pad; } mm_shape;

/* The machine's mul+add ceiling for lavapipe per core (GFLOP/s; 0: unknown), set by bench_ops
 * before the shapes. */
static double ceiling_per_core;

#ifdef T2S_HAVE_OPENBLAS
/* OpenBLAS's workers spin for 2^28 cycles after a call (its THREAD_TIMEOUT, about 75 ms at 3.6 GHz)
 * before they sleep: a tool sample right after one shares the cores with them (and counts their
 * CPU time), which made the shortest shape look 2x slower. So each OpenBLAS sample ends idle. */
static void blas_idle(void) { nanosleep(&(struct timespec){.tv_sec = 0, .tv_nsec = 150 * 1000000L}, NULL); }
#endif

/* One interleaved comparison: the tool's spread, OpenBLAS's, their ratio per round, and the CPU
 * time per call of each (medians). */
typedef struct interleaved {
    bench_spread gpu, blas, ratio;
    double gpu_cpu, blas_cpu;
} interleaved;

/* The device's product (s) and OpenBLAS's in alternate samples, so both see the same load: the
 * spread of each and of their ratio (tool / OpenBLAS) per round. Without OpenBLAS, the device
 * alone (blas->n = 0). */
static int time_interleaved(bench_ctx *b, gpu_seq *s, const float *ha, const float *hb, float *hc, const mm_shape *sh,
                            int m, int n, int k, interleaved *out)
{
    double t0 = t2s_now_ms();
    if (gpu_seq_run(s) != T2S_OK) return 1; /* warm-up: pipelines, first touch */
    const double est = t2s_now_ms() - t0;
    enum { MAX_ROUNDS = 16 };
    int rounds = bench_interleaved_rounds(b) + 2; /* cheap here: a few more samples */
    if (rounds > MAX_ROUNDS) rounds = MAX_ROUNDS;
    int per = bench_reps(b, est) / rounds;
    if (per < 1) per = 1;
    /* and the CPU time of each sample (all threads): what the neighbours' load skews far less */
    double gs[MAX_ROUNDS], bs[MAX_ROUNDS], rs[MAX_ROUNDS], gc[MAX_ROUNDS], bc[MAX_ROUNDS];
#ifdef T2S_HAVE_OPENBLAS
    const int with_blas = 1;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, sh->trans_b ? CblasTrans : CblasNoTrans, m, n, k, 1.0f, ha, k, hb,
                sh->trans_b ? k : n, 0.0f, hc, n);
    blas_idle();
#else
    const int with_blas = 0;
    (void)ha, (void)hb, (void)hc, (void)sh, (void)m, (void)n, (void)k;
#endif
    for (int r = 0; r < rounds; r++) {
        t0 = t2s_now_ms();
        double c0 = bench_cpu_ms();
        for (int i = 0; i < per; i++)
            if (gpu_seq_run(s) != T2S_OK) return 1;
        gs[r] = (t2s_now_ms() - t0) / per;
        gc[r] = (bench_cpu_ms() - c0) / per;
#ifdef T2S_HAVE_OPENBLAS
        /* as many calls: OpenBLAS is faster, so its sample is shorter, never shorter than one call */
        t0 = t2s_now_ms();
        c0 = bench_cpu_ms();
        for (int i = 0; i < per; i++)
            cblas_sgemm(CblasRowMajor, CblasNoTrans, sh->trans_b ? CblasTrans : CblasNoTrans, m, n, k, 1.0f, ha, k, hb,
                        sh->trans_b ? k : n, 0.0f, hc, n);
        bs[r] = (t2s_now_ms() - t0) / per;
        bc[r] = (bench_cpu_ms() - c0) / per;
        rs[r] = gs[r] / bs[r];
        blas_idle();
#endif
    }
    memset(out, 0, sizeof *out);
    out->gpu = bench_spread_of(gs, rounds);
    out->gpu_cpu = bench_spread_of(gc, rounds).median;
    out->blas_cpu = -1;
    if (with_blas)
        out->blas = bench_spread_of(bs, rounds), out->ratio = bench_spread_of(rs, rounds),
        out->blas_cpu = bench_spread_of(bc, rounds).median;
    return 0;
}

/* A matmul row's note: GFLOP per CPU-second of the tool and OpenBLAS, their share of a core's
 * mul+add ceiling, and the interleaved ratio (nothing without OpenBLAS). */
static void set_blas_note(bench_result *row, double flops, const interleaved *t)
{
    bench_set_spread(row, &t->gpu, t->blas.n ? &t->blas : NULL);
    if (!t->blas.n) return;
    char cmp[144];
    bench_ratio_note(cmp, sizeof cmp, "OpenBLAS", &t->gpu, &t->blas, &t->ratio);
    /* per CPU-second against the per-core ceiling: what the tile reaches of the machine */
    const double per_cpu = flops / (t->gpu_cpu * 1e6), blas_per_cpu = flops / (t->blas_cpu * 1e6);
    if (ceiling_per_core > 0)
        snprintf(row->note, sizeof row->note, "GFLOP per CPU-s %.1f (%.0f %% of a core's mul+add ceiling), OpenBLAS %.1f "
                 "(%.0f %%); %s", per_cpu, 100 * per_cpu / ceiling_per_core, blas_per_cpu, 100 * blas_per_cpu / ceiling_per_core,
                 cmp);
    else snprintf(row->note, sizeof row->note, "GFLOP per CPU-s %.1f, OpenBLAS %.1f; %s", per_cpu, blas_per_cpu, cmp);
}

static int bench_matmul_shape(bench_ctx *b, const mm_shape *sh)
{
    gpu_ctx *g = b->gpu;
    int m = sh->m, n = sh->n, k = sh->k;
    /* developer: the CLIP shapes at another batch (T2S_BENCH_M = 50 rows per image, e.g. 250 for b5) */
    if (getenv("T2S_BENCH_M") && strstr(sh->what, "clip") && atoi(getenv("T2S_BENCH_M")) > 0) m = atoi(getenv("T2S_BENCH_M"));
    float *ha = rand_host((size_t)m * k, 1), *hb = rand_host((size_t)k * n, 2), *hc = malloc(sizeof(float) * m * n);
    if (!ha || !hb || !hc) {
        free(ha), free(hb), free(hc);
        return T2S_NOMEM("malloc(bench matrices)"), 1;
    }
    nn_tensor ta, tb, tc, tb_rows;
    const uint32_t brows = sh->trans_b ? n : k, bcols = sh->trans_b ? k : n, bld = bcols + sh->row_pad;
    float *hbp = hb;
    if (sh->row_pad) {
        if (!(hbp = calloc((size_t)brows * bld, sizeof(float)))) return T2S_NOMEM("malloc(bench matrices)"), 1;
        for (uint32_t i = 0; i < brows; i++) memcpy(hbp + (size_t)i * bld, hb + (size_t)i * bcols, sizeof(float) * bcols);
    }
    int up = nn_tensor_from_host(g, 2, (uint32_t[]){m, k}, ha, &ta) ||
             nn_tensor_from_host(g, 2, (uint32_t[]){brows, bld}, hbp, &tb_rows) || nn_tensor_alloc_2d(g, m, n, &tc);
    if (hbp != hb) free(hbp);
    if (up) return 1;
    tb = sh->row_pad ? nn_view_cols(&tb_rows, 0, bcols) : tb_rows;
    gpu_seq *s;
    if (gpu_seq_create(g, &s) != T2S_OK) return 1;
    nn_matmul(s, &ta, &tb, NULL, &tc, sh->trans_b ? NN_TRANS_B : 0, NN_ACT_NONE);
    interleaved main_row;
    if (time_interleaved(b, s, ha, hb, hc, sh, m, n, k, &main_row)) return 1;
    if (getenv("T2S_BENCH_VARIANTS")) { /* developer: the listed matmul kernels side by side, interleaved */
#define NN_GEMM_KERNEL(name, op) #name,
        const char *names[] = {
#include "nn/gemm_kernels.def"
        };
#undef NN_GEMM_KERNEL
#define NN_GEMM_KERNEL(name, op) op,
        gpu_op ops[] = {
#include "nn/gemm_kernels.def"
        };
#undef NN_GEMM_KERNEL
        enum { NV = sizeof ops / sizeof ops[0], ROUNDS = 3 };
        char list[128]; /* a comma-separated list of whole names */
        snprintf(list, sizeof list, ",%s,", getenv("T2S_BENCH_VARIANTS"));
        /* T2S_BENCH_SLAB=1: B in 32-column slabs, as the CLIP weights */
        nn_tensor tbv = tb;
        int slab_b = getenv("T2S_BENCH_SLAB") && atoi(getenv("T2S_BENCH_SLAB"));
        if (slab_b && nn_tensor_from_host_slab(g, sh->trans_b ? n : k, sh->trans_b ? k : n, hb, 0, &tbv)) return 1;
        gpu_seq *sv[NV] = {0};
        double best[NV];
        for (int v = 0; v < NV; v++) {
            char key[16];
            snprintf(key, sizeof key, ",%s,", names[v]);
            best[v] = 1e30;
            if (!strstr(list, key)) continue;
            if (gpu_seq_create(g, &sv[v]) != T2S_OK) return 1;
            nn_gemm_force_op = ops[v];
            nn_matmul(sv[v], &ta, &tbv, NULL, &tc, sh->trans_b ? NN_TRANS_B : 0, NN_ACT_NONE);
            nn_gemm_force_op = -1;
        }
        /* rounds over the variants: the shared machine's load changes by the second */
        double best_cpu[NV];
        for (int v = 0; v < NV; v++) best_cpu[v] = 1e30;
        for (int r = 0; r < ROUNDS; r++)
            for (int v = 0; v < NV; v++) {
                double ms;
                if (!sv[v]) continue;
                if (time_seq(b, sv[v], &ms, NULL)) return 1;
                if (ms < best[v]) best[v] = ms;
                enum { CPU_REPS = 4 };
                double c0 = bench_cpu_ms();
                for (int i = 0; i < CPU_REPS; i++)
                    if (gpu_seq_run(sv[v]) != T2S_OK) return 1;
                double cpu = (bench_cpu_ms() - c0) / CPU_REPS;
                if (cpu < best_cpu[v]) best_cpu[v] = cpu;
            }
        for (int v = 0; v < NV; v++) {
            if (!sv[v]) continue;
            /* GFLOP per CPU-second: per core, whatever else runs on the machine */
            fprintf(stderr, "  variant %-7s %8.3f ms %6.1f GFLOP/s   cpu %8.3f ms %6.1f GFLOP/cpu-s\n", names[v], best[v],
                    2.0 * m * n * k / best[v] / 1e6, best_cpu[v], 2.0 * m * n * k / best_cpu[v] / 1e6);
            gpu_seq_destroy(sv[v]);
        }
        if (slab_b) nn_tensor_free(g, &tbv);
    }
    /* B in 32-column slabs, as the CLIP weights (the CPU devices' layout for them): interleaved
     * with OpenBLAS as the row-major B above, whose own packing OpenBLAS does inside the call */
    interleaved slab_row = {0};
    uint32_t srows = sh->trans_b ? n : k, scols = sh->trans_b ? k : n;
    if (sh->weight) {
        nn_tensor tbs;
        gpu_seq *ss;
        if (nn_tensor_from_host_slab(g, srows, scols, hb, 0, &tbs) || gpu_seq_create(g, &ss) != T2S_OK) return 1;
        nn_matmul(ss, &ta, &tbs, NULL, &tc, sh->trans_b ? NN_TRANS_B : 0, NN_ACT_NONE);
        if (time_interleaved(b, ss, ha, hb, hc, sh, m, n, k, &slab_row)) return 1;
        gpu_seq_destroy(ss);
        nn_tensor_free(g, &tbs);
    }
    /* the same B with its rows not padded: what the padding is for (rows 1 KiB apart share the L1
     * cache's sets) */
    interleaved unpadded_row = {0};
    if (sh->row_pad) {
        nn_tensor tbu;
        gpu_seq *su;
        if (nn_tensor_from_host(g, 2, (uint32_t[]){brows, bcols}, hb, &tbu) || gpu_seq_create(g, &su) != T2S_OK) return 1;
        nn_matmul(su, &ta, &tbu, NULL, &tc, sh->trans_b ? NN_TRANS_B : 0, NN_ACT_NONE);
        if (time_interleaved(b, su, ha, hb, hc, sh, m, n, k, &unpadded_row)) return 1;
        gpu_seq_destroy(su);
        nn_tensor_free(g, &tbu);
    }
    /* weight-like B cold (as in a network every product reads other weights, so B comes from
     * memory, not cache), row-major and in slabs */
    double cold_ms[2] = {-1, -1};
    for (int slab = 0; sh->cold && slab < 2; slab++) {
        enum { NCOLD = 12 };
        nn_tensor tbs[NCOLD];
        gpu_seq *sc;
        if (gpu_seq_create(g, &sc) != T2S_OK) return 1;
        for (int i = 0; i < NCOLD; i++) {
            if (slab ? nn_tensor_from_host_slab(g, srows, scols, hb, 0, &tbs[i])
                     : nn_tensor_from_host(g, 2, (uint32_t[]){srows, scols}, hb, &tbs[i]))
                return 1;
            nn_matmul(sc, &ta, &tbs[i], NULL, &tc, sh->trans_b ? NN_TRANS_B : 0, NN_ACT_NONE);
        }
        if (time_seq(b, sc, &cold_ms[slab], NULL)) return 1;
        cold_ms[slab] /= NCOLD;
        gpu_seq_destroy(sc);
        for (int i = 0; i < NCOLD; i++) nn_tensor_free(g, &tbs[i]);
    }
    double flops = 2.0 * m * n * k;
    /* C reference: one run is enough (it is slow and steady); quick mode skips the biggest */
    double ref_ms = -1;
    if (!b->quick || flops < 2e9) {
        double t0 = t2s_now_ms();
        ref_matmul(ha, hb, hc, m, n, k, sh->trans_b);
        ref_ms = t2s_now_ms() - t0;
    }
    char name[64], shape[96];
    snprintf(name, sizeof name, "matmul%s %s", sh->trans_b ? "_nt" : "", sh->what);
    snprintf(shape, sizeof shape, "M=%d N=%d K=%d", m, n, k);
    bench_result *row = bench_add(b, name, shape, main_row.gpu.median, flops, "GFLOP/s", ref_ms, -1);
    set_blas_note(row, flops, &main_row);
    if (sh->row_pad) {
        size_t used = strlen(row->note);
        snprintf(row->note + used, sizeof row->note - used, "; B's rows %d floats longer than its %u columns, as the LNSF's",
                 sh->row_pad, bcols);
    }
    if (unpadded_row.gpu.n) {
        snprintf(name, sizeof name, "matmul%s %s, rows unpadded", sh->trans_b ? "_nt" : "", sh->what);
        row = bench_add(b, name, shape, unpadded_row.gpu.median, flops, "GFLOP/s", -1, -1);
        set_blas_note(row, flops, &unpadded_row);
    }
    if (slab_row.gpu.n) {
        snprintf(name, sizeof name, "matmul%s %s, slab B", sh->trans_b ? "_nt" : "", sh->what);
        row = bench_add(b, name, shape, slab_row.gpu.median, flops, "GFLOP/s", -1, -1);
        set_blas_note(row, flops, &slab_row);
    }
    const char *extra[2] = {"cold B", "slab B, cold"};
    double extra_ms[2] = {cold_ms[0], cold_ms[1]};
    for (int e = 0; e < 2; e++) {
        if (extra_ms[e] <= 0) continue;
        snprintf(name, sizeof name, "matmul%s %s, %s", sh->trans_b ? "_nt" : "", sh->what, extra[e]);
        bench_add(b, name, shape, extra_ms[e], flops, "GFLOP/s", -1, -1);
    }
    gpu_seq_destroy(s);
    nn_tensor_free(g, &ta);
    nn_tensor_free(g, &tb_rows);
    nn_tensor_free(g, &tc);
    free(ha);
    free(hb);
    free(hc);
    return 0;
}

/* C references for the row ops (what the GPU result is checked against in the tests). */
static void ref_layernorm(const float *x, float *y, int rows, int cols)
{
    for (int r = 0; r < rows; r++) {
        const float *xr = x + (size_t)r * cols;
        double mu = 0, v = 0;
        for (int i = 0; i < cols; i++) mu += xr[i];
        mu /= cols;
        for (int i = 0; i < cols; i++) v += (xr[i] - mu) * (xr[i] - mu);
        float rs = (float)(1 / sqrt(v / cols + 1e-5));
        for (int i = 0; i < cols; i++) y[(size_t)r * cols + i] = (xr[i] - (float)mu) * rs;
    }
}
static void ref_softmax(const float *x, float *y, int rows, int cols)
{
    for (int r = 0; r < rows; r++) {
        const float *xr = x + (size_t)r * cols;
        float mx = xr[0], s = 0;
        for (int i = 1; i < cols; i++) mx = xr[i] > mx ? xr[i] : mx;
        for (int i = 0; i < cols; i++) s += (y[(size_t)r * cols + i] = expf(xr[i] - mx));
        for (int i = 0; i < cols; i++) y[(size_t)r * cols + i] /= s;
    }
}

/* LayerNorm, softmax and attention at CLIP ViT-B/32 batch-8 shapes. */
static int bench_rowops(bench_ctx *b)
{
    gpu_ctx *g = b->gpu;
    const int R = 400, C = 768, B = 8, T = 50, H = 12, D = 64;
    float *hx = rand_host((size_t)B * H * T * T > (size_t)R * 3 * C ? (size_t)B * H * T * T : (size_t)R * 3 * C, 3);
    float *hy = malloc(sizeof(float) * B * H * T * T * 2);
    if (!hx || !hy) {
        free(hx), free(hy);
        return T2S_NOMEM("malloc(bench tensors)"), 1;
    }
    nn_tensor x, y, mean, rstd, qkv, probs, out;
    if (nn_tensor_from_host(g, 2, (uint32_t[]){R, C}, hx, &x) || nn_tensor_alloc_2d(g, R, C, &y) ||
        nn_tensor_alloc_2d(g, 1, R, &mean) || nn_tensor_alloc_2d(g, 1, R, &rstd) ||
        nn_tensor_from_host(g, 2, (uint32_t[]){R, 3 * C}, hx, &qkv) ||
        nn_tensor_alloc_2d(g, B * H * T, T, &probs) || nn_tensor_alloc_2d(g, R, C, &out))
        return 1;
    gpu_seq *s;
    double ms, t0, ref;
    bench_spread sp;
    if (gpu_seq_create(g, &s) != T2S_OK) return 1;
    nn_layernorm_fwd(s, &x, NULL, NULL, &y, &mean, &rstd);
    if (time_seq(b, s, &ms, &sp)) return 1;
    t0 = t2s_now_ms();
    ref_layernorm(hx, hy, R, C);
    ref = t2s_now_ms() - t0;
    bench_set_spread(bench_add(b, "layernorm fwd", "400 x 768", ms, 2.0 * R * C * 4, "GB/s", ref, -1), &sp, NULL);

    gpu_seq_reset(s);
    nn_tensor sc = nn_reshape_2d(&probs, B * H * T, T);
    nn_softmax_fwd(s, &sc, 1.0f, 0, &sc);
    if (time_seq(b, s, &ms, &sp)) return 1;
    t0 = t2s_now_ms();
    ref_softmax(hx, hy, B * H * T, T);
    ref = t2s_now_ms() - t0;
    bench_set_spread(bench_add(b, "softmax fwd", "4800 x 50 (8x12 heads)", ms, 2.0 * B * H * T * T * 4, "GB/s", ref, -1), &sp,
                     NULL);

    gpu_seq_reset(s);
    nn_tensor q = nn_view_cols(&qkv, 0, C), k = nn_view_cols(&qkv, C, C), v = nn_view_cols(&qkv, 2 * C, C);
    nn_attn_shape sh = {B, T, H, D, 0};
    nn_attention_fwd(s, &sh, &q, &k, &v, &probs, &out);
    if (time_seq(b, s, &ms, &sp)) return 1;
    bench_set_spread(bench_add(b, "attention fwd", "B=8 T=50 H=12 Dh=64", ms, 4.0 * B * H * T * T * D, "GFLOP/s", -1, -1), &sp,
                     NULL);
    gpu_seq_destroy(s);
    nn_tensor *ts[] = {&x, &y, &mean, &rstd, &qkv, &probs, &out};
    for (int i = 0; i < 7; i++) nn_tensor_free(g, ts[i]);
    free(hx);
    free(hy);
    return 0;
}

/* The core's clock while it runs this thread, in GHz (0 where it cannot be measured): a chain of
 * dependent register adds retires one per cycle on every x86-64 core (register operands, not
 * immediates, which some renamers fold), so adds per second of this thread's CPU time is the
 * clock, boost included, whatever else the machine runs. A virtual machine's /proc/cpuinfo gives
 * the nominal clock instead (2.10 GHz on a Zen 5 that runs at 3.64). Best of 5 runs of 20 ms. */
static double thread_cpu_s(void)
{
    struct timespec ts;
    return clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0 ? (double)ts.tv_sec + ts.tv_nsec * 1e-9 : -1;
}

static double measured_ghz(void)
{
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    double best = 0;
    if (thread_cpu_s() < 0) return 0;
    for (int run = 0; run < 5; run++) {
        unsigned long x = 0, one = 1, n = 0;
        const double t0 = thread_cpu_s();
        double t = 0;
        do { /* 8 dependent adds per iteration; the loop's own counter runs beside them */
            for (int i = 0; i < 100000; i++)
                __asm__ volatile("add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                                 "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0"
                                 : "+r"(x)
                                 : "r"(one));
            n += 800000;
            t = thread_cpu_s() - t0;
        } while (t < 0.02);
        if (x != n) return 0; /* the chain did not run as written */
        if (n / t / 1e9 > best) best = n / t / 1e9;
    }
    return best;
#else
    return 0;
#endif
}

/* The machine's ceiling for lavapipe's arithmetic, per core: lavapipe lowers fma() to a multiply
 * and an add (lp_screen.c: lower_ffma32), each over vectors of the device's subgroup size (one
 * float per lane), so the ceiling is (vector floats, at most the core's FP datapath) x (multiply +
 * add pairs issued per cycle) x 2 flops x clock. Pairs: 2 on AMD Zen (two FP multiply and two FP
 * add pipes of their own), 1 elsewhere (mul and add share the two FMA ports). Datapath: Zen 2-4
 * 256 bits (Zen 4 splits 512-bit ops), Zen 5 and AVX-512 Intel 512 (core/cpu.h). Clock: measured
 * (measured_ghz), else cpufreq's maximum, else /proc/cpuinfo's "cpu MHz". Returns GFLOP/s per core
 * (0 when no clock is known); how: the figures, and the FMA peak that OpenBLAS can reach on the same
 * core. */
static double muladd_ceiling(const gpu_profile *prof, char *how, size_t size)
{
    const t2s_cpu *cpu = t2s_cpu_get();
    double reported_mhz = 0, max_khz = 0; /* what the system says: the fallbacks, and the note */
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        char line[8192];
        while (reported_mhz == 0 && fgets(line, sizeof line, f)) {
            char *colon = strchr(line, ':');
            if (colon && !strncmp(line, "cpu MHz", 7)) reported_mhz = atof(colon + 1);
        }
        fclose(f);
    }
    FILE *fq = fopen("/sys/devices/system/cpu/cpu0/cpufreq/cpuinfo_max_freq", "r");
    if (fq) {
        if (fscanf(fq, "%lf", &max_khz) != 1) max_khz = 0;
        fclose(fq);
    }
    char clock_src[96];
    double mhz = measured_ghz() * 1000;
    if (mhz > 0) snprintf(clock_src, sizeof clock_src, "measured: dependent adds; /proc/cpuinfo says %.2f", reported_mhz / 1000);
    else if (max_khz / 1000 > reported_mhz) mhz = max_khz / 1000, snprintf(clock_src, sizeof clock_src, "cpufreq max");
    else mhz = reported_mhz, snprintf(clock_src, sizeof clock_src, "/proc/cpuinfo cpu MHz");
    if (mhz <= 0) return 0;
    const int datapath = cpu->fp_datapath;
    const int width = (int)prof->subgroup_size * 32, eff = width < datapath ? width : datapath;
    const int pairs = cpu->zen ? 2 : 1;
    const double ghz = mhz / 1000, ceiling = eff / 32.0 * pairs * 2 * ghz;
    const double fma_peak = (cpu->avx512f ? datapath : 256) / 32.0 * 2 * 2 * ghz; /* 2 FMA pipes */
    snprintf(how, size, "per core: %d-bit vectors (%u lanes; FP datapath %d) x %d mul+add/cycle x 2 x %.2f GHz (%s; %s "
             "family 0x%x); OpenBLAS's FMA peak %.0f", width, prof->subgroup_size, datapath, pairs, ghz, clock_src,
             cpu->vendor[0] ? cpu->vendor : "?", cpu->family, fma_peak);
    return ceiling;
}

int bench_ops(bench_ctx *b)
{
    char how[sizeof b->results[0].note];
    const double per_core = muladd_ceiling(gpu_get_profile(b->gpu), how, sizeof how);
    /* lavapipe runs a thread per core (LP_NUM_THREADS), as OpenBLAS does */
    const long cores = sysconf(_SC_NPROCESSORS_ONLN) > 0 ? sysconf(_SC_NPROCESSORS_ONLN) : 1;
    const char *threads = getenv("LP_NUM_THREADS");
    const long lp_threads = threads && atoi(threads) > 0 && atoi(threads) < cores ? atoi(threads) : cores;
    ceiling_per_core = per_core;
    if (per_core > 0) { /* a row whose rate is the ceiling: 1 ms of work at that rate */
        char shape[96];
        snprintf(shape, sizeof shape, "%ld threads", lp_threads);
        bench_result *r = bench_add(b, "mul+add ceiling", shape, 1.0, per_core * (double)lp_threads * 1e6, "GFLOP/s", -1, -1);
        r->rate_only = 1;
        snprintf(r->note, sizeof r->note, "%s", how);
    }
    static const mm_shape mm[] = {
        {"clip qkv/out", 400, 768, 768, 0, 1},      {"clip fused qkv", 400, 2304, 768, 0, 1},
        {"clip mlp up", 400, 3072, 768, 0, 1, 1},    {"clip mlp down", 400, 768, 3072, 0, 1, 1},
        {"clip x.Wt", 400, 768, 768, 1, 1, 1},       {"clip mlp up x.Wt", 400, 3072, 768, 1, 1, 1},
        {"clip mlp down x.Wt", 400, 768, 3072, 1, 1, 1}, {"lnsf layer", 60000, 256, 256, 0, .row_pad = T2S_LNSF_ROW_PAD},
        {"lnsf layer x.Wt", 60000, 256, 256, 1, .row_pad = T2S_LNSF_ROW_PAD},
    };
    const char *only = getenv("T2S_BENCH_ONLY"); /* developer filter: substring of the op name */
    for (size_t i = 0; i < sizeof mm / sizeof mm[0]; i++) {
        if (only && !strstr(mm[i].what, only)) continue;
        if (bench_matmul_shape(b, &mm[i])) return 1;
    }
    if (!only && bench_rowops(b)) return 1;
    return 0;
}

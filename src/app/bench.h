/* `text2scene bench`: suites of side-by-side measurements (GPU op vs its C reference, and
 * OpenBLAS where present), printed as a table or JSON. Suites are rows in bench_suites.def:
 * `int bench_<name>(bench_ctx *b)` returning 0, or 1 after t2s_fail. */
#ifndef T2S_APP_BENCH_H
#define T2S_APP_BENCH_H

#include <stddef.h>

#include "gpu/gpu.h"

/* Repeated samples of one measurement (ms): n = 0 when it was measured once. */
typedef struct bench_spread {
    double min, median, max;
    int n;
} bench_spread;

typedef struct bench_result {
    char suite[32];
    char name[64];
    char shape[96];
    double gpu_ms;     /* per call on the chosen device */
    double work;       /* flops or bytes per call (0: none) */
    char unit[12];     /* "GFLOP/s", "GB/s" or "" */
    double ref_ms;     /* plain C reference per call, < 0 when not measured */
    double blas_ms;    /* OpenBLAS per call, < 0 when not measured */
    bench_spread spread, peer; /* of gpu_ms and blas_ms (each then a median) */
    int rate_only;     /* a computed rate (work per 1 ms), no time measured */
    char note[320];
} bench_result;

typedef struct bench_ctx {
    gpu_ctx *gpu;
    int quick;         /* fewer repetitions, smaller optional shapes */
    bench_result *results;
    int n_results, cap_results;
    int rows_lost;     /* bench_add ran out of memory: the command fails */
    const char *current_suite;
} bench_ctx;

/* CPU time of the whole process (all threads, lavapipe's workers included): on a shared machine it
 * counts the work a kernel does, not the time other processes hold the cores */
double bench_cpu_ms(void);
/* The shared data folder (T2S_SHARED_DATA, else T2S_SOURCE_DIR/../shared/data; a relocatable
 * build only the variable) into buf, or NULL when there is none. */
const char *bench_shared_dir(char *buf, size_t size);
/* Append a result (suite name filled in). */
bench_result *bench_add(bench_ctx *b, const char *name, const char *shape, double gpu_ms, double work,
                        const char *unit, double ref_ms, double blas_ms);
/* Repetitions to use for something that takes about est_ms per call: aims at ~0.3 s (quick) or
 * ~1.5 s per measurement, at least 1. */
int bench_reps(const bench_ctx *b, double est_ms);

/* Spreads (bench_spread.c). A comparison is too wide to conclude from when the slowest sample of
 * either side, or of their per-round ratio, is over BENCH_SPREAD_WIDE times the fastest. */
#define BENCH_SPREAD_WIDE 1.25
/* min / median / max of n samples (sorted in place). */
bench_spread bench_spread_of(double *samples, int n);
int bench_spread_wide(const bench_spread *s);
/* tool (and peer, when not NULL) into r: gpu_ms (blas_ms) becomes the median. */
void bench_set_spread(bench_result *r, const bench_spread *tool, const bench_spread *peer);
/* Rounds of a tool-against-peer comparison (each round one sample of each, back to back). */
int bench_interleaved_rounds(const bench_ctx *b);
/* n recorded sequences (at most 8) timed in rounds (at most BENCH_MAX_ROUNDS), each round one
 * sample of each (per runs, averaged) back to back, so all see the same load: spread[v] of each
 * and ratio[v] of its time over seqs[0]'s per round. 1 when a run fails (t2s_fail set). */
#define BENCH_MAX_ROUNDS 32
int bench_interleave_seqs(gpu_seq *const *seqs, int n, int rounds, int per, bench_spread *spread, bench_spread *ratio);
/* "N rounds interleaved with PEER: R x its time (per round lo-hi)", and "spread too wide to
 * conclude" when it is; ratio: of tool / peer per round. */
void bench_ratio_note(char *note, size_t size, const char *peer_name, const bench_spread *tool,
                      const bench_spread *peer, const bench_spread *ratio);

/* The last result called name, or NULL. */
const bench_result *bench_find(const bench_ctx *b, const char *name);
/* PyTorch peers (bench_torch.c): 1 when python3 can import torch (version into buf). */
int bench_torch_available(char *version, size_t size);
/* ms of tools/torch_baseline.py MODEL (clip: per image at batch `size`; lnsf: per step over
 * `size` points) with `threads` threads, best of reps; < 0 on failure. */
double bench_torch_ms(const char *model, int size, int threads, int reps);
/* One sample of the tool's side of a comparison (ms, in the peer's unit: per image, per step). */
typedef int (*bench_sample_fn)(void *arg, double *ms);
/* One row `name` with PyTorch's figure, measured interleaved with the tool: each of
 * bench_interleaved_rounds rounds takes one tool sample and PyTorch's best of 1 and nproc
 * threads; the row holds PyTorch's min / median / max and, in its note, the tool's time per round
 * against it ('tool_row' names the tool's row). A single "pytorch" row saying why when torch is
 * absent. */
void bench_torch_rows(bench_ctx *b, const char *model, int size, const char *name, const char *shape,
                      const char *tool_row, bench_sample_fn tool, void *arg);

#define BENCH_SUITE(name, summary) int bench_##name(bench_ctx *b);
#include "app/bench_suites.def"
#undef BENCH_SUITE

#endif

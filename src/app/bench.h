/* `text2scene bench`: suites of side-by-side measurements (GPU op vs its C reference, and
 * OpenBLAS where present), printed as a table or JSON. Suites are rows in bench_suites.def:
 * `int bench_<name>(bench_ctx *b)` returning 0, or 1 after t2s_fail. */
#ifndef T2S_APP_BENCH_H
#define T2S_APP_BENCH_H

#include <stddef.h>

#include "gpu/gpu.h"

typedef struct bench_result {
    char suite[32];
    char name[64];
    char shape[96];
    double gpu_ms;     /* per call on the chosen device */
    double work;       /* flops or bytes per call (0: none) */
    char unit[12];     /* "GFLOP/s", "GB/s" or "" */
    double ref_ms;     /* plain C reference per call, < 0 when not measured */
    double blas_ms;    /* OpenBLAS per call, < 0 when not measured */
    char note[160];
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

/* The last result called name, or NULL. */
const bench_result *bench_find(const bench_ctx *b, const char *name);
/* PyTorch peers (bench_torch.c): 1 when python3 can import torch (version into buf). */
int bench_torch_available(char *version, size_t size);
/* ms of tools/torch_baseline.py MODEL (clip: per image at batch `size`; lnsf: per step over
 * `size` points) with `threads` threads, best of reps; < 0 on failure. */
double bench_torch_ms(const char *model, int size, int threads, int reps);
/* One row `name` with PyTorch's best of 1 and nproc threads, measured now, and the ratio of
 * the row `tool_row` to it; a single "pytorch" row saying why when torch is absent. */
void bench_torch_rows(bench_ctx *b, const char *model, int size, const char *name, const char *shape,
                      const char *tool_row);

#define BENCH_SUITE(name, summary) int bench_##name(bench_ctx *b);
#include "app/bench_suites.def"
#undef BENCH_SUITE

#endif

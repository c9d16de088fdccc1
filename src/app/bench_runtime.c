/* Runtime costs that every op pays: a dispatch, a resubmitted sequence, a buffer copy. */
#include <stdio.h>

#include "app/bench.h"
#include "core/clock.h"

int bench_runtime(bench_ctx *b)
{
    gpu_ctx *g = b->gpu;
    const uint32_t n = 1u << 22; /* 16 MiB of floats */
    gpu_buf x, y;
    if (gpu_alloc(g, (uint64_t)n * 4, &x) != T2S_OK || gpu_alloc(g, (uint64_t)n * 4, &y) != T2S_OK) return 1;
    gpu_seq *s;
    if (gpu_seq_create(g, &s) != T2S_OK) return 1;

    /* 100 tiny dispatches into disjoint ranges: no barriers, pure recording + dispatch overhead */
    struct { uint32_t n; float step; } pc = {256, 1.0f};
    for (int i = 0; i < 100; i++) {
        gpu_buf v = gpu_view(x, (uint64_t)i * 1024, 1024);
        gpu_cmd_dispatch(s, GPU_OP_fill_iota, &v, 1, &pc, sizeof pc, 256, 1, 1);
    }
    if (gpu_seq_run(s) != T2S_OK) return 1;
    int reps = bench_reps(b, 2.0);
    double t0 = t2s_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) return 1;
    double per_seq = (t2s_now_ms() - t0) / reps;
    bench_add(b, "dispatch", "100 x 256 elements", per_seq / 100, 0, "", -1, -1);
    bench_add(b, "resubmit", "sequence of 100 dispatches", per_seq, 0, "", -1, -1);

    if (gpu_seq_reset(s) != T2S_OK) return 1;
    gpu_cmd_copy(s, x, y);
    reps = bench_reps(b, 5.0);
    if (gpu_seq_run(s) != T2S_OK) return 1;
    t0 = t2s_now_ms();
    for (int r = 0; r < reps; r++)
        if (gpu_seq_run(s) != T2S_OK) return 1;
    double copy_ms = (t2s_now_ms() - t0) / reps;
    bench_add(b, "copy", "16 MiB", copy_ms, 2.0 * n * 4, "GB/s", -1, -1);
    gpu_seq_destroy(s);
    gpu_free(g, &x);
    gpu_free(g, &y);
    return 0;
}

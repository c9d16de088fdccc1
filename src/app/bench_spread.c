/* Repeated measurements summarised as min / median / max, and the wording of a comparison whose
 * samples disagree too much to conclude from. */
#include <stdio.h>
#include <stdlib.h>

#include "app/bench.h"
#include "core/clock.h"

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

bench_spread bench_spread_of(double *samples, int n)
{
    bench_spread s = {0, 0, 0, n > 0 ? n : 0};
    if (n <= 0) return s;
    qsort(samples, (size_t)n, sizeof *samples, cmp_double);
    s.min = samples[0];
    s.max = samples[n - 1];
    s.median = n % 2 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
    return s;
}

int bench_spread_wide(const bench_spread *s)
{
    return s->n >= 2 && s->min > 0 && s->max / s->min > BENCH_SPREAD_WIDE;
}

void bench_set_spread(bench_result *r, const bench_spread *tool, const bench_spread *peer)
{
    if (tool && tool->n > 0) r->gpu_ms = tool->median, r->spread = *tool;
    if (peer && peer->n > 0) r->blas_ms = peer->median, r->peer = *peer;
}

int bench_interleaved_rounds(const bench_ctx *b) { return b->quick ? 3 : 7; }

void bench_ratio_note(char *note, size_t size, const char *peer_name, const bench_spread *tool,
                      const bench_spread *peer, const bench_spread *ratio)
{
    const int wide = bench_spread_wide(tool) || bench_spread_wide(peer) || bench_spread_wide(ratio);
    snprintf(note, size, "%d rounds interleaved with %s: %.2fx its time (per round %.2f-%.2f)%s", ratio->n, peer_name,
             ratio->median, ratio->min, ratio->max, wide ? "; spread too wide to conclude (max/min > 1.25)" : "");
}

int bench_interleave_seqs(gpu_seq *const *seqs, int n, int rounds, int per, bench_spread *spread, bench_spread *ratio)
{
    enum { MAX_SEQS = 8 };
    double ms[MAX_SEQS][BENCH_MAX_ROUNDS], rs[MAX_SEQS][BENCH_MAX_ROUNDS];
    if (n > MAX_SEQS) n = MAX_SEQS;
    if (rounds > BENCH_MAX_ROUNDS) rounds = BENCH_MAX_ROUNDS;
    if (per < 1) per = 1;
    for (int r = 0; r < rounds; r++)
        for (int v = 0; v < n; v++) {
            double t0 = t2s_now_ms();
            for (int i = 0; i < per; i++)
                if (gpu_seq_run(seqs[v]) != T2S_OK) return 1;
            ms[v][r] = (t2s_now_ms() - t0) / per;
        }
    for (int v = 0; v < n; v++) {
        for (int r = 0; r < rounds; r++) rs[v][r] = ms[v][r] / ms[0][r];
        spread[v] = bench_spread_of(ms[v], rounds);
        ratio[v] = bench_spread_of(rs[v], rounds);
    }
    return 0;
}

/* The PyTorch peer measured in the same run (tools/torch_baseline.py, Debian's python3-torch). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "app/bench.h"
#include "core/fs.h"
#include "core/status.h"

/* Debian's torch lives with Debian's python; a python3 on PATH may be another one. */
static const char *python(void)
{
    const char *p = getenv("T2S_PYTHON");
    if (p && *p) return p;
    return access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
}

int bench_torch_available(char *version, size_t size)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s -c 'import torch; print(torch.__version__)' 2>/dev/null", python());
    FILE *f = popen(cmd, "r");
    if (!f) return 0;
    char line[128] = "";
    const int got = fgets(line, sizeof line, f) != NULL;
    const int rc = pclose(f);
    if (!got || rc != 0) return 0;
    line[strcspn(line, "\n")] = 0;
    if (version) snprintf(version, size, "%s", line);
    return 1;
}

double bench_torch_ms(const char *model, int size, int threads, int reps)
{
    char cmd[5200];
    snprintf(cmd, sizeof cmd, "%s '%s/tools/torch_baseline.py' %s --%s %d --threads %d --reps %d 2>/dev/null", python(),
             t2s_data_dir(), model, strcmp(model, "clip") ? "points" : "batch", size, threads, reps);
    FILE *f = popen(cmd, "r");
    if (!f) return -1;
    char line[1024] = "";
    const int got = fgets(line, sizeof line, f) != NULL;
    if (pclose(f) != 0 || !got) return -1;
    cJSON *j = cJSON_Parse(line);
    const cJSON *ms = cJSON_GetObjectItem(j, "ms");
    const double v = cJSON_IsNumber(ms) ? ms->valuedouble : -1;
    cJSON_Delete(j);
    return v;
}

const bench_result *bench_find(const bench_ctx *b, const char *name)
{
    for (int i = b->n_results - 1; i >= 0; i--)
        if (!strcmp(b->results[i].name, name)) return &b->results[i];
    return NULL;
}

void bench_torch_rows(bench_ctx *b, const char *model, int size, const char *name, const char *shape,
                      const char *tool_row, bench_sample_fn tool, void *arg)
{
    char version[64];
    if (!bench_torch_available(version, sizeof version)) {
        if (!bench_find(b, "pytorch")) {
            bench_result *r = bench_add(b, "pytorch", "-", 0, 0, "", -1, -1);
            snprintf(r->note, sizeof r->note, "not measured: python3-torch is not importable (apt install python3-torch)");
        }
        return;
    }
    const int nproc = (int)sysconf(_SC_NPROCESSORS_ONLN);
    enum { MAX_ROUNDS = 16 };
    int rounds = bench_interleaved_rounds(b);
    if (rounds > MAX_ROUNDS) rounds = MAX_ROUNDS;
    /* per round: the tool, then PyTorch at 1 and at nproc threads (one timed run each, after the
     * script's warm-up), so a change of the neighbours' load falls on both sides alike */
    double tool_ms[MAX_ROUNDS], peer_ms[MAX_ROUNDS], ratio[MAX_ROUNDS], one_best = 1e300, all_best = 1e300;
    for (int r = 0; r < rounds; r++) {
        if (tool(arg, &tool_ms[r])) {
            bench_result *row = bench_add(b, name, shape, 0, 0, "", -1, -1);
            snprintf(row->note, sizeof row->note, "not measured: the tool's run failed: %s", t2s_last_error());
            return;
        }
        const double one = bench_torch_ms(model, size, 1, 1);
        const double all = nproc > 1 ? bench_torch_ms(model, size, nproc, 1) : one;
        if (one < 0 || all < 0) {
            bench_result *row = bench_add(b, name, shape, 0, 0, "", -1, -1);
            snprintf(row->note, sizeof row->note, "PyTorch %s: the baseline script failed", version);
            return;
        }
        one_best = one < one_best ? one : one_best;
        all_best = all < all_best ? all : all_best;
        peer_ms[r] = one < all ? one : all;
        ratio[r] = tool_ms[r] / peer_ms[r];
    }
    const bench_spread ts = bench_spread_of(tool_ms, rounds), ps = bench_spread_of(peer_ms, rounds),
                       rs = bench_spread_of(ratio, rounds);
    const bench_result *t = bench_find(b, tool_row);
    bench_result *row = bench_add(b, name, shape, ps.median, t ? t->work : 0, t ? t->unit : "", -1, -1);
    bench_set_spread(row, &ps, NULL);
    char cmp[144];
    bench_ratio_note(cmp, sizeof cmp, "PyTorch", &ts, &ps, &rs);
    snprintf(row->note, sizeof row->note, "PyTorch %s, best of 1 thread (min %.1f) and %d (min %.1f); '%s' %.1f-%.1f, %s",
             version, one_best, nproc, all_best, tool_row, ts.min, ts.max, cmp);
}

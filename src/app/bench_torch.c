/* The PyTorch peer measured in the same run (tools/torch_baseline.py, Debian's python3-torch). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "app/bench.h"
#include "core/fs.h"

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
                      const char *tool_row)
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
    const int reps = b->quick ? 2 : 5;
    const double one = bench_torch_ms(model, size, 1, reps);
    const double all = nproc > 1 ? bench_torch_ms(model, size, nproc, reps) : one;
    if (one < 0 || all < 0) {
        bench_result *r = bench_add(b, name, shape, 0, 0, "", -1, -1);
        snprintf(r->note, sizeof r->note, "PyTorch %s: the baseline script failed", version);
        return;
    }
    const double best = one < all ? one : all;
    const bench_result *t = bench_find(b, tool_row);
    bench_result *r = bench_add(b, name, shape, best, t ? t->work : 0, t ? t->unit : "", -1, -1);
    if (t && t->gpu_ms > 0)
        snprintf(r->note, sizeof r->note, "PyTorch %s: 1 thread %.1f, %d threads %.1f; '%s' is %.2fx its best", version,
                 one, nproc, all, tool_row, t->gpu_ms / best);
    else snprintf(r->note, sizeof r->note, "PyTorch %s: 1 thread %.1f, %d threads %.1f", version, one, nproc, all);
}

/* text2scene bench [--quick] [--json] [SUITE...] */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>

#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "app/bench.h"
#include "core/json_alloc.h"

typedef struct suite {
    const char *name;
    const char *summary;
    int (*run)(bench_ctx *b);
} suite;

static const suite suites[] = {
#define BENCH_SUITE(name, summary) {#name, summary, bench_##name},
#include "app/bench_suites.def"
#undef BENCH_SUITE
};
#define N_SUITES ((int)(sizeof suites / sizeof suites[0]))

const char *bench_shared_dir(char *buf, size_t size)
{
    const char *env = getenv("T2S_SHARED_DATA");
    if (env && *env) snprintf(buf, size, "%s", env);
#ifdef T2S_SOURCE_DIR
    else snprintf(buf, size, "%s/../shared/data", T2S_SOURCE_DIR);
#else
    else return NULL; /* a relocatable build knows no source tree beside it */
#endif
    struct stat st;
    return stat(buf, &st) == 0 && S_ISDIR(st.st_mode) ? buf : NULL;
}

double bench_cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

int bench_reps(const bench_ctx *b, double est_ms)
{
    double budget = b->quick ? 300.0 : 1500.0;
    int n = est_ms > 0 ? (int)(budget / est_ms) : 10;
    if (n < 1) n = 1;
    if (n > 1000) n = 1000;
    return n;
}

bench_result *bench_add(bench_ctx *b, const char *name, const char *shape, double gpu_ms, double work,
                        const char *unit, double ref_ms, double blas_ms)
{
    if (b->n_results == b->cap_results) {
        const int cap = b->cap_results ? 2 * b->cap_results : 32;
        bench_result *grown = realloc(b->results, cap * sizeof *grown);
        if (!grown) { /* the caller writes its note into a row that is not kept */
            static bench_result lost;
            b->rows_lost++;
            memset(&lost, 0, sizeof lost);
            return &lost;
        }
        b->results = grown;
        b->cap_results = cap;
    }
    bench_result *r = &b->results[b->n_results++];
    memset(r, 0, sizeof *r);
    snprintf(r->suite, sizeof r->suite, "%s", b->current_suite ? b->current_suite : "");
    snprintf(r->name, sizeof r->name, "%s", name);
    snprintf(r->shape, sizeof r->shape, "%s", shape ? shape : "");
    snprintf(r->unit, sizeof r->unit, "%s", unit ? unit : "");
    r->gpu_ms = gpu_ms;
    r->work = work;
    r->ref_ms = ref_ms;
    r->blas_ms = blas_ms;
    /* progress on stderr so long runs show life; results go to stdout at the end */
    fprintf(stderr, "bench %s/%s %s: %.3f ms\n", r->suite, name, r->shape, gpu_ms);
    return r;
}

static double rate(double work, double ms, const char *unit)
{
    if (work <= 0 || ms <= 0) return 0;
    return work / (ms * 1e-3) / 1e9; /* GFLOP/s or GB/s */
}

/* A number, or null (with a warning) when a measurement came out NaN or infinite. */
static void add_number(cJSON *o, const char *key, double v)
{
    if (isfinite(v)) cJSON_AddNumberToObject(o, key, v);
    else cJSON_AddNullToObject(o, key), fprintf(stderr, "text2scene bench: warning: %s is not finite\n", key);
}

static t2s_status print_json(const bench_ctx *b)
{
    const gpu_profile *p = gpu_get_profile(b->gpu);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "device", p->device_name);
    cJSON_AddStringToObject(root, "driver", p->driver_name);
    cJSON_AddBoolToObject(root, "quick", b->quick);
    cJSON *results = cJSON_AddArrayToObject(root, "results");
    for (int i = 0; i < b->n_results; i++) {
        const bench_result *r = &b->results[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "suite", r->suite);
        cJSON_AddStringToObject(o, "name", r->name);
        cJSON_AddStringToObject(o, "shape", r->shape);
        if (!r->rate_only) add_number(o, "gpu_ms", r->gpu_ms);
        if (r->spread.n) { /* gpu_ms is the median of these samples */
            add_number(o, "gpu_min_ms", r->spread.min);
            add_number(o, "gpu_max_ms", r->spread.max);
            cJSON_AddNumberToObject(o, "samples", r->spread.n);
            cJSON_AddBoolToObject(o, "spread_wide", bench_spread_wide(&r->spread) || bench_spread_wide(&r->peer));
        }
        if (r->unit[0]) {
            cJSON_AddStringToObject(o, "unit", r->unit);
            add_number(o, "gpu_rate", rate(r->work, r->gpu_ms, r->unit));
        }
        if (r->ref_ms >= 0) {
            add_number(o, "ref_ms", r->ref_ms);
            add_number(o, "speedup_vs_ref", r->ref_ms / r->gpu_ms);
            if (r->unit[0]) add_number(o, "ref_rate", rate(r->work, r->ref_ms, r->unit));
        }
        if (r->blas_ms >= 0) {
            add_number(o, "blas_ms", r->blas_ms);
            if (r->peer.n) add_number(o, "blas_min_ms", r->peer.min), add_number(o, "blas_max_ms", r->peer.max);
            add_number(o, "ratio_to_blas", r->blas_ms / r->gpu_ms);
            if (r->unit[0]) add_number(o, "blas_rate", rate(r->work, r->blas_ms, r->unit));
        }
        if (r->note[0]) cJSON_AddStringToObject(o, "note", r->note);
        t2s_json_append(results, o);
    }
    return app_json_print(root);
}

static void print_table(const bench_ctx *b)
{
    const gpu_profile *p = gpu_get_profile(b->gpu);
    printf("device: %s (%s)%s\n", p->device_name, p->driver_name, b->quick ? ", quick" : "");
    /* ms columns: medians of the samples where a row has several (their min-max beside) */
    printf("%-9s %-22s %-26s %10s %19s %10s %10s %8s %10s %8s\n", "suite", "name", "shape", "gpu ms", "min-max", "rate",
           "C ref ms", "x ref", "blas ms", "x blas");
    for (int i = 0; i < b->n_results; i++) {
        const bench_result *r = &b->results[i];
        char rate_s[32] = "", ref_s[32] = "", refx[32] = "", blas_s[32] = "", blasx[32] = "", range[48] = "";
        if (r->spread.n > 1)
            snprintf(range, sizeof range, "%.3f-%.3f%s", r->spread.min, r->spread.max, bench_spread_wide(&r->spread) ? "!" : "");
        if (r->unit[0]) snprintf(rate_s, sizeof rate_s, "%.1f %s", rate(r->work, r->gpu_ms, r->unit), r->unit[1] == 'F' ? "GF/s" : "GB/s");
        if (r->ref_ms >= 0) {
            snprintf(ref_s, sizeof ref_s, "%.3f", r->ref_ms);
            snprintf(refx, sizeof refx, "%.2f", r->ref_ms / r->gpu_ms);
        }
        if (r->blas_ms >= 0) {
            snprintf(blas_s, sizeof blas_s, "%.3f", r->blas_ms);
            snprintf(blasx, sizeof blasx, "%.2f", r->blas_ms / r->gpu_ms);
        }
        char ms[32] = "-";
        if (!r->rate_only) snprintf(ms, sizeof ms, "%.3f", r->gpu_ms);
        printf("%-9s %-22s %-26s %10s %19s %10s %10s %8s %10s %8s%s%s\n", r->suite, r->name, r->shape, ms, range, rate_s,
               ref_s, refx, blas_s, blasx, r->note[0] ? "  " : "", r->note);
    }
}

int cmd_bench(int argc, char **argv)
{
    static char usage_text[4096];
    int off = snprintf(usage_text, sizeof usage_text,
                       "usage: text2scene bench [--quick] [--json] [SUITE...]\n"
                       "  Times GPU ops side by side with their C references (and OpenBLAS where installed).\n"
                       "  --quick  fewer repetitions (seconds, not minutes)\n  --json   machine-readable output\n"
                       "  Times are medians of repeated samples, min-max beside ('!': max over 1.25x min); a peer\n"
                       "  (OpenBLAS, PyTorch) is timed in rounds interleaved with the tool, and a comparison whose\n"
                       "  spread is that wide says it is too wide to conclude.\nsuites:\n");
    for (int i = 0; i < N_SUITES; i++)
        off += snprintf(usage_text + off, sizeof usage_text - (size_t)off, "  %-10s %s\n", suites[i].name, suites[i].summary);
    int json = 0, quick = 0;
    app_opt opts[] = {{"json", 0, NULL, &json}, {"quick", 0, NULL, &quick}};
    const char *pos[32];
    int n_pos;
    int rc = app_parse("bench", argc, argv, opts, 2, pos, &n_pos, 32, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    for (int i = 0; i < n_pos; i++) {
        int found = 0;
        for (int k = 0; k < N_SUITES; k++) found |= !strcmp(pos[i], suites[k].name);
        if (!found) return app_usage_error("bench", "unknown suite '%s'", pos[i]);
    }
    bench_ctx b = {.quick = quick};
    t2s_status s = gpu_create(NULL, &b.gpu);
    if (s != T2S_OK) return app_fail("bench", s);
    int failed = 0;
    for (int k = 0; k < N_SUITES; k++) {
        int wanted = n_pos == 0;
        for (int i = 0; i < n_pos; i++) wanted |= !strcmp(pos[i], suites[k].name);
        if (!wanted) continue;
        b.current_suite = suites[k].name;
        if (suites[k].run(&b) != 0) {
            fprintf(stderr, "text2scene bench: suite %s failed: %s\n", suites[k].name, t2s_last_error());
            failed = 1;
        }
    }
    if (b.rows_lost) {
        fprintf(stderr, "text2scene bench: out of memory: %d result rows lost (bench_add)\n", b.rows_lost);
        failed = 1;
    }
    if (json) {
        if ((s = print_json(&b)) != T2S_OK) failed = app_fail("bench", s);
    } else
        print_table(&b);
    gpu_destroy(b.gpu);
    free(b.results);
    return failed ? EXIT_FAIL : EXIT_OK;
}

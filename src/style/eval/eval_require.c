/* Reading metrics out of an eval.json document by path, --require gates and --baseline
 * regressions (eval.h). */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/eval/eval.h"

static int number_of(const cJSON *v, double *out)
{
    if (!v) return -1;
    if (!cJSON_IsNumber(v)) return -2;
    *out = v->valuedouble;
    return 0;
}

int t2s_eval_value(const cJSON *eval, const char *path, double *v)
{
    if (!strncmp(path, "scene.", 6))
        return number_of(cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(eval, "scene"), path + 6), v);
    if (strncmp(path, "objects.", 8)) return -1;
    const char *rest = path + 8, *dot = strrchr(rest, '.');
    if (!dot || dot == rest || !dot[1]) return -1;
    const char *metric = dot + 1;
    const size_t id_len = (size_t)(dot - rest);
    const cJSON *objs = cJSON_GetObjectItemCaseSensitive(eval, "objects"), *o;
    const int agg_max = id_len == 3 && !strncmp(rest, "max", 3), agg_mean = id_len == 4 && !strncmp(rest, "mean", 4);
    if (agg_max || agg_mean) {
        double acc = agg_max ? -INFINITY : 0;
        int n = 0, worst = -1;
        cJSON_ArrayForEach(o, objs) {
            double x;
            const int r = number_of(cJSON_GetObjectItemCaseSensitive(o, metric), &x);
            if (r == -2) worst = -2;
            if (r) continue;
            acc = agg_max ? fmax(acc, x) : acc + x;
            n++;
        }
        if (!n) return worst;
        *v = agg_max ? acc : acc / n;
        return 0;
    }
    cJSON_ArrayForEach(o, objs) {
        const cJSON *id = cJSON_GetObjectItemCaseSensitive(o, "id");
        if (cJSON_IsString(id) && strlen(id->valuestring) == id_len && !strncmp(id->valuestring, rest, id_len))
            return number_of(cJSON_GetObjectItemCaseSensitive(o, metric), v);
    }
    return -1;
}

int t2s_eval_require(const cJSON *eval, const char *expr, char *msg, size_t size)
{
    static const char *const ops[] = {"<=", ">=", "<", ">"};
    const char *at = NULL;
    int op = -1;
    for (const char *p = expr; *p && op < 0; p++)
        for (int k = 0; k < 4; k++)
            if (!strncmp(p, ops[k], strlen(ops[k]))) { at = p, op = k; break; }
    if (op < 0) {
        snprintf(msg, size, "--require '%s': expected PATH OP NUMBER with OP one of <= >= < >", expr);
        return -1;
    }
    char path[256];
    size_t n = (size_t)(at - expr);
    while (n && (expr[n - 1] == ' ')) n--;
    size_t b = 0;
    while (b < n && expr[b] == ' ') b++;
    if (n - b == 0 || n - b >= sizeof path) {
        snprintf(msg, size, "--require '%s': no metric path before '%s'", expr, ops[op]);
        return -1;
    }
    memcpy(path, expr + b, n - b);
    path[n - b] = 0;
    const char *num = at + strlen(ops[op]);
    char *end;
    errno = 0;
    const double want = strtod(num, &end);
    while (*end == ' ') end++;
    if (end == num || *end || errno || !isfinite(want)) {
        snprintf(msg, size, "--require '%s': '%s' is not a number", expr, num);
        return -1;
    }
    double got;
    const int r = t2s_eval_value(eval, path, &got);
    if (r == -1) {
        snprintf(msg, size, "--require '%s': no metric '%s' (paths: scene.M, objects.max.M, objects.mean.M, objects.ID.M)",
                 expr, path);
        return -1;
    }
    if (r == -2) { /* a gate on a metric the run cannot show is not met */
        snprintf(msg, size, "requirement failed: %s %s %g (it has no value in this run: no CLIP weights, or not measurable)",
                 path, ops[op], want);
        return 0;
    }
    const int ok = op == 0 ? got <= want : op == 1 ? got >= want : op == 2 ? got < want : got > want;
    if (!ok) snprintf(msg, size, "requirement failed: %s %s %g (it is %.6g)", path, ops[op], want, got);
    return ok;
}

/* What --baseline compares, and which way is better (docs/eval.md). */
static const struct { const char *metric; int higher_better; } regress_metrics[] = {
    {"l_hist", 0}, {"hue_outside", 0}, {"seam_jump", 0}, {"clip_text", 1}, {"clip_style", 1}, {"r_precision", 1},
    {"peak_device_mib", 0},
};

static int check_one(const char *path, double now, double base, int higher_better, char *msg, size_t size)
{
    const double worse = higher_better ? base - now : now - base;
    if (!(worse > T2S_EVAL_BASELINE_MARGIN * fabs(base) && worse > T2S_EVAL_BASELINE_FLOOR)) return 0;
    const size_t len = strlen(msg);
    if (len + 1 < size)
        snprintf(msg + len, size - len, "%sregression: %s %.6g (baseline %.6g, margin %g%%)", len ? "\n" : "", path, now,
                 base, 100 * T2S_EVAL_BASELINE_MARGIN);
    return 1;
}

int t2s_eval_regressions(const cJSON *eval, const cJSON *base, char *msg, size_t size)
{
    int n = 0;
    if (size) msg[0] = 0;
    char path[300];
    for (size_t m = 0; m < sizeof regress_metrics / sizeof regress_metrics[0]; m++) {
        double a, b;
        snprintf(path, sizeof path, "scene.%s", regress_metrics[m].metric);
        if (!t2s_eval_value(eval, path, &a) && !t2s_eval_value(base, path, &b))
            n += check_one(path, a, b, regress_metrics[m].higher_better, msg, size);
        const cJSON *o;
        cJSON_ArrayForEach(o, cJSON_GetObjectItemCaseSensitive(eval, "objects")) {
            const cJSON *id = cJSON_GetObjectItemCaseSensitive(o, "id");
            if (!cJSON_IsString(id)) continue;
            snprintf(path, sizeof path, "objects.%s.%s", id->valuestring, regress_metrics[m].metric);
            if (!t2s_eval_value(eval, path, &a) && !t2s_eval_value(base, path, &b))
                n += check_one(path, a, b, regress_metrics[m].higher_better, msg, size);
        }
    }
    return n;
}

/* `text2scene batch JOBS.json --collect`: the state of every job (all shards) from what the
 * workers left in the output folders, as one table and one batch_summary.json. Reads files
 * only (no device), so it runs on a login node while the shards are still going.
 * A job is
 *  - done:       summary.json is there (it is written last);
 *  - running:    no summary, and run.lock's holder is alive (core/runlock.h rules);
 *  - failed:     no summary, and log.jsonl ends in a "failed" or "interrupted" event;
 *  - unfinished: a checkpoint or log without an end (the worker was killed); re-run its shard;
 *  - missing:    nothing in its folder yet. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "app/app.h"
#include "app/batch.h"
#include "core/fs.h"
#include "core/json_alloc.h"
#include "core/runlock.h"
#include "style/eval/eval.h"

typedef struct job_state {
    const char *state;
    double seconds, hist_before, hist_after, base_final;
    char detail[512]; /* the error of a failed job, the holder of a running one */
} job_state;

static int has(const char *dir, const char *name)
{
    char p[1200];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return access(p, F_OK) == 0;
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : -1;
}

static cJSON *read_json(const char *dir, const char *name)
{
    char p[1200], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    if (t2s_read_file(p, &text, &n) != T2S_OK) { t2s_clear_error(); return NULL; }
    cJSON *j = cJSON_Parse(text);
    free(text);
    return j;
}

/* The last event of log.jsonl, parsed (NULL when there is none). */
static cJSON *last_log_event(const char *dir)
{
    char p[1200], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/log.jsonl", dir);
    if (t2s_read_file(p, &text, &n) != T2S_OK) { t2s_clear_error(); return NULL; }
    while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == '\r')) text[--n] = 0;
    char *line = strrchr(text, '\n');
    cJSON *e = cJSON_Parse(line ? line + 1 : text);
    free(text);
    return e;
}

static void judge(const char *dir, double lock_stale_s, job_state *st)
{
    memset(st, 0, sizeof *st);
    st->seconds = st->hist_before = st->hist_after = st->base_final = -1;
    cJSON *sum = has(dir, "summary.json") ? read_json(dir, "summary.json") : NULL;
    if (sum) {
        st->state = "done";
        st->seconds = num(cJSON_GetObjectItemCaseSensitive(sum, "seconds"), "total");
        const cJSON *losses = cJSON_GetObjectItemCaseSensitive(sum, "losses");
        st->hist_before = num(losses, "hist_before");
        st->hist_after = num(losses, "hist_after");
        st->base_final = num(losses, "base_final");
        cJSON_Delete(sum);
        return;
    }
    t2s_lock_holder h;
    if (t2s_runlock_read(dir, &h) && !t2s_runlock_is_stale(&h, lock_stale_s)) {
        st->state = "running";
        snprintf(st->detail, sizeof st->detail, "host %s, pid %ld, for %.0f s", h.parsed ? h.host : "?", h.pid,
                 h.parsed ? difftime(time(NULL), (time_t)h.started) : 0.0);
        return;
    }
    cJSON *e = last_log_event(dir);
    const cJSON *ev = cJSON_GetObjectItemCaseSensitive(e, "event");
    if (cJSON_IsString(ev) && (!strcmp(ev->valuestring, "failed") || !strcmp(ev->valuestring, "interrupted"))) {
        const cJSON *err = cJSON_GetObjectItemCaseSensitive(e, "error");
        st->state = "failed";
        snprintf(st->detail, sizeof st->detail, "%s", cJSON_IsString(err) ? err->valuestring : ev->valuestring);
    } else if (has(dir, "checkpoint.t2s") || has(dir, "log.jsonl")) {
        st->state = "unfinished";
        snprintf(st->detail, sizeof st->detail, "stopped without a record (killed?); re-run its shard to resume");
    } else {
        st->state = "missing";
    }
    cJSON_Delete(e);
}

/* Scene metrics of `text2scene eval` averaged over the jobs whose folder has an eval.json. */
static const char *const eval_mean_keys[] = {"l_hist", "l_hist_before", "hue_outside", "seam_jump", "clip_text",
                                             "clip_style", "r_precision", "parts", "seconds", "peak_device_mib"};
enum { N_EVAL_MEANS = sizeof eval_mean_keys / sizeof eval_mean_keys[0] };

static int add_eval(const char *dir, double sum[N_EVAL_MEANS], int count[N_EVAL_MEANS])
{
    if (!has(dir, "eval.json")) return 0;
    cJSON *e = read_json(dir, "eval.json");
    if (!e) return 0;
    char path[64];
    for (int i = 0; i < N_EVAL_MEANS; i++) {
        double v;
        snprintf(path, sizeof path, "scene.%s", eval_mean_keys[i]);
        if (t2s_eval_value(e, path, &v) == 0) sum[i] += v, count[i]++;
    }
    cJSON_Delete(e);
    return 1;
}

static void add_num(cJSON *o, const char *key, double v)
{
    if (v >= 0) cJSON_AddNumberToObject(o, key, v);
    else cJSON_AddNullToObject(o, key);
}

int batch_collect(const char *jobs_path, const batch_job *jobs, int n, const char *summary_path, double lock_stale_s)
{
    static const char *states[5] = {"done", "failed", "running", "unfinished", "missing"};
    int counts[5] = {0};
    double work_s = 0, eval_sum[N_EVAL_MEANS] = {0};
    int eval_count[N_EVAL_MEANS] = {0}, n_eval = 0;
    cJSON *root = cJSON_CreateObject(), *list = cJSON_CreateArray();
    if (!root || !list) { cJSON_Delete(root); cJSON_Delete(list); fprintf(stderr, "text2scene batch: out of memory\n"); return EXIT_FAIL; }
    printf("%-4s %-10s %-32s %9s %9s %9s  %s\n", "job", "state", "out", "seconds", "hist 0", "hist end", "detail");
    for (int k = 0; k < n; k++) {
        job_state st;
        judge(jobs[k].out, lock_stale_s, &st);
        for (int i = 0; i < 5; i++) counts[i] += !strcmp(st.state, states[i]);
        if (st.seconds > 0) work_s += st.seconds;
        if (!strcmp(st.state, "done")) n_eval += add_eval(jobs[k].out, eval_sum, eval_count);
        char sec[16] = "-", h0[16] = "-", h1[16] = "-";
        if (st.seconds >= 0) snprintf(sec, sizeof sec, "%.1f", st.seconds);
        if (st.hist_before >= 0) snprintf(h0, sizeof h0, "%.4f", st.hist_before);
        if (st.hist_after >= 0) snprintf(h1, sizeof h1, "%.4f", st.hist_after);
        printf("%-4d %-10s %-32.32s %9s %9s %9s  %s\n", k, st.state, jobs[k].out, sec, h0, h1, st.detail);
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "job", k);
        cJSON_AddStringToObject(o, "scene", jobs[k].scene);
        cJSON_AddStringToObject(o, "style", jobs[k].style);
        cJSON_AddStringToObject(o, "out", jobs[k].out);
        cJSON_AddStringToObject(o, "state", st.state);
        add_num(o, "seconds", st.seconds);
        add_num(o, "hist_before", st.hist_before);
        add_num(o, "hist_after", st.hist_after);
        add_num(o, "base_final", st.base_final);
        if (st.detail[0]) cJSON_AddStringToObject(o, "detail", st.detail);
        t2s_json_append(list, o);
    }
    printf("%d jobs: %d done, %d failed, %d running, %d unfinished, %d missing; %.1f s of work in the done jobs\n", n,
           counts[0], counts[1], counts[2], counts[3], counts[4], work_s);
    cJSON_AddStringToObject(root, "jobs_file", jobs_path);
    cJSON_AddNumberToObject(root, "jobs_total", n);
    cJSON *c = cJSON_AddObjectToObject(root, "counts");
    for (int i = 0; i < 5; i++) cJSON_AddNumberToObject(c, states[i], counts[i]);
    cJSON_AddNumberToObject(root, "seconds_done_jobs", work_s);
    /* run `text2scene eval` on the job folders first: this reads their eval.json (no device here) */
    cJSON *em = cJSON_AddObjectToObject(root, "eval_means");
    cJSON_AddNumberToObject(em, "jobs_with_eval", n_eval);
    for (int i = 0; i < N_EVAL_MEANS; i++)
        if (eval_count[i]) cJSON_AddNumberToObject(em, eval_mean_keys[i], eval_sum[i] / eval_count[i]);
        else cJSON_AddNullToObject(em, eval_mean_keys[i]);
    if (n_eval) printf("eval (%d jobs with eval.json): mean scene L_hist %.4f\n", n_eval,
                       eval_count[0] ? eval_sum[0] / eval_count[0] : -1.0);
    t2s_json_set(root, "jobs", list);
    /* main took the first mark (app_json_print): a dropped member is out of memory too */
    char *text = t2s_json_check(0, "cJSON (batch_summary.json)") == T2S_OK ? cJSON_Print(root) : NULL;
    cJSON_Delete(root);
    t2s_status s = text ? t2s_write_file_atomic(summary_path, text, strlen(text))
                        : T2S_NOMEM("cJSON_Print(batch_summary.json)");
    free(text);
    if (s != T2S_OK) return app_fail("batch", s);
    fprintf(stderr, "text2scene batch: %s\n", summary_path);
    return counts[0] == n ? EXIT_OK : EXIT_FAIL;
}

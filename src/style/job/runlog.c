#define _POSIX_C_SOURCE 200809L
#include "style/job/runlog.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "core/clock.h"

t2s_status t2s_runlog_open(t2s_runlog *log, const char *path)
{
    memset(log, 0, sizeof *log);
    log->t0_ms = t2s_now_ms();
    if (path) {
        log->file = fopen(path, "a");
        if (!log->file) return t2s_fail(T2S_E_RUNTIME, "%s: cannot open for writing: %s", path, strerror(errno));
    }
    return T2S_OK;
}

void t2s_runlog_close(t2s_runlog *log)
{
    if (log->file) fclose(log->file);
    for (int i = 0; i < log->n_curves; i++) {
        free(log->curves[i].values);
        free(log->curves[i].iters);
    }
    free(log->curves);
    memset(log, 0, sizeof *log);
}

void t2s_runlog_event(t2s_runlog *log, const char *event, cJSON *obj)
{
    if (!obj) obj = cJSON_CreateObject();
    cJSON_AddNumberToObject(obj, "t", (t2s_now_ms() - log->t0_ms) / 1e3);
    cJSON_AddStringToObject(obj, "event", event);
    if (log->file) {
        char *line = cJSON_PrintUnformatted(obj);
        if (line) {
            fputs(line, log->file);
            fputc('\n', log->file);
            fflush(log->file); /* a killed run keeps everything up to its last event */
            free(line);
        }
    }
    cJSON_Delete(obj);
}

static t2s_curve *curve(t2s_runlog *log, const char *name)
{
    for (int i = 0; i < log->n_curves; i++)
        if (!strcmp(log->curves[i].name, name)) return &log->curves[i];
    if (log->n_curves == log->cap_curves) {
        const int cap = log->cap_curves ? 2 * log->cap_curves : 16;
        t2s_curve *grown = realloc(log->curves, cap * sizeof *grown);
        if (!grown) return NULL;
        log->curves = grown;
        log->cap_curves = cap;
    }
    t2s_curve *c = &log->curves[log->n_curves++];
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "%s", name);
    return c;
}

void t2s_runlog_curve(t2s_runlog *log, const char *name, int iter, float value)
{
    /* The record is diagnostics and its calls cannot fail a run: out of memory, the point is
     * dropped (the curve has a gap), never written through NULL. */
    t2s_curve *c = curve(log, name);
    if (!c) return;
    if (c->n == c->cap) {
        const int cap = c->cap ? 2 * c->cap : 64;
        float *values = realloc(c->values, cap * sizeof *values);
        if (values) c->values = values;
        int *iters = values ? realloc(c->iters, cap * sizeof *iters) : NULL;
        if (iters) c->iters = iters;
        if (!values || !iters) return;
        c->cap = cap;
    }
    c->values[c->n] = value;
    c->iters[c->n] = iter;
    c->n++;
}

const t2s_curve *t2s_runlog_find_curve(const t2s_runlog *log, const char *name)
{
    for (int i = 0; i < log->n_curves; i++)
        if (!strcmp(log->curves[i].name, name)) return &log->curves[i];
    return NULL;
}

void t2s_runlog_progress(t2s_runlog *log, const char *stage, const char *item, int iter, int total, double loss)
{
    if (log->progress) log->progress(log->progress_user, stage, item, iter, total, loss);
}

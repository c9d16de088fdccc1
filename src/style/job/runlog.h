/* The run's record: log.jsonl (one JSON object per line: stage events, losses, timings) and
 * the loss curves kept in memory for summary.json and the report. Progress reporting goes
 * through a callback so the app decides how to draw it (nothing here prints). */
#ifndef T2S_STYLE_JOB_RUNLOG_H
#define T2S_STYLE_JOB_RUNLOG_H

#include <stdio.h>

#include "core/status.h"

typedef struct cJSON cJSON;

typedef struct t2s_curve {
    char name[64];   /* e.g. "base/total", "detail/bed/clip" */
    float *values;
    int *iters;
    int n, cap;
} t2s_curve;

/* Called by long stages every iteration; the app redraws or prints a line every few seconds. */
typedef void (*t2s_progress_fn)(void *user, const char *stage, const char *item, int iter, int total, double loss);

typedef struct t2s_runlog {
    FILE *file;
    double t0_ms;
    t2s_curve *curves;
    int n_curves, cap_curves;
    t2s_progress_fn progress;
    void *progress_user;
} t2s_runlog;

/* Open (append) log.jsonl; path NULL keeps everything in memory only. */
t2s_status t2s_runlog_open(t2s_runlog *log, const char *path);
void t2s_runlog_close(t2s_runlog *log);
/* Write one event: obj gets "t" (seconds since open) and "event" added; obj is consumed. */
void t2s_runlog_event(t2s_runlog *log, const char *event, cJSON *obj);
/* Append a point to a named loss curve (and to log.jsonl every `every` points, 0: never). */
void t2s_runlog_curve(t2s_runlog *log, const char *name, int iter, float value);
const t2s_curve *t2s_runlog_find_curve(const t2s_runlog *log, const char *name);
void t2s_runlog_progress(t2s_runlog *log, const char *stage, const char *item, int iter, int total, double loss);

#endif

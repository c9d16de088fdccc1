/* The job service (job.h): checkpoints by step and by wall time, the stop request, fault
 * points for the tests, outputs through temporaries, and the clean-up of the stop path. */
#define _POSIX_C_SOURCE 200809L
#include "style/job/job.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/fs.h"
#include "core/log.h"
#include "style/stylize_internal.h"

#define DEFAULT_CHECKPOINT_SECONDS 30.0

/* Serialises what the stop path must not cut in half: a checkpoint being written, the list of
 * temporaries, the renames of publishing. t2s_stylize_abandon takes it and keeps it. */
static pthread_mutex_t writes = PTHREAD_MUTEX_INITIALIZER;
static stz_ctx *current; /* the job t2s_stylize_abandon cleans up after */

double stz_checkpoint_interval(void)
{
    const char *e = getenv("T2S_CHECKPOINT_SECONDS");
    if (!e || !*e) return DEFAULT_CHECKPOINT_SECONDS;
    char *end;
    double v = strtod(e, &end);
    return *end == 0 && v >= 0 ? v : DEFAULT_CHECKPOINT_SECONDS;
}

void stz_job_attach(stz_ctx *c, const char *lock_path)
{
    pthread_mutex_lock(&writes);
    current = c;
    snprintf(c->run.lock_path, sizeof c->run.lock_path, "%s", lock_path ? lock_path : "");
    c->run.last_checkpoint_ms = t2s_now_ms();
    pthread_mutex_unlock(&writes);
}

void stz_job_detach(stz_ctx *c)
{
    pthread_mutex_lock(&writes);
    if (current == c) current = NULL;
    free(c->run.outputs);
    c->run.outputs = NULL;
    c->run.n_outputs = c->run.cap_outputs = 0;
    pthread_mutex_unlock(&writes);
}

void t2s_stylize_abandon(void)
{
    pthread_mutex_lock(&writes); /* waits for a checkpoint being written; never released */
    stz_ctx *c = current;
    if (!c) return;
    for (uint32_t i = 0; i < c->run.n_outputs; i++)
        if (c->run.outputs[i].tmp[0]) unlink(c->run.outputs[i].tmp);
    if (c->run.lock_path[0]) unlink(c->run.lock_path);
}

t2s_status stz_checkpoint(stz_ctx *c)
{
    T2S_TRY(t2s_ckpt_put_u64(&c->ckpt, "inputs_hash", c->inputs_hash));
    char device[320];
    stz_device_identity(c, device, sizeof device);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, "inputs.device", device, strlen(device)));
    /* the model apart, so that `edit` can check a run's checkpoint without loading CLIP */
    if (c->clip_model_hash) T2S_TRY(t2s_ckpt_put_u64(&c->ckpt, "inputs.clip_model", c->clip_model_hash));
    pthread_mutex_lock(&writes);
    t2s_status s = t2s_ckpt_save(&c->ckpt, c->ckpt_path);
    pthread_mutex_unlock(&writes);
    c->run.last_checkpoint_ms = t2s_now_ms();
    return s;
}

int stz_interrupted(const stz_ctx *c) { return c->shared->interrupted && *c->shared->interrupted; }

static t2s_status stopped(stz_ctx *c, const char *stage)
{
    return t2s_fail(T2S_E_INTERRUPTED, "stopped in the %s stage; checkpoint written to %s", stage, c->ckpt_path);
}

t2s_status stz_maybe_checkpoint(stz_ctx *c, const char *stage, int step, int every, stz_save_fn save, void *user)
{
    const int stop = stz_interrupted(c);
    const int due = stop || (every > 0 && step > 0 && step % every == 0) ||
                    t2s_now_ms() - c->run.last_checkpoint_ms >= 1e3 * stz_checkpoint_interval();
    if (!due) return T2S_OK;
    char point[64];
    if (save) T2S_TRY(save(c, user));
    snprintf(point, sizeof point, "%s_put", stage);
    stz_fault_point(point, step); /* the state complete in memory, not yet on disk */
    T2S_TRY(stz_checkpoint(c));
    stz_fault_point(stage, step);
    return stop ? stopped(c, stage) : T2S_OK;
}

t2s_status stz_check_stop(stz_ctx *c, const char *stage)
{
    if (!stz_interrupted(c)) return T2S_OK;
    T2S_TRY(stz_checkpoint(c));
    return stopped(c, stage);
}

t2s_status stz_output_json(stz_ctx *c, const char *name, const cJSON *root)
{
    char *text = cJSON_Print(root);
    if (!text) return T2S_NOMEM("cJSON_Print");
    char path[1400], tmp[1500];
    snprintf(path, sizeof path, "%s/%s", c->out, name);
    t2s_status s = stz_output_begin(c, path, tmp, sizeof tmp);
    if (s == T2S_OK) s = t2s_write_file_atomic(tmp, text, strlen(text));
    free(text);
    return s;
}

t2s_status stz_output_begin(stz_ctx *c, const char *path, char *tmp, size_t tmp_size)
{
    stz_run *r = &c->run;
    pthread_mutex_lock(&writes);
    if (r->n_outputs == r->cap_outputs) {
        uint32_t cap = r->cap_outputs ? 2 * r->cap_outputs : 32;
        stz_output *grown = realloc(r->outputs, cap * sizeof *grown);
        if (!grown) {
            pthread_mutex_unlock(&writes);
            return T2S_NOMEM("realloc(outputs)");
        }
        r->outputs = grown, r->cap_outputs = cap;
    }
    stz_output *o = &r->outputs[r->n_outputs++];
    snprintf(o->path, sizeof o->path, "%s", path);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp", path);
    pthread_mutex_unlock(&writes);
    snprintf(tmp, tmp_size, "%s", o->tmp);
    stz_fault_count("output");
    return T2S_OK;
}

/* scene.glb, report.html and summary.json are what makes a folder look finished: renamed last,
 * in the order begun (summary.json is begun last), after every other output. */
static int marks_finished(const char *path)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    return !strcmp(b, "scene.glb") || !strcmp(b, "report.html") || !strcmp(b, "summary.json");
}

t2s_status stz_outputs_publish(stz_ctx *c)
{
    stz_run *r = &c->run;
    t2s_status s = T2S_OK;
    pthread_mutex_lock(&writes);
    for (int pass = 0; pass < 2 && s == T2S_OK; pass++)
        for (uint32_t i = 0; i < r->n_outputs && s == T2S_OK; i++) {
            stz_output *o = &r->outputs[i];
            if (!o->tmp[0] || marks_finished(o->path) != pass) continue;
            if (rename(o->tmp, o->path) != 0)
                s = t2s_fail(T2S_E_RUNTIME, "%s: cannot rename %s into place: %s", o->path, o->tmp, strerror(errno));
            else o->tmp[0] = 0; /* published: no longer a temporary */
            stz_fault_count("publish");
        }
    pthread_mutex_unlock(&writes);
    return s;
}

void stz_outputs_discard(stz_ctx *c)
{
    pthread_mutex_lock(&writes);
    for (uint32_t i = 0; i < c->run.n_outputs; i++)
        if (c->run.outputs[i].tmp[0]) unlink(c->run.outputs[i].tmp);
    c->run.n_outputs = 0;
    pthread_mutex_unlock(&writes);
}

void stz_log_generalisation(stz_ctx *c, const char *stage, uint32_t oi, int round, const stz_generalisation *g)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "object", c->scene.objects[oi].id);
    cJSON_AddStringToObject(e, "stage", stage);
    if (round >= 0) cJSON_AddNumberToObject(e, "round", round);
    cJSON_AddBoolToObject(e, "fresh_views", c->S->fresh_views);
    cJSON_AddNumberToObject(e, "train_before", g->train_before);
    cJSON_AddNumberToObject(e, "train_after", g->train_after);
    cJSON_AddNumberToObject(e, "heldout_before", g->heldout_before);
    cJSON_AddNumberToObject(e, "heldout_after", g->heldout_after);
    t2s_runlog_event(&c->log, "generalisation", e);
}

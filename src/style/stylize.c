/* The stylize job: validate every input, run the stages of stages.def in order with
 * checkpoints between them, write the output directory. The stages themselves live in
 * stage_*.c; this file is the only one that knows their order. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <stdarg.h>
#include <unistd.h>
#include <dirent.h>

#include "core/clock.h"
#include "core/fs.h"
#include "core/log.h"
#include "core/runlock.h"
#include "style/loss/clip_guide.h"
#include "style/plan/plan.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

/* The stages in run order (stages.def). */
static t2s_status (*const stage_entry[T2S_N_STAGES])(stz_ctx *) = {
#define T2S_STAGE(id, name, selectable) stz_stage_##name,
#include "style/stages.def"
#undef T2S_STAGE
};

/* Remove what a previous run left that looks finished (summary.json marks a finished run,
 * scene.glb and report.html are what a user opens), and the temporaries of a run that was
 * killed while writing (this run holds the folder's lock, so no live writer owns them). The
 * renders, objects/ and parts/ of an earlier run stay until this run replaces them. */
static void clear_outputs(const char *out, int keep_checkpoint)
{
    static const char *files[] = {"summary.json", "report.html", "scene.glb", "log.jsonl", "checkpoint.t2s"};
    char p[1200];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        if (keep_checkpoint && (!strcmp(files[i], "checkpoint.t2s") || !strcmp(files[i], "log.jsonl"))) continue;
        snprintf(p, sizeof p, "%s/%s", out, files[i]);
        unlink(p);
    }
    static const char *dirs[] = {"", "/renders", "/objects", "/parts"};
    for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; i++) {
        snprintf(p, sizeof p, "%s%s", out, dirs[i]);
        DIR *d = opendir(p);
        if (!d) continue;
        struct dirent *e;
        while ((e = readdir(d)) != NULL) {
            /* stz_output_begin's NAME.tmp and t2s_write_file_atomic's NAME.tmp.PID */
            const char *t = strstr(e->d_name, ".tmp");
            if (!t || (t[4] != 0 && t[4] != '.')) continue;
            char f[1500];
            snprintf(f, sizeof f, "%s/%s", p, e->d_name);
            unlink(f);
        }
        closedir(d);
    }
}

static void append_note(t2s_job_result *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append_note(t2s_job_result *r, const char *fmt, ...)
{
    size_t n = strlen(r->note);
    if (n && n + 2 < sizeof r->note) memcpy(r->note + n, "; ", 3), n += 2;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->note + n, sizeof r->note - n, fmt, ap);
    va_end(ap);
}

/* 1: out/summary.json is a finished run with this resume key (its figures go into r); 0: no
 * summary; -1: a summary for another key (or one without a key, from an older version). */
static int finished_with_key(const char *out, uint64_t key, t2s_job_result *r)
{
    char path[1200], *text;
    size_t n;
    snprintf(path, sizeof path, "%s/summary.json", out);
    if (access(path, F_OK) != 0) return 0;
    if (t2s_read_file(path, &text, &n) != T2S_OK) { t2s_clear_error(); return -1; }
    cJSON *root = cJSON_Parse(text);
    free(text);
    const cJSON *k = cJSON_GetObjectItemCaseSensitive(root, "resume_key");
    char want[17];
    snprintf(want, sizeof want, "%016llx", (unsigned long long)key);
    int same = cJSON_IsString(k) && !strcmp(k->valuestring, want);
    if (same) {
        const cJSON *sec = cJSON_GetObjectItemCaseSensitive(root, "seconds");
        const cJSON *losses = cJSON_GetObjectItemCaseSensitive(root, "losses");
        const cJSON *v;
        if ((v = cJSON_GetObjectItemCaseSensitive(sec, "total")) && cJSON_IsNumber(v)) r->seconds = v->valuedouble;
        if ((v = cJSON_GetObjectItemCaseSensitive(losses, "hist_before")) && cJSON_IsNumber(v)) r->hist_before = v->valuedouble;
        if ((v = cJSON_GetObjectItemCaseSensitive(losses, "hist_after")) && cJSON_IsNumber(v)) r->hist_after = v->valuedouble;
    }
    cJSON_Delete(root);
    return same ? 1 : -1;
}

/* The checkpoint of an earlier run of this very job (same resume key). */
static t2s_status load_checkpoint(stz_ctx *c)
{
    if (access(c->ckpt_path, F_OK) != 0) return t2s_fail(T2S_E_INPUT, "%s: no checkpoint to resume from", c->ckpt_path);
    T2S_TRY(t2s_ckpt_load(&c->ckpt, c->ckpt_path));
    uint64_t h;
    T2S_TRY(t2s_ckpt_get_u64(&c->ckpt, "inputs_hash", &h, c->ckpt_path));
    if (h != c->inputs_hash)
        return t2s_fail(T2S_E_INPUT, "%s: made for other inputs or settings; run without --resume to start over", c->ckpt_path);
    char made_on[320], device[320];
    if (stz_ckpt_other_device(c, made_on, sizeof made_on, device, sizeof device))
        return t2s_fail(T2S_E_INPUT, "%s: made on another device (%s; this one: %s), where the same seed gives other "
                                     "bytes; resume there (llvmpipe's vector width: LP_NATIVE_VECTOR_WIDTH) or run "
                                     "without --resume to start over", c->ckpt_path, made_on, device);
    return T2S_OK;
}

t2s_status t2s_stylize(const t2s_shared *shared, const t2s_job *job, t2s_job_result *result)
{
    memset(result, 0, sizeof *result);
    result->base_loss = -1;
    double t0 = t2s_now_ms();
    stz_ctx c = {.shared = shared, .job = job, .S = &job->settings, .gpu = shared->gpu, .clip = shared->clip,
                 .result = result};
    t2s_ckpt_init(&c.ckpt);
    snprintf(c.out, sizeof c.out, "%s", job->out_dir);
    t2s_runlock lock = {0};
    t2s_status s;

    /* 1. validate everything before any long work */
    t2s_scene_opts so = {.label_from_names = job->label_from_names};
    if ((s = t2s_scene_load(job->scene, &so, &c.scene)) != T2S_OK) goto done;
    c.scene_files_hash = stz_scene_files_hash(&c);
    if ((s = stz_ctx_inputs(&c)) != T2S_OK) goto done;
    {   /* a run that cannot fit the device's memory is refused before it creates anything */
        t2s_plan plan;
        t2s_plan_make(c.gpu, &c.scene, c.S, c.clip ? (uint32_t)c.clip->image_size : 0, &plan);
        char why[512];
        if (t2s_plan_over_heap(&plan, why, sizeof why)) {
            if (c.S->plan_refuse) {
                s = t2s_fail(T2S_E_INPUT, "%s: %s", job->scene, why);
                goto done;
            }
            append_note(result, "plan.refuse is false, running anyway: %s", why);
        }
    }
    if ((s = t2s_mkdir_p(c.out)) != T2S_OK) goto done;
    c.clip_model_hash = stz_clip_model_hash(c.clip);
    c.inputs_hash = stz_inputs_hash(&c, c.clip_model_hash, NULL);
    snprintf(c.ckpt_path, sizeof c.ckpt_path, "%s/checkpoint.t2s", c.out);
    /* one folder, one run: everything below reads or replaces what is in it */
    int took_over = 0;
    t2s_lock_holder was;
    if ((s = t2s_runlock_acquire(&lock, c.out, job->lock_stale_s, &took_over, &was)) != T2S_OK) goto done;
    stz_job_attach(&c, lock.path);
    if (took_over)
        append_note(result, "took over a stale lock (host %s, pid %ld, refreshed %.0f s ago: holder gone)",
                    was.parsed ? was.host : "?", was.parsed ? was.pid : -1L, was.heartbeat_age_s);
    if (job->resume == T2S_RESUME_AUTO) {
        int f = finished_with_key(c.out, c.inputs_hash, result);
        if (f == 1) { result->skipped = 1; goto done; }
        if (f == -1) append_note(result, "summary.json was made for other inputs, settings or CLIP weights; running from scratch");
    }
    if (job->resume == T2S_RESUME_YES || (job->resume == T2S_RESUME_AUTO && access(c.ckpt_path, F_OK) == 0)) {
        if ((s = load_checkpoint(&c)) == T2S_OK) {
            result->resumed = 1;
        } else if (job->resume == T2S_RESUME_AUTO) {
            append_note(result, "%s; running from scratch", t2s_last_error());
            t2s_clear_error();
            t2s_ckpt_free(&c.ckpt);
            t2s_ckpt_init(&c.ckpt);
            s = T2S_OK;
        } else {
            goto done;
        }
    }
    clear_outputs(c.out, result->resumed);
    char log_path[1200];
    snprintf(log_path, sizeof log_path, "%s/log.jsonl", c.out);
    if ((s = t2s_runlog_open(&c.log, log_path)) != T2S_OK) goto done;
    c.log.progress = shared->progress;
    c.log.progress_user = shared->progress_user;
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "scene", job->scene);
        cJSON_AddStringToObject(e, "target", job->target);
        cJSON_AddStringToObject(e, "style", job->style);
        cJSON_AddStringToObject(e, "device", gpu_get_profile(c.gpu)->device_name);
        cJSON_AddBoolToObject(e, "clip", c.clip != NULL);
        cJSON_AddBoolToObject(e, "clip_fp16", c.clip && clip_gpu_fp16(c.clip->model));
        /* which weights: what a refit of the plan (tools/plan_fit.py) or a rerun needs to name */
        if (c.clip && shared->clip_dir) cJSON_AddStringToObject(e, "clip_dir", shared->clip_dir);
        cJSON_AddBoolToObject(e, "resume", result->resumed);
        if (result->note[0]) cJSON_AddStringToObject(e, "note", result->note);
        /* what `edit` needs to rebuild the job: relative paths are relative to cwd */
        char cwd[1024];
        if (getcwd(cwd, sizeof cwd)) cJSON_AddStringToObject(e, "cwd", cwd);
        if (job->materials_dir) cJSON_AddStringToObject(e, "materials", job->materials_dir);
        cJSON_AddBoolToObject(e, "label_from_names", job->label_from_names);
        char *settings = t2s_settings_to_json(c.S);
        cJSON_AddItemToObject(e, "settings", cJSON_Parse(settings));
        free(settings);
        t2s_runlog_event(&c.log, "start", e);
    }
    if (!c.clip)
        t2s_runlog_event(&c.log, "note", cJSON_CreateString("no CLIP weights: text guidance off, colour terms only"));

    /* a checkpoint before any stage: a run killed at any instant from here on can be resumed */
    if (!result->resumed && (s = stz_checkpoint(&c)) != T2S_OK) goto done;

    /* 2. stages; each is skipped when not selected, and restores itself from the checkpoint */
    for (int i = 0; i < T2S_N_STAGES; i++) {
        const char *name = t2s_stage_name(i);
        const int last = i + 1 == T2S_N_STAGES;
        double ts = t2s_now_ms();
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "stage", name);
        t2s_runlog_event(&c.log, "stage_begin", e);
        if ((s = stz_check_stop(&c, name)) != T2S_OK) goto done; /* a stop asked for while setting up */
        gpu_bytes_peak_window(c.gpu);
        if ((s = stage_entry[i](&c)) != T2S_OK) goto done;
        result->stage_seconds[i] = (t2s_now_ms() - ts) / 1e3;
        result->stage_peak_bytes[i] = gpu_bytes_peak_window(c.gpu);
        e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "stage", name);
        cJSON_AddNumberToObject(e, "seconds", result->stage_seconds[i]);
        t2s_runlog_event(&c.log, "stage_end", e);
        if (!last && (s = stz_checkpoint(&c)) != T2S_OK) goto done;
        if (!last && stz_interrupted(&c)) {
            s = t2s_fail(T2S_E_INTERRUPTED, "stopped after the %s stage; checkpoint written to %s", name, c.ckpt_path);
            goto done;
        }
    }
    result->peak_device_bytes = gpu_bytes_peak(c.gpu);
    result->seconds = (t2s_now_ms() - t0) / 1e3;
    s = stz_write_summary(&c, NULL); /* last: its presence marks a finished run */
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "seconds", result->seconds);
        cJSON_AddNumberToObject(e, "peak_device_bytes", (double)result->peak_device_bytes);
        t2s_runlog_event(&c.log, "done", e);
    }
done:
    if (s != T2S_OK) {
        snprintf(result->error, sizeof result->error, "%s", t2s_last_error());
        if (c.log.t0_ms > 0) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "error", result->error);
            t2s_runlog_event(&c.log, s == T2S_E_INTERRUPTED ? "interrupted" : "failed", e);
        }
        t2s_fail(s, "%s", result->error);
    }
    if (!result->skipped) result->seconds = (t2s_now_ms() - t0) / 1e3;
    stz_ctx_free(&c);
    t2s_runlock_release(&lock); /* after the last write into the folder */
    return s;
}

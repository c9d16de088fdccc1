/* text2scene batch JOBS.json: many stylize jobs sharing one device, one loaded CLIP model and
 * its text-embedding cache, and the on-disk geometry caches. On a cluster every worker runs
 * its shard of the list (batch_shard.c); the jobs' output folders on the shared file system
 * are the only coordination: a finished job (summary.json with the same resume key) is
 * skipped, an unfinished one resumes from its checkpoint, and a job another live worker holds
 * (run.lock) is waited for instead of run twice. A failing job is reported and the rest
 * continue; exit 1 when any job of the shard did not finish, so a scheduler's retry re-runs
 * exactly the missing work. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/batch.h"
#include "app/plan_print.h"
#include "app/progress.h"
#include "core/fs.h"
#include "core/runlock.h"

static const char *usage_text =
    "usage: text2scene batch JOBS.json [--clip DIR] [--clip-fp16] [--preset NAME] [--config FILE]\n"
    "                        [--shard i/n | --shards n] [--resume | --fresh] [--lock-stale SECONDS]\n"
    "       text2scene batch JOBS.json --collect [--summary FILE]\n"
    "       text2scene batch [JOBS.json] --print-shard [--shard i/n | --shards n]\n"
    "       text2scene batch JOBS.json --plan [--json] [--recalibrate] [--shard i/n | --shards n]\n"
    "  JOBS.json: [{\"scene\": ..., \"target\": ..., \"style\": ..., \"seed\": N, \"out\": DIR,\n"
    "               \"preset\": NAME, \"config\": {settings}, \"materials\": DIR (all three optional)}, ...]\n"
    "  Paths are relative to JOBS.json. --preset/--config give the defaults for every job (without\n"
    "  --preset: best on a GPU device, fast on a CPU one).\n"
    "  --clip DIR: CLIP weights folder (else T2S_CLIP, else the folder tools/get-clip.sh fills,\n"
    "  ~/.local/share/text2scene/clip-vit-base-patch32); none: colour-only.\n"
    "  --clip-fp16 keeps CLIP's linear weights in fp16 on the device (or T2S_CLIP_FP16=1).\n"
    "  --shard i/n     run the jobs k with k mod n = i (k: 0-based position in JOBS.json). Without it\n"
    "                  the shard comes from SLURM_ARRAY_TASK_ID/_MIN/_COUNT (Slurm arrays) or from\n"
    "                  JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs) with --shards n or T2S_SHARDS;\n"
    "                  otherwise every job. --print-shard says what it inferred and exits.\n"
    "  --resume        (the default) skip jobs finished with the same inputs, settings and CLIP\n"
    "                  weights; continue unfinished ones from their checkpoints; run the rest\n"
    "  --fresh         start every job of the shard from scratch\n"
    "  --lock-stale S  a job folder's lock whose holder is gone is taken over: at once when its pid\n"
    "                  is dead on this host, after S seconds without its heartbeat on any host\n"
    "                  (default 600, or T2S_LOCK_STALE); a live holder's job is waited for\n"
    "  --plan          no running: each job's predicted peak device memory and time on this device, per\n"
    "                  stage (docs/plan.md); --json: as JSON; --recalibrate: measure the device again\n"
    "  --collect       no running: one table and batch_summary.json (beside JOBS.json, or --summary)\n"
    "                  over every job of every shard: done / failed / running / unfinished / missing\n"
    "  Exit: 0 when every job of the shard finished, 1 when any did not (the others still ran).\n";

static double parse_seconds(const char *v, int *ok)
{
    double s = 0;
    *ok = !v || app_parse_seconds(v, &s);
    return s;
}

static void print_shard(const batch_shard *sh, const batch_job *jobs, int n)
{
    printf("shard %d/%d (%s)\n", sh->index, sh->count, sh->source);
    if (!jobs) return;
    int mine = 0;
    printf("jobs:");
    for (int k = 0; k < n; k++)
        if (k % sh->count == sh->index) printf(" %d", k), mine++;
    printf("%s (%d of %d)\n", mine ? "" : " none", mine, n);
}

static void sleep_s(double s)
{
    struct timespec t = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    nanosleep(&t, NULL);
}

static void run_one(t2s_shared *shared, app_progress *progress, batch_job *b, int k)
{
    b->status = t2s_stylize(shared, &b->job, &b->result);
    app_progress_done(progress);
    if (b->result.note[0]) fprintf(stderr, "text2scene batch: job %d: %s\n", k, b->result.note);
    if (b->status == T2S_E_BUSY) return; /* the caller waits for the holder */
    b->ran = 1;
    if (b->status != T2S_OK) {
        snprintf(b->result.error, sizeof b->result.error, "%s", t2s_last_error());
        fprintf(stderr, "text2scene batch: job %d failed: %s\n", k, b->result.error);
    } else if (b->result.skipped) {
        fprintf(stderr, "text2scene batch: job %d: already finished with the same inputs and settings (%s/summary.json)\n",
                k, b->out);
    }
}

/* A job another live worker holds: wait until its lock is released or goes stale, then take it
 * like any other (usually skipped: the holder finished it). */
static void wait_and_run(t2s_shared *shared, app_progress *progress, batch_job *b, int k, double stale_s)
{
    fprintf(stderr, "text2scene batch: job %d is held by another worker; waiting for it (%s)\n", k, b->result.error);
    while (!*shared->interrupted) {
        t2s_lock_holder h;
        if (!t2s_runlock_read(b->out, &h) || t2s_runlock_is_stale(&h, stale_s)) {
            run_one(shared, progress, b, k);
            if (b->ran) return;
        }
        sleep_s(2.0);
    }
    b->status = T2S_E_INTERRUPTED;
    snprintf(b->result.error, sizeof b->result.error, "interrupted while waiting for another worker's run");
}

static void print_table(const batch_job *jobs, int n, const batch_shard *sh)
{
    printf("%-4s %-32s %-28s %9s %9s %9s  %s\n", "job", "scene", "out", "seconds", "hist 0", "hist end", "status");
    int mine = 0, ok = 0;
    for (int k = 0; k < n; k++) {
        const batch_job *b = &jobs[k];
        if (!b->mine) continue;
        mine++;
        if (b->status == T2S_OK) {
            ok++;
            printf("%-4d %-32.32s %-28.28s %9.1f %9.4f %9.4f  %s\n", k, b->scene, b->out, b->result.seconds,
                   b->result.hist_before, b->result.hist_after,
                   b->result.skipped ? "ok (finished before)" : b->result.resumed ? "ok (resumed)" : "ok");
        } else {
            printf("%-4d %-32.32s %-28.28s %9s %9s %9s  FAILED: %s\n", k, b->scene, b->out, "-", "-", "-", b->result.error);
        }
    }
    printf("%d of %d jobs succeeded (shard %d/%d of %d jobs)\n", ok, mine, sh->index, sh->count, n);
}

/* The jobs file (NULL: none) read against preset's settings with config applied; jobs freed on failure. */
static t2s_status read_jobs(const char *preset, const char *config, const char *jobs_file, batch_job **jobs, int *n)
{
    t2s_settings defaults;
    t2s_status s = t2s_settings_preset(&defaults, preset);
    if (s == T2S_OK && config) s = t2s_settings_apply_file(&defaults, config);
    if (s == T2S_OK && jobs_file) s = batch_parse_jobs(jobs_file, &defaults, jobs, n);
    if (s != T2S_OK) free(*jobs), *jobs = NULL, *n = 0;
    return s;
}

int cmd_batch(int argc, char **argv)
{
    const char *clip = NULL, *preset = NULL, *config = NULL, *shard_opt = NULL, *shards_opt = NULL,
               *stale_opt = NULL, *summary = NULL;
    int clip_fp16 = 0, print = 0, collect = 0, resume = 0, fresh = 0, plan = 0, json = 0, recalibrate = 0;
    app_opt opts[] = {{"clip", 1, &clip}, {"preset", 1, &preset}, {"config", 1, &config},
                      {"clip-fp16", 0, NULL, &clip_fp16}, {"shard", 1, &shard_opt}, {"shards", 1, &shards_opt},
                      {"print-shard", 0, NULL, &print}, {"collect", 0, NULL, &collect}, {"summary", 1, &summary},
                      {"resume", 0, NULL, &resume}, {"fresh", 0, NULL, &fresh}, {"lock-stale", 1, &stale_opt},
                      {"plan", 0, NULL, &plan}, {"json", 0, NULL, &json}, {"recalibrate", 0, NULL, &recalibrate}};
    const char *pos[2];
    int n_pos;
    int rc = app_parse("batch", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos != 1 && !(print && n_pos == 0)) return app_usage_error("batch", "expected one JOBS.json argument");
    if (resume && fresh) return app_usage_error("batch", "--resume and --fresh contradict each other");
    if (collect + print + plan > 1) return app_usage_error("batch", "--collect, --print-shard and --plan are separate actions");
    if ((json || recalibrate) && !plan) return app_usage_error("batch", "--json and --recalibrate go with --plan");
    int ok;
    double stale_s = parse_seconds(stale_opt, &ok);
    if (!ok) return app_usage_error("batch", "--lock-stale needs a positive number of seconds, not '%s'", stale_opt);
    if (stale_s <= 0) stale_s = t2s_runlock_default_stale();

    batch_shard shard;
    t2s_status s = collect ? T2S_OK : batch_shard_infer(shard_opt, shards_opt, &shard);
    if (s != T2S_OK) return app_fail("batch", s);
    /* Without --preset the device decides (best on a GPU, fast on a CPU device), but only where jobs run
     * or are planned: --print-shard and --collect read no setting's value, so they check the file with
     * `fast` and open no device. The jobs are read before the device opens, so a bad file fails first. */
    const int device_default = !preset && !collect && !print;
    batch_job *jobs = NULL;
    int n = 0;
    if ((s = read_jobs(preset ? preset : "fast", config, n_pos == 1 ? pos[0] : NULL, &jobs, &n)) != T2S_OK)
        return app_fail("batch", s);
    if (device_default) {
        const char *def;
        if ((s = app_default_preset(NULL, "batch", 1, &def)) != T2S_OK) { free(jobs); return app_fail("batch", s); }
        if (strcmp(def, "fast")) { /* read again with the device's defaults */
            free(jobs), jobs = NULL, n = 0;
            preset = def;
            if ((s = read_jobs(preset, config, n_pos == 1 ? pos[0] : NULL, &jobs, &n)) != T2S_OK) return app_fail("batch", s);
        }
    }
    if (print) {
        print_shard(&shard, jobs, n);
        free(jobs);
        return EXIT_OK;
    }
    if (collect) {
        char path[1100];
        if (!summary) {
            char dir[1024];
            t2s_path_dirname(dir, sizeof dir, pos[0]);
            snprintf(path, sizeof path, "%s/batch_summary.json", dir);
            summary = path;
        }
        rc = batch_collect(pos[0], jobs, n, summary, stale_s);
        free(jobs);
        return rc;
    }

    if (plan) {
        const t2s_job **mine_jobs = malloc(sizeof *mine_jobs * (size_t)(n ? n : 1));
        int n_mine = 0;
        for (int k = 0; mine_jobs && k < n; k++)
            if (k % shard.count == shard.index) mine_jobs[n_mine++] = &jobs[k].job;
        rc = mine_jobs ? app_print_plan("batch", clip, clip_fp16, mine_jobs, n_mine, json, recalibrate)
                       : app_fail("batch", T2S_NOMEM("malloc(plan jobs)"));
        free(mine_jobs);
        free(jobs);
        return rc;
    }

    app_interrupt_install();
    app_progress progress;
    app_progress_init(&progress);
    app_clip_location clip_loc;
    t2s_shared shared = {.clip_dir = app_clip_for_run(clip, &clip_loc), .clip_fp16 = clip_fp16, .progress = app_progress_cb,
                         .progress_user = &progress, .interrupted = app_interrupt_flag()};
    int mine = 0;
    for (int k = 0; k < n; k++) {
        jobs[k].mine = k % shard.count == shard.index;
        jobs[k].job.resume = fresh ? T2S_RESUME_NO : T2S_RESUME_AUTO;
        jobs[k].job.lock_stale_s = stale_s;
        mine += jobs[k].mine;
    }
    fprintf(stderr, "text2scene batch: shard %d/%d (%s): %d of %d jobs\n", shard.index, shard.count, shard.source, mine, n);
    if (mine && (s = app_open_shared(&shared)) != T2S_OK) { free(jobs); return app_fail("batch", s); }
    /* first pass: everything this worker can claim; second: what other workers held */
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < n; k++) {
            batch_job *b = &jobs[k];
            if (!b->mine || b->ran) continue;
            if (*shared.interrupted) {
                b->status = T2S_E_INTERRUPTED;
                snprintf(b->result.error, sizeof b->result.error, "not started (interrupted)");
                continue;
            }
            if (pass == 0) {
                fprintf(stderr, "text2scene batch: job %d: %s -> %s\n", k, b->scene, b->out);
                run_one(&shared, &progress, b, k);
            } else {
                b->job.resume = T2S_RESUME_AUTO; /* the other worker's result counts, even under --fresh */
                wait_and_run(&shared, &progress, b, k, stale_s);
            }
        }
    int failed = 0;
    for (int k = 0; k < n; k++) failed += jobs[k].mine && jobs[k].status != T2S_OK;
    if (mine && app_close_shared(&shared) != EXIT_OK) failed++;
    print_table(jobs, n, &shard);
    free(jobs);
    return failed ? EXIT_FAIL : EXIT_OK;
}

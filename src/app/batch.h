/* What `text2scene batch` is made of: the job list (batch_jobs.c), which jobs belong to this
 * worker (batch_shard.c: --shard, Slurm arrays, Kubernetes Indexed Jobs) and the table over
 * every job that the shards left on a shared file system (batch_collect.c). */
#ifndef T2S_APP_BATCH_H
#define T2S_APP_BATCH_H

#include "style/stylize.h"

typedef struct batch_job {
    char scene[1024], target[1024], out[1024], style[256], materials[1024];
    t2s_job job;
    t2s_job_result result;
    t2s_status status;
    int mine;      /* in this worker's shard */
    int ran;       /* this worker ran (or skipped) it */
} batch_job;

/* Parse and validate every job of JOBS.json before any runs, so a typo in job 9 fails at once.
 * Paths are relative to the file. *out is malloc'd. */
t2s_status batch_parse_jobs(const char *path, const t2s_settings *defaults, batch_job **out, int *n_out);

/* This worker's share of the jobs: job k belongs to shard k mod count. */
typedef struct batch_shard {
    int index, count;
    char source[256]; /* where it came from, e.g. "SLURM_ARRAY_TASK_ID=3 - SLURM_ARRAY_TASK_MIN=0, ..." */
} batch_shard;

/* --shard "i/n" when given; else the scheduler's environment (Slurm array, or Kubernetes'
 * JOB_COMPLETION_INDEX with shards_opt or T2S_SHARDS); else 0/1 (every job). */
t2s_status batch_shard_infer(const char *shard_opt, const char *shards_opt, batch_shard *out);

/* --collect: one table and batch_summary.json over every job from what is in the output
 * folders; returns 0 when every job is done, 1 otherwise. */
int batch_collect(const char *jobs_path, const batch_job *jobs, int n, const char *summary_path, double lock_stale_s);

#endif

/* Which jobs of a batch this worker runs. Job k (0-based, in JOBS.json order) belongs to shard
 * k mod n: stable for a given n, and it spreads neighbouring (often similar-sized) jobs over
 * the workers. The shard is --shard i/n, else the cluster scheduler's own environment:
 *  - Slurm job arrays: SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT (and
 *    SLURM_ARRAY_TASK_STEP for --array=0-30:2): index (ID - MIN) / STEP of COUNT;
 *  - Kubernetes Indexed Jobs: JOB_COMPLETION_INDEX, with the count from --shards n or T2S_SHARDS
 *    (the pod does not see the Job's completions; the manifest passes it).
 * Without any of them every job is this worker's (shard 0/1). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/batch.h"

static int parse_int(const char *s, long *v)
{
    uint64_t u;
    if (!app_parse_u64(s, 999999999, &u)) return 0; /* digits only: no sign, blank or exponent */
    *v = (long)u;
    return 1;
}

static t2s_status check_range(batch_shard *out, long i, long n)
{
    if (n < 1) return t2s_fail(T2S_E_USAGE, "shard count must be at least 1 (from %s)", out->source);
    if (i >= n) return t2s_fail(T2S_E_USAGE, "shard index %ld is not below the shard count %ld (from %s)", i, n, out->source);
    out->index = (int)i;
    out->count = (int)n;
    return T2S_OK;
}

/* An empty variable counts as unset (a wrapper script may pass them through blank). */
static const char *env(const char *name)
{
    const char *v = getenv(name);
    return v && *v ? v : NULL;
}

t2s_status batch_shard_infer(const char *shard_opt, const char *shards_opt, batch_shard *out)
{
    memset(out, 0, sizeof *out);
    long i, n;
    if (shard_opt) {
        snprintf(out->source, sizeof out->source, "--shard %s", shard_opt);
        const char *slash = strchr(shard_opt, '/');
        char head[32];
        if (!slash || (size_t)(slash - shard_opt) >= sizeof head)
            return t2s_fail(T2S_E_USAGE, "--shard needs i/n (e.g. 0/4), not '%s'", shard_opt);
        memcpy(head, shard_opt, (size_t)(slash - shard_opt));
        head[slash - shard_opt] = 0;
        if (!parse_int(head, &i) || !parse_int(slash + 1, &n))
            return t2s_fail(T2S_E_USAGE, "--shard needs i/n with non-negative integers, not '%s'", shard_opt);
        return check_range(out, i, n);
    }
    const char *id = env("SLURM_ARRAY_TASK_ID");
    if (id) {
        const char *min = env("SLURM_ARRAY_TASK_MIN"), *count = env("SLURM_ARRAY_TASK_COUNT"),
                   *step = env("SLURM_ARRAY_TASK_STEP");
        long lo = 0, st = 1;
        snprintf(out->source, sizeof out->source, "SLURM_ARRAY_TASK_ID=%s, SLURM_ARRAY_TASK_MIN=%s, "
                 "SLURM_ARRAY_TASK_COUNT=%s%s%s", id, min ? min : "(unset)", count ? count : "(unset)",
                 step ? ", SLURM_ARRAY_TASK_STEP=" : "", step ? step : "");
        if (!parse_int(id, &i) || (min && !parse_int(min, &lo)) || !parse_int(count, &n) || (step && !parse_int(step, &st)) ||
            st < 1 || i < lo || (i - lo) % st)
            return t2s_fail(T2S_E_USAGE, "cannot tell the shard from the Slurm array (%s); pass --shard i/n", out->source);
        return check_range(out, (i - lo) / st, n);
    }
    const char *k8s = env("JOB_COMPLETION_INDEX");
    if (k8s) {
        const char *shards = shards_opt ? shards_opt : env("T2S_SHARDS");
        snprintf(out->source, sizeof out->source, "JOB_COMPLETION_INDEX=%s, %s%s", k8s,
                 shards_opt ? "--shards " : "T2S_SHARDS=", shards ? shards : "(unset)");
        if (!parse_int(k8s, &i)) return t2s_fail(T2S_E_USAGE, "JOB_COMPLETION_INDEX='%s' is not an index", k8s);
        if (!shards || !parse_int(shards, &n))
            return t2s_fail(T2S_E_USAGE, "JOB_COMPLETION_INDEX is set but the shard count is not: pass --shards n "
                            "(the Job's completions) or set T2S_SHARDS");
        return check_range(out, i, n);
    }
    if (shards_opt) return t2s_fail(T2S_E_USAGE, "--shards n needs JOB_COMPLETION_INDEX (use --shard i/n otherwise)");
    snprintf(out->source, sizeof out->source, "no --shard and no scheduler environment: every job");
    out->index = 0;
    out->count = 1;
    return T2S_OK;
}

/* batch without a device: which jobs a worker takes (--shard, the Slurm array environment,
 * Kubernetes' JOB_COMPLETION_INDEX with --shards / T2S_SHARDS, and the usage errors), and
 * --collect over output folders in every state a shard can leave them in. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "testutil.h"

static char tmp[512], jobs[600];
/* the scheduler variables of an enclosing Slurm job or pod must not leak into the cases */
#define NO_SCHED "SLURM_ARRAY_TASK_ID= SLURM_ARRAY_TASK_MIN= SLURM_ARRAY_TASK_COUNT= SLURM_ARRAY_TASK_STEP= JOB_COMPLETION_INDEX= T2S_SHARDS="

static void expect_shard(const char *env, const char *args, const char *want_shard, const char *want_jobs)
{
    char full[1200], prefix[600], out[2048], err[2048];
    snprintf(prefix, sizeof prefix, NO_SCHED " %s", env ? env : "");
    snprintf(full, sizeof full, "batch %s --print-shard %s", jobs, args);
    int rc = tu_run_tool_out(prefix, full, out, sizeof out, err, sizeof err);
    if (rc != 0) fail_msg("%s %s: exit %d: %s", env ? env : "", full, rc, err);
    if (!strstr(out, want_shard) || !strstr(out, want_jobs))
        fail_msg("%s %s: want '%s' and '%s', got:\n%s", env ? env : "", full, want_shard, want_jobs, out);
}

static void expect_usage_error(const char *env, const char *args, const char *needle)
{
    char full[1200], prefix[600], out[2048], err[2048];
    snprintf(prefix, sizeof prefix, NO_SCHED " %s", env ? env : "");
    snprintf(full, sizeof full, "batch %s --print-shard %s", jobs, args);
    int rc = tu_run_tool_out(prefix, full, out, sizeof out, err, sizeof err);
    if (rc != 2 || !strstr(err, needle)) fail_msg("%s %s: want exit 2 naming '%s', got %d: %s", env ? env : "", full, needle, rc, err);
}

static void test_shard_inference(void **state)
{
    expect_shard(NULL, "", "shard 0/1", "jobs: 0 1 2 3 4 5 6 (7 of 7)");
    expect_shard(NULL, "--shard 1/3", "shard 1/3 (--shard 1/3)", "jobs: 1 4 (2 of 7)");
    expect_shard(NULL, "--shard 0/3", "shard 0/3", "jobs: 0 3 6 (3 of 7)");
    expect_shard(NULL, "--shard 6/8", "shard 6/8", "jobs: 6 (1 of 7)");
    expect_shard(NULL, "--shard 7/8", "shard 7/8", "jobs: none (0 of 7)");
    /* sbatch --array=0-2: the index is ID - MIN */
    expect_shard("SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_COUNT=3", "", "shard 2/3 (SLURM_ARRAY_TASK_ID=2",
                 "jobs: 2 5 (2 of 7)");
    expect_shard("SLURM_ARRAY_TASK_ID=11 SLURM_ARRAY_TASK_MIN=10 SLURM_ARRAY_TASK_COUNT=2", "", "shard 1/2", "jobs: 1 3 5");
    /* --array=0-6:3 gives ids 0, 3, 6 */
    expect_shard("SLURM_ARRAY_TASK_ID=6 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_STEP=3", "",
                 "shard 2/3", "jobs: 2 5");
    /* --shard wins over the environment */
    expect_shard("SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_COUNT=3", "--shard 0/2", "shard 0/2 (--shard",
                 "jobs: 0 2 4 6");
    expect_shard("JOB_COMPLETION_INDEX=3", "--shards 4", "shard 3/4 (JOB_COMPLETION_INDEX=3, --shards 4)", "jobs: 3 (1 of 7)");
    expect_shard("JOB_COMPLETION_INDEX=0 T2S_SHARDS=2", "", "shard 0/2 (JOB_COMPLETION_INDEX=0, T2S_SHARDS=2)", "jobs: 0 2 4 6");

    expect_usage_error(NULL, "--shard 3/3", "not below the shard count");
    expect_usage_error(NULL, "--shard 1", "--shard needs i/n");
    expect_usage_error(NULL, "--shard a/2", "--shard needs i/n");
    expect_usage_error(NULL, "--shard 0/0", "at least 1");
    expect_usage_error("JOB_COMPLETION_INDEX=1", "", "pass --shards n");
    expect_usage_error("JOB_COMPLETION_INDEX=4", "--shards 4", "not below the shard count");
    expect_usage_error("SLURM_ARRAY_TASK_ID=3", "", "cannot tell the shard from the Slurm array");
    expect_usage_error(NULL, "--shards 2", "--shards n needs JOB_COMPLETION_INDEX");
}

static void put(const char *job, const char *name, const char *text)
{
    char dir[700], path[800];
    snprintf(dir, sizeof dir, "%s/%s", tmp, job);
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/%s", dir, name);
    tu_write_text(path, text);
}

/* Folders as shards leave them: a finished job, a failed one, one held by a live worker (this
 * test's own pid), one whose worker was killed (checkpoint and a stale lock of a dead pid),
 * and one never started. */
static void test_collect_reports_every_state(void **state)
{
    char host[256], lock[400], args[1500], out[4096], err[2048];
    gethostname(host, sizeof host);
    put("j0", "summary.json", "{\"seconds\": {\"total\": 12.5}, \"losses\": {\"hist_before\": 0.75, \"hist_after\": 0.5}}");
    put("j1", "log.jsonl", "{\"t\": 0, \"event\": \"start\"}\n{\"t\": 1, \"event\": \"failed\", \"error\": \"x.png: cannot open\"}\n");
    snprintf(lock, sizeof lock, "host=%s\npid=%ld\nstarted=%ld\n", host, (long)getpid(), (long)time(NULL));
    put("j2", "run.lock", lock);
    put("j2", "log.jsonl", "{\"t\": 0, \"event\": \"start\"}\n");
    snprintf(lock, sizeof lock, "host=%s\npid=999999999\nstarted=%ld\n", host, (long)time(NULL)); /* no such pid */
    put("j3", "run.lock", lock);
    put("j3", "checkpoint.t2s", "T2SCKPT2");
    char jf[600], summary[700];
    snprintf(jf, sizeof jf, "%s/collect.json", tmp);
    tu_write_text(jf, "[{\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"a\", \"out\": \"j0\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"b\", \"out\": \"j1\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"c\", \"out\": \"j2\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"d\", \"out\": \"j3\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"e\", \"out\": \"j4\"}]");
    snprintf(args, sizeof args, "batch %s --collect", jf);
    int rc = tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err);
    printf("%s", out);
    assert_int_equal(rc, 1); /* not every job is done */
    assert_non_null(strstr(out, "5 jobs: 1 done, 1 failed, 1 running, 1 unfinished, 1 missing; 12.5 s"));
    assert_non_null(strstr(out, "x.png: cannot open"));
    cJSON *sum = tu_read_json(tmp, "batch_summary.json");
    const cJSON *counts = cJSON_GetObjectItem(sum, "counts");
    assert_int_equal(cJSON_GetObjectItem(counts, "done")->valueint, 1);
    assert_int_equal(cJSON_GetObjectItem(counts, "missing")->valueint, 1);
    static const char *want[5] = {"done", "failed", "running", "unfinished", "missing"};
    const cJSON *list = cJSON_GetObjectItem(sum, "jobs");
    assert_int_equal(cJSON_GetArraySize(list), 5);
    for (int k = 0; k < 5; k++)
        assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(list, k), "state")->valuestring, want[k]);
    assert_true(cJSON_GetObjectItem(cJSON_GetArrayItem(list, 0), "seconds")->valuedouble == 12.5);
    cJSON_Delete(sum);

    /* all done: exit 0, and --summary puts the file elsewhere */
    for (int k = 1; k < 5; k++) {
        char j[8];
        snprintf(j, sizeof j, "j%d", k);
        put(j, "summary.json", "{\"seconds\": {\"total\": 1}, \"losses\": {\"hist_before\": 0.7, \"hist_after\": 0.6}}");
    }
    snprintf(summary, sizeof summary, "%s/elsewhere.json", tmp);
    snprintf(args, sizeof args, "batch %s --collect --summary %s", jf, summary);
    rc = tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err);
    assert_int_equal(rc, 0);
    assert_non_null(strstr(out, "5 jobs: 5 done, 0 failed"));
    assert_int_equal(access(summary, F_OK), 0);
}

static void test_duplicate_output_folders_are_refused(void **state)
{
    char jf[600], args[1200], out[1024], err[2048];
    snprintf(jf, sizeof jf, "%s/dup.json", tmp);
    tu_write_text(jf, "[{\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"a\", \"out\": \"same\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"b\", \"out\": \"other\"},"
                      " {\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"c\", \"out\": \"same\"}]");
    snprintf(args, sizeof args, "batch %s --print-shard", jf);
    assert_int_equal(tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err), 1);
    assert_non_null(strstr(err, "jobs[0] and jobs[2] have the same output folder"));
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    snprintf(jobs, sizeof jobs, "%s/jobs.json", tmp);
    char text[4096] = "[";
    for (int k = 0; k < 7; k++) {
        char one[200];
        snprintf(one, sizeof one, "%s{\"scene\": \"s.json\", \"target\": \"t.png\", \"style\": \"s%d\", \"out\": \"o%d\"}",
                 k ? ", " : "", k, k);
        strcat(text, one);
    }
    strcat(text, "]");
    tu_write_text(jobs, text);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shard_inference),
        cmocka_unit_test(test_collect_reports_every_state),
        cmocka_unit_test(test_duplicate_output_folders_are_refused),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

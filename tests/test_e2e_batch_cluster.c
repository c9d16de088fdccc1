/* batch on a cluster, played with local processes over tiny jobs (a one-object scene, tiny
 * preset, CLIP off): two shards in parallel run every job exactly once and --collect sees all
 * of them; a re-run skips finished jobs; a worker killed mid-job is finished by re-running its
 * shard (stale lock taken over, checkpoint resumed, nothing else touched); changed settings
 * rerun a finished job from scratch; two workers handed the same shard never run one job
 * twice (the run-folder lock); stylize refuses a folder a live run holds and takes over a
 * dead one's. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "testutil.h"

enum { JOBS = 6 };
static char tmp[256], scene[400], target[400];
static const char *tool;

static int exists(const char *dir, const char *rel)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return access(p, F_OK) == 0;
}

static char *slurp(const char *path)
{
    char *text;
    size_t n;
    if (t2s_read_file(path, &text, &n) != T2S_OK) { t2s_clear_error(); return NULL; }
    return text;
}

static int count(const char *text, const char *needle)
{
    int c = 0;
    for (const char *p = text; p && (p = strstr(p, needle)); p += strlen(needle)) c++;
    return c;
}

/* What a worker's table says of job k: 2 ran it now, 1 resumed it, 0 found it finished before
 * (or had it done by the worker that held it), -1 failed or absent. */
static int status_of(const char *table, int k)
{
    char head[16];
    snprintf(head, sizeof head, "\n%-4d ", k);
    const char *line = strstr(table, head);
    if (!line) return -1;
    const char *end = strchr(line + 1, '\n');
    char row[512];
    snprintf(row, sizeof row, "%.*s", (int)(end ? end - line : (long)strlen(line)), line + 1);
    if (strstr(row, "  ok (finished before)")) return 0;
    if (strstr(row, "  ok (resumed)")) return 1;
    return strstr(row, "  ok") ? 2 : -1;
}

/* How many times job k was started (each run writes one "start" event; skipping writes none). */
static int starts(const char *dir, int k)
{
    char p[800];
    snprintf(p, sizeof p, "%s/o%d/log.jsonl", dir, k);
    char *t = slurp(p);
    int c = count(t, "\"event\":\"start\"");
    free(t);
    return c;
}

static void make_jobs(const char *dir, int seed_of_job0)
{
    char path[700], text[16384] = "[", one[2000];
    mkdir(dir, 0755);
    for (int k = 0; k < JOBS; k++) {
        snprintf(one, sizeof one, "%s{\"scene\": \"%s\", \"target\": \"%s\", \"style\": \"style %d\", \"seed\": %d, \"out\": \"o%d\"}\n",
                 k ? ", " : "", scene, target, k, k ? k : seed_of_job0, k);
        strcat(text, one);
    }
    strcat(text, "]\n");
    snprintf(path, sizeof path, "%s/jobs.json", dir);
    tu_write_text(path, text);
}

/* Run `batch DIR/jobs.json --preset tiny ARGS` for each ARGS at once (separate processes),
 * stdout / stderr to DIR/w<i>.out / .err; returns the exit codes. */
static void run_workers(const char *dir, const char *env, const char *const *args, int n, int *rc)
{
    char cmd[16384] = "", one[4096];
    for (int i = 0; i < n; i++) {
        snprintf(one, sizeof one, "(%s '%s' batch '%s/jobs.json' --preset tiny %s >'%s/w%d.out' 2>'%s/w%d.err'; echo $? >'%s/w%d.rc') & ",
                 env ? env : "", tool, dir, args[i], dir, i, dir, i, dir, i);
        strcat(cmd, one);
    }
    strcat(cmd, "wait");
    assert_int_equal(system(cmd), 0);
    for (int i = 0; i < n; i++) {
        char p[800];
        snprintf(p, sizeof p, "%s/w%d.rc", dir, i);
        char *t = slurp(p);
        assert_non_null(t);
        rc[i] = atoi(t);
        free(t);
    }
}

static char *worker_text(const char *dir, int i, const char *ext)
{
    char p[800];
    snprintf(p, sizeof p, "%s/w%d.%s", dir, i, ext);
    char *t = slurp(p);
    assert_non_null(t);
    return t;
}

static void test_two_shards_in_parallel_then_collect(void **state)
{
    char dir[400], line[64], args[1200], out[8192], err[4096];
    snprintf(dir, sizeof dir, "%s/two", tmp);
    make_jobs(dir, 0);
    const char *shards[2] = {"--shard 0/2", "--shard 1/2"};
    int rc[2];
    run_workers(dir, NULL, shards, 2, rc);
    for (int i = 0; i < 2; i++) {
        char *o = worker_text(dir, i, "out");
        if (rc[i] != 0) fail_msg("shard %d/2 exited %d:\n%s", i, rc[i], o);
        snprintf(line, sizeof line, "3 of 3 jobs succeeded (shard %d/2 of 6 jobs)", i);
        assert_non_null(strstr(o, line));
        for (int k = 0; k < JOBS; k++) assert_int_equal(status_of(o, k), k % 2 == i ? 2 : -1);
        free(o);
    }
    for (int k = 0; k < JOBS; k++) {
        char o[700];
        snprintf(o, sizeof o, "%s/o%d", dir, k);
        if (starts(dir, k) != 1) fail_msg("job %d ran %d times (want once)", k, starts(dir, k));
        assert_true(exists(o, "summary.json") && exists(o, "scene.glb"));
        assert_false(exists(o, "run.lock")); /* released */
    }
    snprintf(args, sizeof args, "batch '%s/jobs.json' --collect", dir);
    assert_int_equal(tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err), 0);
    printf("%s", out);
    assert_non_null(strstr(out, "6 jobs: 6 done, 0 failed, 0 running, 0 unfinished, 0 missing"));
    cJSON *sum = tu_read_json(dir, "batch_summary.json");
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "counts"), "done")->valueint, JOBS);
    const cJSON *jobs = cJSON_GetObjectItem(sum, "jobs");
    for (int k = 0; k < JOBS; k++) {
        const cJSON *j = cJSON_GetArrayItem(jobs, k);
        assert_true(cJSON_GetObjectItem(j, "seconds")->valuedouble > 0);
        assert_true(cJSON_GetObjectItem(j, "hist_after")->valuedouble < cJSON_GetObjectItem(j, "hist_before")->valuedouble);
    }
    cJSON_Delete(sum);
    /* again: nothing left to do */
    const char *again[1] = {"--shard 0/2"};
    run_workers(dir, NULL, again, 1, rc);
    char *o = worker_text(dir, 0, "out");
    assert_int_equal(rc[0], 0);
    assert_int_equal(count(o, "ok (finished before)"), 3);
    for (int k = 0; k < JOBS; k += 2) assert_int_equal(status_of(o, k), 0);
    free(o);
    for (int k = 0; k < JOBS; k++) assert_int_equal(starts(dir, k), 1);
}

static void test_killed_worker_is_finished_by_rerunning_its_shard(void **state)
{
    char dir[400], args[1200], out[8192], err[4096];
    snprintf(dir, sizeof dir, "%s/kill", tmp);
    make_jobs(dir, 0);
    const char *shard[1] = {"--shard 0/2"};
    int rc[1];
    run_workers(dir, "T2S_FAULT=base:2", shard, 1, rc); /* SIGKILL in job 0's base stage, as a node loss */
    assert_int_equal(rc[0], 128 + 9);
    char o0[700];
    snprintf(o0, sizeof o0, "%s/o0", dir);
    assert_true(exists(o0, "checkpoint.t2s"));
    assert_true(exists(o0, "run.lock")); /* left behind by the dead worker */
    assert_false(exists(o0, "summary.json"));
    snprintf(args, sizeof args, "batch '%s/jobs.json' --collect", dir);
    assert_int_equal(tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err), 1);
    printf("%s", out);
    assert_non_null(strstr(out, "6 jobs: 0 done, 0 failed, 0 running, 1 unfinished, 5 missing"));

    run_workers(dir, NULL, shard, 1, rc);
    char *e = worker_text(dir, 0, "err"), *o = worker_text(dir, 0, "out");
    if (rc[0] != 0) fail_msg("re-run exited %d:\n%s", rc[0], e);
    assert_non_null(strstr(e, "job 0: took over a stale lock"));
    assert_int_equal(status_of(o, 0), 1);
    for (int k = 2; k < JOBS; k += 2) assert_int_equal(status_of(o, k), 2);
    free(e), free(o);
    char *log = slurp(strcat(o0, "/log.jsonl"));
    assert_int_equal(count(log, "\"event\":\"start\""), 2);
    assert_int_equal(count(log, "\"resume\":true"), 1);
    free(log);
    for (int k = 2; k < JOBS; k += 2) assert_int_equal(starts(dir, k), 1);
    for (int k = 1; k < JOBS; k += 2) { /* the other shard's jobs are not this worker's business */
        char ok[700];
        snprintf(ok, sizeof ok, "%s/o%d", dir, k);
        assert_false(exists(ok, "log.jsonl"));
    }

    /* job 0 with another seed: its finished result no longer counts; the others are skipped */
    make_jobs(dir, 7);
    run_workers(dir, NULL, shard, 1, rc);
    e = worker_text(dir, 0, "err");
    if (rc[0] != 0) fail_msg("run with a changed job exited %d:\n%s", rc[0], e);
    assert_non_null(strstr(e, "job 0: summary.json was made for other inputs, settings or CLIP weights; running from scratch"));
    free(e);
    o = worker_text(dir, 0, "out");
    assert_int_equal(status_of(o, 0), 2);
    for (int k = 2; k < JOBS; k += 2) assert_int_equal(status_of(o, k), 0);
    free(o);
    for (int k = 2; k < JOBS; k += 2) assert_int_equal(starts(dir, k), 1);
}

static void test_overlapping_shards_never_run_a_job_twice(void **state)
{
    char dir[400];
    snprintf(dir, sizeof dir, "%s/overlap", tmp);
    make_jobs(dir, 0);
    const char *same[2] = {"--shard 0/1", "--shard 0/1"};
    int rc[2];
    run_workers(dir, NULL, same, 2, rc);
    int waited = 0;
    char *tables[2];
    for (int i = 0; i < 2; i++) {
        char *e = worker_text(dir, i, "err");
        if (rc[i] != 0) fail_msg("worker %d exited %d:\n%s", i, rc[i], e);
        waited += count(e, "held by another worker");
        free(e);
        tables[i] = worker_text(dir, i, "out");
    }
    printf("the two workers met %d jobs held by the other\n", waited);
    /* a fresh run truncates log.jsonl, so the tables are the witness: one worker ran the job,
     * the other found it finished */
    for (int k = 0; k < JOBS; k++) {
        int a = status_of(tables[0], k), b = status_of(tables[1], k);
        if (!((a == 2 && b == 0) || (a == 0 && b == 2)))
            fail_msg("job %d: worker 0 says %d, worker 1 says %d (want one 2 = ran, one 0 = finished before)", k, a, b);
        assert_int_equal(starts(dir, k), 1);
    }
    free(tables[0]), free(tables[1]);
}

static void test_stylize_refuses_a_live_run_and_takes_over_a_dead_one(void **state)
{
    char dir[400], lock[700], text[400], host[256], args[2048], err[4096];
    snprintf(dir, sizeof dir, "%s/held", tmp);
    mkdir(dir, 0755);
    snprintf(lock, sizeof lock, "%s/run.lock", dir);
    gethostname(host, sizeof host);
    snprintf(text, sizeof text, "host=%s\npid=%ld\nstarted=%ld\n", host, (long)getpid(), (long)time(NULL)); /* alive: us */
    tu_write_text(lock, text);
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --out %s", scene, target, dir);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    printf("%s", err);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(err, "in use by a live run"));
    assert_false(exists(dir, "log.jsonl")); /* nothing of the live run was touched */
    assert_true(exists(dir, "run.lock"));

    pid_t p = fork();
    if (p == 0) _exit(0);
    waitpid(p, NULL, 0);
    snprintf(text, sizeof text, "host=%s\npid=%ld\nstarted=%ld\n", host, (long)p, (long)time(NULL)); /* gone */
    tu_write_text(lock, text);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize over a dead run's lock exited %d: %s", rc, err);
    assert_non_null(strstr(err, "took over a stale lock"));
    assert_true(exists(dir, "summary.json"));
    assert_false(exists(dir, "run.lock"));
}

int main(void)
{
    tool = tu_tool();
    if (!tool) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    snprintf(scene, sizeof scene, "%s/lamp.json", tmp);
    char json[1024];
    snprintf(json, sizeof json, "{\"name\": \"lamp\", \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", "
                                "\"class\": \"lamp\"}]}\n", T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    snprintf(target, sizeof target, "%s/assets/demo/target.png", T2S_SOURCE_DIR);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_shards_in_parallel_then_collect),
        cmocka_unit_test(test_killed_worker_is_finished_by_rerunning_its_shard),
        cmocka_unit_test(test_overlapping_shards_never_run_a_job_twice),
        cmocka_unit_test(test_stylize_refuses_a_live_run_and_takes_over_a_dead_one),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

/* `stylize --plan` and `batch --plan` (docs/plan.md): the table names every stage and its JSON
 * every stage's figures; the predicted peak of a tiny demo run is within the memory goal (20 %)
 * of what the run measures (summary.json); a heap limit below the prediction refuses the run
 * with one line and exit 1 before its output folder exists; a two-job batch is planned; the detail
 * stage and the CLIP terms have fitted rows; the times follow the load (other work on the CPUs). */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "testutil.h"

static char tmp[512];
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";
static const char *stage_names[] = {"structure", "parts", "base", "detail", "output"};
static char out_buf[65536], err_buf[8192], args[4096];

static cJSON *parse_or_fail(const char *text, const char *what)
{
    cJSON *j = cJSON_Parse(text);
    if (!j) fail_msg("%s printed no JSON: %.300s", what, text);
    return j;
}

static double number(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v)) fail_msg("no number '%s' in the plan", key);
    return v->valuedouble;
}

static void test_plan_table_and_json(void **state)
{
    (void)state;
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --plan", demo, target);
    int rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize --plan failed (%d): %s", rc, err_buf);
    for (size_t i = 0; i < sizeof stage_names / sizeof stage_names[0]; i++) {
        char row[64];
        snprintf(row, sizeof row, "\n  %s ", stage_names[i]);
        if (!strstr(out_buf, row)) fail_msg("the plan has no row for the %s stage:\n%s", stage_names[i], out_buf);
    }
    assert_non_null(strstr(out_buf, "\n  run "));
    assert_non_null(strstr(out_buf, "the run fits"));
    assert_null(strstr(out_buf, " ?")); /* calibrated: every time is a number */

    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --plan --json", demo, target);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize --plan --json failed (%d): %s", rc, err_buf);
    cJSON *plan = parse_or_fail(out_buf, "stylize --plan --json");
    const cJSON *stages = cJSON_GetObjectItemCaseSensitive(plan, "stages"), *st;
    assert_int_equal(cJSON_GetArraySize(stages), 5);
    double peak = 0, seconds = 0, idle_seconds = 0;
    int i = 0;
    cJSON_ArrayForEach(st, stages) {
        assert_string_equal(cJSON_GetObjectItemCaseSensitive(st, "stage")->valuestring, stage_names[i]);
        const int runs = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(st, "runs"));
        /* colour-only: the detail stage is skipped (detail.without_clip is false) */
        assert_int_equal(runs, i != 3);
        if (runs) {
            assert_true(number(st, "peak_bytes") > 0);
            assert_true(number(st, "seconds") > 0);
        }
        if (number(st, "peak_bytes") > peak) peak = number(st, "peak_bytes");
        seconds += number(st, "seconds");
        idle_seconds += number(st, "idle_seconds");
        i++;
    }
    assert_float_equal(number(plan, "peak_bytes"), peak, 1);
    assert_float_equal(number(plan, "seconds"), seconds, 1e-6 * seconds + 1e-9);
    assert_true(number(plan, "heap_bytes") > peak);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(plan, "fits")));
    const cJSON *cal = cJSON_GetObjectItemCaseSensitive(plan, "calibration");
    assert_true(number(cal, "device_seconds") > 0 && number(cal, "host_seconds") > 0);
    /* on a CPU device the load multiplies both terms alike */
    assert_float_equal(number(plan, "idle_seconds"), idle_seconds, 1e-6 * idle_seconds + 1e-9);
    if (number(cal, "device_load") == number(cal, "host_load"))
        assert_float_equal(number(plan, "seconds"), number(cal, "host_load") * idle_seconds, 1e-6 * seconds + 1e-9);
    /* the first plan measured the device: this one read the cache */
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(cal, "cached")));
    cJSON_Delete(plan);
}

static void test_plan_memory_matches_a_tiny_run(void **state)
{
    (void)state;
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --plan --json", demo, target);
    int rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize --plan --json failed (%d): %s", rc, err_buf);
    cJSON *plan = parse_or_fail(out_buf, "stylize --plan --json");
    const double predicted = number(plan, "peak_bytes");
    cJSON_Delete(plan);

    char out[600];
    snprintf(out, sizeof out, "%s/tiny", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --out %s", demo, target, out);
    rc = tu_run_tool("T2S_CLIP=", args, err_buf, sizeof err_buf);
    if (rc) fail_msg("the tiny demo run failed (%d): %s", rc, err_buf);
    cJSON *summary = tu_read_json(out, "summary.json");
    const double measured = number(summary, "peak_device_bytes");
    const cJSON *by_stage = cJSON_GetObjectItemCaseSensitive(summary, "peak_device_bytes_by_stage");
    double stage_max = 0;
    for (int i = 0; i < 5; i++) stage_max = fmax(stage_max, number(by_stage, stage_names[i]));
    cJSON_Delete(summary);
    assert_true(stage_max > 0 && stage_max <= measured);
    if (fabs(predicted / measured - 1) > 0.2)
        fail_msg("predicted peak %.1f MiB, measured %.1f MiB: off by more than 20 %%", predicted / 1048576.0,
                 measured / 1048576.0);
}

static void test_heap_limit_refuses_before_any_output(void **state)
{
    (void)state;
    char config[600], out[600];
    snprintf(config, sizeof config, "%s/small_heap.json", tmp);
    tu_write_text(config, "{\"plan\": {\"heap_mib\": 1}}");
    snprintf(out, sizeof out, "%s/refused", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --config %s --out %s", demo, target,
             config, out);
    int rc = tu_run_tool("T2S_CLIP=", args, err_buf, sizeof err_buf);
    assert_int_equal(rc, 1);
    /* one line, after the colour-only notice that opening the device without CLIP weights prints */
    const char *line = err_buf;
    if (!strncmp(line, "text2scene: no CLIP weights", 27)) line = strchr(line, '\n') + 1;
    const char *nl = strchr(line, '\n');
    if (!nl || nl[1]) fail_msg("the refusal is not one line: %s", err_buf);
    assert_int_equal(strncmp(line, "text2scene stylize: ", 20), 0);
    assert_non_null(strstr(err_buf, "plan.heap_mib"));
    assert_non_null(strstr(err_buf, "scene.json"));
    struct stat st;
    assert_int_not_equal(stat(out, &st), 0); /* not even the folder */

    /* the plan itself says so, and still exits 0 */
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --config %s --plan", demo, target,
             config);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize --plan with a small heap failed (%d): %s", rc, err_buf);
    assert_non_null(strstr(out_buf, "does NOT fit"));
}

static void test_batch_plan_two_jobs(void **state)
{
    (void)state;
    char jobs[600];
    snprintf(jobs, sizeof jobs, "%s/jobs.json", tmp);
    char text[2048];
    snprintf(text, sizeof text,
             "[{\"scene\": \"%s\", \"target\": \"%s\", \"style\": \"modern\", \"out\": \"a\"},"
             " {\"scene\": \"%s\", \"target\": \"%s\", \"style\": \"rustic\", \"out\": \"b\","
             "  \"config\": {\"base\": {\"iterations\": 48}}}]",
             demo, target, demo, target);
    tu_write_text(jobs, text);
    snprintf(args, sizeof args, "batch %s --preset tiny --plan", jobs);
    int rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("batch --plan failed (%d): %s", rc, err_buf);
    assert_non_null(strstr(out_buf, "job 0 -> "));
    assert_non_null(strstr(out_buf, "job 1 -> "));
    assert_non_null(strstr(out_buf, "batch: 2 jobs"));

    snprintf(args, sizeof args, "batch %s --preset tiny --plan --json", jobs);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("batch --plan --json failed (%d): %s", rc, err_buf);
    cJSON *all = parse_or_fail(out_buf, "batch --plan --json");
    const cJSON *list = cJSON_GetObjectItemCaseSensitive(all, "jobs");
    assert_int_equal(cJSON_GetArraySize(list), 2);
    const double s0 = number(cJSON_GetArrayItem(list, 0), "seconds"), s1 = number(cJSON_GetArrayItem(list, 1), "seconds");
    assert_true(s1 > s0); /* twice the base stage's steps */
    assert_float_equal(number(all, "seconds"), s0 + s1, 1e-6 * (s0 + s1));
    cJSON_Delete(all);
    /* nothing ran */
    char out[700];
    struct stat st;
    snprintf(out, sizeof out, "%s/a", tmp);
    assert_int_not_equal(stat(out, &st), 0);
}

static const cJSON *plan_stage(const cJSON *plan, int i)
{
    return cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(plan, "stages"), i);
}

static cJSON *plan_json(const char *extra)
{
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny %s --plan --json", demo, target, extra);
    int rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("%s failed (%d): %s", args, rc, err_buf);
    return parse_or_fail(out_buf, args);
}

/* The detail stage has fitted rows (colour-only under detail.without_clip, and with CLIP), and the
 * terms only CLIP runs have cost something: with the tiny random CLIP the parts stage (its CLIP
 * renders) and the detail stage (CLIP's passes over the renders and crops) take longer than
 * colour-only. */
static void test_plan_detail_and_clip_rows(void **state)
{
    (void)state;
    char config[600], model[600], extra[1400];
    snprintf(config, sizeof config, "%s/without_clip.json", tmp);
    tu_write_text(config, "{\"detail\": {\"without_clip\": true}}");
    snprintf(args, sizeof args, "stylize %s --target %s --style modern --preset tiny --config %s --plan", demo, target, config);
    int rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize --plan with detail.without_clip failed (%d): %s", rc, err_buf);
    if (strstr(out_buf, "?") || !strstr(out_buf, "\n  detail ") || strstr(out_buf, "not run"))
        fail_msg("the plan with detail.without_clip leaves a stage unknown or out:\n%s", out_buf);

    snprintf(extra, sizeof extra, "--config %s", config);
    cJSON *colour = plan_json(extra);
    const cJSON *detail = plan_stage(colour, 3);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(detail, "runs")));
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(detail, "fitted")));
    assert_true(number(detail, "peak_bytes") > 0 && number(detail, "seconds") > 0);

    if (!tu_tiny_clip(tmp, model, sizeof model)) { cJSON_Delete(colour); skip(); }
    /* the same sizes and steps with CLIP: the detail render keeps its size (there are crops), so what
     * CLIP adds there is its passes over the render and its crops */
    snprintf(extra, sizeof extra, "--config %s --clip %s", config, model);
    cJSON *with_clip = plan_json(extra);
    const cJSON *clip_detail = plan_stage(with_clip, 3);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(clip_detail, "fitted")));
    assert_true(number(with_clip, "resident_bytes") > 0); /* the weights */
    /* as on an idle machine: each plan measures its own share of the CPUs, at whatever load the
     * other tests make; the calibration is the same (cached by the first plan) */
    const double parts_colour = number(plan_stage(colour, 1), "idle_seconds"), parts_clip = number(plan_stage(with_clip, 1), "idle_seconds");
    if (!(parts_clip > parts_colour))
        fail_msg("the parts stage with CLIP is planned at %.2f s, colour-only at %.2f s", parts_clip, parts_colour);
    const double detail_colour = number(detail, "idle_seconds"), detail_clip = number(clip_detail, "idle_seconds");
    if (!(detail_clip > detail_colour))
        fail_msg("the detail stage with CLIP is planned at %.2f s, colour-only at %.2f s", detail_clip, detail_colour);
    cJSON_Delete(with_clip);
    cJSON_Delete(colour);
}

/* Busy child processes, three per CPU, at the tool's priority; stopped by stop_spinners. */
static int start_spinners(pid_t *pids, int max)
{
    long n = 3 * sysconf(_SC_NPROCESSORS_ONLN);
    if (n > max) n = max;
    for (long i = 0; i < n; i++) {
        pids[i] = fork();
        if (pids[i] == 0)
            for (volatile unsigned long x = 0;; x++) {}
        if (pids[i] < 0) fail_msg("fork failed");
    }
    const struct timespec settle = {0, 200 * 1000 * 1000};
    nanosleep(&settle, NULL);
    return (int)n;
}

static void stop_spinners(pid_t *pids, int n)
{
    for (int i = 0; i < n; i++) kill(pids[i], SIGKILL);
    for (int i = 0; i < n; i++) waitpid(pids[i], NULL, 0);
}

/* Each plan measures the share of the CPUs a run gets now and divides the times by it (on lavapipe
 * the device is the CPUs): with three busy processes per CPU the share falls, and the same
 * cached calibration then predicts longer, by exactly the ratio of the shares. */
static void test_plan_follows_the_load(void **state)
{
    (void)state;
    cJSON *quiet = plan_json("");
    const cJSON *cq = cJSON_GetObjectItemCaseSensitive(quiet, "calibration");
    pid_t pids[128];
    int n = start_spinners(pids, 128);
    cJSON *busy = plan_json("");
    stop_spinners(pids, n);
    const cJSON *cb = cJSON_GetObjectItemCaseSensitive(busy, "calibration");
    const double share_q = number(cq, "cpu_share"), share_b = number(cb, "cpu_share");
    assert_true(share_q > 0 && share_q <= 1 && share_b > 0 && share_b <= 1);
    if (!(share_b < 0.8 * share_q))
        fail_msg("%d busy processes left the plan's share of the CPUs at %.2f (%.2f without them)", n, share_b, share_q);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(cb, "cached")));
    assert_float_equal(number(cb, "device_seconds"), number(cq, "device_seconds"), 1e-9);
    /* lavapipe is a CPU device: its device work slows with the load as well as the host's */
    assert_float_equal(number(cb, "device_load"), 1 / share_b, 1e-6 / share_b);
    assert_float_equal(number(cb, "host_load"), 1 / share_b, 1e-6 / share_b);
    const double want = number(quiet, "seconds") * share_q / share_b, got = number(busy, "seconds");
    assert_float_equal(got, want, 1e-6 * want);
    cJSON_Delete(busy);
    cJSON_Delete(quiet);
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plan_table_and_json),
        cmocka_unit_test(test_plan_memory_matches_a_tiny_run),
        cmocka_unit_test(test_heap_limit_refuses_before_any_output),
        cmocka_unit_test(test_batch_plan_two_jobs),
        cmocka_unit_test(test_plan_detail_and_clip_rows),
        cmocka_unit_test(test_plan_follows_the_load),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    tu_rmtree(tmp);
    return tu_exit(failed);
}

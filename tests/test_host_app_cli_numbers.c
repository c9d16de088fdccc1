/* Every command option that takes a number (seeds, sizes, counts, levels, seconds, shards,
 * coordinates) refuses negative, non-numeric, partly numeric and out-of-range values before doing
 * anything: exit 2, one line on stderr naming the option, nothing on stdout. And a good value
 * gets past the parser (the command then fails on its missing input, exit 1, not 2). No device
 * is needed: every case stops at argument parsing. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char g_dir[512];

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(g_dir, sizeof g_dir);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tu_rmtree(g_dir);
}

/* A value that must be refused wherever a whole number is asked for. */
static const char *bad_whole[] = {"-1", "+3", "abc", "''", "1e3", "' 7'", "3.5", "0x10", "7abc", "99999999999999999999999"};
enum { N_BAD_WHOLE = sizeof bad_whole / sizeof bad_whole[0] };

/* Runs `command` with `option value` spliced in at %s and checks the usage error. */
static void expect_usage_error(const char *command_fmt, const char *option, const char *value)
{
    char args[3072], out[4096], err[4096], opt_val[512];
    snprintf(opt_val, sizeof opt_val, "%s %s", option, value);
    snprintf(args, sizeof args, command_fmt, opt_val);
    const int rc = tu_run_tool_out("T2S_LOCK_STALE=", args, out, sizeof out, err, sizeof err);
    int lines = 0;
    for (const char *p = err; *p; p++) lines += *p == '\n';
    if (rc != 2 || lines != 1 || !strstr(err, option) || *out)
        fail_msg("text2scene %s: want exit 2 and one stderr line naming %s, got exit %d, stdout '%s', stderr:\n%s", args,
                 option, rc, out, err);
}

static void expect_parsed(const char *command_fmt, const char *option, const char *value)
{
    char args[3072], err[4096], opt_val[512];
    snprintf(opt_val, sizeof opt_val, "%s %s", option, value);
    snprintf(args, sizeof args, command_fmt, opt_val);
    const int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 1) fail_msg("text2scene %s: want exit 1 (the missing input), got %d:\n%s", args, rc, err);
}

typedef struct numeric_option {
    const char *command; /* with %s where the option goes; inputs that do not exist */
    const char *option;
    const char *out_of_range[3];
    const char *good; /* NULL: accepting it would start the device */
} numeric_option;

/* Every option parses through app_parse_u32_range / app_parse_u64, so the full list of bad
 * values goes to the first option and one of them, in turn, to each of the others, besides their
 * own out-of-range values (each case starts the tool: 0.35 s of shared-library start-up, 0.65 s
 * under AddressSanitizer). */
static void check_options(const numeric_option *opts, int n)
{
    for (int i = 0; i < n; i++) {
        const numeric_option *o = &opts[i];
        if (i == 0)
            for (int k = 0; k < N_BAD_WHOLE; k++) expect_usage_error(o->command, o->option, bad_whole[k]);
        else
            expect_usage_error(o->command, o->option, bad_whole[i % N_BAD_WHOLE]);
        for (int k = 0; k < 3 && o->out_of_range[k]; k++) expect_usage_error(o->command, o->option, o->out_of_range[k]);
        if (o->good) expect_parsed(o->command, o->option, o->good);
    }
}

static void test_whole_numbers(void **state)
{
    (void)state;
    if (!tu_tool()) skip();
    char missing[600], jobs[600];
    snprintf(missing, sizeof missing, "%s/missing", g_dir);
    snprintf(jobs, sizeof jobs, "%s/jobs.json", g_dir);
    tu_write_text(jobs, "{\"jobs\": []}");
    char c_segment[1024], c_segeval[1024], c_render[2048], c_hist[2048], c_stylize[2048], c_materials[1024], c_batch[1024];
    snprintf(c_segment, sizeof c_segment, "segment '%s.off' %%s", missing);
    snprintf(c_segeval, sizeof c_segeval, "segeval --benchmark '%s' %%s", missing);
    snprintf(c_render, sizeof c_render, "render '%s.off' --out '%s/r' %%s", missing, g_dir);
    snprintf(c_hist, sizeof c_hist, "hist '%s.png' '%s.png' %%s", missing, missing);
    snprintf(c_stylize, sizeof c_stylize, "stylize '%s.json' --target '%s.png' --style s --out '%s/s' %%s", missing,
             missing, g_dir);
    snprintf(c_materials, sizeof c_materials, "materials --out '%s/m' %%s", g_dir);
    snprintf(c_batch, sizeof c_batch, "batch '%s' --print-shard %%s", jobs);
    const numeric_option opts[] = {
        {c_segment, "--levels", {"0", "9"}, "8"},
        {c_segeval, "--levels", {"0", "9"}, "1"},
        {c_render, "--size", {"15", "4097"}, NULL},
        {c_render, "--views", {"0", "1001"}, NULL},
        {c_render, "--ss", {"0", "5"}, NULL},
        {c_render, "--seed", {"18446744073709551616"}, NULL},
        {c_hist, "--max-size", {"65537"}, "0"},
        {c_stylize, "--seed", {"18446744073709551616"}, NULL},
        {c_stylize, "--texture-size", {"511", "4097"}, NULL},
        {c_materials, "--count", {"0"}, NULL},
        {c_materials, "--size", {"15", "4097"}, NULL},
        {c_materials, "--thumb", {"15", "1025"}, NULL},
        {c_materials, "--seed", {"18446744073709551616"}, NULL},
    };
    check_options(opts, sizeof opts / sizeof opts[0]);
    /* --shard i/n: both halves whole numbers, i < n */
    const char *shards[] = {"-1/4", "1/-4", "+1/4", "1e0/4", "4/4", "0/0", "1"};
    for (size_t k = 0; k < sizeof shards / sizeof shards[0]; k++) expect_usage_error(c_batch, "--shard", shards[k]);
}

static void test_seconds(void **state)
{
    (void)state;
    if (!tu_tool()) skip();
    char c_stylize[2048], c_batch[1024], missing[600];
    snprintf(missing, sizeof missing, "%s/missing", g_dir);
    snprintf(c_stylize, sizeof c_stylize, "stylize '%s.json' --target '%s.png' --style s --out '%s/s' %%s", missing,
             missing, g_dir);
    snprintf(c_batch, sizeof c_batch, "batch '%s.json' %%s", missing);
    const char *bad[] = {"-1", "0", "0.0", "abc", "''", "inf", "nan", "1e999", "' 5'", "5s", "0x10", ".", "1.2.3"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) expect_usage_error(c_stylize, "--lock-stale", bad[k]);
    for (size_t k = 0; k < 6; k++) expect_usage_error(c_batch, "--lock-stale", bad[k]); /* the same parser */
    expect_parsed(c_batch, "--lock-stale", "2.5"); /* then: the jobs file is missing */
}

static void test_coordinates(void **state)
{
    (void)state;
    if (!tu_tool()) skip();
    char c_edit[1024];
    snprintf(c_edit, sizeof c_edit, "edit '%s/missing-run' %%s", g_dir);
    const char *bad[] = {"abc", "''", "nan", "inf", "-inf", "1e999", "2x"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char v[64];
        snprintf(v, sizeof v, "chair %s", bad[k]);
        expect_usage_error(c_edit, "--rotate", v);
    }
    expect_usage_error(c_edit, "--move", "chair 0 nan 0");
    expect_parsed(c_edit, "--rotate", "chair -90"); /* negative degrees are fine; the run folder is missing */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_whole_numbers),
        cmocka_unit_test(test_seconds),
        cmocka_unit_test(test_coordinates),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

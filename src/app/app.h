/* Shared helpers for subcommands: argument parsing conventions and error exits. */
#ifndef T2S_APP_APP_H
#define T2S_APP_APP_H

#include <stdint.h>
#include <stdio.h>

#include "core/status.h"

#define T2S_COMMAND(name, summary) int cmd_##name(int argc, char **argv);
#include "app/commands.def"
#undef T2S_COMMAND

enum { EXIT_OK = 0, EXIT_FAIL = 1, EXIT_USAGE = 2 };

/* Print "text2scene <cmd>: <last error>" to stderr and return 1 (or 2 for T2S_E_USAGE). */
int app_fail(const char *cmd, t2s_status s);
/* Print "text2scene <cmd>: <message>" and "(see text2scene <cmd> --help)"; return 2. */
int app_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Print s to stdout as a JSON string literal (quotes, escapes). */
void app_json_str(const char *s);
/* True when arg is -h or --help. */
int app_is_help(const char *arg);

/* A whole number in [0, max] written in decimal digits only ("-1", "+3", "1e3", " 7", a value
 * past max or past 2^64-1 are refused: strtoull would quietly wrap a minus sign). 1 on success. */
int app_parse_u64(const char *s, uint64_t max, uint64_t *out);
/* app_parse_u64 of a value in [lo, hi]. 1 on success. */
int app_parse_u32_range(const char *s, uint32_t lo, uint32_t hi, uint32_t *out);
/* A positive finite number of seconds in decimal ("600", "2.5"); "-1", "0", "inf", "nan", "1e999",
 * " 5", "5s" and "" are refused. 1 on success. */
int app_parse_seconds(const char *s, double *out);

/* JSON output is built with cJSON, never printf: a NaN or infinite value becomes null (JSON has
 * no such numbers); app_json_floats counts them in *non_finite so the command can warn. */
struct cJSON;
struct cJSON *app_json_floats(const float *v, int n, int *non_finite);
/* Add key: v to object, or key: null (counted in *non_finite) when v is NaN or infinite. */
void app_json_number(struct cJSON *object, const char *key, double v, int *non_finite);
/* Print the value as one line of JSON to stdout, then delete it. Out of memory (printing, or any
 * cJSON allocation since main installed the counting hook, core/json_alloc.h: a value may lack a
 * member) prints nothing and returns T2S_E_NOMEM. */
t2s_status app_json_print(struct cJSON *value);

/* A tiny long-option parser: options are "--name value" or "--flag"; every option must be in
 * the table, unknown ones are a usage error. Positional arguments are collected in order. */
typedef struct app_opt {
    const char *name;   /* without the leading "--" */
    int takes_value;
    const char **value; /* set for options with values (last wins) */
    int *flag;          /* incremented for flags */
    const char **multi; /* optional: array to append repeated values */
    int *multi_count;
    int multi_max;
} app_opt;
/* Returns 0 on success, or the exit code (2) after printing a usage error. -h/--help prints usage
 * (the text) to stdout and returns -1: the caller then exits 0. */
int app_parse(const char *cmd, int argc, char **argv, app_opt *opts, int n_opts, const char **pos,
              int *n_pos, int max_pos, const char *usage);

#endif

#include "app/app.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>

#include <cjson/cJSON.h>
#include <string.h>

#include "core/json_alloc.h"

int app_fail(const char *cmd, t2s_status s)
{
    const char *msg = t2s_last_error();
    fprintf(stderr, "text2scene %s: %s\n", cmd, msg && *msg ? msg : "failed");
    return s == T2S_E_USAGE ? EXIT_USAGE : EXIT_FAIL;
}

int app_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "text2scene %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, " (see text2scene %s --help)\n", cmd);
    va_end(ap);
    return EXIT_USAGE;
}

int app_is_help(const char *arg) { return !strcmp(arg, "-h") || !strcmp(arg, "--help"); }

int app_parse(const char *cmd, int argc, char **argv, app_opt *opts, int n_opts, const char **pos,
              int *n_pos, int max_pos, const char *usage)
{
    *n_pos = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (app_is_help(a)) { fputs(usage, stdout); return -1; }
        if (!strcmp(a, "--")) {
            for (i++; i < argc; i++) {
                if (*n_pos >= max_pos) return app_usage_error(cmd, "too many arguments");
                pos[(*n_pos)++] = argv[i];
            }
            break;
        }
        if (a[0] == '-' && a[1] == '-' && a[2]) {
            const char *name = a + 2;
            const char *eq = strchr(name, '=');
            size_t len = eq ? (size_t)(eq - name) : strlen(name);
            app_opt *o = NULL;
            for (int k = 0; k < n_opts; k++)
                if (strlen(opts[k].name) == len && !strncmp(opts[k].name, name, len)) o = &opts[k];
            if (!o) return app_usage_error(cmd, "unknown option '--%.*s'", (int)len, name);
            if (o->takes_value) {
                const char *v = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
                if (!v) return app_usage_error(cmd, "option '--%s' needs a value", o->name);
                if (o->value) *o->value = v;
                if (o->multi) {
                    if (*o->multi_count >= o->multi_max) return app_usage_error(cmd, "too many '--%s'", o->name);
                    o->multi[(*o->multi_count)++] = v;
                }
            } else {
                if (eq) return app_usage_error(cmd, "option '--%s' takes no value", o->name);
                if (o->flag) (*o->flag)++;
            }
            continue;
        }
        if (a[0] == '-' && a[1] && !(a[1] >= '0' && a[1] <= '9') && a[1] != '.')
            return app_usage_error(cmd, "unknown option '%s'", a);
        if (*n_pos >= max_pos) return app_usage_error(cmd, "unexpected argument '%s'", a);
        pos[(*n_pos)++] = a;
    }
    return 0;
}

void app_json_str(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') printf("\\%c", c);
        else if (c < 0x20) printf("\\u%04x", c);
        else putchar(c);
    }
    putchar('"');
}

int app_parse_u64(const char *s, uint64_t max, uint64_t *out)
{
    if (!s || !*s) return 0;
    uint64_t v = 0;
    for (const char *p = s; *p; p++) {
        if (*p < '0' || *p > '9') return 0;
        const uint64_t d = (uint64_t)(*p - '0');
        if (v > (UINT64_MAX - d) / 10) return 0;
        v = v * 10 + d;
    }
    if (v > max) return 0;
    *out = v;
    return 1;
}

int app_parse_u32_range(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
    uint64_t v;
    if (!app_parse_u64(s, hi, &v) || v < lo) return 0;
    *out = (uint32_t)v;
    return 1;
}

int app_parse_seconds(const char *s, double *out)
{
    /* digits and at most one point: strtod alone would take "inf", "0x1p3" and leading blanks */
    if (!s || !*s || strspn(s, "0123456789.") != strlen(s) || strchr(s, '.') != strrchr(s, '.') || !strcmp(s, "."))
        return 0;
    char *end;
    const double v = strtod(s, &end);
    if (*end || !isfinite(v) || !(v > 0)) return 0;
    *out = v;
    return 1;
}

struct cJSON *app_json_floats(const float *v, int n, int *non_finite)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; i < n; i++) {
        if (isfinite(v[i])) t2s_json_append(a, cJSON_CreateNumber((double)v[i]));
        else t2s_json_append(a, cJSON_CreateNull()), ++*non_finite;
    }
    return a;
}

void app_json_number(struct cJSON *object, const char *key, double v, int *non_finite)
{
    if (isfinite(v)) cJSON_AddNumberToObject(object, key, v);
    else cJSON_AddNullToObject(object, key), ++*non_finite;
}

t2s_status app_json_print(struct cJSON *value)
{
    /* main took the first mark: no cJSON allocation of this process may have failed */
    t2s_status s = t2s_json_check(0, "cJSON (the command's JSON output)");
    char *text = s == T2S_OK ? cJSON_PrintUnformatted(value) : NULL;
    if (s == T2S_OK && !text) s = T2S_NOMEM("cJSON_PrintUnformatted(the command's JSON output)");
    if (text) printf("%s\n", text);
    free(text);
    cJSON_Delete(value);
    return s;
}

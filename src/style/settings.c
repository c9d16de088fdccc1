/* The stylize settings, made from style/settings.def: the presets, the --config JSON reader and
 * writer with its checks, the settings of the resume key and the docs table; and the stage names
 * of style/stages.def. */
#include "style/settings.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/json_alloc.h"

/* Every row of settings.def as data: one table drives JSON in and out, the checks, the resume
 * key and the docs table, so they never disagree. */
typedef enum { T_INT, T_U64, T_FLOAT, T_BOOL, T_STR8 } field_type;
typedef enum { C_ANY, C_AT_LEAST, C_RANGE, C_ABOVE, C_ABOVE_UPTO, C_ONE_OF } check_kind;
typedef struct check { check_kind kind; double lo, hi; const char *words; } check;
typedef struct field {
    const char *key;
    field_type type;
    size_t offset, size;
    int keyed; /* enters the resume key */
    check chk;
    const char *doc;
} field;
#define KEYED_JOB 1
#define KEYED_OUTPUT 0
#define CHK_ANY {C_ANY, 0, 0, NULL}
#define CHK_AT_LEAST(a) {C_AT_LEAST, (a), 0, NULL}
#define CHK_RANGE(a, b) {C_RANGE, (a), (b), NULL}
#define CHK_ABOVE(a) {C_ABOVE, (a), 0, NULL}
#define CHK_ABOVE_UPTO(a, b) {C_ABOVE_UPTO, (a), (b), NULL}
#define CHK_ONE_OF(words) {C_ONE_OF, 0, 0, (words)}
static const field fields[] = {
#define T2S_SETTING(key, type, member, paper, fast, tiny, best, resume, check, doc)                                  \
    {key, T_##type, offsetof(t2s_settings, member), sizeof(((t2s_settings *)0)->member), KEYED_##resume, CHK_##check, \
     doc},
#include "style/settings.def"
#undef T2S_SETTING
};
#define N_FIELDS (sizeof fields / sizeof fields[0])

/* The presets' values (settings.def's paper, fast, tiny and best columns), in the columns' order. */
static const char *const PRESET_NAMES[T2S_N_PRESETS] = {"paper", "fast", "tiny", "best"};

#define SET_INT(m, v) ((m) = (v))
#define SET_U64(m, v) ((m) = (v))
#define SET_FLOAT(m, v) ((m) = (v))
#define SET_BOOL(m, v) ((m) = (v))
#define SET_STR8(m, v) snprintf((m), sizeof(m), "%s", (v))

t2s_status t2s_settings_preset(t2s_settings *s, const char *name)
{
    int which = -1;
    for (int i = 0; i < T2S_N_PRESETS; i++)
        if (!strcmp(name, PRESET_NAMES[i])) which = i;
    memset(s, 0, sizeof *s);
    snprintf(s->preset, sizeof s->preset, "%s", name);
    const int w = which < 0 ? 0 : which; /* an unknown name is refused; the struct holds paper's */
#define T2S_SETTING(key, type, member, paper, fast, tiny, best, ...) \
    SET_##type(s->member, w == 0 ? (paper) : w == 1 ? (fast) : w == 2 ? (tiny) : (best));
#include "style/settings.def"
#undef T2S_SETTING
    s->stages_mask = T2S_STAGE_ALL;
    if (which < 0) return t2s_fail(T2S_E_USAGE, "unknown preset '%s' (paper, fast, tiny or best)", name);
    return T2S_OK;
}

const char *t2s_settings_default_preset(int device_is_cpu) { return device_is_cpu ? "fast" : "best"; }

static const field *find_field(const char *key)
{
    for (size_t i = 0; i < N_FIELDS; i++)
        if (!strcmp(fields[i].key, key)) return &fields[i];
    return NULL;
}

static t2s_status apply_item(t2s_settings *s, const char *key, const cJSON *v, const char *what)
{
    const field *f = find_field(key);
    if (!f) return t2s_fail(T2S_E_INPUT, "%s: unknown setting '%s'", what, key);
    char *p = (char *)s + f->offset;
    switch (f->type) {
    case T_INT:
    case T_U64: {
        /* range first: converting an out-of-range double to an integer is undefined */
        double d = cJSON_IsNumber(v) ? v->valuedouble : -1, top = f->type == T_INT ? (double)INT_MAX + 1 : 0x1p64;
        if (!(d >= 0 && d < top && d == floor(d)))
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a non-negative integer below %.0f", what, key, top);
        if (f->type == T_INT) *(int *)p = (int)d;
        else *(uint64_t *)p = (uint64_t)d;
        return T2S_OK;
    }
    case T_FLOAT:
        if (!cJSON_IsNumber(v) || !isfinite((float)v->valuedouble)) /* 1e39 would be an infinite float */
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a number (finite as a float)", what, key);
        *(float *)p = (float)v->valuedouble;
        return T2S_OK;
    case T_BOOL:
        if (!cJSON_IsBool(v)) return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be true or false", what, key);
        *(int *)p = cJSON_IsTrue(v);
        return T2S_OK;
    case T_STR8:
        if (!cJSON_IsString(v) || strlen(v->valuestring) >= f->size)
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a short string", what, key);
        snprintf(p, f->size, "%s", v->valuestring);
        return T2S_OK;
    }
    return T2S_OK;
}

/* Whether word (length n) is one of the '|'-separated words. */
static int one_of(const char *words, const char *word, size_t n)
{
    for (const char *p = words; *p;) {
        size_t len = strcspn(p, "|");
        if (len == n && !strncmp(p, word, n)) return 1;
        p += len + (p[len] == '|');
    }
    return 0;
}

/* What a check allows, in words: "at least 1", "in 16..2048", "katz or graph". */
static void check_text(const check *c, char *buf, size_t size)
{
    switch (c->kind) {
    case C_ANY: snprintf(buf, size, "anything"); break;
    case C_AT_LEAST: snprintf(buf, size, "at least %g", c->lo); break;
    case C_RANGE: snprintf(buf, size, "in %g..%g", c->lo, c->hi); break;
    case C_ABOVE: snprintf(buf, size, "above %g", c->lo); break;
    case C_ABOVE_UPTO: snprintf(buf, size, "above %g and at most %g", c->lo, c->hi); break;
    case C_ONE_OF: {
        size_t n = 0;
        buf[0] = 0;
        for (const char *p = c->words; *p && n < size;) {
            size_t len = strcspn(p, "|");
            const int last = !p[len];
            int k = snprintf(buf + n, size - n, "%s\"%.*s\"", n ? (last ? " or " : ", ") : "", (int)len, p);
            n += k > 0 ? (size_t)k : 0;
            p += len + !last;
        }
        break;
    }
    }
}

static double number_of(const field *f, const t2s_settings *s)
{
    const char *p = (const char *)s + f->offset;
    switch (f->type) {
    case T_INT:
    case T_BOOL: return *(const int *)p;
    case T_U64: return (double)*(const uint64_t *)p;
    case T_FLOAT: return *(const float *)p;
    case T_STR8: break;
    }
    return 0;
}

static int check_ok(const field *f, const t2s_settings *s)
{
    const check *c = &f->chk;
    if (c->kind == C_ONE_OF) {
        const char *v = (const char *)s + f->offset;
        return one_of(c->words, v, strlen(v));
    }
    const double v = number_of(f, s);
    switch (c->kind) {
    case C_ANY: return 1;
    case C_AT_LEAST: return v >= c->lo;
    case C_RANGE: return v >= c->lo && v <= c->hi;
    case C_ABOVE: return v > c->lo;
    case C_ABOVE_UPTO: return v > c->lo && v <= c->hi;
    case C_ONE_OF: break;
    }
    return 1;
}

static t2s_status validate(const t2s_settings *s, const char *what)
{
    for (size_t i = 0; i < N_FIELDS; i++)
        if (!check_ok(&fields[i], s)) {
            char allowed[128];
            check_text(&fields[i].chk, allowed, sizeof allowed);
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be %s", what, fields[i].key, allowed);
        }
    /* checks across settings */
    if (!(s->crop_min_area <= s->crop_max_area))
        return t2s_fail(T2S_E_INPUT, "%s: setting 'detail.crop_min_area' must be at most detail.crop_max_area", what);
    return T2S_OK;
}

/* Accept both flat dotted keys ("detail.iterations": 10) and nested objects ({"detail": {...}}). */
static t2s_status apply_object(t2s_settings *s, const cJSON *obj, const char *prefix, const char *what)
{
    for (const cJSON *it = obj->child; it; it = it->next) {
        char key[128];
        snprintf(key, sizeof key, "%s%s%s", prefix, prefix[0] ? "." : "", it->string);
        if (!strcmp(key, "preset")) continue; /* handled by the caller */
        if (cJSON_IsObject(it)) T2S_TRY(apply_object(s, it, key, what));
        else T2S_TRY(apply_item(s, key, it, what));
    }
    return T2S_OK;
}

t2s_status t2s_settings_apply_json(t2s_settings *s, const char *json_text, const char *what)
{
    const unsigned long mark = t2s_json_mark();
    cJSON *root = cJSON_Parse(json_text);
    if (!root && t2s_json_check(mark, "cJSON_Parse(settings)") != T2S_OK) return T2S_E_NOMEM;
    if (!root) return t2s_fail(T2S_E_INPUT, "%s: not valid JSON (near '%.20s')", what, cJSON_GetErrorPtr() ? cJSON_GetErrorPtr() : "");
    if (!cJSON_IsObject(root)) { cJSON_Delete(root); return t2s_fail(T2S_E_INPUT, "%s: settings must be a JSON object", what); }
    const cJSON *preset = cJSON_GetObjectItemCaseSensitive(root, "preset");
    t2s_status st = T2S_OK;
    if (preset) {
        if (!cJSON_IsString(preset)) st = t2s_fail(T2S_E_INPUT, "%s: 'preset' must be a string", what);
        else {
            uint64_t seed = s->seed;
            int mask = s->stages_mask, disp = s->displacement;
            st = t2s_settings_preset(s, preset->valuestring);
            s->seed = seed, s->stages_mask = mask, s->displacement = disp;
        }
    }
    if (st == T2S_OK) st = apply_object(s, root, "", what);
    cJSON_Delete(root);
    if (st == T2S_OK) st = validate(s, what);
    return st;
}

t2s_status t2s_settings_apply_file(t2s_settings *s, const char *path)
{
    char *text;
    size_t n;
    T2S_TRY(t2s_read_file(path, &text, &n));
    t2s_status st = t2s_settings_apply_json(s, text, path);
    free(text);
    return st;
}

static const char *const stage_names[T2S_N_STAGES] = {
#define T2S_STAGE(id, name, selectable) #name,
#include "style/stages.def"
#undef T2S_STAGE
};
static const int stage_selectable[T2S_N_STAGES] = {
#define T2S_STAGE(id, name, selectable) selectable,
#include "style/stages.def"
#undef T2S_STAGE
};

const char *t2s_stage_name(int i) { return i >= 0 && i < T2S_N_STAGES ? stage_names[i] : "?"; }

void t2s_stage_list(char *buf, size_t size, const char *sep)
{
    size_t n = 0;
    if (size) buf[0] = 0;
    for (int i = 0; i < T2S_N_STAGES && n < size; i++) {
        if (!stage_selectable[i]) continue;
        int w = snprintf(buf + n, size - n, "%s%s", n ? sep : "", stage_names[i]);
        n += w > 0 ? (size_t)w : 0;
    }
}

t2s_status t2s_settings_parse_stages(const char *list, int *mask)
{
    *mask = 0;
    const char *p = list;
    while (*p) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        int found = 0;
        for (int i = 0; i < T2S_N_STAGES; i++)
            if (stage_selectable[i] && strlen(stage_names[i]) == len && !strncmp(stage_names[i], p, len)) {
                *mask |= 1 << i;
                found = 1;
            }
        if (!found) {
            char known[128];
            t2s_stage_list(known, sizeof known, ", ");
            return t2s_fail(T2S_E_USAGE, "unknown stage '%.*s' (%s)", (int)len, p, known);
        }
        p += len + (e ? 1 : 0);
    }
    if (!*mask) return t2s_fail(T2S_E_USAGE, "no stages given");
    return T2S_OK;
}

char *t2s_settings_to_json(const t2s_settings *s)
{
    const unsigned long mark = t2s_json_mark();
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "preset", s->preset);
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field *f = &fields[i];
        const char *p = (const char *)s + f->offset;
        switch (f->type) {
        case T_INT: cJSON_AddNumberToObject(root, f->key, *(const int *)p); break;
        case T_U64: cJSON_AddNumberToObject(root, f->key, (double)*(const uint64_t *)p); break;
        case T_FLOAT: cJSON_AddNumberToObject(root, f->key, *(const float *)p); break;
        case T_BOOL: cJSON_AddBoolToObject(root, f->key, *(const int *)p); break;
        case T_STR8: cJSON_AddStringToObject(root, f->key, p); break;
        }
    }
    /* NULL (out of memory) also when a field was dropped: never a partial record */
    char *out = t2s_json_check(mark, "cJSON (settings)") == T2S_OK ? cJSON_PrintUnformatted(root) : NULL;
    cJSON_Delete(root);
    return out;
}

char *t2s_settings_resume_json(const t2s_settings *s)
{
    t2s_settings k = *s;
    for (size_t i = 0; i < N_FIELDS; i++)
        if (!fields[i].keyed) memset((char *)&k + fields[i].offset, 0, fields[i].size);
    return t2s_settings_to_json(&k);
}

/* A growing string for the docs table. */
typedef struct { char *p; size_t n, cap; int failed; } text;

static void put(text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(text *t, const char *fmt, ...)
{
    if (t->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(t->p ? t->p + t->n : NULL, t->p ? t->cap - t->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) { t->failed = 1; return; }
        if (t->p && t->n + (size_t)k < t->cap) { t->n += (size_t)k; return; }
        size_t cap = t->cap ? 2 * t->cap : 4096;
        while (cap < t->n + (size_t)k + 1) cap *= 2;
        char *q = realloc(t->p, cap);
        if (!q) { t->failed = 1; return; }
        t->p = q, t->cap = cap;
    }
}

/* Markdown cell text: '|' escaped. */
static void put_cell(text *t, const char *s)
{
    for (; *s; s++) put(t, *s == '|' ? "\\|" : "%c", *s);
}

static void put_value(text *t, const field *f, const t2s_settings *s)
{
    const char *p = (const char *)s + f->offset;
    switch (f->type) {
    case T_INT: put(t, "%d", *(const int *)p); break;
    case T_U64: put(t, "%llu", (unsigned long long)*(const uint64_t *)p); break;
    case T_FLOAT: put(t, "%g", (double)*(const float *)p); break;
    case T_BOOL: put(t, "%s", *(const int *)p ? "true" : "false"); break;
    case T_STR8: put(t, "`%s`", p); break;
    }
}

/* The part of a key before its first '.' (the whole key without one). */
static size_t section_len(const char *key) { return strcspn(key, "."); }

char *t2s_settings_doc_table(void)
{
    static const char *const type_names[] = {[T_INT] = "integer", [T_U64] = "integer", [T_FLOAT] = "number",
                                             [T_BOOL] = "true / false", [T_STR8] = "string"};
    t2s_settings preset[T2S_N_PRESETS];
    for (int k = 0; k < T2S_N_PRESETS; k++)
        if (t2s_settings_preset(&preset[k], PRESET_NAMES[k]) != T2S_OK) return NULL;
    text t = {0};
    put(&t, "| key | type |");
    for (int k = 0; k < T2S_N_PRESETS; k++) put(&t, " %s |", PRESET_NAMES[k]);
    put(&t, " allowed | resume key | what |\n|---|---|");
    for (int k = 0; k < T2S_N_PRESETS; k++) put(&t, "---|");
    put(&t, "---|---|---|\n");
    /* grouped by section (the part before the first '.'), sections and rows in settings.def's order */
    for (size_t i = 0; i < N_FIELDS; i++) {
        const size_t ni = section_len(fields[i].key);
        int seen = 0;
        for (size_t j = 0; j < i && !seen; j++)
            seen = section_len(fields[j].key) == ni && !strncmp(fields[j].key, fields[i].key, ni);
        if (seen) continue;
        for (size_t j = i; j < N_FIELDS; j++) {
            const field *f = &fields[j];
            if (section_len(f->key) != ni || strncmp(f->key, fields[i].key, ni)) continue;
            put(&t, "| `%s` | %s |", f->key, type_names[f->type]);
            for (int k = 0; k < T2S_N_PRESETS; k++) {
                put(&t, " ");
                put_value(&t, f, &preset[k]);
                put(&t, " |");
            }
            char allowed[128] = "";
            if (f->chk.kind != C_ANY) check_text(&f->chk, allowed, sizeof allowed);
            put(&t, " ");
            put_cell(&t, allowed);
            put(&t, " | %s | ", f->keyed ? "yes" : "no: output only");
            put_cell(&t, f->doc);
            put(&t, " |\n");
        }
    }
    if (t.failed) {
        free(t.p);
        return NULL;
    }
    return t.p;
}

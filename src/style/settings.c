#include "style/settings.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/json_alloc.h"

t2s_status t2s_settings_preset(t2s_settings *s, const char *name)
{
    memset(s, 0, sizeof *s);
    /* paper settings first; the other presets shrink them */
    snprintf(s->preset, sizeof s->preset, "%s", name);
    s->seed = 1;
    s->structure_candidates = 0;
    s->structure_poses = 20;
    s->structure_size = 224;
    s->structure_clip_weight = 0.2f;
    s->structure_region_weight = 1.0f;
    s->structure_pattern_weight = 1.0f;
    s->structure_match_colours = 1;
    s->structure_any_surface = 0;
    s->structure_per_element = 0;
    s->fresh_views = 1;
    s->heldout_views = 16;
    s->parts = (t2s_stage_settings){.iterations = 300, .views = 4, .size = 224, .lr = 0.01f};
    s->merge_delta_e = 3.0f;
    s->parts_max_rounds = 3;
    snprintf(s->segment_method, sizeof s->segment_method, "katz");
    snprintf(s->export_mode, sizeof s->export_mode, "texture");
    s->texture_size = 1024;
    s->segment_levels = 3;
    s->base = (t2s_stage_settings){.iterations = 500, .views = 4, .size = 224, .lr = 0.01f};
    s->scene_poses = 20;
    s->base_object_clip_weight = 0.2f;
    s->base_scene_clip_weight = 0.2f;
    s->base_object_hist_weight = 1.0f;
    s->base_object_views = 1;
    s->detail = (t2s_stage_settings){.iterations = 1500, .views = 1, .size = 224, .lr = 5e-4f};
    s->detail_crops = 4;
    s->crop_min_area = 0.10f;
    s->crop_max_area = 0.20f;
    s->lr_decay = 0.9f;
    s->lr_decay_every = 100;
    s->subdivide_faces = 120000;
    s->eigen_count = 128;
    s->lnsf_alpha = 0.3f;
    s->displacement = 0;
    s->checkpoint_every = 100;
    s->stages_mask = T2S_STAGE_ALL;
    if (!strcmp(name, "paper")) return T2S_OK;
    if (!strcmp(name, "fast")) {
        /* sized for the built-in demo on a 2-core CPU with lavapipe, CLIP off: about 4 minutes
         * on an idle machine, so a first tools/demo.sh stays well under 10 */
        s->structure_candidates = 64;
        s->structure_poses = 4;
        s->structure_size = 80;
        s->parts = (t2s_stage_settings){.iterations = 40, .views = 1, .size = 96, .lr = 0.03f};
        s->parts_max_rounds = 2;
        s->segment_levels = 3; /* levels 2 leaves chairs coarse (segbench: accuracy 0.928, part
                                  recovery 0.771); 3 meets 0.95 / 0.8 for +30 % of a small cost */
        s->base = (t2s_stage_settings){.iterations = 80, .views = 2, .size = 96, .lr = 0.03f};
        s->scene_poses = 6;
        s->detail = (t2s_stage_settings){.iterations = 32, .views = 1, .size = 96, .lr = 5e-4f};
        s->detail_crops = 1;
        s->subdivide_faces = 6000;
        s->eigen_count = 32;
        s->checkpoint_every = 20;
        return T2S_OK;
    }
    if (!strcmp(name, "tiny")) {
        s->texture_size = 512;
        s->structure_candidates = 6;
        s->structure_poses = 2;
        s->structure_size = 32;
        s->parts = (t2s_stage_settings){.iterations = 4, .views = 1, .size = 32, .lr = 0.05f};
        s->parts_max_rounds = 2;
        s->segment_levels = 1;
        s->base = (t2s_stage_settings){.iterations = 24, .views = 1, .size = 64, .lr = 0.03f};
        s->scene_poses = 2;
        s->detail = (t2s_stage_settings){.iterations = 4, .views = 1, .size = 32, .lr = 5e-4f};
        s->detail_crops = 1;
        s->subdivide_faces = 2000;
        s->eigen_count = 8;
        s->checkpoint_every = 2;
        return T2S_OK;
    }
    return t2s_fail(T2S_E_USAGE, "unknown preset '%s' (paper, fast or tiny)", name);
}

/* One table drives JSON in and out, so the two never disagree. */
typedef enum { F_INT, F_FLOAT, F_U64, F_STR, F_BOOL } field_type;
typedef struct field { const char *key; field_type type; size_t offset; size_t size; } field;
#define FI(k, m) {k, F_INT, offsetof(t2s_settings, m), 0}
#define FF(k, m) {k, F_FLOAT, offsetof(t2s_settings, m), 0}
#define FB(k, m) {k, F_BOOL, offsetof(t2s_settings, m), 0}
#define FS(k, m) {k, F_STR, offsetof(t2s_settings, m), sizeof(((t2s_settings *)0)->m)}
static const field fields[] = {
    {"seed", F_U64, offsetof(t2s_settings, seed), 0},
    FI("structure.candidates", structure_candidates), FI("structure.poses", structure_poses),
    FI("structure.size", structure_size), FF("structure.clip_weight", structure_clip_weight),
    FF("structure.region_weight", structure_region_weight), FF("structure.pattern_weight", structure_pattern_weight),
    FI("parts.iterations", parts.iterations), FI("parts.views", parts.views), FI("parts.size", parts.size),
    FF("parts.lr", parts.lr), FF("parts.merge_delta_e", merge_delta_e), FI("parts.max_rounds", parts_max_rounds),
    FS("parts.segment_method", segment_method), FI("parts.segment_levels", segment_levels),
    FI("base.iterations", base.iterations), FI("base.views", base.views), FI("base.size", base.size),
    FF("base.lr", base.lr), FI("base.scene_poses", scene_poses), FF("base.object_clip_weight", base_object_clip_weight),
    FF("base.scene_clip_weight", base_scene_clip_weight), FF("base.object_hist_weight", base_object_hist_weight),
    FI("base.object_views", base_object_views),
    FB("structure.any_surface", structure_any_surface), FB("structure.per_element", structure_per_element),
    FB("structure.match_colours", structure_match_colours),
    FB("views.fresh", fresh_views), FI("views.heldout", heldout_views),
    FB("detail.without_clip", detail_without_clip),
    FI("detail.iterations", detail.iterations), FI("detail.views", detail.views), FI("detail.size", detail.size),
    FF("detail.lr", detail.lr), FI("detail.crops", detail_crops), FF("detail.crop_min_area", crop_min_area),
    FF("detail.crop_max_area", crop_max_area), FF("detail.lr_decay", lr_decay), FI("detail.lr_decay_every", lr_decay_every),
    FI("detail.subdivide_faces", subdivide_faces), FI("detail.eigen_count", eigen_count), FF("detail.alpha", lnsf_alpha),
    FB("detail.displacement", displacement), FI("checkpoint_every", checkpoint_every),
    FS("output.export", export_mode), FI("output.texture_size", texture_size),
};
#define N_FIELDS (sizeof fields / sizeof fields[0])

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
    case F_INT:
    case F_U64: {
        /* range first: converting an out-of-range double to an integer is undefined */
        double d = cJSON_IsNumber(v) ? v->valuedouble : -1, top = f->type == F_INT ? (double)INT_MAX + 1 : 0x1p64;
        if (!(d >= 0 && d < top && d == floor(d)))
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a non-negative integer below %.0f", what, key, top);
        if (f->type == F_INT) *(int *)p = (int)d;
        else *(uint64_t *)p = (uint64_t)d;
        return T2S_OK;
    }
    case F_FLOAT:
        if (!cJSON_IsNumber(v) || !isfinite((float)v->valuedouble)) /* 1e39 would be an infinite float */
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a number (finite as a float)", what, key);
        *(float *)p = (float)v->valuedouble;
        return T2S_OK;
    case F_BOOL:
        if (!cJSON_IsBool(v)) return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be true or false", what, key);
        *(int *)p = cJSON_IsTrue(v);
        return T2S_OK;
    case F_STR:
        if (!cJSON_IsString(v) || strlen(v->valuestring) >= f->size)
            return t2s_fail(T2S_E_INPUT, "%s: setting '%s' must be a short string", what, key);
        snprintf(p, f->size, "%s", v->valuestring);
        return T2S_OK;
    }
    return T2S_OK;
}

static t2s_status validate(const t2s_settings *s, const char *what)
{
    if (strcmp(s->segment_method, "katz") && strcmp(s->segment_method, "graph"))
        return t2s_fail(T2S_E_INPUT, "%s: parts.segment_method must be \"katz\" or \"graph\"", what);
    if (strcmp(s->export_mode, "texture") && strcmp(s->export_mode, "vertex"))
        return t2s_fail(T2S_E_INPUT, "%s: output.export must be \"texture\" or \"vertex\"", what);
    if (s->texture_size < 512 || s->texture_size > 4096)
        return t2s_fail(T2S_E_INPUT, "%s: output.texture_size must be in 512..4096", what);
    const t2s_stage_settings *st[3] = {&s->parts, &s->base, &s->detail};
    for (int i = 0; i < 3; i++)
        if (st[i]->views < 1 || st[i]->size < 16 || st[i]->size > 2048 || !(st[i]->lr > 0))
            return t2s_fail(T2S_E_INPUT, "%s: stage settings need views >= 1, 16 <= size <= 2048 and lr > 0", what);
    if (s->base_object_views < 1)
        return t2s_fail(T2S_E_INPUT, "%s: base.object_views must be >= 1", what);
    if (!(s->structure_region_weight >= 0))
        return t2s_fail(T2S_E_INPUT, "%s: structure.region_weight must be >= 0", what);
    if (!(s->structure_pattern_weight >= 0))
        return t2s_fail(T2S_E_INPUT, "%s: structure.pattern_weight must be >= 0", what);
    if (s->structure_size < 16 || s->structure_poses < 1 || s->scene_poses < 1)
        return t2s_fail(T2S_E_INPUT, "%s: structure.size >= 16, structure.poses >= 1 and base.scene_poses >= 1", what);
    if (!(s->crop_min_area > 0 && s->crop_min_area <= s->crop_max_area && s->crop_max_area <= 1))
        return t2s_fail(T2S_E_INPUT, "%s: need 0 < detail.crop_min_area <= detail.crop_max_area <= 1", what);
    if (s->eigen_count < 1 || s->eigen_count > 256)
        return t2s_fail(T2S_E_INPUT, "%s: detail.eigen_count must be in 1..256", what);
    if (s->lr_decay_every < 1 || s->checkpoint_every < 1)
        return t2s_fail(T2S_E_INPUT, "%s: detail.lr_decay_every and checkpoint_every must be >= 1", what);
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
        case F_INT: cJSON_AddNumberToObject(root, f->key, *(const int *)p); break;
        case F_U64: cJSON_AddNumberToObject(root, f->key, (double)*(const uint64_t *)p); break;
        case F_FLOAT: cJSON_AddNumberToObject(root, f->key, *(const float *)p); break;
        case F_BOOL: cJSON_AddBoolToObject(root, f->key, *(const int *)p); break;
        case F_STR: cJSON_AddStringToObject(root, f->key, p); break;
        }
    }
    /* NULL (out of memory) also when a field was dropped: never a partial record */
    char *out = t2s_json_check(mark, "cJSON (settings)") == T2S_OK ? cJSON_PrintUnformatted(root) : NULL;
    cJSON_Delete(root);
    return out;
}

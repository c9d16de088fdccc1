/* `text2scene edit`: a finished run's results restored from its checkpoint, the edits applied to
 * the scene and to the results that travel with each object, only what the edits ask for run
 * again (a restyled object's detail stage; stage 3 with refit_base), then the output stage into a
 * new folder with a new checkpoint, so the new folder is a finished run of its own.
 *
 * The edited scene is never written as a scene file: the new run's "start" event names the
 * original scene and lists every edit made since the original run, and loading it replays them
 * on the loaded scene (the same float operations, so the same bytes). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "style/edit.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/fs.h"
#include "core/json_alloc.h"
#include "io/scene_edit.h"
#include "style/services/saved.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

static const char *op_names[] = {"move", "rotate", "remove", "duplicate", "restyle"};

const char *t2s_edit_op_name(t2s_edit_op op) { return op_names[op]; }

static cJSON *xyz_json(const float v[3])
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; k < 3; k++) t2s_json_append(a, cJSON_CreateNumber(v[k]));
    return a;
}

cJSON *t2s_edit_to_json(const t2s_edit *e)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "op", op_names[e->op]);
    cJSON_AddStringToObject(o, "id", e->id);
    switch (e->op) {
    case T2S_EDIT_MOVE: t2s_json_set(o, "to", xyz_json(e->xyz)); break;
    case T2S_EDIT_ROTATE: cJSON_AddNumberToObject(o, "yaw_deg", e->yaw_deg); break;
    case T2S_EDIT_REMOVE: break;
    case T2S_EDIT_DUPLICATE:
        cJSON_AddStringToObject(o, "new_id", e->new_id);
        t2s_json_set(o, "at", xyz_json(e->xyz));
        break;
    case T2S_EDIT_RESTYLE: cJSON_AddStringToObject(o, "text", e->text); break;
    }
    return o;
}

static t2s_status json_string(const cJSON *j, const char *key, const char *what, char *out, size_t size)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    if (!cJSON_IsString(v) || strlen(v->valuestring) >= size)
        return t2s_fail(T2S_E_INPUT, "%s: edit needs \"%s\" (a string shorter than %zu bytes)", what, key, size);
    snprintf(out, size, "%s", v->valuestring);
    return T2S_OK;
}

static t2s_status json_xyz(const cJSON *j, const char *key, const char *what, float out[3])
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 3)
        return t2s_fail(T2S_E_INPUT, "%s: edit needs \"%s\": [x, y, z]", what, key);
    for (int k = 0; k < 3; k++) {
        const cJSON *n = cJSON_GetArrayItem(v, k);
        if (!cJSON_IsNumber(n) || !isfinite(n->valuedouble))
            return t2s_fail(T2S_E_INPUT, "%s: edit \"%s\" element %d is not a finite number", what, key, k);
        out[k] = (float)n->valuedouble;
    }
    return T2S_OK;
}

t2s_status t2s_edit_from_json(const cJSON *j, const char *what, t2s_edit *e)
{
    memset(e, 0, sizeof *e);
    char op[32];
    if (!cJSON_IsObject(j)) return t2s_fail(T2S_E_INPUT, "%s: an edit must be a JSON object", what);
    T2S_TRY(json_string(j, "op", what, op, sizeof op));
    int found = 0;
    for (int i = 0; i < 5; i++)
        if (!strcmp(op, op_names[i])) e->op = (t2s_edit_op)i, found = 1;
    if (!found) return t2s_fail(T2S_E_INPUT, "%s: unknown edit \"%s\"", what, op);
    T2S_TRY(json_string(j, "id", what, e->id, sizeof e->id));
    switch (e->op) {
    case T2S_EDIT_MOVE: return json_xyz(j, "to", what, e->xyz);
    case T2S_EDIT_ROTATE: {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, "yaw_deg");
        if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
            return t2s_fail(T2S_E_INPUT, "%s: rotate needs a finite \"yaw_deg\"", what);
        e->yaw_deg = (float)v->valuedouble;
        return T2S_OK;
    }
    case T2S_EDIT_REMOVE: return T2S_OK;
    case T2S_EDIT_DUPLICATE:
        T2S_TRY(json_string(j, "new_id", what, e->new_id, sizeof e->new_id));
        return json_xyz(j, "at", what, e->xyz);
    case T2S_EDIT_RESTYLE: return json_string(j, "text", what, e->text, sizeof e->text);
    }
    return T2S_OK;
}

t2s_status t2s_edit_check_new_id(const char *id)
{
    if (!*id) return t2s_fail(T2S_E_INPUT, "the new id is empty");
    if (strlen(id) >= 128) return t2s_fail(T2S_E_INPUT, "new id '%.40s...' is longer than 127 bytes", id);
    if (id[0] == '.') return t2s_fail(T2S_E_INPUT, "new id '%s' starts with '.' (ids name output files)", id);
    for (const unsigned char *p = (const unsigned char *)id; *p; p++)
        if (*p == '/' || *p == '\\' || *p < 0x20)
            return t2s_fail(T2S_E_INPUT, "new id '%s' has a '/', '\\' or control character (ids name output files)", id);
    return T2S_OK;
}

/* "bed, lamp, chair" (cut short with "..."). */
static void id_list(const t2s_scene *s, char *buf, size_t size)
{
    size_t n = 0;
    buf[0] = 0;
    for (uint32_t i = 0; i < s->n_objects && n + 8 < size; i++) {
        int w = snprintf(buf + n, size - n, "%s%s", i ? ", " : "", s->objects[i].id);
        if (w < 0 || (size_t)w >= size - n) { snprintf(buf + (size > 4 ? size - 4 : 0), 4, "..."); return; }
        n += (size_t)w;
    }
}

static t2s_status find(const t2s_scene *s, const t2s_edit *e, int *index)
{
    *index = t2s_scene_find_object(s, e->id);
    if (*index >= 0) return T2S_OK;
    char ids[400];
    id_list(s, ids, sizeof ids);
    return t2s_fail(T2S_E_INPUT, "--%s %s: no object '%s' in the scene (objects: %s)", op_names[e->op], e->id, e->id, ids);
}

t2s_status t2s_scene_apply_edit(t2s_scene *s, const t2s_edit *e, t2s_placement *placement)
{
    int i;
    T2S_TRY(find(s, e, &i));
    t2s_placement p = {.yaw_deg = 0};
    t2s_scene_object_anchor(&s->objects[i], p.from);
    memcpy(p.to, p.from, sizeof p.to);
    switch (e->op) {
    case T2S_EDIT_MOVE:
        t2s_scene_point_from_file(s, e->xyz, p.to);
        t2s_scene_object_place(&s->objects[i], &p);
        break;
    case T2S_EDIT_ROTATE:
        p.yaw_deg = e->yaw_deg;
        t2s_scene_object_place(&s->objects[i], &p);
        break;
    case T2S_EDIT_REMOVE: t2s_scene_object_remove(s, (uint32_t)i); break;
    case T2S_EDIT_DUPLICATE: {
        t2s_status st = t2s_edit_check_new_id(e->new_id);
        if (st != T2S_OK) {
            char why[256];
            snprintf(why, sizeof why, "%s", t2s_last_error());
            return t2s_fail(st, "--duplicate %s %s: %s", e->id, e->new_id, why);
        }
        if (t2s_scene_find_object(s, e->new_id) >= 0)
            return t2s_fail(T2S_E_INPUT, "--duplicate %s %s: the id '%s' is already taken", e->id, e->new_id, e->new_id);
        T2S_TRY(t2s_scene_object_duplicate(s, (uint32_t)i, e->new_id));
        t2s_scene_point_from_file(s, e->xyz, p.to);
        t2s_scene_object_place(&s->objects[s->n_objects - 1], &p);
        break;
    }
    case T2S_EDIT_RESTYLE: T2S_TRY(t2s_scene_object_set_text(&s->objects[i], e->text)); break;
    }
    if (placement) *placement = p;
    return T2S_OK;
}

/* The run's last "start" event (a resumed run has one per try; an edited run's is the edit's). */
static t2s_status read_start(const char *run, cJSON **start)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/log.jsonl", run);
    char *text;
    size_t n;
    *start = NULL;
    T2S_TRY(t2s_read_file(path, &text, &n));
    const unsigned long mark = t2s_json_mark();
    for (char *line = text, *next; line && *line; line = next) {
        next = strchr(line, '\n');
        if (next) *next++ = 0;
        cJSON *e = cJSON_Parse(line);
        const cJSON *ev = cJSON_GetObjectItemCaseSensitive(e, "event");
        if (cJSON_IsString(ev) && !strcmp(ev->valuestring, "start")) {
            cJSON_Delete(*start);
            *start = e;
        } else {
            cJSON_Delete(e);
        }
    }
    free(text);
    if (t2s_json_check(mark, "cJSON_Parse(log.jsonl)") != T2S_OK) {
        cJSON_Delete(*start);
        *start = NULL;
        return T2S_E_NOMEM;
    }
    if (!*start) return t2s_fail(T2S_E_INPUT, "%s: no \"start\" event: not a stylize run's log", path);
    return T2S_OK;
}

static int is_file(const char *dir, const char *name)
{
    char p[1200];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

t2s_status t2s_edit_check_run(const char *run, t2s_edit_run_info *info)
{
    struct stat st;
    memset(info, 0, sizeof *info);
    if (stat(run, &st) != 0 || !S_ISDIR(st.st_mode)) return t2s_fail(T2S_E_INPUT, "%s: no such run folder", run);
    if (!is_file(run, "summary.json"))
        return t2s_fail(T2S_E_INPUT, "%s: not a finished run (no summary.json); finish it with stylize --resume first", run);
    if (!is_file(run, "checkpoint.t2s")) return t2s_fail(T2S_E_INPUT, "%s: the run has no checkpoint.t2s to edit from", run);
    cJSON *start;
    T2S_TRY(read_start(run, &start));
    info->clip = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(start, "clip"));
    info->clip_fp16 = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(start, "clip_fp16"));
    cJSON_Delete(start);
    return T2S_OK;
}

/* Everything one edit call holds; freed by edit_free. */
typedef struct edit_state {
    cJSON *start;
    t2s_edit *prev;          /* the edits the run already carries */
    uint32_t n_prev;
    char scene[1024], target[1024], materials[1024], style[512];
    t2s_job job;
    t2s_settings restore;    /* the run's settings with no stage selected: stages only restore */
    t2s_settings run;        /* one stage selected at a time for what is retrained */
    stz_ctx c;
    float **stage2;          /* per object: its stage-2 part colours (the checkpoint keeps both) */
    uint8_t *retrain;        /* per object: restyled, its detail stage runs again */
    char tmp[1000];
    int tmp_made;
    char note[2048];         /* what the report says of this edit */
    char run_device[320];    /* the device the run was made on, when not this one ("" otherwise) */
} edit_state;

static void edit_free(edit_state *E)
{
    for (uint32_t i = 0; E->stage2 && i < E->c.scene.n_objects; i++) free(E->stage2[i]);
    free(E->stage2);
    free(E->retrain);
    free(E->prev);
    cJSON_Delete(E->start);
    stz_ctx_free(&E->c);
}

static const char *opt_str(const cJSON *j, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

/* A path the run recorded, relative to the folder it was started in. */
static void resolve(char *out, size_t size, const char *cwd, const char *path)
{
    if (cwd && path[0] != '/') t2s_path_join(out, size, cwd, path);
    else snprintf(out, size, "%s", path);
}

static t2s_status load_run_job(edit_state *E, const char *run)
{
    char what[1200];
    snprintf(what, sizeof what, "%s/log.jsonl", run);
    T2S_TRY(read_start(run, &E->start));
    const char *scene = opt_str(E->start, "scene"), *target = opt_str(E->start, "target"),
               *style = opt_str(E->start, "style"), *cwd = opt_str(E->start, "cwd"),
               *materials = opt_str(E->start, "materials");
    const cJSON *settings = cJSON_GetObjectItemCaseSensitive(E->start, "settings");
    if (!scene || !target || !style || !cJSON_IsObject(settings))
        return t2s_fail(T2S_E_INPUT, "%s: the start event lacks scene, target, style or settings", what);
    resolve(E->scene, sizeof E->scene, cwd, scene);
    resolve(E->target, sizeof E->target, cwd, target);
    snprintf(E->style, sizeof E->style, "%s", style);
    if (materials) resolve(E->materials, sizeof E->materials, cwd, materials);
    E->job = (t2s_job){.scene = E->scene, .target = E->target, .style = E->style,
                       .materials_dir = materials ? E->materials : NULL,
                       .label_from_names = cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(E->start, "label_from_names"))};
    T2S_TRY(t2s_settings_preset(&E->job.settings, "paper"));
    char *text = cJSON_PrintUnformatted(settings);
    if (!text) return T2S_NOMEM("cJSON_PrintUnformatted(the run's settings)");
    t2s_status s = t2s_settings_apply_json(&E->job.settings, text, what);
    free(text);
    T2S_TRY(s);
    /* the stage selection is not in the settings: the run's summary says whether detail ran */
    cJSON *sum = NULL;
    char sum_path[1200], *sum_text;
    size_t sum_n;
    snprintf(sum_path, sizeof sum_path, "%s/summary.json", run);
    if (t2s_read_file(sum_path, &sum_text, &sum_n) == T2S_OK) sum = cJSON_Parse(sum_text), free(sum_text);
    else t2s_clear_error();
    if (cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(sum, "detail_ran"))) E->job.settings.stages_mask &= ~T2S_STAGE_DETAIL;
    cJSON_Delete(sum);
    const cJSON *edits = cJSON_GetObjectItemCaseSensitive(E->start, "edits");
    E->n_prev = cJSON_IsArray(edits) ? (uint32_t)cJSON_GetArraySize(edits) : 0;
    E->prev = calloc(E->n_prev ? E->n_prev : 1, sizeof *E->prev);
    if (!E->prev) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < E->n_prev; i++) T2S_TRY(t2s_edit_from_json(cJSON_GetArrayItem(edits, (int)i), what, &E->prev[i]));
    return T2S_OK;
}

/* The edits as compact JSON, the form the inputs hash and the log keep. */
static cJSON *edits_json(const t2s_edit *a, uint32_t na, const t2s_edit *b, uint32_t nb)
{
    cJSON *arr = cJSON_CreateArray();
    for (uint32_t i = 0; i < na; i++) t2s_json_append(arr, t2s_edit_to_json(&a[i]));
    for (uint32_t i = 0; i < nb; i++) t2s_json_append(arr, t2s_edit_to_json(&b[i]));
    return arr;
}

static t2s_status hash_with_edits(const stz_ctx *c, uint64_t clip_hash, const t2s_edit *a, uint32_t na,
                                  const t2s_edit *b, uint32_t nb, uint64_t *hash)
{
    if (na + nb == 0) {
        *hash = stz_inputs_hash(c, clip_hash, NULL);
        return T2S_OK;
    }
    const unsigned long mark = t2s_json_mark();
    cJSON *arr = edits_json(a, na, b, nb);
    char *text = t2s_json_check(mark, "cJSON (edits)") == T2S_OK ? cJSON_PrintUnformatted(arr) : NULL;
    cJSON_Delete(arr);
    if (!text) return T2S_NOMEM("cJSON_PrintUnformatted(edits)");
    *hash = stz_inputs_hash(c, clip_hash, text);
    free(text);
    return T2S_OK;
}

static t2s_status grow_objects(edit_state *E, uint32_t n)
{
    stz_object *o = realloc(E->c.objects, sizeof *o * n);
    if (o) E->c.objects = o;
    float **s2 = realloc(E->stage2, sizeof *s2 * n);
    if (s2) E->stage2 = s2;
    uint8_t *r = realloc(E->retrain, n);
    if (r) E->retrain = r;
    return o && s2 && r ? T2S_OK : T2S_NOMEM("allocation");
}

static t2s_status copy_object(const stz_object *a, const float *a_stage2, uint32_t nf, stz_object *b, float **b_stage2)
{
    *b = *a;
    b->part_of_face = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    b->part_color = malloc(sizeof(float) * 3 * (a->n_parts ? a->n_parts : 1));
    *b_stage2 = malloc(sizeof(float) * 3 * (a->n_parts ? a->n_parts : 1));
    memset(&b->detail, 0, sizeof b->detail);
    memset(&b->rest, 0, sizeof b->rest);
    b->placements = NULL;
    if (a->n_placements) {
        b->placements = malloc(sizeof *b->placements * a->n_placements);
        if (!b->placements) return T2S_NOMEM("allocation");
        memcpy(b->placements, a->placements, sizeof *b->placements * a->n_placements);
    }
    if (a->rest.nv) T2S_TRY(t2s_mesh_copy(&a->rest, &b->rest));
    if (!b->part_of_face || !b->part_color || !*b_stage2) return T2S_NOMEM("allocation");
    memcpy(b->part_of_face, a->part_of_face, sizeof(uint32_t) * nf);
    memcpy(b->part_color, a->part_color, sizeof(float) * 3 * a->n_parts);
    memcpy(*b_stage2, a_stage2, sizeof(float) * 3 * a->n_parts);
    return a->detail_done ? t2s_mesh_copy(&a->detail, &b->detail) : T2S_OK;
}

/* One edit on the scene and on the results of its object. */
/* Remember the placement for the textured export (stylize_internal.h, stz_object.rest). */
static t2s_status record_placement(stz_object *o, const t2s_mesh *before, const t2s_placement *p)
{
    if (!o->rest.nv) T2S_TRY(t2s_mesh_copy(before, &o->rest));
    t2s_placement *pl = realloc(o->placements, sizeof *pl * (o->n_placements + 1));
    if (!pl) return T2S_NOMEM("allocation");
    o->placements = pl;
    pl[o->n_placements++] = *p;
    return T2S_OK;
}

static t2s_status apply(edit_state *E, const t2s_edit *e)
{
    stz_ctx *c = &E->c;
    int i = t2s_scene_find_object(&c->scene, e->id);
    t2s_placement p;
    t2s_mesh before = {0};
    if ((e->op == T2S_EDIT_MOVE || e->op == T2S_EDIT_ROTATE) && i >= 0 && !c->objects[i].rest.nv)
        T2S_TRY(t2s_mesh_copy(&c->scene.objects[i].mesh, &before));
    if (e->op == T2S_EDIT_DUPLICATE) T2S_TRY(grow_objects(E, c->scene.n_objects + 1));
    t2s_status st = t2s_scene_apply_edit(&c->scene, e, &p);
    if (st) { t2s_mesh_free(&before); return st; }
    const uint32_t n = c->scene.n_objects;
    switch (e->op) {
    case T2S_EDIT_MOVE:
    case T2S_EDIT_ROTATE:
        if (c->objects[i].detail_done) t2s_mesh_place(&c->objects[i].detail, &p);
        st = record_placement(&c->objects[i], &before, &p);
        t2s_mesh_free(&before);
        T2S_TRY(st);
        break;
    case T2S_EDIT_REMOVE: {
        stz_object *o = &c->objects[i];
        free(o->part_of_face), free(o->part_color), free(E->stage2[i]);
        t2s_mesh_free(&o->detail);
        t2s_mesh_free(&o->rest);
        free(o->placements);
        memmove(o, o + 1, sizeof *o * (n - (uint32_t)i));
        memmove(E->stage2 + i, E->stage2 + i + 1, sizeof *E->stage2 * (n - (uint32_t)i));
        memmove(E->retrain + i, E->retrain + i + 1, n - (uint32_t)i);
        break;
    }
    case T2S_EDIT_DUPLICATE: {
        E->stage2[n - 1] = NULL;
        E->retrain[n - 1] = E->retrain[i];
        T2S_TRY(copy_object(&c->objects[i], E->stage2[i], c->scene.objects[i].mesh.nf, &c->objects[n - 1], &E->stage2[n - 1]));
        if (c->objects[n - 1].detail_done) t2s_mesh_place(&c->objects[n - 1].detail, &p);
        /* the copy stood where its source stands (the source's mesh) before this placement */
        T2S_TRY(record_placement(&c->objects[n - 1], &c->scene.objects[i].mesh, &p));
        break;
    }
    case T2S_EDIT_RESTYLE: E->retrain[i] = 1; break;
    }
    return T2S_OK;
}

/* A finished run's checkpoint rewritten for the edited scene: the structure's entries as they
 * were, every object's entries under its new index. */
static t2s_status rebuild_checkpoint(edit_state *E, int had_base)
{
    stz_ctx *c = &E->c;
    t2s_ckpt fresh;
    t2s_ckpt_init(&fresh);
    static const char *per_object[] = {"parts.", "detail.", "base.", "inputs"};
    for (uint32_t i = 0; i < c->ckpt.count; i++) {
        const t2s_ckpt_entry *e = &c->ckpt.entries[i];
        int drop = 0;
        for (size_t k = 0; k < sizeof per_object / sizeof per_object[0]; k++)
            drop |= !strncmp(e->name, per_object[k], strlen(per_object[k]));
        t2s_status s = drop ? T2S_OK : t2s_ckpt_put(&fresh, e->name, e->data, e->size);
        if (s != T2S_OK) { t2s_ckpt_free(&fresh); return s; }
    }
    t2s_ckpt_free(&c->ckpt);
    c->ckpt = fresh;
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        float *final = c->objects[oi].part_color;
        c->objects[oi].part_color = E->stage2[oi];
        t2s_status s = stz_save_parts(c, oi);
        c->objects[oi].part_color = final;
        T2S_TRY(s);
        if (c->objects[oi].detail_done) T2S_TRY(stz_save_detail(c, oi));
    }
    return had_base ? stz_save_base(c) : T2S_OK;
}

static t2s_status copy_file(const char *from, const char *to)
{
    char *data;
    size_t n;
    T2S_TRY(t2s_read_file(from, &data, &n));
    t2s_status s = t2s_write_file_atomic(to, data, n);
    free(data);
    return s;
}

static void log_stage(stz_ctx *c, const char *event, const char *stage, double seconds)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "stage", stage);
    if (seconds >= 0) cJSON_AddNumberToObject(e, "seconds", seconds);
    t2s_runlog_event(&c->log, event, e);
}

static t2s_status choose_out(const t2s_edit_job *ej, char *out, size_t size)
{
    struct stat st;
    if (ej->out_dir) {
        if (stat(ej->out_dir, &st) == 0)
            return t2s_fail(T2S_E_INPUT, "%s: already exists; edit writes a new run folder (remove it or choose another --out)",
                            ej->out_dir);
        snprintf(out, size, "%s", ej->out_dir);
        return T2S_OK;
    }
    /* "." or "..": name the new folder after the run folder's own name */
    char abs[1024];
    const char *base = strrchr(ej->run_dir, '/') ? strrchr(ej->run_dir, '/') + 1 : ej->run_dir;
    const char *dir = (!strcmp(base, ".") || !strcmp(base, "..")) && realpath(ej->run_dir, abs) ? abs : ej->run_dir;
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/') len--;
    for (int k = 1; k < 10000; k++) {
        snprintf(out, size, "%.*s-edit%d", (int)len, dir, k);
        if (stat(out, &st) != 0) return T2S_OK;
    }
    return t2s_fail(T2S_E_INPUT, "%s: no free <run>-edit<N> folder name; give --out", ej->run_dir);
}

static void track_free(stz_object *t, uint32_t n)
{
    for (uint32_t i = 0; t && i < n; i++) t2s_mesh_free(&t[i].rest), free(t[i].placements);
    free(t);
}

/* The run's recorded edits replayed on the scene as loaded, keeping each object's mesh as loaded
 * and its placements (stz_object.rest) for the textured export, as apply() does for new edits. */
static t2s_status replay_edits(edit_state *E, const t2s_edit_job *ej, stz_object **track_out)
{
    stz_ctx *c = &E->c;
    const uint32_t cap = c->scene.n_objects + E->n_prev + 1;
    stz_object *t = calloc(cap, sizeof *t);
    if (!t) return T2S_NOMEM("allocation");
    t2s_status s = T2S_OK;
    for (uint32_t k = 0; s == T2S_OK && k < E->n_prev; k++) {
        const t2s_edit *e = &E->prev[k];
        const int i = t2s_scene_find_object(&c->scene, e->id);
        t2s_mesh before = {0};
        if ((e->op == T2S_EDIT_MOVE || e->op == T2S_EDIT_ROTATE) && i >= 0 && !t[i].rest.nv)
            s = t2s_mesh_copy(&c->scene.objects[i].mesh, &before);
        t2s_placement p;
        if (s == T2S_OK && (s = t2s_scene_apply_edit(&c->scene, e, &p)) != T2S_OK) {
            char why[512];
            snprintf(why, sizeof why, "%s", t2s_last_error());
            s = t2s_fail(s, "%s/log.jsonl: recorded edit %u no longer applies to %s: %s", ej->run_dir, k + 1, E->job.scene, why);
        }
        const uint32_t n = c->scene.n_objects;
        if (s == T2S_OK) switch (e->op) {
            case T2S_EDIT_MOVE:
            case T2S_EDIT_ROTATE: s = record_placement(&t[i], &before, &p); break;
            case T2S_EDIT_DUPLICATE:
                if (t[i].rest.nv) s = t2s_mesh_copy(&t[i].rest, &t[n - 1].rest);
                if (s == T2S_OK && t[i].n_placements) {
                    t[n - 1].placements = malloc(sizeof *t[i].placements * t[i].n_placements);
                    if (!t[n - 1].placements) s = T2S_NOMEM("allocation");
                    else {
                        memcpy(t[n - 1].placements, t[i].placements, sizeof *t[i].placements * t[i].n_placements);
                        t[n - 1].n_placements = t[i].n_placements;
                    }
                }
                if (s == T2S_OK) s = record_placement(&t[n - 1], &c->scene.objects[i].mesh, &p);
                break;
            case T2S_EDIT_REMOVE:
                t2s_mesh_free(&t[i].rest), free(t[i].placements);
                memmove(t + i, t + i + 1, sizeof *t * (n - (uint32_t)i));
                memset(t + n, 0, sizeof *t);
                break;
            case T2S_EDIT_RESTYLE: /* trained again where it stood */
                t2s_mesh_free(&t[i].rest), free(t[i].placements);
                t[i].placements = NULL, t[i].n_placements = 0;
                break;
            }
        t2s_mesh_free(&before);
    }
    if (s != T2S_OK) { track_free(t, cap); return s; }
    *track_out = t;
    return T2S_OK;
}

/* Restore, check, edit: everything that can fail for a reason of the input, before any output. */
static t2s_status prepare(edit_state *E, const t2s_shared *shared, const t2s_edit_job *ej, uint64_t *run_clip_hash,
                          int *had_base)
{
    stz_ctx *c = &E->c;
    t2s_edit_run_info info;
    T2S_TRY(t2s_edit_check_run(ej->run_dir, &info));
    T2S_TRY(load_run_job(E, ej->run_dir));
    int restyles = 0;
    for (uint32_t i = 0; i < ej->n_edits; i++) restyles += ej->edits[i].op == T2S_EDIT_RESTYLE;
    if (restyles && !shared->clip)
        return t2s_fail(T2S_E_INPUT, "--restyle needs CLIP weights (--clip DIR or T2S_CLIP): the detail stage learns the new "
                                     "text through CLIP, without it the text would change nothing; nothing was written");
    if (ej->refit_base && info.clip && !shared->clip)
        return t2s_fail(T2S_E_INPUT, "--refit-base: %s was made with CLIP; its base stage needs the same weights "
                                     "(--clip DIR or T2S_CLIP)", ej->run_dir);
    c->shared = shared, c->job = &E->job, c->gpu = shared->gpu, c->clip = shared->clip;
    E->restore = E->job.settings;
    E->restore.stages_mask = 0;
    c->S = &E->restore;
    snprintf(c->ckpt_path, sizeof c->ckpt_path, "%s/checkpoint.t2s", ej->run_dir);

    /* the run's scene as the run saw it: the file, then the edits it already carries */
    t2s_scene_opts so = {.label_from_names = E->job.label_from_names};
    T2S_TRY(t2s_scene_load(E->job.scene, &so, &c->scene));
    c->scene_files_hash = stz_scene_files_hash(c); /* of the scene as its file has it, before the edits */
    stz_object *track = NULL;
    t2s_status rs = replay_edits(E, ej, &track);
    if (rs != T2S_OK) return rs;
    if (rs == T2S_OK) rs = stz_ctx_inputs(c);
    for (uint32_t i = 0; i < c->scene.n_objects; i++) { /* the placements travel with the objects */
        if (rs == T2S_OK) {
            c->objects[i].rest = track[i].rest, c->objects[i].placements = track[i].placements;
            c->objects[i].n_placements = track[i].n_placements;
        } else t2s_mesh_free(&track[i].rest), free(track[i].placements);
    }
    free(track); /* entries past n_objects were emptied by removals */
    T2S_TRY(rs);
    T2S_TRY(t2s_ckpt_load(&c->ckpt, c->ckpt_path));

    /* the checkpoint belongs to these inputs (the model apart from the run's own record when CLIP
     * is not loaded; runs older than that record are checked when it is) */
    uint64_t mh = 0, want;
    int checkable = 1;
    if (info.clip) {
        if (t2s_ckpt_get(&c->ckpt, "inputs.clip_model")) T2S_TRY(t2s_ckpt_get_u64(&c->ckpt, "inputs.clip_model", &mh, c->ckpt_path));
        else if (c->clip) mh = stz_clip_model_hash(c->clip);
        else checkable = 0;
    }
    T2S_TRY(t2s_ckpt_get_u64(&c->ckpt, "inputs_hash", &want, c->ckpt_path));
    uint64_t have = want;
    if (checkable) T2S_TRY(hash_with_edits(c, mh, E->prev, E->n_prev, NULL, 0, &have));
    if (have != want)
        return t2s_fail(T2S_E_INPUT, "%s: made for other inputs than the run's log names (the scene, its meshes, the target, "
                                     "the materials or the CLIP model changed since the run)", c->ckpt_path);
    if (info.clip && c->clip && mh && stz_clip_model_hash(c->clip) != mh && (restyles || ej->refit_base))
        return t2s_fail(T2S_E_INPUT, "%s was made with another CLIP model (or with%s fp16 weights); pass the run's --clip",
                        ej->run_dir, info.clip_fp16 ? "" : "out");
    *run_clip_hash = mh;
    *had_base = t2s_ckpt_get(&c->ckpt, "base.done") != NULL;
    /* an edit may run anywhere, but what it trains or bakes again then comes from another device,
     * whose bytes differ for the same seed: the report says so (checkpoints without the entry are
     * taken as this device's) */
    char here[320];
    stz_ckpt_other_device(c, E->run_device, sizeof E->run_device, here, sizeof here);

    /* every stage restores itself and runs nothing */
    T2S_TRY(stz_stage_structure(c));
    T2S_TRY(stz_stage_parts(c));
    E->stage2 = calloc(c->scene.n_objects, sizeof *E->stage2);
    E->retrain = calloc(c->scene.n_objects, 1);
    if (!E->stage2 || !E->retrain) return T2S_NOMEM("allocation");
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        const uint32_t n = 3 * c->objects[oi].n_parts;
        if (!(E->stage2[oi] = malloc(sizeof(float) * (n ? n : 1)))) return T2S_NOMEM("allocation");
        memcpy(E->stage2[oi], c->objects[oi].part_color, sizeof(float) * n);
    }
    T2S_TRY(stz_stage_base(c));
    T2S_TRY(stz_stage_detail(c));

    for (uint32_t i = 0; i < ej->n_edits; i++) T2S_TRY(apply(E, &ej->edits[i]));
    if (c->scene.n_objects == 0) return t2s_fail(T2S_E_INPUT, "the edits remove every object; nothing would be left to edit");
    return T2S_OK;
}

/* Append to a fixed buffer, cut short when full. */
static void add(char *buf, size_t size, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void add(char *buf, size_t size, const char *fmt, ...)
{
    size_t n = strlen(buf);
    if (n + 1 >= size) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + n, size - n, fmt, ap);
    va_end(ap);
}

/* "Edited from RUN: move chair to (0.5, 0, 0.5); remove rug. Trained again: nothing." */
static void describe(edit_state *E, const t2s_edit_job *ej, const char *run_abs, int retrains)
{
    const size_t n = sizeof E->note;
    E->note[0] = 0;
    add(E->note, n, "Edited from %s: ", run_abs);
    for (uint32_t i = 0; i < ej->n_edits; i++) {
        const t2s_edit *e = &ej->edits[i];
        const char *sep = i + 1 < ej->n_edits ? "; " : ".";
        switch (e->op) {
        case T2S_EDIT_MOVE: add(E->note, n, "move %s to (%g, %g, %g)%s", e->id, e->xyz[0], e->xyz[1], e->xyz[2], sep); break;
        case T2S_EDIT_ROTATE: add(E->note, n, "turn %s by %g degrees%s", e->id, e->yaw_deg, sep); break;
        case T2S_EDIT_REMOVE: add(E->note, n, "remove %s%s", e->id, sep); break;
        case T2S_EDIT_DUPLICATE:
            add(E->note, n, "copy %s as %s at (%g, %g, %g)%s", e->id, e->new_id, e->xyz[0], e->xyz[1], e->xyz[2], sep);
            break;
        case T2S_EDIT_RESTYLE: add(E->note, n, "restyle %s as \"%s\"%s", e->id, e->text, sep); break;
        }
    }
    add(E->note, n, " Trained again: %s%s%s.", retrains ? "the restyled objects' detail stage" : "",
        retrains && ej->refit_base ? " and " : "", ej->refit_base ? "the base colours (stage 3)" : retrains ? "" : "nothing");
    if (E->run_device[0]) {
        char here[320];
        stz_device_identity(&E->c, here, sizeof here);
        add(E->note, n, " The run was made on %s; what this edit trains and bakes comes from %s.", E->run_device, here);
    }
}

static t2s_status write_run(edit_state *E, const t2s_edit_job *ej, uint64_t run_clip_hash, int had_base, const char *out)
{
    stz_ctx *c = &E->c;
    t2s_job_result *result = c->result;
    snprintf(E->tmp, sizeof E->tmp, "%.900s.partial-%ld", out, (long)getpid());
    T2S_TRY(t2s_mkdir_p(E->tmp));
    E->tmp_made = 1;
    snprintf(c->out, sizeof c->out, "%s", E->tmp);
    char path[1300], from[1300];
    /* the new log continues the run's: its history, then this edit */
    snprintf(from, sizeof from, "%s/log.jsonl", ej->run_dir);
    snprintf(path, sizeof path, "%s/log.jsonl", E->tmp);
    T2S_TRY(copy_file(from, path));
    T2S_TRY(t2s_runlog_open(&c->log, path));
    c->log.progress = c->shared->progress;
    c->log.progress_user = c->shared->progress_user;
    int retrains = 0;
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) retrains += E->retrain[oi];
    /* the results are the run's model's, unless this edit trains with CLIP on a run made without */
    c->clip_model_hash = run_clip_hash ? run_clip_hash : (retrains || ej->refit_base) ? stz_clip_model_hash(c->clip) : 0;
    char run_abs[1024];
    if (!realpath(ej->run_dir, run_abs)) snprintf(run_abs, sizeof run_abs, "%s", ej->run_dir);
    {
        const unsigned long mark = t2s_json_mark();
        cJSON *e = cJSON_Duplicate(E->start, 1);
        cJSON_DeleteItemFromObjectCaseSensitive(e, "t");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "event");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "edits");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "edit_of");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "device");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "resume");
        cJSON_DeleteItemFromObjectCaseSensitive(e, "clip");
        cJSON_AddBoolToObject(e, "resume", 0);
        cJSON_AddBoolToObject(e, "clip", c->clip_model_hash != 0);
        cJSON_AddStringToObject(e, "device", gpu_get_profile(c->gpu)->device_name);
        cJSON_AddStringToObject(e, "edit_of", run_abs);
        t2s_json_set(e, "edits", edits_json(E->prev, E->n_prev, ej->edits, ej->n_edits));
        /* a later edit restores the run from this event: never a partial one */
        if (t2s_json_check(mark, "cJSON (the start event)") != T2S_OK) { cJSON_Delete(e); return T2S_E_NOMEM; }
        t2s_runlog_event(&c->log, "start", e);
    }
    for (uint32_t i = 0; i < ej->n_edits; i++) t2s_runlog_event(&c->log, "edit", t2s_edit_to_json(&ej->edits[i]));
    if (E->run_device[0]) {
        char text[800];
        snprintf(text, sizeof text, "the run was made on %s: what this edit trains and bakes comes from this device",
                 E->run_device);
        t2s_runlog_event(&c->log, "note", cJSON_CreateString(text));
    }

    T2S_TRY(rebuild_checkpoint(E, had_base));
    snprintf(c->ckpt_path, sizeof c->ckpt_path, "%s/checkpoint.t2s", E->tmp);
    T2S_TRY(hash_with_edits(c, c->clip_model_hash, E->prev, E->n_prev, ej->edits, ej->n_edits, &c->inputs_hash));
    T2S_TRY(stz_checkpoint(c));

    E->run = E->job.settings;
    if (ej->refit_base) {
        double ts = t2s_now_ms();
        log_stage(c, "stage_begin", t2s_stage_name(T2S_STAGE_I_BASE), -1);
        t2s_ckpt_remove_prefix(&c->ckpt, "base.");
        for (uint32_t oi = 0; oi < c->scene.n_objects; oi++)
            memcpy(c->objects[oi].part_color, E->stage2[oi], sizeof(float) * 3 * c->objects[oi].n_parts);
        E->run.stages_mask = T2S_STAGE_BASE;
        c->S = &E->run;
        T2S_TRY(stz_stage_base(c));
        T2S_TRY(stz_checkpoint(c));
        result->stage_seconds[T2S_STAGE_I_BASE] = (t2s_now_ms() - ts) / 1e3;
        log_stage(c, "stage_end", t2s_stage_name(T2S_STAGE_I_BASE), result->stage_seconds[T2S_STAGE_I_BASE]);
    }
    if (retrains) {
        double ts = t2s_now_ms();
        log_stage(c, "stage_begin", t2s_stage_name(T2S_STAGE_I_DETAIL), -1);
        E->run.stages_mask = T2S_STAGE_DETAIL;
        c->S = &E->run;
        for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
            if (!E->retrain[oi]) continue;
            stz_object *so = &c->objects[oi];
            t2s_mesh_free(&so->detail);
            so->detail_done = 0;
            so->detail_gen = (stz_generalisation){0};
            /* trained again where it stands now: that is the mesh its texture is laid out on */
            t2s_mesh_free(&so->rest);
            free(so->placements), so->placements = NULL, so->n_placements = 0;
            char prefix[32];
            snprintf(prefix, sizeof prefix, "detail.%u.", oi);
            t2s_ckpt_remove_prefix(&c->ckpt, prefix);
        }
        /* the stage restores every other object from the checkpoint just rebuilt and trains
         * only the restyled ones, which have no result any more */
        c->only_objects = E->retrain;
        t2s_status ds = stz_stage_detail(c);
        c->only_objects = NULL;
        T2S_TRY(ds);
        result->stage_seconds[T2S_STAGE_I_DETAIL] = (t2s_now_ms() - ts) / 1e3;
        log_stage(c, "stage_end", t2s_stage_name(T2S_STAGE_I_DETAIL), result->stage_seconds[T2S_STAGE_I_DETAIL]);
    }
    if (retrains) E->job.settings.stages_mask |= T2S_STAGE_DETAIL; /* for summary.json's detail_ran */
    c->S = &E->job.settings;
    describe(E, ej, run_abs, retrains);
    c->report_note = E->note;
    double ts = t2s_now_ms();
    log_stage(c, "stage_begin", t2s_stage_name(T2S_STAGE_I_OUTPUT), -1);
    T2S_TRY(stz_stage_output(c));
    result->stage_seconds[T2S_STAGE_I_OUTPUT] = (t2s_now_ms() - ts) / 1e3;
    log_stage(c, "stage_end", t2s_stage_name(T2S_STAGE_I_OUTPUT), result->stage_seconds[T2S_STAGE_I_OUTPUT]);
    T2S_TRY(stz_checkpoint(c));

    result->peak_device_bytes = gpu_bytes_peak(c->gpu);
    const unsigned long mark = t2s_json_mark();
    cJSON *extra = cJSON_CreateObject();
    cJSON_AddStringToObject(extra, "of", run_abs);
    t2s_json_set(extra, "edits", edits_json(ej->edits, ej->n_edits, NULL, 0));
    t2s_json_set(extra, "all_edits", edits_json(E->prev, E->n_prev, ej->edits, ej->n_edits));
    cJSON *re = cJSON_AddArrayToObject(extra, "retrained_detail");
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++)
        if (E->retrain[oi]) t2s_json_append(re, cJSON_CreateString(c->scene.objects[oi].id));
    cJSON_AddBoolToObject(extra, "refit_base", ej->refit_base);
    if (t2s_json_check(mark, "cJSON (summary.json's edit record)") != T2S_OK) { cJSON_Delete(extra); return T2S_E_NOMEM; }
    return stz_write_summary(c, extra); /* last: its presence marks a finished run */
}

t2s_status t2s_edit_run(const t2s_shared *shared, const t2s_edit_job *ej, t2s_job_result *result, char *out_used,
                        size_t out_size)
{
    memset(result, 0, sizeof *result);
    result->base_loss = -1;
    const double t0 = t2s_now_ms();
    edit_state E;
    memset(&E, 0, sizeof E);
    t2s_ckpt_init(&E.c.ckpt);
    E.c.result = result;
    char out[1024] = "";
    uint64_t run_clip_hash = 0;
    int had_base = 0;
    t2s_status s = ej->n_edits ? T2S_OK : t2s_fail(T2S_E_USAGE, "no edits given");
    if (s == T2S_OK) s = choose_out(ej, out, sizeof out);
    if (s == T2S_OK) s = prepare(&E, shared, ej, &run_clip_hash, &had_base);
    if (s == T2S_OK) s = write_run(&E, ej, run_clip_hash, had_base, out);
    result->seconds = (t2s_now_ms() - t0) / 1e3;
    if (s == T2S_OK) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "seconds", result->seconds);
        cJSON_AddNumberToObject(e, "peak_device_bytes", (double)result->peak_device_bytes);
        t2s_runlog_event(&E.c.log, "done", e);
    } else {
        snprintf(result->error, sizeof result->error, "%s", t2s_last_error());
    }
    edit_free(&E);
    if (s == T2S_OK && rename(E.tmp, out) != 0)
        s = t2s_fail(T2S_E_RUNTIME, "%s: cannot rename %s to it: %s", out, E.tmp, strerror(errno));
    if (s != T2S_OK && E.tmp_made) {
        char keep[512];
        snprintf(keep, sizeof keep, "%s", t2s_last_error());
        t2s_remove_tree(E.tmp);
        t2s_fail(s, "%s", keep);
    }
    if (s == T2S_OK && out_used) snprintf(out_used, out_size, "%s", out);
    return s;
}

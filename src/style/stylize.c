/* The stylize job: validate every input, run the selected stages in order with checkpoints,
 * write the output directory. The stages themselves live in stage_*.c. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <stdarg.h>
#include <unistd.h>
#include <dirent.h>

#include "core/fs.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/runlock.h"
#include "style/clip_guide.h"
#include "style/hist.h"
#include "style/stylize_internal.h"

static const char *stage_names[5] = {"structure", "parts", "base", "detail", "output"};

/* The CLIP model behind a job's guide (stz_ctx keeps it as void *). */
static const clip_gpu *clip_model_of(const t2s_clip_guide *clip) { return clip ? clip->model : NULL; }

static uint64_t hash_file(uint64_t h, const char *path)
{
    char *data;
    size_t n;
    if (t2s_read_file(path, &data, &n) != T2S_OK) { t2s_clear_error(); return t2s_hash64(h, path, strlen(path)); }
    h = t2s_hash64(h, data, n);
    free(data);
    return h;
}

uint64_t stz_clip_model_hash(struct t2s_clip_guide *clip) { return clip ? clip_gpu_model_hash(clip_model_of(clip)) : 0; }

uint64_t stz_inputs_hash(const stz_ctx *c, uint64_t clip_model_hash, const char *edits_json)
{
    uint64_t h = hash_file(0, c->job->scene);
    for (uint32_t i = 0; i < c->scene.n_structure; i++) h = hash_file(h, c->scene.structure[i].source);
    for (uint32_t i = 0; i < c->scene.n_objects; i++) h = hash_file(h, c->scene.objects[i].source);
    h = hash_file(h, c->job->target);
    h = t2s_hash64(h, c->job->style, strlen(c->job->style));
    t2s_settings s = *c->S;
    s.stages_mask = 0; /* running more stages later is a continuation, not a different job */
    /* the output stage runs again on every resume, so how it exports is not part of the job */
    memset(s.export_mode, 0, sizeof s.export_mode);
    s.texture_size = 0;
    char *json = t2s_settings_to_json(&s);
    h = t2s_hash64(h, json, strlen(json));
    free(json);
    h = t2s_hash64(h, clip_model_hash ? "clip" : "noclip", clip_model_hash ? 4 : 6);
    /* another model, or the same one with fp16 weights, gives other numbers */
    if (clip_model_hash) h = t2s_hash64(h, &clip_model_hash, sizeof clip_model_hash);
    if (c->job->materials_dir && t2s_mat_user_hash(c->job->materials_dir, &h) != T2S_OK) /* the library reports why */
        t2s_clear_error(), h = t2s_hash64(h, c->job->materials_dir, strlen(c->job->materials_dir));
    if (edits_json) h = t2s_hash64(h, edits_json, strlen(edits_json)); /* an edited scene is another job */
    return h;
}

t2s_status stz_validate_scene(const stz_ctx *c)
{
    const t2s_scene *s = &c->scene;
    if (s->n_objects == 0) return t2s_fail(T2S_E_INPUT, "%s: the scene has no objects to stylize", c->job->scene);
    for (uint32_t i = 0; i < s->n_objects; i++) {
        const t2s_scene_object *o = &s->objects[i];
        if (!o->cls || !*o->cls)
            return t2s_fail(T2S_E_INPUT, "%s: object '%s' has no class label", c->job->scene, o->id);
        T2S_TRY(t2s_mesh_validate(&o->mesh, o->source));
    }
    for (uint32_t i = 0; i < s->n_structure; i++) T2S_TRY(t2s_mesh_validate(&s->structure[i].mesh, s->structure[i].source));
    return T2S_OK;
}

/* Remove what a previous run left, so a failed run never looks like a finished one. */
t2s_status stz_alloc_state(stz_ctx *c)
{
    c->objects = calloc(c->scene.n_objects ? c->scene.n_objects : 1, sizeof *c->objects);
    c->structure = calloc(c->scene.n_structure ? c->scene.n_structure : 1, sizeof *c->structure);
    if (!c->objects || !c->structure) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < c->scene.n_objects; i++)
        c->objects[i].hist_before = c->objects[i].hist_after = c->objects[i].hue_outside = c->objects[i].chromatic = -1;
    return T2S_OK;
}

/* Remove what a previous run left that looks finished (summary.json marks a finished run,
 * scene.glb and report.html are what a user opens), and the temporaries of a run that was
 * killed while writing (this run holds the folder's lock, so no live writer owns them). The
 * renders, objects/ and parts/ of an earlier run stay until this run replaces them. */
static void clear_outputs(const char *out, int keep_checkpoint)
{
    static const char *files[] = {"summary.json", "report.html", "scene.glb", "log.jsonl", "checkpoint.t2s"};
    char p[1200];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        if (keep_checkpoint && (!strcmp(files[i], "checkpoint.t2s") || !strcmp(files[i], "log.jsonl"))) continue;
        snprintf(p, sizeof p, "%s/%s", out, files[i]);
        unlink(p);
    }
    static const char *dirs[] = {"", "/renders", "/objects", "/parts"};
    for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; i++) {
        snprintf(p, sizeof p, "%s%s", out, dirs[i]);
        DIR *d = opendir(p);
        if (!d) continue;
        struct dirent *e;
        while ((e = readdir(d)) != NULL) {
            /* stz_output_begin's NAME.tmp and t2s_write_file_atomic's NAME.tmp.PID */
            const char *t = strstr(e->d_name, ".tmp");
            if (!t || (t[4] != 0 && t[4] != '.')) continue;
            char f[1500];
            snprintf(f, sizeof f, "%s/%s", p, e->d_name);
            unlink(f);
        }
        closedir(d);
    }
}

static void append_note(t2s_job_result *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append_note(t2s_job_result *r, const char *fmt, ...)
{
    size_t n = strlen(r->note);
    if (n && n + 2 < sizeof r->note) memcpy(r->note + n, "; ", 3), n += 2;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->note + n, sizeof r->note - n, fmt, ap);
    va_end(ap);
}

/* 1: out/summary.json is a finished run with this resume key (its figures go into r); 0: no
 * summary; -1: a summary for another key (or one without a key, from an older version). */
static int finished_with_key(const char *out, uint64_t key, t2s_job_result *r)
{
    char path[1200], *text;
    size_t n;
    snprintf(path, sizeof path, "%s/summary.json", out);
    if (access(path, F_OK) != 0) return 0;
    if (t2s_read_file(path, &text, &n) != T2S_OK) { t2s_clear_error(); return -1; }
    cJSON *root = cJSON_Parse(text);
    free(text);
    const cJSON *k = cJSON_GetObjectItemCaseSensitive(root, "resume_key");
    char want[17];
    snprintf(want, sizeof want, "%016llx", (unsigned long long)key);
    int same = cJSON_IsString(k) && !strcmp(k->valuestring, want);
    if (same) {
        const cJSON *sec = cJSON_GetObjectItemCaseSensitive(root, "seconds");
        const cJSON *losses = cJSON_GetObjectItemCaseSensitive(root, "losses");
        const cJSON *v;
        if ((v = cJSON_GetObjectItemCaseSensitive(sec, "total")) && cJSON_IsNumber(v)) r->seconds = v->valuedouble;
        if ((v = cJSON_GetObjectItemCaseSensitive(losses, "hist_before")) && cJSON_IsNumber(v)) r->hist_before = v->valuedouble;
        if ((v = cJSON_GetObjectItemCaseSensitive(losses, "hist_after")) && cJSON_IsNumber(v)) r->hist_after = v->valuedouble;
    }
    cJSON_Delete(root);
    return same ? 1 : -1;
}

/* The checkpoint of an earlier run of this very job (same resume key). */
static t2s_status load_checkpoint(stz_ctx *c)
{
    if (access(c->ckpt_path, F_OK) != 0) return t2s_fail(T2S_E_INPUT, "%s: no checkpoint to resume from", c->ckpt_path);
    T2S_TRY(t2s_ckpt_load(&c->ckpt, c->ckpt_path));
    uint64_t h;
    T2S_TRY(t2s_ckpt_get_u64(&c->ckpt, "inputs_hash", &h, c->ckpt_path));
    if (h != c->inputs_hash)
        return t2s_fail(T2S_E_INPUT, "%s: made for other inputs or settings; run without --resume to start over", c->ckpt_path);
    return T2S_OK;
}

/* The target's colour histogram, once per job (256² is plenty for a colour distribution). */
t2s_status stz_target_histogram(stz_ctx *c)
{
    enum { N = 256 };
    t2s_image small;
    T2S_TRY(t2s_image_resize(&c->target, N, N, &small));
    float *planar = malloc(sizeof(float) * 3 * N * N);
    c->target_hist = malloc(sizeof(float) * T2S_HIST_SIZE);
    if (!planar || !c->target_hist) { free(planar); t2s_image_free(&small); return T2S_NOMEM("allocation"); }
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++)
            for (int k = 0; k < 3; k++) planar[(k * N + y) * N + x] = small.px[4 * (y * N + x) + k];
    t2s_hist_desc d = {.batch = 1, .width = N, .height = N, .pooled = 1};
    t2s_status s = t2s_hist_compute(c->gpu, &d, planar, NULL, c->target_hist);
    free(planar);
    t2s_image_free(&small);
    return s;
}

void stz_ctx_free(stz_ctx *c)
{
    free(c->target_hist);
    for (uint32_t i = 0; c->objects && i < c->scene.n_objects; i++) {
        free(c->objects[i].part_of_face);
        free(c->objects[i].part_color);
        t2s_mesh_free(&c->objects[i].detail);
        t2s_mesh_free(&c->objects[i].rest);
        free(c->objects[i].placements);
    }
    free(c->objects);
    stz_structure_free(c);
    stz_materials_free(c);
    free(c->structure);
    t2s_scene_free(&c->scene);
    t2s_image_free(&c->target);
    t2s_ckpt_free(&c->ckpt);
    t2s_runlog_close(&c->log);
    stz_outputs_discard(c); /* a job that did not finish leaves no finished-looking file */
    stz_job_detach(c);
}

t2s_status stz_write_summary(stz_ctx *c, cJSON *extra)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "scene", c->scene.name);
    cJSON_AddStringToObject(root, "style", c->job->style);
    cJSON_AddStringToObject(root, "device", gpu_get_profile(c->gpu)->device_name);
    /* the model the results were made with (an edit restores them without loading it) */
    cJSON_AddBoolToObject(root, "clip", c->clip_model_hash != 0);
    cJSON_AddBoolToObject(root, "detail_ran", (c->S->stages_mask & T2S_STAGE_DETAIL) && (c->clip_model_hash || c->S->detail_without_clip));
    cJSON_AddBoolToObject(root, "clip_fp16", c->clip && clip_gpu_fp16(clip_model_of(c->clip)));
    cJSON_AddNumberToObject(root, "seed", (double)c->S->seed);
    char key[17];
    snprintf(key, sizeof key, "%016llx", (unsigned long long)c->inputs_hash);
    cJSON_AddStringToObject(root, "resume_key", key); /* batch skips a finished job only when it matches */
    cJSON *st = cJSON_AddObjectToObject(root, "seconds");
    for (int i = 0; i < 5; i++) cJSON_AddNumberToObject(st, stage_names[i], c->result->stage_seconds[i]);
    cJSON_AddNumberToObject(st, "total", c->result->seconds);
    cJSON *losses = cJSON_AddObjectToObject(root, "losses");
    cJSON_AddNumberToObject(losses, "hist_before", c->result->hist_before);
    cJSON_AddNumberToObject(losses, "hist_after", c->result->hist_after);
    if (c->result->base_loss >= 0) cJSON_AddNumberToObject(losses, "base_final", c->result->base_loss);
    cJSON *parts = cJSON_AddArrayToObject(losses, "parts_rounds");
    for (uint32_t i = 0; i < c->scene.n_objects; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", c->scene.objects[i].id);
        cJSON *counts = cJSON_AddArrayToObject(o, "segments");
        for (int r = 0; r <= c->objects[i].rounds && r < STZ_MAX_ROUNDS; r++)
            cJSON_AddItemToArray(counts, cJSON_CreateNumber(c->objects[i].round_counts[r]));
        cJSON_AddItemToArray(parts, o);
    }
    cJSON *objs = cJSON_AddArrayToObject(losses, "objects");
    for (uint32_t i = 0; i < c->scene.n_objects; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", c->scene.objects[i].id);
        cJSON_AddNumberToObject(o, "parts", c->objects[i].n_parts);
        const stz_object *so = &c->objects[i];
        if (so->detail_done) cJSON_AddNumberToObject(o, "detail_loss", so->detail_loss);
        if (so->hist_before >= 0) { /* the object alone against the target: its pull toward the palette */
            cJSON_AddNumberToObject(o, "hist_before", so->hist_before);
            cJSON_AddNumberToObject(o, "hist_after", so->hist_after);
        }
        if (so->hue_outside >= 0) {
            cJSON_AddNumberToObject(o, "hue_outside_target", so->hue_outside);
            cJSON_AddNumberToObject(o, "chromatic_share", so->chromatic);
        }
        const stz_generalisation *gens[2] = {&so->parts_gen, &so->detail_gen};
        static const char *gen_names[2] = {"parts_views", "detail_views"};
        for (int g = 0; g < 2; g++) {
            if (!gens[g]->done) continue;
            cJSON *v = cJSON_AddObjectToObject(o, gen_names[g]);
            cJSON_AddNumberToObject(v, "train_before", gens[g]->train_before);
            cJSON_AddNumberToObject(v, "train_after", gens[g]->train_after);
            cJSON_AddNumberToObject(v, "heldout_before", gens[g]->heldout_before);
            cJSON_AddNumberToObject(v, "heldout_after", gens[g]->heldout_after);
        }
        if (so->tex.done) { /* how the textured export wrote it (stz_texture.h) */
            cJSON *x = cJSON_AddObjectToObject(o, "export");
            cJSON_AddStringToObject(x, "topology", so->tex.subdivided ? "subdivided (displaced)" : "original");
            cJSON_AddNumberToObject(x, "faces", so->tex.faces);
            cJSON_AddStringToObject(x, "uv", so->tex.from_file ? "file" : "atlas");
            cJSON_AddNumberToObject(x, "charts", so->tex.charts);
            cJSON_AddNumberToObject(x, "texel_density_spread", so->tex.density_spread);
            cJSON_AddNumberToObject(x, "wasted_texture_share", so->tex.wasted_share);
            cJSON_AddNumberToObject(x, "seconds", so->tex.seconds);
        }
        cJSON_AddItemToArray(objs, o);
    }
    {
        cJSON *x = cJSON_AddObjectToObject(root, "export");
        cJSON_AddStringToObject(x, "mode", c->S->export_mode);
        if (!strcmp(c->S->export_mode, "texture")) cJSON_AddNumberToObject(x, "texture_size", c->S->texture_size);
        cJSON_AddNumberToObject(x, "scene_mb", (double)c->scene_bytes / 1e6);
        cJSON_AddNumberToObject(x, "seconds", c->export_seconds);
    }
    cJSON *structure = cJSON_AddArrayToObject(root, "structure");
    for (uint32_t i = 0; c->structure && i < c->scene.n_structure; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "element", c->scene.structure[i].name);
        cJSON_AddStringToObject(o, "class", t2s_structure_class_name(c->scene.structure[i].cls));
        cJSON_AddStringToObject(o, "group", stz_structure_group(c, i));
        cJSON_AddStringToObject(o, "material", c->structure[i].name);
        cJSON_AddStringToObject(o, "family", stz_material_family(c, c->structure[i].material));
        cJSON_AddNumberToObject(o, "score", c->structure[i].score);
        /* the region term of the pick; null when not measured (structure.region_weight 0, or no
         * scoring pose saw the group, or stage 1 did not run) */
        if (isfinite(c->structure[i].region_loss)) cJSON_AddNumberToObject(o, "region_loss", c->structure[i].region_loss);
        else cJSON_AddNullToObject(o, "region_loss");
        cJSON_AddItemToArray(structure, o);
    }
    cJSON_AddNumberToObject(root, "peak_device_bytes", (double)c->result->peak_device_bytes);
    char *settings = t2s_settings_to_json(c->S);
    cJSON_AddItemToObject(root, "settings", cJSON_Parse(settings));
    free(settings);
    if (extra) cJSON_AddItemToObject(root, "edit", extra);
    char *text = cJSON_Print(root);
    cJSON_Delete(root);
    if (!text) return T2S_NOMEM("cJSON_Print");
    char path[1200], tmp[1300];
    snprintf(path, sizeof path, "%s/summary.json", c->out);
    t2s_status s = stz_output_begin(c, path, tmp, sizeof tmp);
    if (s == T2S_OK) s = t2s_write_file_atomic(tmp, text, strlen(text));
    free(text);
    if (s == T2S_OK) s = stz_outputs_publish(c); /* the outputs in the order they were made, this one last */
    return s;
}

t2s_status t2s_stylize(const t2s_shared *shared, const t2s_job *job, t2s_job_result *result)
{
    memset(result, 0, sizeof *result);
    result->base_loss = -1;
    double t0 = t2s_now_ms();
    stz_ctx c = {.shared = shared, .job = job, .S = &job->settings, .gpu = shared->gpu, .clip = shared->clip,
                 .result = result};
    t2s_ckpt_init(&c.ckpt);
    snprintf(c.out, sizeof c.out, "%s", job->out_dir);
    t2s_runlock lock = {0};
    t2s_status s;

    /* 1. validate everything before any long work */
    t2s_scene_opts so = {.label_from_names = job->label_from_names};
    if ((s = t2s_scene_load(job->scene, &so, &c.scene)) != T2S_OK) goto done;
    if ((s = stz_validate_scene(&c)) != T2S_OK) goto done;
    if ((s = t2s_image_load(job->target, &c.target)) != T2S_OK) goto done;
    t2s_image_to_srgb(&c.target);
    if ((s = stz_target_histogram(&c)) != T2S_OK) goto done;
    if ((s = t2s_mkdir_p(c.out)) != T2S_OK) goto done;
    if ((s = stz_alloc_state(&c)) != T2S_OK) goto done;
    c.clip_model_hash = stz_clip_model_hash(c.clip);
    c.inputs_hash = stz_inputs_hash(&c, c.clip_model_hash, NULL);
    snprintf(c.ckpt_path, sizeof c.ckpt_path, "%s/checkpoint.t2s", c.out);
    /* one folder, one run: everything below reads or replaces what is in it */
    int took_over = 0;
    t2s_lock_holder was;
    if ((s = t2s_runlock_acquire(&lock, c.out, job->lock_stale_s, &took_over, &was)) != T2S_OK) goto done;
    stz_job_attach(&c, lock.path);
    if (took_over)
        append_note(result, "took over a stale lock (host %s, pid %ld, refreshed %.0f s ago: holder gone)",
                    was.parsed ? was.host : "?", was.parsed ? was.pid : -1L, was.heartbeat_age_s);
    if (job->resume == T2S_RESUME_AUTO) {
        int f = finished_with_key(c.out, c.inputs_hash, result);
        if (f == 1) { result->skipped = 1; goto done; }
        if (f == -1) append_note(result, "summary.json was made for other inputs, settings or CLIP weights; running from scratch");
    }
    if (job->resume == T2S_RESUME_YES || (job->resume == T2S_RESUME_AUTO && access(c.ckpt_path, F_OK) == 0)) {
        if ((s = load_checkpoint(&c)) == T2S_OK) {
            result->resumed = 1;
        } else if (job->resume == T2S_RESUME_AUTO) {
            append_note(result, "%s; running from scratch", t2s_last_error());
            t2s_clear_error();
            t2s_ckpt_free(&c.ckpt);
            t2s_ckpt_init(&c.ckpt);
            s = T2S_OK;
        } else {
            goto done;
        }
    }
    clear_outputs(c.out, result->resumed);
    char log_path[1200];
    snprintf(log_path, sizeof log_path, "%s/log.jsonl", c.out);
    if ((s = t2s_runlog_open(&c.log, log_path)) != T2S_OK) goto done;
    c.log.progress = shared->progress;
    c.log.progress_user = shared->progress_user;
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "scene", job->scene);
        cJSON_AddStringToObject(e, "target", job->target);
        cJSON_AddStringToObject(e, "style", job->style);
        cJSON_AddStringToObject(e, "device", gpu_get_profile(c.gpu)->device_name);
        cJSON_AddBoolToObject(e, "clip", c.clip != NULL);
        cJSON_AddBoolToObject(e, "clip_fp16", c.clip && clip_gpu_fp16(clip_model_of(c.clip)));
        cJSON_AddBoolToObject(e, "resume", result->resumed);
        if (result->note[0]) cJSON_AddStringToObject(e, "note", result->note);
        /* what `edit` needs to rebuild the job: relative paths are relative to cwd */
        char cwd[1024];
        if (getcwd(cwd, sizeof cwd)) cJSON_AddStringToObject(e, "cwd", cwd);
        if (job->materials_dir) cJSON_AddStringToObject(e, "materials", job->materials_dir);
        cJSON_AddBoolToObject(e, "label_from_names", job->label_from_names);
        char *settings = t2s_settings_to_json(c.S);
        cJSON_AddItemToObject(e, "settings", cJSON_Parse(settings));
        free(settings);
        t2s_runlog_event(&c.log, "start", e);
    }
    if (!c.clip)
        t2s_runlog_event(&c.log, "note", cJSON_CreateString("no CLIP weights: text guidance off, colour terms only"));

    /* a checkpoint before any stage: a run killed at any instant from here on can be resumed */
    if (!result->resumed && (s = stz_checkpoint(&c)) != T2S_OK) goto done;

    /* 2. stages; each is skipped when not selected, and restores itself from the checkpoint */
    t2s_status (*stages[5])(stz_ctx *) = {stz_stage_structure, stz_stage_parts, stz_stage_base, stz_stage_detail,
                                           stz_stage_output};
    for (int i = 0; i < 5; i++) {
        double ts = t2s_now_ms();
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "stage", stage_names[i]);
        t2s_runlog_event(&c.log, "stage_begin", e);
        if ((s = stz_check_stop(&c, stage_names[i])) != T2S_OK) goto done; /* a stop asked for while setting up */
        if ((s = stages[i](&c)) != T2S_OK) goto done;
        result->stage_seconds[i] = (t2s_now_ms() - ts) / 1e3;
        e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "stage", stage_names[i]);
        cJSON_AddNumberToObject(e, "seconds", result->stage_seconds[i]);
        t2s_runlog_event(&c.log, "stage_end", e);
        if (i < 4 && (s = stz_checkpoint(&c)) != T2S_OK) goto done;
        if (i < 4 && stz_interrupted(&c)) {
            s = t2s_fail(T2S_E_INTERRUPTED, "stopped after the %s stage; checkpoint written to %s", stage_names[i], c.ckpt_path);
            goto done;
        }
    }
    result->peak_device_bytes = gpu_bytes_peak(c.gpu);
    result->seconds = (t2s_now_ms() - t0) / 1e3;
    s = stz_write_summary(&c, NULL); /* last: its presence marks a finished run */
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "seconds", result->seconds);
        cJSON_AddNumberToObject(e, "peak_device_bytes", (double)result->peak_device_bytes);
        t2s_runlog_event(&c.log, "done", e);
    }
done:
    if (s != T2S_OK) {
        snprintf(result->error, sizeof result->error, "%s", t2s_last_error());
        if (c.log.t0_ms > 0) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "error", result->error);
            t2s_runlog_event(&c.log, s == T2S_E_INTERRUPTED ? "interrupted" : "failed", e);
        }
        t2s_fail(s, "%s", result->error);
    }
    if (!result->skipped) result->seconds = (t2s_now_ms() - t0) / 1e3;
    stz_ctx_free(&c);
    t2s_runlock_release(&lock); /* after the last write into the folder */
    return s;
}

/* The job list of `text2scene batch`: JOBS.json parsed and checked as a whole. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/batch.h"
#include "core/fs.h"

static const char *str_field(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

t2s_status batch_parse_jobs(const char *path, const t2s_settings *defaults, batch_job **out, int *n_out)
{
    char *text;
    size_t size;
    T2S_TRY(t2s_read_file(path, &text, &size));
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (!root) return t2s_fail(T2S_E_INPUT, "%s: not valid JSON", path);
    const cJSON *list = cJSON_IsArray(root) ? root : cJSON_GetObjectItemCaseSensitive(root, "jobs");
    if (!cJSON_IsArray(list) || cJSON_GetArraySize(list) == 0) {
        cJSON_Delete(root);
        return t2s_fail(T2S_E_INPUT, "%s: expected a non-empty array of jobs (or {\"jobs\": [...]})", path);
    }
    char dir[1024];
    t2s_path_dirname(dir, sizeof dir, path);
    int n = cJSON_GetArraySize(list);
    batch_job *jobs = calloc((size_t)n, sizeof *jobs);
    if (!jobs) { cJSON_Delete(root); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory (%d jobs)", path, n); }
    t2s_status s = T2S_OK;
    for (int i = 0; i < n && s == T2S_OK; i++) {
        const cJSON *o = cJSON_GetArrayItem(list, i);
        batch_job *b = &jobs[i];
        const char *scene = str_field(o, "scene"), *target = str_field(o, "target"), *style = str_field(o, "style"),
                   *outd = str_field(o, "out"), *preset = str_field(o, "preset");
        if (!cJSON_IsObject(o) || !scene || !target || !style) {
            s = t2s_fail(T2S_E_INPUT, "%s: jobs[%d]: needs string fields scene, target and style", path, i);
            break;
        }
        t2s_path_join(b->scene, sizeof b->scene, dir, scene);
        t2s_path_join(b->target, sizeof b->target, dir, target);
        if (outd) t2s_path_join(b->out, sizeof b->out, dir, outd);
        else snprintf(b->out, sizeof b->out, "out/job%03d", i);
        snprintf(b->style, sizeof b->style, "%s", style);
        b->job.settings = *defaults;
        if (preset && (s = t2s_settings_preset(&b->job.settings, preset)) != T2S_OK) {
            s = t2s_fail(s, "%s: jobs[%d]: %s", path, i, t2s_last_error());
            break;
        }
        const cJSON *seed = cJSON_GetObjectItemCaseSensitive(o, "seed");
        if (seed) {
            if (!cJSON_IsNumber(seed) || seed->valuedouble < 0) {
                s = t2s_fail(T2S_E_INPUT, "%s: jobs[%d]: seed must be a non-negative integer", path, i);
                break;
            }
            b->job.settings.seed = (uint64_t)seed->valuedouble;
        }
        const cJSON *cfg = cJSON_GetObjectItemCaseSensitive(o, "config");
        if (cfg) {
            char *cfg_text = cJSON_PrintUnformatted(cfg);
            if (!cfg_text) { s = T2S_NOMEM("cJSON_PrintUnformatted(jobs[].config)"); break; }
            char what[1100];
            snprintf(what, sizeof what, "%s: jobs[%d].config", path, i);
            s = t2s_settings_apply_json(&b->job.settings, cfg_text, what);
            free(cfg_text);
            if (s != T2S_OK) break;
        }
        const char *mats = str_field(o, "materials");
        if (mats) {
            t2s_path_join(b->materials, sizeof b->materials, dir, mats);
            b->job.materials_dir = b->materials;
        }
        b->job.scene = b->scene;
        b->job.target = b->target;
        b->job.style = b->style;
        b->job.out_dir = b->out;
        /* one folder per job: two jobs writing one folder would take each other's results for
         * their own (or wait on each other's lock) */
        for (int j = 0; j < i && s == T2S_OK; j++)
            if (!strcmp(jobs[j].out, b->out))
                s = t2s_fail(T2S_E_INPUT, "%s: jobs[%d] and jobs[%d] have the same output folder %s", path, j, i, b->out);
    }
    cJSON_Delete(root);
    if (s != T2S_OK) { free(jobs); return s; }
    *out = jobs;
    *n_out = n;
    return T2S_OK;
}


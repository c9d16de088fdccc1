/* text2scene batch JOBS.json: many stylize jobs sharing one device, one loaded CLIP model and
 * its text-embedding cache, and the on-disk geometry caches; a failing job is reported and the
 * rest continue; one summary table at the end. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/progress.h"
#include "core/fs.h"
#include "style/stylize.h"

static const char *usage_text =
    "usage: text2scene batch JOBS.json [--clip DIR] [--clip-fp16] [--preset NAME] [--config FILE]\n"
    "  JOBS.json: [{\"scene\": ..., \"target\": ..., \"style\": ..., \"seed\": N, \"out\": DIR,\n"
    "               \"preset\": NAME, \"config\": {settings}, \"materials\": DIR (all three optional)}, ...]\n"
    "  Paths are relative to JOBS.json. --preset/--config give the defaults for every job.\n"
    "  --clip DIR: CLIP weights folder (else T2S_CLIP, else the folder tools/get-clip.sh fills,\n"
    "  ~/.local/share/text2scene/clip-vit-base-patch32); none: colour-only.\n"
    "  --clip-fp16 keeps CLIP's linear weights in fp16 on the device (or T2S_CLIP_FP16=1).\n";

typedef struct batch_job {
    char scene[1024], target[1024], out[1024], style[256], materials[1024];
    t2s_job job;
    t2s_job_result result;
    t2s_status status;
} batch_job;

static const char *str_field(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

/* Parse and validate every job before running any, so a typo in job 9 fails at once. */
static t2s_status parse_jobs(const char *path, const t2s_settings *defaults, batch_job **out, int *n_out)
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
    }
    cJSON_Delete(root);
    if (s != T2S_OK) { free(jobs); return s; }
    *out = jobs;
    *n_out = n;
    return T2S_OK;
}

int cmd_batch(int argc, char **argv)
{
    const char *clip = NULL, *preset = "paper", *config = NULL;
    int clip_fp16 = 0;
    app_opt opts[] = {{"clip", 1, &clip}, {"preset", 1, &preset}, {"config", 1, &config},
                      {"clip-fp16", 0, NULL, &clip_fp16}};
    const char *pos[2];
    int n_pos;
    int rc = app_parse("batch", argc, argv, opts, 4, pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos != 1) return app_usage_error("batch", "expected one JOBS.json argument");
    t2s_settings defaults;
    t2s_status s = t2s_settings_preset(&defaults, preset);
    if (s == T2S_OK && config) s = t2s_settings_apply_file(&defaults, config);
    if (s != T2S_OK) return app_fail("batch", s);
    batch_job *jobs = NULL;
    int n = 0;
    if ((s = parse_jobs(pos[0], &defaults, &jobs, &n)) != T2S_OK) return app_fail("batch", s);

    app_interrupt_install();
    app_progress progress;
    app_progress_init(&progress);
    app_clip_location clip_loc;
    t2s_shared shared = {.clip_dir = app_clip_for_run(clip, &clip_loc), .clip_fp16 = clip_fp16, .progress = app_progress_cb,
                         .progress_user = &progress, .interrupted = app_interrupt_flag()};
    if ((s = app_open_shared(&shared)) != T2S_OK) { free(jobs); return app_fail("batch", s); }
    int failed = 0;
    for (int i = 0; i < n; i++) {
        if (*shared.interrupted) {
            jobs[i].status = T2S_E_INTERRUPTED;
            snprintf(jobs[i].result.error, sizeof jobs[i].result.error, "not started (interrupted)");
            failed++;
            continue;
        }
        fprintf(stderr, "text2scene batch: job %d/%d: %s -> %s\n", i + 1, n, jobs[i].scene, jobs[i].out);
        jobs[i].status = t2s_stylize(&shared, &jobs[i].job, &jobs[i].result);
        app_progress_done(&progress);
        if (jobs[i].status != T2S_OK) {
            snprintf(jobs[i].result.error, sizeof jobs[i].result.error, "%s", t2s_last_error());
            fprintf(stderr, "text2scene batch: job %d failed: %s\n", i + 1, jobs[i].result.error);
            failed++;
        }
    }
    if (app_close_shared(&shared) != EXIT_OK) failed++;
    printf("%-4s %-32s %-28s %9s %9s %9s  %s\n", "job", "scene", "out", "seconds", "hist 0", "hist end", "status");
    for (int i = 0; i < n; i++) {
        const batch_job *b = &jobs[i];
        if (b->status == T2S_OK)
            printf("%-4d %-32.32s %-28.28s %9.1f %9.4f %9.4f  ok\n", i + 1, b->scene, b->out, b->result.seconds,
                   b->result.hist_before, b->result.hist_after);
        else
            printf("%-4d %-32.32s %-28.28s %9s %9s %9s  FAILED: %s\n", i + 1, b->scene, b->out, "-", "-", "-",
                   b->result.error);
    }
    printf("%d of %d jobs succeeded\n", n - failed, n);
    free(jobs);
    return failed ? EXIT_FAIL : EXIT_OK;
}

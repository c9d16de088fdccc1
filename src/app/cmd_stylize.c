/* text2scene stylize SCENE --target IMG --style TEXT [...] */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/plan_print.h"
#include "app/progress.h"
#include "style/plan/plan.h"
#include "style/stylize.h"

/* %s: the selectable stages (style/stages.def) */
static const char *usage_format =
    "usage: text2scene stylize SCENE --target IMG --style TEXT [options]\n"
    "  SCENE is a scene manifest (.json, see docs/scene-format.md) or a labeled .glb.\n"
    "  --target IMG          target image whose colours the scene should take\n"
    "  --style TEXT          style text, e.g. \"mid-century\" (prompts read \"..., <TEXT> style\")\n"
    "  --out DIR             output directory (default: out/<scene name>)\n"
    "  --clip DIR            Hugging Face openai/clip-vit-base-patch32 folder (else T2S_CLIP, else\n"
    "                        ~/.local/share/text2scene/clip-vit-base-patch32, where tools/get-clip.sh\n"
    "                        puts it); without weights text guidance is off: a colour-only mode\n"
    "                        (docs/stylize.md)\n"
    "  --clip-fp16           keep CLIP's linear weights in fp16 on the device (or T2S_CLIP_FP16=1)\n"
    "  --preset NAME         paper (the paper's method) | fast | tiny | best (the paper's sizes with\n"
    "                        this tool's additions); default: best on a GPU device, fast on a CPU one\n"
    "  --config FILE         JSON overrides of any setting (keys and presets: docs/stylize.md)\n"
    "  --seed N              random seed (default 1)\n"
    "  --stages LIST         comma-separated subset of %s\n"
    "  --resume              continue from the last checkpoint in --out\n"
    "  --lock-stale S        --out is locked while a run uses it (run.lock): a second run refuses;\n"
    "                        a lock whose holder is gone is taken over (dead pid on this host, or no\n"
    "                        heartbeat for S seconds on any host; default 600 or T2S_LOCK_STALE)\n"
    "  --displacement        also learn a displacement along the normal in the detail stage (the\n"
    "                        texture export writes it as a normal map, vertex the displaced mesh)\n"
    "  --export MODE         texture (default): every object at its own topology with a baked\n"
    "                        base-colour texture; vertex: the subdivided mesh with vertex colours\n"
    "  --texture-size N      texels per side of each object's texture, 512..4096 (default 1024)\n"
    "  --materials DIR       add the texture images of DIR to the structure material library\n"
    "  --label-from-names    label unlabeled glb nodes from their names\n"
    "  --print-settings      print the settings the options give (JSON, as log.jsonl records them) and\n"
    "                        exit; SCENE, --target and --style are not needed\n"
    "  --print-settings-table  print every setting as the Markdown table of docs/stylize.md and exit\n"
    "  --plan                print each stage's predicted peak device memory and time on this device and\n"
    "                        exit without running (docs/plan.md); --json: as JSON; --recalibrate: measure\n"
    "                        the device again instead of reading its cached calibration\n";

/* The settings the options give, over preset NAME; 0 or the exit code of the refusal. */
static int make_settings(const char *preset, const char *config, const char *seed, const char *stages, int displacement,
                         const char *export_mode, const char *texture_size, t2s_settings *out)
{
    t2s_status s = t2s_settings_preset(out, preset);
    if (s != T2S_OK) return app_fail("stylize", s);
    if (config && (s = t2s_settings_apply_file(out, config)) != T2S_OK) return app_fail("stylize", s);
    if (seed) {
        if (!app_parse_u64(seed, UINT64_MAX, &out->seed))
            return app_usage_error("stylize", "--seed needs a non-negative whole number, not '%s'", seed);
    }
    if (stages && (s = t2s_settings_parse_stages(stages, &out->stages_mask)) != T2S_OK)
        return app_fail("stylize", s);
    if (displacement) out->displacement = 1;
    if (export_mode) {
        if (strcmp(export_mode, "texture") && strcmp(export_mode, "vertex"))
            return app_usage_error("stylize", "--export must be texture or vertex, not '%s'", export_mode);
        snprintf(out->export_mode, sizeof out->export_mode, "%s", export_mode);
    }
    if (texture_size) {
        uint32_t v;
        if (!app_parse_u32_range(texture_size, 512, 4096, &v))
            return app_usage_error("stylize", "--texture-size needs a whole number in 512..4096, not '%s'", texture_size);
        out->texture_size = (int)v;
    }
    return 0;
}

int cmd_stylize(int argc, char **argv)
{
    const char *target = NULL, *style = NULL, *out = NULL, *clip = NULL, *preset = NULL, *config = NULL,
               *seed = NULL, *stages = NULL, *materials = NULL,
               *export_mode = NULL, *texture_size = NULL, *lock_stale = NULL;
    int resume = 0, displacement = 0, label_from_names = 0, clip_fp16 = 0, print_settings = 0, print_table = 0;
    int plan = 0, json = 0, recalibrate = 0;
    app_opt opts[] = {
        {"target", 1, &target}, {"style", 1, &style}, {"out", 1, &out}, {"clip", 1, &clip},
        {"preset", 1, &preset}, {"config", 1, &config}, {"seed", 1, &seed}, {"stages", 1, &stages},
        {"materials", 1, &materials}, {"resume", 0, NULL, &resume}, {"displacement", 0, NULL, &displacement},
        {"label-from-names", 0, NULL, &label_from_names}, {"clip-fp16", 0, NULL, &clip_fp16},
        {"export", 1, &export_mode}, {"texture-size", 1, &texture_size},
        {"lock-stale", 1, &lock_stale}, {"print-settings", 0, NULL, &print_settings},
        {"print-settings-table", 0, NULL, &print_table}, {"plan", 0, NULL, &plan}, {"json", 0, NULL, &json},
        {"recalibrate", 0, NULL, &recalibrate},
    };
    char stage_list[128], usage_text[4608];
    t2s_stage_list(stage_list, sizeof stage_list, ",");
    snprintf(usage_text, sizeof usage_text, usage_format, stage_list);
    const char *pos[2];
    int n_pos;
    int rc = app_parse("stylize", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (print_table) {
        char *table = t2s_settings_doc_table();
        if (!table) return app_fail("stylize", T2S_NOMEM("settings table"));
        fputs(table, stdout);
        free(table);
        return EXIT_OK;
    }
    if ((json || recalibrate) && !plan) return app_usage_error("stylize", "--json and --recalibrate go with --plan");
    if (!print_settings) {
        if (n_pos != 1) return app_usage_error("stylize", "expected one SCENE argument");
        if (!target) return app_usage_error("stylize", "--target IMG is required");
        if (!style) return app_usage_error("stylize", "--style TEXT is required");
    }

    t2s_job job = {.scene = n_pos ? pos[0] : NULL, .target = target, .style = style, .materials_dir = materials,
                   .resume = resume, .label_from_names = label_from_names};
    /* without --preset the options are checked against best first, so a bad config is refused
     * before the device opens; the device's default then applies */
    rc = make_settings(preset ? preset : "best", config, seed, stages, displacement, export_mode, texture_size,
                       &job.settings);
    if (rc) return rc;
    if (print_settings) {
        if (!preset) {
            const char *def;
            t2s_status s = app_default_preset(NULL, "stylize", 0, &def);
            if (s != T2S_OK) return app_fail("stylize", s);
            if ((rc = make_settings(def, config, seed, stages, displacement, export_mode, texture_size, &job.settings)))
                return rc;
        }
        char *json = t2s_settings_to_json(&job.settings);
        if (!json) return app_fail("stylize", T2S_NOMEM("settings JSON"));
        printf("%s\n", json);
        free(json);
        return EXIT_OK;
    }
    if (lock_stale) {
        if (!app_parse_seconds(lock_stale, &job.lock_stale_s))
            return app_usage_error("stylize", "--lock-stale needs a positive number of seconds, not '%s'", lock_stale);
    }
    char out_buf[1024];
    if (!out) {
        const char *base = strrchr(pos[0], '/');
        base = base ? base + 1 : pos[0];
        snprintf(out_buf, sizeof out_buf, "out/%.*s", (int)strcspn(base, "."), base);
        out = out_buf;
    }
    job.out_dir = out;
    if (plan) {
        const t2s_job *one = &job;
        return app_print_plan("stylize", clip, clip_fp16, &one, 1, json, recalibrate);
    }

    app_interrupt_install();
    /* argv is main's argv + 1 (commands.def): argv[-1] is the program as it was run */
    app_interrupt_set_resume(argv[-1], argc, argv);
    app_progress progress;
    app_progress_init(&progress);
    app_clip_location clip_loc;
    t2s_shared shared = {.clip_dir = app_clip_for_run(clip, &clip_loc), .clip_fp16 = clip_fp16, .progress = app_progress_cb,
                         .progress_user = &progress, .interrupted = app_interrupt_flag()};
    t2s_status s = app_open_shared(&shared);
    if (s != T2S_OK) return app_fail("stylize", s);
    if (!preset) {
        const char *def;
        s = app_default_preset(shared.gpu, "stylize", 0, &def);
        if (s == T2S_OK) rc = make_settings(def, config, seed, stages, displacement, export_mode, texture_size, &job.settings);
        /* a config's "preset" key chose instead: nothing to say */
        if (s == T2S_OK && !rc && !strcmp(job.settings.preset, def)) app_say_default_preset(shared.gpu, "stylize", def);
        if (s != T2S_OK || rc) {
            app_close_shared(&shared);
            return rc ? rc : app_fail("stylize", s);
        }
    }
    t2s_job_result result;
    s = t2s_stylize(&shared, &job, &result);
    app_progress_done(&progress);
    if (result.note[0]) fprintf(stderr, "text2scene stylize: %s\n", result.note);
    int closed = app_close_shared(&shared);
    if (s == T2S_E_INTERRUPTED) {
        app_fail("stylize", s);
        app_interrupt_print_resume();
        return app_interrupt_exit_code();
    }
    if (s != T2S_OK) return app_fail("stylize", s);
    if (closed != EXIT_OK) return closed;
    char per_stage[256] = "";
    for (int i = 0, n = 0; i < T2S_N_STAGES && n >= 0 && (size_t)n < sizeof per_stage; i++)
        n += snprintf(per_stage + n, sizeof per_stage - (size_t)n, "%s%s %.1f", i ? ", " : "", t2s_stage_name(i),
                      result.stage_seconds[i]);
    fprintf(stderr, "text2scene stylize: done in %.1f s (%s); L_hist %.4f -> %.4f; peak device memory %.1f MiB\n",
            result.seconds, per_stage, result.hist_before, result.hist_after, result.peak_device_bytes / 1048576.0);
    printf("%s/report.html\n", out);
    return EXIT_OK;
}

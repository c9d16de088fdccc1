/* text2scene eval: quality metrics of finished runs (style/eval/eval.h), eval.json into each run
 * folder, the runs side by side on stdout, --require gates and --baseline regressions. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "core/fs.h"
#include "gpu/gpu.h"
#include "io/glb_asset.h"
#include "style/eval/eval.h"
#include "style/loss/clip_guide.h"

enum { MAX_RUNS = 32, MAX_REQUIRES = 32 };

static const char *usage_text =
    "usage: text2scene eval RUN_DIR... [--json] [--views N] [--scene-views N] [--size PX] [--clip DIR]\n"
    "                       [--require 'PATH OP NUMBER']... [--baseline eval.json] [--any-scene]\n"
    "  Scores finished stylize/edit runs on pinned views of their scene.glb (the same views for\n"
    "  every run of a scene) and writes RUN_DIR/eval.json; prints the runs side by side.\n"
    "  --views N          cameras per object (default 8); --scene-views N: poses in the room (8)\n"
    "  --size PX          render size (default 224)\n"
    "  --clip DIR         CLIP weights for the CLIP rows (else T2S_CLIP, else the default folder;\n"
    "                     without weights those rows say \"no weights\")\n"
    "  --require EXPR     PATH OP NUMBER, PATH one of scene.M, objects.max.M, objects.mean.M,\n"
    "                     objects.ID.M, OP one of <= >= < >; exit 1 naming each one not met\n"
    "  --baseline FILE    an earlier eval.json: exit 1 when a metric is worse by more than 5%\n"
    "  --any-scene        compare runs of different scenes (refused by default, by provenance)\n"
    "  --json             the eval.json documents as one JSON array on stdout\n"
    "  Metrics, formulas and the JSON schema: docs/eval.md.\n";

static const char *scene_hash_of(const cJSON *prov)
{
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(prov, "scene_hash");
    return cJSON_IsString(h) ? h->valuestring : NULL;
}

/* The provenance scene hash of a run folder's scene.glb ("" when it has none). */
static t2s_status run_scene_hash(const char *run, char *out, size_t size)
{
    char path[1200], *extras;
    snprintf(path, sizeof path, "%s/summary.json", run);
    if (access(path, F_OK) != 0) return t2s_fail(T2S_E_INPUT, "%s: not a finished run folder (no summary.json)", run);
    snprintf(path, sizeof path, "%s/scene.glb", run);
    T2S_TRY(t2s_glb_asset_extras(path, &extras));
    cJSON *p = extras ? cJSON_Parse(extras) : NULL;
    free(extras);
    const char *h = scene_hash_of(p);
    snprintf(out, size, "%s", h ? h : "");
    cJSON_Delete(p);
    return T2S_OK;
}

/* The value at a metric path as written (a number, "no weights", null), or NULL. */
static const cJSON *raw_value(const cJSON *doc, const char *path)
{
    const char *dot = strrchr(path, '.');
    if (!strncmp(path, "scene.", 6)) return cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(doc, "scene"), dot + 1);
    const size_t id_len = (size_t)(dot - (path + 8));
    const cJSON *o;
    cJSON_ArrayForEach(o, cJSON_GetObjectItemCaseSensitive(doc, "objects")) {
        const cJSON *id = cJSON_GetObjectItemCaseSensitive(o, "id");
        if (cJSON_IsString(id) && strlen(id->valuestring) == id_len && !strncmp(id->valuestring, path + 8, id_len))
            return cJSON_GetObjectItemCaseSensitive(o, dot + 1);
    }
    return NULL;
}

static void print_cell(const cJSON *doc, const char *path)
{
    const cJSON *v = raw_value(doc, path);
    if (cJSON_IsNumber(v)) printf(" %14.4g", v->valuedouble);
    else if (cJSON_IsString(v)) printf(" %14.14s", v->valuestring);
    else printf(" %14s", v ? "-" : ""); /* null: not measurable; absent: the run lacks the object */
}

static void print_table(cJSON **docs, const char **runs, int n)
{
    static const char *const scene_rows[] = {"l_hist", "l_hist_before", "hue_outside", "seam_jump", "clip_text",
                                             "clip_style", "r_precision", "parts", "seconds", "peak_device_mib",
                                             "train_hist_after"};
    static const char *const object_rows[] = {"l_hist", "hue_outside", "seam_jump", "clip_text", "clip_style",
                                              "r_precision", "parts"};
    printf("%-40s", "metric");
    for (int r = 0; r < n; r++) {
        const char *b = strrchr(runs[r], '/');
        b = b && b[1] ? b + 1 : runs[r];
        printf(" %14.14s", b);
    }
    printf("\n");
    char path[300];
    for (size_t m = 0; m < sizeof scene_rows / sizeof scene_rows[0]; m++) {
        snprintf(path, sizeof path, "scene.%s", scene_rows[m]);
        printf("%-40s", path);
        for (int r = 0; r < n; r++) print_cell(docs[r], path);
        printf("\n");
    }
    /* objects by id, in the first run's order, then ids only later runs have */
    for (int r0 = 0; r0 < n; r0++) {
        const cJSON *o;
        cJSON_ArrayForEach(o, cJSON_GetObjectItemCaseSensitive(docs[r0], "objects")) {
            const cJSON *id = cJSON_GetObjectItemCaseSensitive(o, "id");
            if (!cJSON_IsString(id)) continue;
            int seen = 0;
            for (int e = 0; e < r0 && !seen; e++) {
                snprintf(path, sizeof path, "objects.%s.l_hist", id->valuestring);
                double v;
                seen = t2s_eval_value(docs[e], path, &v) != -1;
            }
            if (seen) continue;
            for (size_t m = 0; m < sizeof object_rows / sizeof object_rows[0]; m++) {
                snprintf(path, sizeof path, "objects.%s.%s", id->valuestring, object_rows[m]);
                printf("%-40.40s", path);
                for (int r = 0; r < n; r++) print_cell(docs[r], path);
                printf("\n");
            }
        }
    }
    for (int r = 0; r < n; r++) {
        const cJSON *of = cJSON_GetObjectItemCaseSensitive(docs[r], "edit_of");
        if (cJSON_IsString(of)) printf("%s: an edit of %s\n", runs[r], of->valuestring);
    }
}

static t2s_status write_eval(const char *run, const cJSON *doc)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/eval.json", run);
    char *text = cJSON_Print(doc);
    if (!text) return T2S_NOMEM("cJSON_Print(eval.json)");
    t2s_status s = t2s_write_file_atomic(path, text, strlen(text));
    free(text);
    return s;
}

int cmd_eval(int argc, char **argv)
{
    const char *views = NULL, *scene_views = NULL, *size = NULL, *clip_flag = NULL, *baseline = NULL;
    const char *requires[MAX_REQUIRES];
    int json = 0, any_scene = 0, n_req = 0;
    app_opt opts[] = {
        {"json", 0, NULL, &json}, {"views", 1, &views}, {"scene-views", 1, &scene_views}, {"size", 1, &size},
        {"clip", 1, &clip_flag}, {"baseline", 1, &baseline}, {"any-scene", 0, NULL, &any_scene},
        {"require", 1, NULL, NULL, requires, &n_req, MAX_REQUIRES},
    };
    const char *runs[MAX_RUNS];
    int n_runs;
    int rc = app_parse("eval", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), runs, &n_runs, MAX_RUNS, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_runs < 1) return app_usage_error("eval", "expected at least one RUN_DIR");
    t2s_eval_opts eo;
    t2s_eval_opts_default(&eo);
    if (views && !app_parse_u32_range(views, 1, 256, &eo.views))
        return app_usage_error("eval", "--views needs a whole number in 1..256, not '%s'", views);
    if (scene_views && !app_parse_u32_range(scene_views, 1, 256, &eo.scene_views))
        return app_usage_error("eval", "--scene-views needs a whole number in 1..256, not '%s'", scene_views);
    if (size && !app_parse_u32_range(size, 16, 1024, &eo.size))
        return app_usage_error("eval", "--size needs a whole number in 16..1024, not '%s'", size);
    /* the expressions are checked before any work: a typo should not cost a rendering pass */
    cJSON *probe = cJSON_Parse("{\"scene\":{},\"objects\":[]}");
    for (int i = 0; i < n_req; i++) {
        char msg[512];
        const char *e = requires[i], *op = strpbrk(e, "<>");
        const int shape_ok = op && op != e && op[op[1] == '=' ? 2 : 1] && (!strncmp(e, "scene.", 6) || !strncmp(e, "objects.", 8));
        if (!shape_ok || (t2s_eval_require(probe, e, msg, sizeof msg) < 0 && !strstr(msg, "no metric"))) {
            cJSON_Delete(probe);
            return app_usage_error("eval", "--require '%s': expected PATH OP NUMBER, e.g. 'scene.l_hist<=0.45'", e);
        }
    }
    cJSON_Delete(probe);
    cJSON *base = NULL;
    if (baseline) {
        char *text;
        size_t n;
        t2s_status s = t2s_read_file(baseline, &text, &n);
        if (s != T2S_OK) return app_fail("eval", s);
        base = cJSON_ParseWithLength(text, n);
        free(text);
        if (cJSON_IsArray(base)) { /* an --json array: its first run */
            cJSON *first = cJSON_DetachItemFromArray(base, 0);
            cJSON_Delete(base);
            base = first;
        }
        if (!cJSON_IsObject(cJSON_GetObjectItemCaseSensitive(base, "scene"))) {
            cJSON_Delete(base);
            fprintf(stderr, "text2scene eval: %s: not an eval.json (no scene object)\n", baseline);
            return EXIT_FAIL;
        }
    }
    /* runs of different scenes are not comparable (by their provenance), unless asked */
    if (!any_scene) {
        char first[40] = "", h[40];
        const char *first_run = NULL;
        for (int r = 0; r < n_runs; r++) {
            t2s_status s = run_scene_hash(runs[r], h, sizeof h);
            if (s != T2S_OK) { cJSON_Delete(base); return app_fail("eval", s); }
            if (!h[0]) continue;
            if (first[0] && strcmp(first, h)) {
                fprintf(stderr, "text2scene eval: %s and %s are runs of different scenes (scene_hash %s, %s); "
                                "--any-scene compares them anyway\n", first_run, runs[r], first, h);
                cJSON_Delete(base);
                return EXIT_FAIL;
            }
            if (!first[0]) snprintf(first, sizeof first, "%s", h), first_run = runs[r];
        }
        const char *bh = scene_hash_of(cJSON_GetObjectItemCaseSensitive(base, "provenance"));
        if (bh && first[0] && strcmp(bh, first)) {
            fprintf(stderr, "text2scene eval: the baseline %s is of another scene (scene_hash %s, the runs %s); "
                            "--any-scene compares them anyway\n", baseline, bh, first);
            cJSON_Delete(base);
            return EXIT_FAIL;
        }
    }

    gpu_ctx *g = NULL;
    t2s_status s = gpu_create(NULL, &g);
    if (s != T2S_OK) { cJSON_Delete(base); return app_fail("eval", s); }
    app_clip_location loc;
    const char *clip_dir = app_clip_for_run(clip_flag, &loc);
    t2s_clip_guide *clip = NULL;
    if (clip_dir && (s = t2s_clip_guide_open(g, clip_dir, 0, &clip)) != T2S_OK) {
        gpu_destroy(g);
        cJSON_Delete(base);
        return app_fail("eval", s);
    }
    cJSON *docs[MAX_RUNS] = {0};
    for (int r = 0; r < n_runs && s == T2S_OK; r++) {
        if ((s = t2s_eval_run(g, clip, runs[r], &eo, &docs[r])) == T2S_OK) s = write_eval(runs[r], docs[r]);
    }
    t2s_clip_guide_close(clip);
    gpu_destroy(g);
    if (s != T2S_OK) {
        for (int r = 0; r < n_runs; r++) cJSON_Delete(docs[r]);
        cJSON_Delete(base);
        return app_fail("eval", s);
    }
    int failed = 0;
    for (int r = 0; r < n_runs; r++) {
        for (int i = 0; i < n_req; i++) {
            char msg[600];
            const int ok = t2s_eval_require(docs[r], requires[i], msg, sizeof msg);
            if (ok != 1) fprintf(stderr, "text2scene eval: %s: %s\n", runs[r], msg), failed = 1;
        }
        if (base) {
            char msg[8192];
            if (t2s_eval_regressions(docs[r], base, msg, sizeof msg)) {
                for (char *line = strtok(msg, "\n"); line; line = strtok(NULL, "\n"))
                    fprintf(stderr, "text2scene eval: %s: %s\n", runs[r], line);
                failed = 1;
            }
        }
    }
    if (json) {
        cJSON *arr = cJSON_CreateArray();
        for (int r = 0; r < n_runs; r++) cJSON_AddItemToArray(arr, docs[r]);
        s = app_json_print(arr);
    } else {
        print_table(docs, runs, n_runs);
        for (int r = 0; r < n_runs; r++) cJSON_Delete(docs[r]);
    }
    cJSON_Delete(base);
    if (s != T2S_OK) return app_fail("eval", s);
    return failed ? EXIT_FAIL : EXIT_OK;
}

/* `text2scene eval` and provenance: the metric functions on inputs with a known answer
 * (R-precision and its tie rule, metric paths, --require, --baseline regressions), then end to
 * end on the demo (tiny preset, colour-only, run twice: the same bytes and provenance) and on a
 * small scene with the tiny random CLIP (the CLIP rows filled), `info scene.glb`. */
#define _XOPEN_SOURCE 700
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "style/eval/eval.h"
#include "testutil.h"

static char tmp[512];
static const char *tool;
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

/* R-precision from given embeddings: images near their prompt hit, a distractor identical to the
 * object's own prompt ties every image and a tie is a miss. */
static void test_r_precision_known_answer(void **state)
{
    (void)state;
    enum { D = 4 };
    const float texts[3 * D] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    const float img[3 * D] = {0.9f, 0.1f, 0.0f, 0.1f, 2.0f, 0.5f, 0.1f, 0.0f, 0.1f, 0.9f, 0.0f, 0.0f};
    assert_float_equal(t2s_eval_r_precision(img, 2, texts, 3, D, 0), 1.0f, 0);       /* both nearest prompt 0 */
    assert_float_equal(t2s_eval_r_precision(img, 3, texts, 3, D, 0), 2.0f / 3, 1e-6); /* the third is nearest 1 */
    assert_float_equal(t2s_eval_r_precision(img + 2 * D, 1, texts, 3, D, 1), 1.0f, 0);
    const float tied[2 * D] = {1, 0, 0, 0, 1, 0, 0, 0}; /* the distractor equals the own prompt */
    assert_float_equal(t2s_eval_r_precision(img, 2, tied, 2, D, 0), 0.0f, 0);
    assert_true(isnan(t2s_eval_r_precision(img, 1, texts, 3, D, 3))); /* no such prompt */

    char prompts[64][160];
    const uint32_t n = t2s_eval_prompts("bed", "mid-century", prompts, 64);
    assert_string_equal(prompts[0], "a bed, mid-century style");
    assert_int_equal(n, 1 + 7 + 9); /* the own prompt, 7 other styles, 9 other classes */
    for (uint32_t i = 1; i < n; i++) assert_string_not_equal(prompts[i], prompts[0]);
}

static const char *doc_text =
    "{\"scene\": {\"l_hist\": 0.4, \"clip_text\": \"no weights\", \"hue_outside\": 0.01},"
    " \"objects\": [{\"id\": \"bed\", \"l_hist\": 0.3, \"hue_outside\": 0.0, \"clip_text\": \"no weights\"},"
    "               {\"id\": \"lamp.2\", \"l_hist\": 0.5, \"hue_outside\": 0.03}]}";

static void test_paths_require_baseline(void **state)
{
    (void)state;
    cJSON *doc = cJSON_Parse(doc_text);
    assert_non_null(doc);
    double v;
    assert_int_equal(t2s_eval_value(doc, "scene.l_hist", &v), 0);
    assert_float_equal(v, 0.4, 1e-12);
    assert_int_equal(t2s_eval_value(doc, "objects.max.l_hist", &v), 0);
    assert_float_equal(v, 0.5, 1e-12);
    assert_int_equal(t2s_eval_value(doc, "objects.mean.hue_outside", &v), 0);
    assert_float_equal(v, 0.015, 1e-12);
    assert_int_equal(t2s_eval_value(doc, "objects.lamp.2.l_hist", &v), 0); /* ids may hold dots */
    assert_float_equal(v, 0.5, 1e-12);
    assert_int_equal(t2s_eval_value(doc, "scene.clip_text", &v), -2);
    assert_int_equal(t2s_eval_value(doc, "objects.max.clip_text", &v), -2);
    assert_int_equal(t2s_eval_value(doc, "objects.sofa.l_hist", &v), -1);
    assert_int_equal(t2s_eval_value(doc, "room.l_hist", &v), -1);

    char msg[512];
    assert_int_equal(t2s_eval_require(doc, "scene.l_hist<=0.45", msg, sizeof msg), 1);
    assert_int_equal(t2s_eval_require(doc, "scene.l_hist < 0.4", msg, sizeof msg), 0);
    assert_non_null(strstr(msg, "requirement failed: scene.l_hist < 0.4"));
    assert_int_equal(t2s_eval_require(doc, "objects.max.hue_outside<=0.02", msg, sizeof msg), 0);
    assert_non_null(strstr(msg, "objects.max.hue_outside"));
    assert_int_equal(t2s_eval_require(doc, "objects.bed.l_hist>0.2", msg, sizeof msg), 1);
    assert_int_equal(t2s_eval_require(doc, "scene.clip_text>=20", msg, sizeof msg), 0); /* no weights: not met */
    assert_int_equal(t2s_eval_require(doc, "scene.l_hist=0.4", msg, sizeof msg), -1);
    assert_int_equal(t2s_eval_require(doc, "scene.l_hist<=abc", msg, sizeof msg), -1);
    assert_int_equal(t2s_eval_require(doc, "scene.nothing<=1", msg, sizeof msg), -1);

    /* the same document is no regression; a worse L_hist beyond the margin is, a slightly worse not */
    char rmsg[4096];
    assert_int_equal(t2s_eval_regressions(doc, doc, rmsg, sizeof rmsg), 0);
    cJSON *worse = cJSON_Duplicate(doc, 1);
    cJSON_SetNumberValue(cJSON_GetObjectItem(cJSON_GetObjectItem(worse, "scene"), "l_hist"), 0.43);
    cJSON_SetNumberValue(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(worse, "objects"), 0), "l_hist"), 0.305);
    assert_int_equal(t2s_eval_regressions(worse, doc, rmsg, sizeof rmsg), 1);
    assert_non_null(strstr(rmsg, "regression: scene.l_hist"));
    cJSON_Delete(worse);
    cJSON_Delete(doc);
}

static cJSON *parse_or_fail(const char *text, const char *what)
{
    cJSON *j = cJSON_Parse(text);
    if (!j) fail_msg("%s: output is not JSON: %.300s", what, text);
    return j;
}

static void check_number(const cJSON *o, const char *key, double lo, double hi)
{
    const cJSON *v = cJSON_GetObjectItem(o, key);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble < lo || v->valuedouble > hi)
        fail_msg("eval.json: %s is not a number in [%g, %g]", key, lo, hi);
}

static char out_buf[1 << 20], err_buf[16384];

static const cJSON *first_provenance(cJSON *info)
{
    const cJSON *p = cJSON_GetObjectItem(info, "provenance");
    if (!cJSON_IsObject(p)) fail_msg("info --json: no provenance object");
    return p;
}

static void test_demo_eval_and_provenance(void **state)
{
    (void)state;
    char args[4096], run1[600], run2[600], glb1[700], glb2[700];
    snprintf(run1, sizeof run1, "%s/demo1", tmp);
    snprintf(run2, sizeof run2, "%s/demo2", tmp);
    for (int r = 0; r < 2; r++) {
        snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 --out %s", demo, target,
                 r ? run2 : run1);
        const int rc = tu_run_tool(NULL, args, err_buf, sizeof err_buf);
        if (rc) fail_msg("stylize failed (%d): %s", rc, err_buf);
    }
    snprintf(glb1, sizeof glb1, "%s/scene.glb", run1);
    snprintf(glb2, sizeof glb2, "%s/scene.glb", run2);
    tu_validate_gltf(glb1);
    /* the same inputs: the same bytes, provenance included */
    char *a, *b;
    size_t na, nb;
    assert_int_equal(t2s_read_file(glb1, &a, &na), T2S_OK);
    assert_int_equal(t2s_read_file(glb2, &b, &nb), T2S_OK);
    assert_true(na == nb && !memcmp(a, b, na));
    free(a), free(b);

    /* info FILE: the provenance, and the build record of the run's summary.json */
    snprintf(args, sizeof args, "info %s --json", glb1);
    int rc = tu_run_tool_out(NULL, args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("info FILE --json failed (%d): %s", rc, err_buf);
    cJSON *info = parse_or_fail(out_buf, "info --json");
    const cJSON *p = first_provenance(info);
    assert_string_equal(cJSON_GetObjectItem(p, "preset")->valuestring, "tiny");
    assert_string_equal(cJSON_GetObjectItem(p, "seed")->valuestring, "7");
    assert_string_equal(cJSON_GetObjectItem(p, "clip_model")->valuestring, "none");
    assert_string_equal(cJSON_GetObjectItem(p, "materials_hash")->valuestring, "none");
    static const char *hashes[] = {"settings_hash", "scene_hash", "target_hash"};
    for (size_t i = 0; i < sizeof hashes / sizeof hashes[0]; i++)
        assert_int_equal(strlen(cJSON_GetObjectItem(p, hashes[i])->valuestring), 16);
    assert_non_null(cJSON_GetObjectItem(p, "device")->valuestring);
    const cJSON *build = cJSON_GetObjectItem(info, "build");
    assert_true(cJSON_IsString(cJSON_GetObjectItem(build, "git")) && cJSON_IsString(cJSON_GetObjectItem(build, "date")) &&
                cJSON_IsString(cJSON_GetObjectItem(build, "host")));
    cJSON_Delete(info);
    snprintf(args, sizeof args, "info %s", glb1);
    rc = tu_run_tool_out(NULL, args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("info FILE failed (%d): %s", rc, err_buf);
    assert_non_null(strstr(out_buf, "preset"));
    assert_non_null(strstr(out_buf, "build.git"));
    snprintf(args, sizeof args, "info %s/summary.json", run1); /* not a glTF file: one line, exit 1 */
    assert_int_equal(tu_run_tool(NULL, args, err_buf, sizeof err_buf), 1);
    assert_non_null(strstr(err_buf, "summary.json"));

    /* eval: the JSON fields present and finite, the CLIP rows without weights say so */
    snprintf(args, sizeof args, "eval %s --views 2 --scene-views 2 --size 64 --json", run1);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval failed (%d): %s", rc, err_buf);
    cJSON *arr = parse_or_fail(out_buf, "eval --json");
    assert_int_equal(cJSON_GetArraySize(arr), 1);
    const cJSON *doc = cJSON_GetArrayItem(arr, 0), *scene = cJSON_GetObjectItem(doc, "scene");
    check_number(scene, "l_hist", 0, 1);
    check_number(scene, "l_hist_before", 0, 1);
    check_number(scene, "hue_outside", 0, 1);
    check_number(scene, "parts", 1, 1e6);
    check_number(scene, "seconds", 0, 1e6);
    check_number(scene, "peak_device_mib", 0, 1e6);
    check_number(scene, "train_hist_after", 0, 1);
    assert_string_equal(cJSON_GetObjectItem(scene, "clip_text")->valuestring, "no weights");
    assert_string_equal(cJSON_GetObjectItem(scene, "r_precision")->valuestring, "no weights");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(doc, "edit_of")));
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(doc, "provenance"), "preset")->valuestring, "tiny");
    const cJSON *o;
    int n_obj = 0, textured = 0;
    cJSON_ArrayForEach(o, cJSON_GetObjectItem(doc, "objects")) {
        check_number(o, "l_hist", 0, 1);
        check_number(o, "hue_outside", 0, 1);
        if (cJSON_IsNumber(cJSON_GetObjectItem(o, "seam_jump"))) check_number(o, "seam_jump", -1, 1), textured++;
        assert_string_equal(cJSON_GetObjectItem(o, "clip_style")->valuestring, "no weights");
        n_obj++;
    }
    assert_true(n_obj >= 3);
    assert_true(textured >= 1); /* the default export is textured: its charts are measured */
    cJSON *saved = tu_read_json(run1, "eval.json");
    assert_true(cJSON_Compare(saved, doc, 1));
    cJSON_Delete(saved);
    cJSON_Delete(arr);

    /* --require passes and fails (exit 1 naming the requirement); a malformed one is bad usage */
    snprintf(args, sizeof args, "eval %s --views 2 --scene-views 2 --size 64 --require 'scene.l_hist<=1' --require "
             "'objects.max.hue_outside<=1'", run1);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval --require (met) failed (%d): %s", rc, err_buf);
    assert_non_null(strstr(out_buf, "scene.l_hist"));
    snprintf(args, sizeof args, "eval %s --views 2 --scene-views 2 --size 64 --require 'scene.l_hist<0' --require "
             "'objects.mean.l_hist>=2'", run1);
    rc = tu_run_tool(NULL, args, err_buf, sizeof err_buf);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(err_buf, "requirement failed: scene.l_hist < 0"));
    assert_non_null(strstr(err_buf, "requirement failed: objects.mean.l_hist >= 2"));
    snprintf(args, sizeof args, "eval %s --require 'scene.l_hist=0.4'", run1);
    assert_int_equal(tu_run_tool(NULL, args, err_buf, sizeof err_buf), 2);

    /* two runs side by side; the second against the first as baseline (identical: no regression) */
    char base[700];
    snprintf(base, sizeof base, "%s/eval.json", run1);
    snprintf(args, sizeof args, "eval %s %s --views 2 --scene-views 2 --size 64 --baseline %s", run1, run2, base);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval of two runs with a baseline failed (%d): %s", rc, err_buf);
    assert_non_null(strstr(out_buf, "demo1"));
    assert_non_null(strstr(out_buf, "demo2"));
    cJSON *e1 = tu_read_json(run1, "eval.json"), *e2 = tu_read_json(run2, "eval.json");
    /* the same scene.glb on the same pinned views: the same metrics (the run's seconds may differ) */
    assert_true(cJSON_Compare(cJSON_GetObjectItem(e1, "objects"), cJSON_GetObjectItem(e2, "objects"), 1));
    assert_float_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(e1, "scene"), "l_hist")->valuedouble,
                       cJSON_GetObjectItem(cJSON_GetObjectItem(e2, "scene"), "l_hist")->valuedouble, 0);
    const double l_hist = cJSON_GetObjectItem(cJSON_GetObjectItem(e1, "scene"), "l_hist")->valuedouble;
    cJSON_Delete(e1), cJSON_Delete(e2);

    /* an edit run is evaluated like any run and names its parent; it keeps the parent's provenance */
    char edited[700], parent[4096];
    snprintf(edited, sizeof edited, "%s/demo1_moved", tmp);
    snprintf(args, sizeof args, "edit %s --move lamp 0.2 0 0.1 --out %s", run1, edited);
    rc = tu_run_tool("T2S_CLIP=", args, err_buf, sizeof err_buf);
    if (rc) fail_msg("edit failed (%d): %s", rc, err_buf);
    snprintf(args, sizeof args, "eval %s --views 2 --scene-views 2 --size 64 --json", edited);
    rc = tu_run_tool_out("T2S_CLIP=", args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval of the edit failed (%d): %s", rc, err_buf);
    cJSON *ea = parse_or_fail(out_buf, "eval --json (edit)");
    const cJSON *of = cJSON_GetObjectItem(cJSON_GetArrayItem(ea, 0), "edit_of");
    assert_true(cJSON_IsString(of));
    assert_non_null(realpath(run1, parent));
    assert_string_equal(of->valuestring, parent);
    cJSON_Delete(ea);

    /* batch --collect: the means of the jobs' eval.json */
    char jobs[700], text[4096];
    snprintf(jobs, sizeof jobs, "%s/jobs.json", tmp);
    snprintf(text, sizeof text,
             "[{\"scene\": \"%s\", \"target\": \"%s\", \"style\": \"mid-century\", \"seed\": 7, \"out\": \"demo1\"},\n"
             " {\"scene\": \"%s\", \"target\": \"%s\", \"style\": \"mid-century\", \"seed\": 7, \"out\": \"demo2\"}]\n",
             demo, target, demo, target);
    tu_write_text(jobs, text);
    snprintf(args, sizeof args, "batch '%s' --collect", jobs);
    rc = tu_run_tool_out(NULL, args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("batch --collect failed (%d): %s", rc, err_buf);
    cJSON *bs = tu_read_json(tmp, "batch_summary.json");
    const cJSON *em = cJSON_GetObjectItem(bs, "eval_means");
    assert_int_equal(cJSON_GetObjectItem(em, "jobs_with_eval")->valueint, 2);
    assert_float_equal(cJSON_GetObjectItem(em, "l_hist")->valuedouble, l_hist, 1e-12);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(em, "clip_text"))); /* no run had weights */
    cJSON_Delete(bs);
}

/* A small scene with the tiny random CLIP: the CLIP rows are numbers, and runs of different
 * scenes are refused side by side unless --any-scene. */
static void test_tiny_clip_eval(void **state)
{
    (void)state;
    char model[600];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char scene[600], args[4096], out[600], demo_run[600];
    tu_small_scene(tmp, scene, sizeof scene);
    snprintf(out, sizeof out, "%s/clip_run", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --clip %s --out %s", scene, target,
             model, out);
    int rc = tu_run_tool(NULL, args, err_buf, sizeof err_buf);
    if (rc) fail_msg("stylize with the tiny CLIP failed (%d): %s", rc, err_buf);
    snprintf(args, sizeof args, "eval %s --views 3 --scene-views 2 --size 64 --clip %s --json", out, model);
    rc = tu_run_tool_out(NULL, args, out_buf, sizeof out_buf, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval with the tiny CLIP failed (%d): %s", rc, err_buf);
    cJSON *arr = parse_or_fail(out_buf, "eval --json");
    const cJSON *doc = cJSON_GetArrayItem(arr, 0), *o;
    assert_int_equal(strlen(cJSON_GetObjectItem(doc, "clip_model")->valuestring), 16);
    cJSON_ArrayForEach(o, cJSON_GetObjectItem(doc, "objects")) {
        check_number(o, "clip_text", -100, 100);
        check_number(o, "clip_style", -100, 100);
        check_number(o, "r_precision", 0, 1);
        check_number(o, "r_precision_prompts", 17, 17);
    }
    check_number(cJSON_GetObjectItem(doc, "scene"), "r_precision", 0, 1);
    assert_string_not_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(doc, "provenance"), "clip_model")->valuestring, "none");
    cJSON_Delete(arr);

    /* another scene next to it: refused, unless asked */
    snprintf(demo_run, sizeof demo_run, "%s/demo1", tmp);
    struct stat st;
    if (stat(demo_run, &st) != 0) return; /* the demo test did not run */
    snprintf(args, sizeof args, "eval %s %s --views 1 --scene-views 1 --size 32", out, demo_run);
    rc = tu_run_tool("T2S_CLIP=", args, err_buf, sizeof err_buf);
    assert_int_equal(rc, 1);
    assert_non_null(strstr(err_buf, "different scenes"));
    snprintf(args, sizeof args, "eval %s %s --views 1 --scene-views 1 --size 32 --any-scene", out, demo_run);
    rc = tu_run_tool("T2S_CLIP=", args, err_buf, sizeof err_buf);
    if (rc) fail_msg("eval --any-scene failed (%d): %s", rc, err_buf);
}

int main(void)
{
    tool = getenv("T2S_TOOL");
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest unit[] = {
        cmocka_unit_test(test_r_precision_known_answer),
        cmocka_unit_test(test_paths_require_baseline),
    };
    int failed = tu_run_tests(unit, NULL, NULL);
    if (!tool) { tu_skip_note(0, "T2S_TOOL not set: the end-to-end eval tests"); return tu_exit(failed); }
    const struct CMUnitTest e2e[] = {
        cmocka_unit_test(test_demo_eval_and_provenance),
        cmocka_unit_test(test_tiny_clip_eval),
    };
    failed += tu_run_tests(e2e, NULL, NULL);
    return tu_exit(failed);
}

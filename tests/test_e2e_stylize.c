/* End to end: `text2scene stylize` on the built-in demo bedroom (tiny preset, CLIP off) and on
 * a small scene with a tiny random CLIP model; outputs complete and valid; same seed → the same
 * scene.glb bytes; a run killed in the middle of stage 3 and resumed gives the same scene.glb;
 * the final scene is closer to the target's colours than the grey scene; bad inputs fail fast. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "testutil.h"

static char tmp[512];
static const char *tool;

static int exists(const char *dir, const char *rel)
{
    char p[1024];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0 && st.st_size > 0;
}

static void assert_same_file(const char *a, const char *b)
{
    char *x, *y;
    size_t nx, ny;
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    assert_int_equal(t2s_read_file(b, &y, &ny), T2S_OK);
    if (nx != ny || memcmp(x, y, nx)) fail_msg("%s and %s differ (%zu vs %zu bytes)", a, b, nx, ny);
    free(x), free(y);
}


/* The report opens in headless Chromium and every image on it decodes (the page records the
 * count on <body> after its load event). */
static void check_report_in_browser(const char *dir)
{
    if (system("command -v chromium >/dev/null 2>&1") != 0) fail_msg("chromium is not installed (tools/deps.txt)");
    char cmd[4096], out[700];
    snprintf(out, sizeof out, "%s/dom.html", tmp);
    snprintf(cmd, sizeof cmd,
             "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-background-networking "
             "--disable-component-update --disable-sync --no-first-run --user-data-dir=%s/chromium "
             "--dump-dom file://%s/report.html >%s 2>/dev/null", tmp, dir, out);
    assert_int_equal(system(cmd), 0);
    char *dom;
    size_t n;
    assert_int_equal(t2s_read_file(out, &dom, &n), T2S_OK);
    const char *attr = strstr(dom, "data-images-loaded=\"");
    if (!attr) fail_msg("report.html: no image count after load (page did not run)");
    int loaded = -1, total = -2;
    sscanf(attr + strlen("data-images-loaded=\""), "%d/%d", &loaded, &total);
    if (loaded != total || total < 5) fail_msg("report.html: %d of %d images decoded in Chromium", loaded, total);
    free(dom);
}

/* Colour-only results: every object alone is closer to the target's colours after stage 3
 * than before it, and takes no hue the target lacks. */
static void check_objects_toward_target(const cJSON *sum)
{
    const cJSON *objs = cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "objects");
    assert_true(cJSON_GetArraySize(objs) > 0);
    for (int i = 0; i < cJSON_GetArraySize(objs); i++) {
        const cJSON *o = cJSON_GetArrayItem(objs, i);
        const char *id = cJSON_GetObjectItem(o, "id")->valuestring;
        const cJSON *hb = cJSON_GetObjectItem(o, "hist_before"), *ha = cJSON_GetObjectItem(o, "hist_after");
        const cJSON *hue = cJSON_GetObjectItem(o, "hue_outside_target");
        if (!hb || !ha || !hue) fail_msg("summary.json: object %s lacks hist_before/hist_after/hue_outside_target", id);
        printf("object %-12s masked L_hist %.4f -> %.4f, hue outside the target %.3f\n", id, hb->valuedouble,
               ha->valuedouble, hue->valuedouble);
        if (!(ha->valuedouble < hb->valuedouble)) fail_msg("object %s did not move toward the target (%.4f -> %.4f)", id,
                                                           hb->valuedouble, ha->valuedouble);
        if (hue->valuedouble > 0.05) fail_msg("object %s: %.1f%% of its colourful pixels have hues the target lacks", id,
                                              100 * hue->valuedouble);
    }
}

static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

/* The uninterrupted demo run the first two tests compare with, made once by whichever of them
 * runs first (a test never depends on another test having run, or on its folder). */
static char straight_run[600], straight_err[4096];
static int straight_rc = -1;

static void make_straight_run(void)
{
    if (straight_rc != -1) return;
    char args[4096];
    snprintf(straight_run, sizeof straight_run, "%s/run1", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 --out %s", demo, target,
             straight_run);
    straight_rc = tu_run_tool(NULL, args, straight_err, sizeof straight_err);
}

static void test_demo_tiny_complete_and_deterministic(void **state)
{
    char args[4096], out1[600], out2[600], err[4096];
    make_straight_run();
    snprintf(out1, sizeof out1, "%s", straight_run);
    snprintf(out2, sizeof out2, "%s/run2", tmp);
    int rc = straight_rc;
    snprintf(err, sizeof err, "%s", straight_err);
    if (rc != 0) fail_msg("stylize failed (%d): %s", rc, err);
    assert_non_null(strstr(err, "text guidance is off"));
    static const char *files[] = {"scene.glb", "summary.json", "report.html", "log.jsonl", "renders/scene_00_before.png",
                                  "renders/scene_00_after.png", "renders/target.png", "objects/bed.glb", "parts/bed.png"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        if (!exists(out1, files[i])) fail_msg("missing output %s", files[i]);
    cJSON *sum = tu_read_json(out1, "summary.json");
    const cJSON *losses = cJSON_GetObjectItem(sum, "losses");
    double before = cJSON_GetObjectItem(losses, "hist_before")->valuedouble;
    double after = cJSON_GetObjectItem(losses, "hist_after")->valuedouble;
    if (!(after < before)) fail_msg("L_hist did not fall: grey %.4f, stylized %.4f", before, after);
    check_objects_toward_target(sum);
    assert_true(cJSON_IsFalse(cJSON_GetObjectItem(sum, "detail_ran"))); /* no CLIP: skipped ... */
    assert_non_null(strstr(err, "detail stage"));                      /* ... and said so */
    cJSON_Delete(sum);
    char glb[700];
    snprintf(glb, sizeof glb, "%s/scene.glb", out1);
    tu_validate_gltf(glb);
    snprintf(glb, sizeof glb, "%s/objects/bed.glb", out1);
    tu_validate_gltf(glb);
    check_report_in_browser(out1);

    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 --out %s", demo, target, out2);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("second stylize failed (%d): %s", rc, err);
    char a[700], b[700];
    snprintf(a, sizeof a, "%s/scene.glb", out1);
    snprintf(b, sizeof b, "%s/scene.glb", out2);
    assert_same_file(a, b);
}

static void test_resume_after_kill_in_base_stage(void **state)
{
    char args[4096], out[600], straight[600], err[4096];
    make_straight_run();
    if (straight_rc != 0) fail_msg("the uninterrupted run failed (%d): %s", straight_rc, straight_err);
    snprintf(straight, sizeof straight, "%s", straight_run);
    snprintf(out, sizeof out, "%s/killed", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 --out %s", demo, target, out);
    int rc = tu_run_tool("T2S_FAULT=base:2", args, err, sizeof err);
    assert_int_equal(rc, 128 + 9); /* SIGKILL, as kill -9 */
    assert_false(exists(out, "summary.json"));
    assert_true(exists(out, "checkpoint.t2s"));
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 --out %s --resume", demo,
             target, out);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("resume failed (%d): %s", rc, err);
    char a[700], b[700];
    snprintf(a, sizeof a, "%s/scene.glb", straight);
    snprintf(b, sizeof b, "%s/scene.glb", out);
    assert_same_file(a, b);
}

static void test_bad_inputs_fail_fast(void **state)
{
    char args[4096], err[4096], out[600];
    snprintf(out, sizeof out, "%s/bad", tmp);
    snprintf(args, sizeof args, "stylize %s --target /nonexistent.png --style x --preset tiny --out %s", demo, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 1);
    assert_non_null(strstr(err, "/nonexistent.png"));
    assert_false(exists(out, "summary.json"));
    snprintf(args, sizeof args, "stylize %s --style x --out %s", demo, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 2); /* --target missing: usage */
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --clip %s/noclip --out %s", demo, target, tmp, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 1);
    assert_non_null(strstr(err, "noclip"));
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset nope --out %s", demo, target, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 2);
    /* seeds: negative, signed, past 2^64 - 1 or not a number are refused, not wrapped */
    static const char *bad_seeds[] = {"-1", "+3", "18446744073709551616", "1e3", "0x10", ""};
    for (size_t i = 0; i < sizeof bad_seeds / sizeof bad_seeds[0]; i++) {
        snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --seed '%s' --out %s", demo, target,
                 bad_seeds[i], out);
        assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 2);
        assert_non_null(strstr(err, "--seed"));
    }
    snprintf(args, sizeof args, "stylize %s --target %s --style x --export png --out %s", demo, target, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 2);
    snprintf(args, sizeof args, "stylize %s --target %s --style x --texture-size 100 --out %s", demo, target, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 2);
    assert_false(exists(out, "summary.json"));
}

/* A displaced run's objects keep their own faces and carry the displacement as a normal map:
 * every object node has TANGENT and a normalTexture whose texels decode to unit normals facing
 * out of the surface, and the summary says so. How much they tilt is the run's: the tiny
 * preset's four detail steps learn an offset that is one value over the whole object (the map
 * is then flat); test_style_relief checks the map against known displacements. */
static void check_displacement_normal_maps(const char *run, const char *glb)
{
    uint8_t *bin;
    cJSON *root = tu_read_glb(glb, &bin);
    const cJSON *nodes = cJSON_GetObjectItem(root, "nodes"), *meshes = cJSON_GetObjectItem(root, "meshes");
    const cJSON *mats = cJSON_GetObjectItem(root, "materials");
    int objects = 0;
    for (int i = 0; i < cJSON_GetArraySize(nodes); i++) {
        const cJSON *nd = cJSON_GetArrayItem(nodes, i);
        if (!cJSON_GetObjectItem(cJSON_GetObjectItem(nd, "extras"), "t2s_class")) continue;
        const char *name = cJSON_GetObjectItem(nd, "name")->valuestring;
        const cJSON *prim = cJSON_GetArrayItem(cJSON_GetObjectItem(cJSON_GetArrayItem(meshes, cJSON_GetObjectItem(nd, "mesh")->valueint),
                                                                   "primitives"), 0);
        if (!cJSON_GetObjectItem(cJSON_GetObjectItem(prim, "attributes"), "TANGENT")) fail_msg("object %s has no TANGENT", name);
        const cJSON *nt = cJSON_GetObjectItem(cJSON_GetArrayItem(mats, cJSON_GetObjectItem(prim, "material")->valueint), "normalTexture");
        if (!nt) fail_msg("object %s was trained with displacement but has no normalTexture", name);
        t2s_image img = tu_glb_texture(root, bin, cJSON_GetObjectItem(nt, "index")->valueint);
        size_t tilted = 0, n = (size_t)img.w * img.h;
        for (size_t t = 0; t < n; t++) {
            double v[3], len = 0;
            for (int k = 0; k < 3; k++) v[k] = 2.0 * img.px[4 * t + k] - 1.0, len += v[k] * v[k];
            /* 8 bits: each component within 1/255 of a unit vector's */
            if (!(v[2] > 0) || fabs(sqrt(len) - 1.0) > 0.02) fail_msg("object %s: texel %zu decodes to (%.3f, %.3f, %.3f)", name, t, v[0], v[1], v[2]);
            tilted += hypot(v[0], v[1]) > 3.0 / 255;
        }
        const double share = (double)tilted / (double)n;
        printf("displacement normal map of %s: %ux%u, %.1f%% of the texels tilted beyond quantisation\n", name, img.w, img.h,
               100 * share);
        t2s_image_free(&img);
        objects++;
    }
    assert_true(objects > 0);
    cJSON_Delete(root);
    free(bin);
    cJSON *sum = tu_read_json(run, "summary.json");
    const cJSON *objs = cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "objects");
    for (int i = 0; i < cJSON_GetArraySize(objs); i++) {
        const cJSON *x = cJSON_GetObjectItem(cJSON_GetArrayItem(objs, i), "export");
        assert_string_equal(cJSON_GetObjectItem(x, "topology")->valuestring, "original");
        assert_true(cJSON_IsTrue(cJSON_GetObjectItem(x, "normal_map")));
    }
    cJSON_Delete(sum);
}

/* A scene of two demo objects with a tiny random CLIP model: every stage with text guidance on,
 * including the displacement head and its grey-render geometry term. */
static void test_tiny_random_clip_all_stages(void **state)
{
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char scene[600];
    tu_small_scene(tmp, scene, sizeof scene);
    char args[4096], err[4096], out[600];
    snprintf(out, sizeof out, "%s/clip_run", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --displacement --clip %s --out %s", scene, target,
             model, out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize with CLIP failed (%d): %s", rc, err);
    assert_null(strstr(err, "text guidance is off"));
    cJSON *sum = tu_read_json(out, "summary.json");
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(sum, "clip")));
    assert_true(cJSON_IsFalse(cJSON_GetObjectItem(sum, "clip_fp16")));
    const cJSON *objs = cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "objects");
    for (int i = 0; i < cJSON_GetArraySize(objs); i++) /* fresh views: train and held-out losses measured */
        for (int g = 0; g < 2; g++) {
            const cJSON *v = cJSON_GetObjectItem(cJSON_GetArrayItem(objs, i), g ? "detail_views" : "parts_views");
            if (!v || !cJSON_GetObjectItem(v, "heldout_after")) fail_msg("summary.json: object %d lacks %s", i, g ? "detail_views" : "parts_views");
        }
    cJSON_Delete(sum);
    char glb[700];
    snprintf(glb, sizeof glb, "%s/scene.glb", out);
    tu_validate_gltf(glb);
    check_displacement_normal_maps(out, glb);

    /* killed in the detail stage, once right after a checkpoint and once while one was being
     * put together (the field's state complete in memory, not yet on disk): resuming gives the
     * same bytes as the run that was never interrupted */
    static const char *faults[2] = {"detail:2", "detail_put:2"};
    for (int f = 0; f < 2; f++) {
        char killed[700], env[64], a[800], b[800];
        snprintf(killed, sizeof killed, "%s/clip_killed%d", tmp, f);
        snprintf(env, sizeof env, "T2S_FAULT=%s", faults[f]);
        snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --displacement --clip %s --out %s",
                 scene, target, model, killed);
        rc = tu_run_tool(env, args, err, sizeof err);
        if (rc != 128 + 9) fail_msg("%s: expected the run to be killed, got %d: %s", faults[f], rc, err);
        assert_false(exists(killed, "summary.json"));
        snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --displacement --clip %s --out %s --resume",
                 scene, target, model, killed);
        rc = tu_run_tool(NULL, args, err, sizeof err);
        if (rc != 0) fail_msg("resume after %s failed (%d): %s", faults[f], rc, err);
        snprintf(a, sizeof a, "%s/scene.glb", out);
        snprintf(b, sizeof b, "%s/scene.glb", killed);
        assert_same_file(a, b);
    }

    /* the same model through `text2scene clip`, fp32 and with fp16 weight storage: the text
     * embeddings agree closely, and the JSON says which storage ran */
    static char js[2][65536];
    for (int h = 0; h < 2; h++) {
        snprintf(args, sizeof args, "clip --model %s --text \"a wooden chair, mid-century style\" --json%s", model,
                 h ? " --fp16" : "");
        rc = tu_run_tool_out(NULL, args, js[h], sizeof js[h], err, sizeof err);
        if (rc != 0) fail_msg("clip%s failed (%d): %s", h ? " --fp16" : "", rc, err);
    }
    cJSON *j32 = cJSON_Parse(js[0]), *j16 = cJSON_Parse(js[1]);
    assert_non_null(j32);
    assert_non_null(j16);
    assert_true(cJSON_IsFalse(cJSON_GetObjectItem(j32, "fp16_weights")));
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(j16, "fp16_weights")));
    cJSON *e32 = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(j32, "texts"), 0), "embedding");
    cJSON *e16 = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(j16, "texts"), 0), "embedding");
    assert_int_equal(cJSON_GetArraySize(e32), 64);
    assert_int_equal(cJSON_GetArraySize(e16), 64);
    double dot = 0; /* both L2-normalised */
    for (int i = 0; i < 64; i++) dot += cJSON_GetArrayItem(e32, i)->valuedouble * cJSON_GetArrayItem(e16, i)->valuedouble;
    printf("clip text embedding, fp16 weights vs fp32: cosine %.7f\n", dot);
    assert_true(dot >= 0.999);
    cJSON_Delete(j32);
    cJSON_Delete(j16);
}

/* Fresh views every step: what the detail field learns holds on views it never saw. One object,
 * the detail stage on the colour terms (detail.without_clip), fresh vs fixed views. */
static void test_fresh_views_generalise(void **state)
{
    char scene[600], cfg[600], json[2048], args[4096], err[4096];
    snprintf(scene, sizeof scene, "%s/chair.json", tmp);
    snprintf(json, sizeof json, "{\"name\": \"chair\", \"objects\": [{\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", "
                                "\"class\": \"chair\"}]}\n", T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    double gain[2][2]; /* [fixed, fresh][train, held-out] */
    for (int fresh = 0; fresh < 2; fresh++) {
        char out[700];
        snprintf(cfg, sizeof cfg, "%s/views%d.json", tmp, fresh);
        snprintf(json, sizeof json, "{\"views\": {\"fresh\": %s, \"heldout\": 8}, \"detail\": {\"without_clip\": true, "
                                    "\"iterations\": 40, \"lr\": 0.002}}\n", fresh ? "true" : "false");
        tu_write_text(cfg, json);
        snprintf(out, sizeof out, "%s/views_run%d", tmp, fresh);
        snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --config %s --stages parts,base,detail --out %s",
                 scene, target, cfg, out);
        int rc = tu_run_tool(NULL, args, err, sizeof err);
        if (rc != 0) fail_msg("stylize (fresh %d) failed (%d): %s", fresh, rc, err);
        cJSON *sum = tu_read_json(out, "summary.json");
        const cJSON *v = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "objects"), 0),
                                             "detail_views");
        if (!v) fail_msg("summary.json: no detail_views");
        gain[fresh][0] = cJSON_GetObjectItem(v, "train_before")->valuedouble - cJSON_GetObjectItem(v, "train_after")->valuedouble;
        gain[fresh][1] = cJSON_GetObjectItem(v, "heldout_before")->valuedouble - cJSON_GetObjectItem(v, "heldout_after")->valuedouble;
        printf("%s views: train-view loss fell by %.5f, held-out by %.5f\n", fresh ? "fresh" : "fixed", gain[fresh][0],
               gain[fresh][1]);
        cJSON_Delete(sum);
    }
    if (!(gain[1][0] > 0)) fail_msg("fresh views: the train-view loss did not fall (%.5f)", gain[1][0]);
    if (!(gain[1][1] >= 0.5 * gain[1][0]))
        fail_msg("fresh views: held-out improvement %.5f is less than half the train-view one %.5f", gain[1][1], gain[1][0]);
}

/* batch: a failing job is reported, the others still run; one summary table at the end. */
static void test_batch_continues_after_failure(void **state)
{
    char jobs[600], scene[600], args[2048], err[4096];
    snprintf(scene, sizeof scene, "%s/lamp.json", tmp);
    char json[4096];
    snprintf(json, sizeof json, "{\"name\": \"lamp\", \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", "
                                "\"class\": \"lamp\"}]}\n", T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    snprintf(jobs, sizeof jobs, "%s/jobs.json", tmp);
    snprintf(json, sizeof json,
             "[{\"scene\": \"lamp.json\", \"target\": \"/nonexistent.png\", \"style\": \"x\", \"out\": \"b1\"},\n"
             " {\"scene\": \"lamp.json\", \"target\": \"%s\", \"style\": \"art deco\", \"seed\": 3, \"out\": \"b2\"}]\n",
             target);
    tu_write_text(jobs, json);
    char out_txt[700], cmd[4096];
    snprintf(out_txt, sizeof out_txt, "%s/batch.txt", tmp);
    snprintf(args, sizeof args, "batch %s --preset tiny >%s", jobs, out_txt);
    snprintf(cmd, sizeof cmd, "%s", args);
    int rc = tu_run_tool(NULL, cmd, err, sizeof err);
    assert_int_equal(rc, 1); /* one job failed */
    char b2[700];
    snprintf(b2, sizeof b2, "%s/b2", tmp);
    assert_true(exists(b2, "summary.json"));
    assert_true(exists(b2, "scene.glb"));
    char *text;
    size_t n;
    assert_int_equal(t2s_read_file(out_txt, &text, &n), T2S_OK);
    assert_non_null(strstr(text, "1 of 2 jobs succeeded"));
    assert_non_null(strstr(text, "nonexistent.png"));
    free(text);
}

int main(void)
{
    tool = tu_tool();
    if (!tool) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_demo_tiny_complete_and_deterministic),
        cmocka_unit_test(test_resume_after_kill_in_base_stage),
        cmocka_unit_test(test_bad_inputs_fail_fast),
        cmocka_unit_test(test_tiny_random_clip_all_stages),
        cmocka_unit_test(test_fresh_views_generalise),
        cmocka_unit_test(test_batch_continues_after_failure),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp); /* kept for a look when something failed */
    return tu_exit(failed);
}

/* The `paper` preset end to end on lavapipe with only the counts cut: every stage at the paper's
 * sizes, poses and resolutions (structure search at 224 px over 20 poses, parts and base at
 * 224 px with 4 views, 20 scene poses, the output stills at 2 x base.size = 448 px scored by
 * L_hist, 1024 px textures, 120k-face subdivision), colour-only on the demo and with a
 * random CLIP whose image tower takes 224 px on two of its objects; no structure element keeps
 * the default material. The output stage's 20 stills of 448 x 448 once
 * failed (their histogram partials exceed one 128 MiB binding); this runs that shape. Label slow
 * (tests/CMakeLists.txt). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/clock.h"
#include "testutil.h"

static char tmp[512];
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

/* Counts cut to one of each, every size, pose count and resolution left at the paper's. Two more
 * counts are cut: the eigenfunctions (16 of the paper's 128, the LNSF's input features, solved
 * on the host) and the held-out views (2 of 16: with CLIP, scoring 16 held-out views before and
 * after took most of the detail stage's 6.5 minutes per object on a loaded 2-core machine). The
 * detail stage still renders at the paper's 120k faces and 224 px. The one file of these
 * settings, which tools/gpu-check.sh runs on a GPU too (and a bundle carries). */
static const char *paper_shaped_config = T2S_SOURCE_DIR "/tools/gpu-check-paper.json";

static int exists(const char *dir, const char *rel)
{
    char p[1024];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0 && st.st_size > 0;
}

/* The CLIP case stylizes two of the demo's objects (the bed and the lamp) in the demo's room: the
 * object count is a count too, and at the paper's 120k-face detail mesh and 224 px each object's
 * detail stage takes minutes on two cores. */
static const char *two_object_scene(char *path, size_t size)
{
    snprintf(path, size, "%s/assets/demo/paper_shaped_two.json", tmp);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"name\": \"demo-two\", \"scene_text\": \"a bedroom\", \"up\": \"+y\",\n"
             " \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},\n"
             "   {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Ceiling\", \"class\": \"ceiling\"},\n"
             "   {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"bed\", \"mesh\": \"%s/assets/demo/bed.obj\", \"class\": \"bed\",\n"
             "   \"transform\": {\"translation\": [-0.3, 0, -1.14]}},\n"
             "  {\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\",\n"
             "   \"transform\": {\"translation\": [0.8, 0.55, -2.07]}}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    char dir[700];
    snprintf(dir, sizeof dir, "%s/assets", tmp);
    mkdir(dir, 0755);
    snprintf(dir, sizeof dir, "%s/assets/demo", tmp);
    mkdir(dir, 0755);
    tu_write_text(path, json);
    return path;
}

static void run_paper_shaped(const char *name, const char *clip_model)
{
    char two[700];
    const char *scene = clip_model ? two_object_scene(two, sizeof two) : demo;
    char out[600], args[4096], err[8192];
    snprintf(out, sizeof out, "%s/%s", tmp, name);
    char clip_arg[800] = "";
    if (clip_model) snprintf(clip_arg, sizeof clip_arg, " --clip %s", clip_model);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset paper --config %s --seed 3%s --out %s",
             scene, target, paper_shaped_config, clip_arg, out);
    double t0 = t2s_now_s();
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    double dt = t2s_now_s() - t0;
    printf("paper-shaped %s: exit %d in %.0f s\n", name, rc, dt);
    if (rc != 0) fail_msg("paper-shaped %s stylize failed (%d): %s", name, rc, err);
    static const char *files[] = {"scene.glb", "summary.json", "report.html", "renders/scene_00_before.png",
                                  "renders/scene_19_after.png", "objects/bed.glb"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        if (!exists(out, files[i])) fail_msg("%s: missing output %s", name, files[i]);
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *losses = cJSON_GetObjectItem(sum, "losses");
    const cJSON *hb = cJSON_GetObjectItem(losses, "hist_before"), *ha = cJSON_GetObjectItem(losses, "hist_after");
    if (!cJSON_IsNumber(hb) || !cJSON_IsNumber(ha)) fail_msg("%s: summary.json lacks losses.hist_before/hist_after", name);
    printf("paper-shaped %s: L_hist %.4f -> %.4f\n", name, hb->valuedouble, ha->valuedouble);
    /* no structure element keeps the default material: the paper's 20 poses see every element,
     * and one they did not would be scored against its band */
    const cJSON *e, *st = cJSON_GetObjectItem(sum, "structure");
    assert_true(cJSON_GetArraySize(st) > 0);
    cJSON_ArrayForEach(e, st) {
        const cJSON *fam = cJSON_GetObjectItem(e, "family"), *el = cJSON_GetObjectItem(e, "element");
        if (!cJSON_IsString(fam) || !cJSON_IsString(el)) fail_msg("%s: summary.json structure entry without element/family", name);
        if (!strcmp(fam->valuestring, "default")) fail_msg("%s: %s kept the default material", name, el->valuestring);
    }
    assert_true(cJSON_IsBool(cJSON_GetObjectItem(sum, "clip")));
    assert_int_equal(cJSON_IsTrue(cJSON_GetObjectItem(sum, "clip")), clip_model != NULL);
    if (clip_model) assert_true(cJSON_IsTrue(cJSON_GetObjectItem(sum, "detail_ran")));
    cJSON_Delete(sum);
    char glb[700];
    snprintf(glb, sizeof glb, "%s/scene.glb", out);
    tu_validate_gltf(glb);
}

static void test_paper_shaped_colour_only(void **state) { run_paper_shaped("colour", NULL); }

static void test_paper_shaped_random_clip(void **state)
{
    char model[700];
    if (!tu_clip_model(tmp, "clip224", 224, 13, model, sizeof model)) skip(); /* the paper's 224 px */
    run_paper_shaped("clip", model);
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return 77; }
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_shaped_colour_only),
        cmocka_unit_test(test_paper_shaped_random_clip),
    };
    const char *only = getenv("T2S_TEST_FILTER");
    if (only && *only) cmocka_set_test_filter(only);
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

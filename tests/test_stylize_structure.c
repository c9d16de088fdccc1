/* Stage 1 end to end (`text2scene stylize --stages structure`, tiny preset, CLIP off): the
 * walls of the demo bedroom share one material, every element's family suits its class (the
 * lists below are written out here, as a person furnishing a room would give them), the
 * manifest's "group" splits a class, structure.per_element gives the paper's choice per element,
 * and --resume refuses a checkpoint once a texture was added to the --materials folder.
 * The ceiling is above every view of the tiny preset's 2 scoring poses (they look 5-25 degrees
 * down), and a group no pose sees keeps the neutral plaster; the tests score on 8 poses so that
 * the ceiling is seen and really chooses. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512];
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

static cJSON *read_json(const char *dir, const char *rel)
{
    char p[1024], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    cJSON *j = cJSON_Parse(text);
    free(text);
    assert_non_null(j);
    return j;
}

static const char *str(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItem(o, key);
    if (!cJSON_IsString(v)) fail_msg("summary structure entry without a string \"%s\"", key);
    return v->valuestring;
}

/* The families a person would put on each class ("user" images say it themselves). */
static int suits(const char *cls, const char *family)
{
    static const char *floor[] = { "wood planks", "parquet", "tiles", "stone", "carpet", "concrete", "terrazzo", "marble", NULL };
    static const char *wall[] = { "plaster", "wallpaper stripes", "damask", "brick", "wood planks", "tiles", "concrete", "fabric", NULL };
    static const char *ceiling[] = { "plaster", "wood planks", "concrete", NULL };
    const char **list = !strcmp(cls, "floor") ? floor : !strcmp(cls, "wall") ? wall : !strcmp(cls, "ceiling") ? ceiling : NULL;
    if (!list) fail_msg("unknown class '%s'", cls);
    for (; *list; list++)
        if (!strcmp(*list, family)) return 1;
    return !strcmp(family, "user");
}

/* Run stage 1 on scene with a settings file `config` (JSON text) into tmp/<name>. */
static void run_structure(const char *scene, const char *config, const char *name, const char *extra, char *out, size_t size)
{
    char cfg[700], args[4096], err[4096];
    snprintf(out, size, "%s/%s", tmp, name);
    snprintf(cfg, sizeof cfg, "%s/%s.config.json", tmp, name);
    tu_write_text(cfg, config);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --stages structure --config %s --out %s %s",
             scene, target, cfg, out, extra ? extra : "");
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize %s failed (%d): %s", name, rc, err);
}

/* Every element names its class, group and family, and the family suits the class. */
static const cJSON *check_structure(const cJSON *sum, int n_want)
{
    const cJSON *st = cJSON_GetObjectItem(sum, "structure");
    assert_int_equal(cJSON_GetArraySize(st), n_want);
    const cJSON *e;
    cJSON_ArrayForEach(e, st) {
        const char *cls = str(e, "class"), *fam = str(e, "family");
        str(e, "group");
        if (!suits(cls, fam)) fail_msg("%s (%s) got %s, a %s", str(e, "element"), cls, str(e, "material"), fam);
    }
    return st;
}

static const cJSON *element(const cJSON *st, const char *name)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, st)
        if (!strcmp(str(e, "element"), name)) return e;
    fail_msg("no structure element '%s' in summary.json", name);
    return NULL;
}

static const char *walls[4] = { "Wall_North", "Wall_East", "Wall_South", "Wall_West" };

static void test_demo_one_material_per_class(void **state)
{
    char out[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8}}", "shared", NULL, out, sizeof out);
    cJSON *sum = read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    const cJSON *e;
    cJSON_ArrayForEach(e, st) assert_string_equal(str(e, "group"), str(e, "class")); /* the default group */
    for (int w = 1; w < 4; w++)
        assert_string_equal(str(element(st, walls[w]), "material"), str(element(st, walls[0]), "material"));
    assert_string_equal(str(element(st, "Floor"), "class"), "floor");
    assert_string_not_equal(str(element(st, "Ceiling"), "family"), "default"); /* seen, so chosen */
    cJSON_Delete(sum);
}

static void test_demo_per_element(void **state)
{
    char out[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8, \"per_element\": true}}", "per_element", NULL, out, sizeof out);
    cJSON *sum = read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    const cJSON *e;
    cJSON_ArrayForEach(e, st) assert_string_equal(str(e, "group"), str(e, "element")); /* each its own */
    /* each wall chose on its own: with this seed they do not all agree (the shared run above,
     * same seed and candidates, gives one material to all four) */
    int distinct = 1;
    for (int w = 1; w < 4; w++) {
        int same = 0;
        for (int v = 0; v < w; v++) same |= !strcmp(str(element(st, walls[w]), "material"), str(element(st, walls[v]), "material"));
        distinct += !same;
    }
    if (distinct < 2) fail_msg("per_element: all four walls got %s", str(element(st, walls[0]), "material"));
    cJSON_Delete(sum);
}

/* A small scene: the demo room with its north wall in a group of its own, and the lamp. */
static void write_small_scene(const char *path)
{
    char json[4096];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Ceiling\", \"class\": \"ceiling\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_North\", \"class\": \"wall\", \"group\": \"feature\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_[ESW]*\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(path, json);
}

static void test_manifest_group_splits_a_class(void **state)
{
    char scene[700], out[700];
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    write_small_scene(scene);
    run_structure(scene, "{\"structure\": {\"poses\": 8}}", "groups", NULL, out, sizeof out);
    cJSON *sum = read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    assert_string_equal(str(element(st, "Wall_North"), "group"), "feature");
    for (int w = 1; w < 4; w++) {
        assert_string_equal(str(element(st, walls[w]), "group"), "wall");
        assert_string_equal(str(element(st, walls[w]), "material"), str(element(st, walls[1]), "material"));
    }
    cJSON_Delete(sum);
}

static void write_texture(const char *dir, const char *file, float r, float g, float b)
{
    t2s_image img;
    char path[1024];
    assert_int_equal(t2s_image_alloc(&img, 16, 16, 1), T2S_OK);
    for (size_t p = 0; p < 16 * 16; p++) img.px[4 * p] = r, img.px[4 * p + 1] = g, img.px[4 * p + 2] = b, img.px[4 * p + 3] = 1;
    t2s_path_join(path, sizeof path, dir, file);
    assert_int_equal(t2s_image_write_png(path, &img, 0), T2S_OK);
    t2s_image_free(&img);
}

/* The checkpoint is made for the folder's contents: the same folder resumes, one more texture
 * in it is another job. */
static void test_resume_refuses_changed_materials(void **state)
{
    char scene[700], mats[700], extra[1024], out[700], args[4096], err[4096];
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    write_small_scene(scene);
    snprintf(mats, sizeof mats, "%s/textures", tmp);
    assert_int_equal(t2s_mkdir_p(mats), T2S_OK);
    write_texture(mats, "wall_teal.png", 0.1f, 0.45f, 0.45f);
    snprintf(extra, sizeof extra, "--materials %s", mats);
    run_structure(scene, "{}", "mats", extra, out, sizeof out);
    cJSON *first = read_json(out, "summary.json");
    char cfg[700];
    snprintf(cfg, sizeof cfg, "%s/mats.config.json", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --stages structure --config %s --out %s %s --resume",
             scene, target, cfg, out, extra);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("resume with the same folder failed (%d): %s", rc, err);
    cJSON *again = read_json(out, "summary.json"); /* restored, not searched again: the same picks */
    const cJSON *a = cJSON_GetObjectItem(first, "structure"), *b = cJSON_GetObjectItem(again, "structure");
    for (int i = 0; i < cJSON_GetArraySize(a); i++)
        assert_string_equal(str(cJSON_GetArrayItem(a, i), "material"), str(cJSON_GetArrayItem(b, i), "material"));
    cJSON_Delete(first), cJSON_Delete(again);
    write_texture(mats, "floor_cork.png", 0.6f, 0.45f, 0.3f);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    assert_int_equal(rc, 1);
    if (!strstr(err, "made for other inputs")) fail_msg("resume after adding a texture: %s", err);
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { printf("SKIP: T2S_TOOL not set\n"); return 0; }
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_demo_one_material_per_class),
        cmocka_unit_test(test_demo_per_element),
        cmocka_unit_test(test_manifest_group_splits_a_class),
        cmocka_unit_test(test_resume_refuses_changed_materials),
    };
    int failed = cmocka_run_group_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp); /* kept for a look when something failed */
    return failed;
}

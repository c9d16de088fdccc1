/* Stage 1 end to end (`text2scene stylize --stages structure`, tiny preset, CLIP off): the
 * walls of the demo bedroom share one material, every element's family suits its class (the
 * lists below are written out here, as a person furnishing a room would give them), the
 * manifest's "group" splits a class, structure.per_element gives the paper's choice per element,
 * and --resume refuses a checkpoint once a texture was added to the --materials folder.
 * The region term (structure.region_weight, on by default) records a finite region_loss per
 * seen element and is deterministic; the paper preset's search (none of the additions) records
 * its picks and scores. A scene's room type narrows the candidates.
 * The ceiling is above every view of the tiny preset's 2 scoring poses (they look 5-25 degrees
 * down), and a group no pose sees keeps the neutral plaster; the tests score on 8 poses so that
 * the ceiling is seen and really chooses. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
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

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItem(o, key);
    if (!cJSON_IsNumber(v)) fail_msg("summary structure entry without a number \"%s\"", key);
    return v->valuedouble;
}

/* Every element was seen, so each has its region term: a Hellinger distance, finite, in [0, 1]. */
static void check_region(const cJSON *st)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, st) {
        if (!cJSON_GetObjectItem(e, "region_loss")) fail_msg("%s: no \"region_loss\" in summary.json", str(e, "element"));
        double r = num(e, "region_loss");
        if (!isfinite(r) || r < 0 || r > 1) fail_msg("%s: region_loss %g", str(e, "element"), r);
        if (!(num(e, "score") >= r)) fail_msg("%s: score %g below its region term %g", str(e, "element"), num(e, "score"), r);
    }
}

static void test_demo_one_material_per_class(void **state)
{
    char out[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8}}", "shared", NULL, out, sizeof out);
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    const cJSON *e;
    cJSON_ArrayForEach(e, st) assert_string_equal(str(e, "group"), str(e, "class")); /* the default group */
    for (int w = 1; w < 4; w++)
        assert_string_equal(str(element(st, walls[w]), "material"), str(element(st, walls[0]), "material"));
    assert_string_equal(str(element(st, "Floor"), "class"), "floor");
    assert_string_not_equal(str(element(st, "Ceiling"), "family"), "default"); /* seen, so chosen */
    check_region(st);
    cJSON_Delete(sum);
}

/* The same job again gives the same picks and the same numbers (the region term included). */
static void test_region_term_deterministic(void **state)
{
    char out_a[700], out_b[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8}}", "region_a", NULL, out_a, sizeof out_a);
    run_structure(demo, "{\"structure\": {\"poses\": 8}}", "region_b", NULL, out_b, sizeof out_b);
    cJSON *a = tu_read_json(out_a, "summary.json"), *b = tu_read_json(out_b, "summary.json");
    const cJSON *sa = check_structure(a, 6), *sb = check_structure(b, 6);
    check_region(sa);
    for (int i = 0; i < 6; i++) {
        const cJSON *ea = cJSON_GetArrayItem(sa, i), *eb = cJSON_GetArrayItem(sb, i);
        assert_string_equal(str(ea, "material"), str(eb, "material"));
        assert_true(num(ea, "score") == num(eb, "score"));
        assert_true(num(ea, "region_loss") == num(eb, "region_loss"));
    }
    cJSON_Delete(a), cJSON_Delete(b);
}

/* The matched candidates (structure.match_colours, on by default) offer every wall material in
 * the target's wall colour: on the demo the walls then pick one of them; the floor never gets
 * one. (The region term alone no longer tells the two runs apart: since the by-colour subset is
 * ranked with the group's real shading, the run without matching is offered the library's
 * nearest tints too, and a warm plaster's region term, 0.34, beats the matched brick's 0.44,
 * which wins on the pattern term.) */
static void test_matched_colours(void **state)
{
    char on[700], off[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8}}", "match_on", NULL, on, sizeof on);
    run_structure(demo, "{\"structure\": {\"poses\": 8, \"match_colours\": false}}", "match_off", NULL, off, sizeof off);
    cJSON *sa = tu_read_json(on, "summary.json"), *sb = tu_read_json(off, "summary.json");
    const cJSON *a = check_structure(sa, 6), *b = check_structure(sb, 6);
    const char *pick = str(element(a, "Wall_North"), "material");
    if (!strstr(pick, "matched to the walls")) fail_msg("walls with matched colours picked %s", pick);
    if (strstr(str(element(b, "Wall_North"), "material"), "matched")) fail_msg("match_colours false still matched");
    if (strstr(str(element(a, "Floor"), "material"), "matched")) fail_msg("the floor got a matched candidate");
    double ra = num(element(a, "Wall_North"), "region_loss"), rb = num(element(b, "Wall_North"), "region_loss");
    printf("# walls: %s region %.4f; without matching: %s region %.4f\n", pick, ra, str(element(b, "Wall_North"), "material"), rb);
    if (!isfinite(ra) || !isfinite(rb)) fail_msg("walls without a region term: %g, %g", ra, rb);
    cJSON_Delete(sa), cJSON_Delete(sb);
}

/* structure.region_weight 0 is the search as it was before the region term: L_hist of the
 * whole renders alone, over the class-suitable candidates, one material per class (the room
 * rules keep these picks: the bedroom loses only wall tiles, none of which the subset drew). The picks and scores below are what that search gave
 * for this job (tiny preset, seed 1, 8 poses, the built-in library) before the term was
 * added; region_loss is null (not measured). When the library or the renderer changes on
 * purpose, re-record them from a run with region_weight 0 (last: the demo assets made with the
 * project's shapes and RNG, the same picks with scores within 5e-5). */
static void test_region_weight_zero_is_the_old_search(void **state)
{
    static const struct { const char *element, *material; double score; } old[] = {
        { "Floor", "terrazzo 4, warm tint", 0.7624366283416748 },
        { "Ceiling", "plaster 1, warm tint", 0.6819767355918884 },
        { "Wall_North", "damask 1, light tint", 0.6881346702575684 },
        { "Wall_East", "damask 1, light tint", 0.6881346702575684 },
        { "Wall_South", "damask 1, light tint", 0.6881346702575684 },
        { "Wall_West", "damask 1, light tint", 0.6881346702575684 },
    };
    char out[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8, \"region_weight\": 0}}", "region_off", NULL, out, sizeof out);
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    for (size_t i = 0; i < sizeof old / sizeof old[0]; i++) {
        const cJSON *e = element(st, old[i].element);
        assert_string_equal(str(e, "material"), old[i].material);
        if (fabs(num(e, "score") - old[i].score) > 1e-6)
            fail_msg("%s: score %.9g, the old search gave %.9g", old[i].element, num(e, "score"), old[i].score);
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(e, "region_loss")));
    }
    const cJSON *e;
    cJSON_ArrayForEach(e, st) assert_string_not_equal(str(e, "family"), "default"); /* every element scored */
    cJSON_Delete(sum);
}

/* How often `needle` occurs in the file dir/rel. */
static int count_in_file(const char *dir, const char *rel, const char *needle)
{
    char path[1024], *text;
    size_t n;
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    assert_int_equal(t2s_read_file(path, &text, &n), T2S_OK);
    int k = 0;
    for (const char *p = text; (p = strstr(p, needle)); p++) k++;
    free(text);
    return k;
}

/* The paper preset's structure search: L_hist of the whole renders alone (no region, pattern or
 * matched-colour terms), every element its own pick, from the whole library whatever its class
 * or the room (Text2Scene §3.1), cut to 6 candidates, 8 poses of 32 px (the output's texture
 * size too, which does not enter the search). The picks and scores below are what that search
 * gave for this job (seed 1, the built-in library); region_loss is null (not measured). Until
 * the paper preset turned this tool's additions off, this test ran the tiny preset with
 * region_weight 0, which still had the class-suitable candidates and one material per class:
 * it recorded those additions, not the paper. When the library or the renderer changes on
 * purpose, re-record them from this config. */
static void test_paper_preset_search(void **state)
{
    static const struct { const char *element, *material; double score; } old[] = {
        { "Floor", "concrete 4", 0.75289785861969 },
        { "Ceiling", "wallpaper stripes 5, cool tint", 0.659324288368225 },
        { "Wall_North", "parquet 5, dark tint", 0.7333146333694458 },
        { "Wall_East", "wallpaper stripes 1, muted tint", 0.699279546737671 },
        { "Wall_South", "wallpaper stripes 5, cool tint", 0.6796517968177795 },
        { "Wall_West", "wallpaper stripes 1, muted tint", 0.660504162311554 },
    };
    char out[700];
    run_structure(demo, "{\"preset\": \"paper\", \"structure\": {\"candidates\": 6, \"poses\": 8, \"size\": 32},"
                        " \"output\": {\"texture_size\": 512}}", "paper", NULL, out, sizeof out);
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *st = cJSON_GetObjectItem(sum, "structure");
    assert_int_equal(cJSON_GetArraySize(st), 6);
    for (size_t i = 0; i < sizeof old / sizeof old[0]; i++) {
        const cJSON *e = element(st, old[i].element);
        assert_string_equal(str(e, "group"), old[i].element); /* per element */
        assert_string_equal(str(e, "material"), old[i].material);
        if (fabs(num(e, "score") - old[i].score) > 1e-6)
            fail_msg("%s: score %.9g, the paper preset's search gave %.9g", old[i].element, num(e, "score"), old[i].score);
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(e, "region_loss")));
    }
    const cJSON *e;
    cJSON_ArrayForEach(e, st) assert_string_not_equal(str(e, "family"), "default"); /* every element scored */
    /* and no room rules: nothing said about the room type */
    assert_int_equal(count_in_file(out, "log.jsonl", "\"event\":\"room\""), 0);
    cJSON_Delete(sum);
}

/* Each element its own group. The walls' independence is shown with the paper's score
 * (region_weight 0): with the region term every wall is compared with the same wall band of
 * the target, and on this demo all four then pick the same material, which shows nothing. */
static void test_demo_per_element(void **state)
{
    char out[700];
    run_structure(demo, "{\"structure\": {\"poses\": 8, \"per_element\": true, \"region_weight\": 0}}", "per_element", NULL,
                  out, sizeof out);
    cJSON *sum = tu_read_json(out, "summary.json");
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
    /* with the region term each element still picks on its own and records its own term */
    run_structure(demo, "{\"structure\": {\"poses\": 8, \"per_element\": true}}", "per_element_region", NULL, out, sizeof out);
    sum = tu_read_json(out, "summary.json");
    st = check_structure(sum, 6);
    cJSON_ArrayForEach(e, st) assert_string_equal(str(e, "group"), str(e, "element"));
    check_region(st);
    cJSON_Delete(sum);
}

/* A small scene: the demo room with its north wall in a group of its own, and the lamp; `keys`
 * (NULL: none) adds manifest keys such as "\"room\": \"kitchen\", ". */
static void write_small_scene_with(const char *path, const char *keys)
{
    char json[4096];
    snprintf(json, sizeof json,
             "{%s\"name\": \"small\", \"structure\": [\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Ceiling\", \"class\": \"ceiling\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_North\", \"class\": \"wall\", \"group\": \"feature\"},\n"
             " {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_[ESW]*\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"}]}\n",
             keys ? keys : "", T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(path, json);
}

static void write_small_scene(const char *path) { write_small_scene_with(path, NULL); }

/* The room type narrows the candidates: a scene_text that says "a living room" is a living room
 * (log.jsonl's room event) and its walls are no tiles; a scene that says no room type uses the
 * class rules alone and says so once on stderr. (That no living-room wall candidate is a tile, in
 * any subset, is test_style_materials' test_room_table.) */
static void test_room_type(void **state)
{
    char scene[700], out[700], cfg[700], args[4096], err[8192];
    snprintf(scene, sizeof scene, "%s/living.json", tmp);
    write_small_scene_with(scene, "\"scene_text\": \"a living room with a sofa\", ");
    run_structure(scene, "{\"structure\": {\"poses\": 8, \"candidates\": 24}}", "living", NULL, out, sizeof out);
    assert_int_equal(count_in_file(out, "log.jsonl", "\"room\":\"living room\",\"from\":\"scene_text\""), 1);
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *st = check_structure(sum, 6);
    for (int w = 0; w < 4; w++) assert_string_not_equal(str(element(st, walls[w]), "family"), "tiles");
    cJSON_Delete(sum);
    /* no room word: the class rules, one line on stderr */
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    write_small_scene(scene);
    snprintf(out, sizeof out, "%s/noroom", tmp);
    snprintf(cfg, sizeof cfg, "%s/noroom.config.json", tmp);
    tu_write_text(cfg, "{}");
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --stages structure --config %s --out %s",
             scene, target, cfg, out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize without a room type failed (%d): %s", rc, err);
    const char *line = strstr(err, "room type unknown");
    if (!line || strstr(line + 1, "room type unknown")) fail_msg("want one 'room type unknown' line on stderr: %s", err);
    assert_int_equal(count_in_file(out, "log.jsonl", "\"room\":\"unknown\",\"from\":\"none\""), 1);
    /* the paper's search has no room rules: nothing to say */
    snprintf(out, sizeof out, "%s/noroom_paper", tmp);
    tu_write_text(cfg, "{\"structure\": {\"room_aware\": false}}");
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --stages structure --config %s --out %s",
             scene, target, cfg, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 0);
    if (strstr(err, "room type")) fail_msg("room_aware false still speaks of the room type: %s", err);
}

static void test_manifest_group_splits_a_class(void **state)
{
    char scene[700], out[700];
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    write_small_scene(scene);
    run_structure(scene, "{\"structure\": {\"poses\": 8}}", "groups", NULL, out, sizeof out);
    cJSON *sum = tu_read_json(out, "summary.json");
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
    cJSON *first = tu_read_json(out, "summary.json");
    char cfg[700];
    snprintf(cfg, sizeof cfg, "%s/mats.config.json", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --stages structure --config %s --out %s %s --resume",
             scene, target, cfg, out, extra);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("resume with the same folder failed (%d): %s", rc, err);
    cJSON *again = tu_read_json(out, "summary.json"); /* restored, not searched again: the same picks */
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
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_demo_one_material_per_class),
        cmocka_unit_test(test_demo_per_element),
        cmocka_unit_test(test_room_type),
        cmocka_unit_test(test_region_term_deterministic),
        cmocka_unit_test(test_matched_colours),
        cmocka_unit_test(test_region_weight_zero_is_the_old_search),
        cmocka_unit_test(test_paper_preset_search),
        cmocka_unit_test(test_manifest_group_splits_a_class),
        cmocka_unit_test(test_resume_refuses_changed_materials),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp); /* kept for a look when something failed */
    return tu_exit(failed);
}

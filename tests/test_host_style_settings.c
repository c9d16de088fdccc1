/* style/settings: the presets' values (written out here by hand, not read from settings.def, so a
 * changed row fails), --config files that misspell a key, give a wrong type or a value outside
 * what a setting allows are refused with one line naming the file and the key, nested stage
 * objects, the output-only settings outside the resume key, docs/stylize.md's settings table
 * as settings.def makes it, and `stylize --print-settings` / `--print-settings-table`. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "style/settings.h"
#include "testutil.h"

static char tmp[512];

/* Every setting's value in each preset, as text (a number, true / false, or the string). */
typedef struct { const char *key, *paper, *fast, *tiny, *best; } want_row;
static const want_row WANT[] = {
    {"seed", "1", "1", "1", "1"},
    {"structure.candidates", "0", "64", "6", "0"},
    {"structure.poses", "20", "4", "2", "20"},
    {"structure.size", "224", "80", "32", "224"},
    {"structure.clip_weight", "0.2", "0.2", "0.2", "0.2"},
    {"structure.region_weight", "0", "1", "1", "1"},
    {"structure.pattern_weight", "0", "1", "1", "1"},
    {"structure.lightness_weight", "0", "2", "2", "2"},
    {"structure.any_surface", "true", "false", "false", "false"},
    {"structure.per_element", "true", "false", "false", "false"},
    {"structure.match_colours", "false", "true", "true", "true"},
    {"structure.room_aware", "false", "true", "true", "true"},
    {"parts.iterations", "300", "40", "4", "300"},
    {"parts.views", "4", "1", "1", "4"},
    {"parts.size", "224", "96", "32", "224"},
    {"parts.lr", "0.01", "0.03", "0.05", "0.01"},
    {"parts.merge_delta_e", "3", "3", "3", "3"},
    {"parts.max_rounds", "3", "2", "2", "3"},
    {"parts.segment_method", "katz", "katz", "katz", "katz"},
    {"parts.segment_levels", "3", "3", "1", "3"},
    {"base.iterations", "500", "80", "24", "500"},
    {"base.views", "4", "2", "1", "4"},
    {"base.size", "224", "96", "64", "224"},
    {"base.lr", "0.01", "0.03", "0.03", "0.01"},
    {"base.scene_poses", "20", "6", "2", "20"},
    {"base.object_clip_weight", "0.2", "0.2", "0.2", "0.2"},
    {"base.scene_clip_weight", "0.2", "0.2", "0.2", "0.2"},
    {"base.object_hist_weight", "0", "1", "1", "1"},
    {"base.object_views", "1", "1", "1", "1"},
    {"views.fresh", "true", "true", "true", "true"},
    {"views.heldout", "16", "16", "16", "16"},
    {"detail.without_clip", "false", "false", "false", "false"},
    {"detail.iterations", "1500", "32", "4", "1500"},
    {"detail.views", "1", "1", "1", "1"},
    {"detail.size", "224", "96", "32", "224"},
    {"detail.lr", "0.0005", "0.0005", "0.0005", "0.0005"},
    {"detail.crops", "4", "1", "1", "4"},
    {"detail.crop_min_area", "0.1", "0.1", "0.1", "0.1"},
    {"detail.crop_max_area", "0.2", "0.2", "0.2", "0.2"},
    {"detail.lr_decay", "0.9", "0.9", "0.9", "0.9"},
    {"detail.lr_decay_every", "100", "100", "100", "100"},
    {"detail.subdivide_faces", "120000", "6000", "2000", "120000"},
    {"detail.eigen_count", "128", "32", "8", "128"},
    {"detail.alpha", "0.3", "0.3", "0.3", "0.3"},
    {"detail.displacement", "false", "false", "false", "false"},
    {"checkpoint_every", "100", "20", "2", "100"},
    {"output.export", "texture", "texture", "texture", "texture"},
    {"output.texture_size", "1024", "1024", "512", "1024"},
    {"output.pbr", "true", "true", "true", "true"},
    {"plan.heap_mib", "0", "0", "0", "0"},
    {"plan.refuse", "true", "true", "true", "true"},
};

static void check_value(const char *preset, const cJSON *root, const char *key, const char *want)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, key);
    if (!v) fail_msg("%s: no setting '%s'", preset, key);
    if (cJSON_IsBool(v)) {
        if (strcmp(cJSON_IsTrue(v) ? "true" : "false", want)) fail_msg("%s: %s is %s, want %s", preset, key, cJSON_IsTrue(v) ? "true" : "false", want);
    } else if (cJSON_IsString(v)) {
        if (strcmp(v->valuestring, want)) fail_msg("%s: %s is \"%s\", want \"%s\"", preset, key, v->valuestring, want);
    } else if (cJSON_IsNumber(v)) {
        /* floats are written as the double of the float: compare as floats */
        if ((float)v->valuedouble != (float)strtod(want, NULL))
            fail_msg("%s: %s is %.9g, want %s", preset, key, v->valuedouble, want);
    } else {
        fail_msg("%s: %s has an unexpected JSON type", preset, key);
    }
}

static void test_presets(void **state)
{
    (void)state;
    const char *names[T2S_N_PRESETS] = {"paper", "fast", "tiny", "best"};
    for (int p = 0; p < T2S_N_PRESETS; p++) {
        t2s_settings s;
        assert_int_equal(t2s_settings_preset(&s, names[p]), T2S_OK);
        assert_string_equal(s.preset, names[p]);
        assert_int_equal(s.stages_mask, T2S_STAGE_ALL);
        char *json = t2s_settings_to_json(&s);
        assert_non_null(json);
        assert_true(!strncmp(json, "{\"preset\":\"", 11)); /* the preset's name first */
        cJSON *root = cJSON_Parse(json);
        assert_non_null(root);
        for (size_t i = 0; i < sizeof WANT / sizeof WANT[0]; i++)
            check_value(names[p], root, WANT[i].key,
                        p == 0 ? WANT[i].paper : p == 1 ? WANT[i].fast : p == 2 ? WANT[i].tiny : WANT[i].best);
        /* and no setting without its values written out above */
        for (const cJSON *it = root->child; it; it = it->next) {
            int known = !strcmp(it->string, "preset");
            for (size_t i = 0; i < sizeof WANT / sizeof WANT[0] && !known; i++) known = !strcmp(it->string, WANT[i].key);
            if (!known) fail_msg("setting '%s' has no expected preset values in this test (WANT)", it->string);
        }
        cJSON_Delete(root);
        /* what the JSON says reads back to the same settings */
        t2s_settings again;
        assert_int_equal(t2s_settings_preset(&again, "paper"), T2S_OK);
        assert_int_equal(t2s_settings_apply_json(&again, json, "written"), T2S_OK);
        char *json2 = t2s_settings_to_json(&again);
        assert_string_equal(json2, json);
        free(json2);
        free(json);
    }
    /* the members behind a few keys (a key pointing at the wrong member would pass the JSON) */
    t2s_settings s;
    assert_int_equal(t2s_settings_preset(&s, "fast"), T2S_OK);
    assert_int_equal(s.parts.iterations, 40);
    assert_int_equal(s.base.views, 2);
    assert_int_equal(s.detail.size, 96);
    assert_true(s.detail.lr == 5e-4f);
    assert_int_equal(s.structure_size, 80);
    assert_int_equal(s.scene_poses, 6);
    assert_int_equal(s.subdivide_faces, 6000);
    assert_int_equal(s.checkpoint_every, 20);
    assert_int_equal(s.structure_match_colours, 1);
    assert_true(s.lnsf_alpha == 0.3f);
    assert_string_equal(s.segment_method, "katz");
    assert_int_equal(t2s_settings_preset(&s, "tiny"), T2S_OK);
    assert_int_equal(s.texture_size, 512);
    assert_string_equal(s.export_mode, "texture");
    assert_int_equal(s.eigen_count, 8);
    assert_int_equal(s.segment_levels, 1);
    assert_true(s.seed == 1);
    assert_int_equal(t2s_settings_preset(&s, "huge"), T2S_E_USAGE);
    t2s_clear_error();
    /* without --preset: best on a GPU device, fast on a CPU one (a run of the paper's sizes takes
     * hours to days on lavapipe) */
    assert_string_equal(t2s_settings_default_preset(0), "best");
    assert_string_equal(t2s_settings_default_preset(1), "fast");
}

/* paper is the paper's method: every addition of this tool off, and best the same sizes with all
 * of them on (the sizes are the WANT rows above; here the additions by name, so a new addition
 * that paper keeps on fails) */
static void test_paper_has_no_additions(void **state)
{
    (void)state;
    t2s_settings p, b;
    assert_int_equal(t2s_settings_preset(&p, "paper"), T2S_OK);
    assert_int_equal(t2s_settings_preset(&b, "best"), T2S_OK);
    assert_true(p.structure_region_weight == 0 && p.structure_pattern_weight == 0 && !p.structure_match_colours);
    assert_true(p.structure_lightness_weight == 0 && b.structure_lightness_weight > 0);
    assert_true(p.base_object_hist_weight == 0);
    assert_true(p.structure_any_surface && p.structure_per_element && !p.structure_room_aware);
    assert_true(b.structure_region_weight > 0 && b.structure_pattern_weight > 0 && b.structure_match_colours);
    assert_true(b.base_object_hist_weight > 0);
    assert_true(!b.structure_any_surface && !b.structure_per_element && b.structure_room_aware);
    /* the rest is the paper's */
    b.structure_region_weight = p.structure_region_weight, b.structure_pattern_weight = p.structure_pattern_weight;
    b.structure_match_colours = p.structure_match_colours, b.base_object_hist_weight = p.base_object_hist_weight;
    b.structure_any_surface = p.structure_any_surface, b.structure_per_element = p.structure_per_element;
    b.structure_room_aware = p.structure_room_aware, b.structure_lightness_weight = p.structure_lightness_weight;
    snprintf(b.preset, sizeof b.preset, "paper");
    char *jp = t2s_settings_to_json(&p), *jb = t2s_settings_to_json(&b);
    assert_string_equal(jb, jp);
    free(jp), free(jb);
}

/* A --config file with text must be refused with exactly "<path>: <...'key'...>", one line. */
static void refused(const char *name, const char *text, const char *key, const char *words)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s.json", tmp, name);
    tu_write_text(path, text);
    t2s_settings s;
    assert_int_equal(t2s_settings_preset(&s, "tiny"), T2S_OK);
    t2s_status st = t2s_settings_apply_file(&s, path);
    if (st != T2S_E_INPUT) fail_msg("%s: %s accepted (status %d)", name, text, (int)st);
    const char *e = t2s_last_error();
    char quoted[128];
    snprintf(quoted, sizeof quoted, "'%s'", key);
    if (strncmp(e, path, strlen(path)) || strncmp(e + strlen(path), ": ", 2) || !strstr(e, quoted) || strchr(e, '\n') ||
        (words && !strstr(e, words)))
        fail_msg("%s: the error '%s' should be one line naming %s and %s%s%s", name, e, path, quoted, words ? " and saying " : "",
                 words ? words : "");
    t2s_clear_error();
}

static void test_refusals(void **state)
{
    (void)state;
    refused("misspelt", "{\"detail.iteration\": 3}", "detail.iteration", "unknown setting");
    refused("misspelt_nested", "{\"base\": {\"iteratoins\": 3}}", "base.iteratoins", "unknown setting");
    refused("misspelt_section", "{\"stucture\": {\"poses\": 3}}", "stucture.poses", "unknown setting");
    refused("int_as_string", "{\"parts.iterations\": \"300\"}", "parts.iterations", "integer");
    refused("int_fraction", "{\"detail.crops\": 1.5}", "detail.crops", "integer");
    refused("int_negative", "{\"structure.candidates\": -1}", "structure.candidates", "integer");
    refused("float_as_bool", "{\"parts.lr\": true}", "parts.lr", "number");
    refused("bool_as_number", "{\"views.fresh\": 1}", "views.fresh", "true or false");
    refused("string_as_number", "{\"parts.segment_method\": 2}", "parts.segment_method", "string");
    refused("string_word", "{\"parts.segment_method\": \"kats\"}", "parts.segment_method", "\"katz\" or \"graph\"");
    refused("export_word", "{\"output\": {\"export\": \"mesh\"}}", "output.export", "\"texture\" or \"vertex\"");
    refused("below_range", "{\"output.texture_size\": 256}", "output.texture_size", "512..4096");
    refused("above_range", "{\"detail\": {\"eigen_count\": 300}}", "detail.eigen_count", "1..256");
    refused("at_least", "{\"structure.poses\": 0}", "structure.poses", "at least 1");
    refused("negative_weight", "{\"structure.region_weight\": -0.5}", "structure.region_weight", "at least 0");
    refused("zero_lr", "{\"base.lr\": 0}", "base.lr", "above 0");
    refused("stage_views", "{\"detail.views\": 0}", "detail.views", "at least 1");
    refused("stage_size", "{\"parts\": {\"size\": 8}}", "parts.size", "16..2048");
    refused("crop_area", "{\"detail.crop_max_area\": 1.5}", "detail.crop_max_area", NULL);
    refused("crops_crossed", "{\"detail.crop_min_area\": 0.5, \"detail.crop_max_area\": 0.3}", "detail.crop_min_area", NULL);
    refused("preset_type", "{\"preset\": 3}", "preset", NULL);
}

static void test_nested_and_preset_key(void **state)
{
    (void)state;
    t2s_settings s;
    assert_int_equal(t2s_settings_preset(&s, "tiny"), T2S_OK);
    assert_int_equal(t2s_settings_apply_json(&s, "{\"base\": {\"iterations\": 7, \"lr\": 0.5}, \"detail.size\": 48,"
                                                 " \"structure\": {\"any_surface\": true}, \"output.export\": \"vertex\"}",
                                             "nested"),
                     T2S_OK);
    assert_int_equal(s.base.iterations, 7);
    assert_true(s.base.lr == 0.5f);
    assert_int_equal(s.detail.size, 48);
    assert_int_equal(s.structure_any_surface, 1);
    assert_string_equal(s.export_mode, "vertex");
    /* a "preset" key starts over from that preset, keeping the seed, the stages and --displacement */
    s.seed = 99, s.stages_mask = T2S_STAGE_BASE, s.displacement = 1;
    assert_int_equal(t2s_settings_apply_json(&s, "{\"preset\": \"fast\", \"parts.iterations\": 5}", "preset"), T2S_OK);
    assert_string_equal(s.preset, "fast");
    assert_int_equal(s.parts.iterations, 5);
    assert_int_equal(s.base.iterations, 80);
    assert_true(s.seed == 99);
    assert_int_equal(s.stages_mask, T2S_STAGE_BASE);
    assert_int_equal(s.displacement, 1);
}

static void test_resume_key_settings(void **state)
{
    (void)state;
    t2s_settings a, b;
    assert_int_equal(t2s_settings_preset(&a, "tiny"), T2S_OK);
    b = a;
    /* how the output is written is not part of the job */
    snprintf(b.export_mode, sizeof b.export_mode, "vertex");
    b.texture_size = 2048;
    b.output_pbr = 0;
    char *ka = t2s_settings_resume_json(&a), *kb = t2s_settings_resume_json(&b);
    assert_string_equal(ka, kb);
    assert_non_null(strstr(ka, "\"output.export\":\"\""));
    assert_non_null(strstr(ka, "\"output.texture_size\":0"));
    assert_non_null(strstr(ka, "\"output.pbr\":false"));
    free(kb);
    /* the stage selection is no setting of the key either */
    b = a;
    b.stages_mask = T2S_STAGE_STRUCTURE;
    kb = t2s_settings_resume_json(&b);
    assert_string_equal(ka, kb);
    free(kb);
    /* everything else is */
    b = a;
    b.parts.iterations++;
    kb = t2s_settings_resume_json(&b);
    assert_string_not_equal(ka, kb);
    free(kb);
    b = a;
    b.displacement = 1;
    kb = t2s_settings_resume_json(&b);
    assert_string_not_equal(ka, kb);
    free(kb);
    /* the full record keeps the output settings */
    char *full = t2s_settings_to_json(&a);
    assert_non_null(strstr(full, "\"output.export\":\"texture\""));
    free(full);
    free(ka);
}

static void test_docs_table(void **state)
{
    (void)state;
    char path[1024], *doc;
    size_t n;
    snprintf(path, sizeof path, "%s/docs/stylize.md", T2S_SOURCE_DIR);
    assert_int_equal(t2s_read_file(path, &doc, &n), T2S_OK);
    const char *begin = "<!-- settings table: begin -->\n", *end = "<!-- settings table: end -->\n";
    char *b = strstr(doc, begin), *e = b ? strstr(b, end) : NULL;
    if (!b || !e) fail_msg("%s: no settings table between '%.29s' and '%.27s'", path, begin, end);
    b += strlen(begin);
    char *table = t2s_settings_doc_table();
    assert_non_null(table);
    if ((size_t)(e - b) != strlen(table) || strncmp(b, table, strlen(table)))
        fail_msg("%s: the settings table is not what src/style/settings.def makes; run tools/settings_table.py", path);
    /* one row per setting, after the header and the rule */
    size_t lines = 0;
    for (const char *p = table; *p; p++) lines += *p == '\n';
    assert_int_equal(lines, 2 + sizeof WANT / sizeof WANT[0]);
    free(table);
    free(doc);
}

/* `stylize --print-settings` prints what the options give, without a scene; --print-settings-table
 * the docs table. */
static void test_cli_prints(void **state)
{
    (void)state;
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set (run under ctest)"); skip(); }
    char cfg[700], args[1024], err[512];
    static char out[1 << 16];
    snprintf(cfg, sizeof cfg, "%s/cli.json", tmp);
    tu_write_text(cfg, "{\"detail\": {\"iterations\": 9}}");
    snprintf(args, sizeof args, "stylize --print-settings --preset fast --config %s --seed 5 --displacement --texture-size 2048", cfg);
    assert_int_equal(tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err), 0);
    cJSON *root = cJSON_Parse(out);
    assert_non_null(root);
    check_value("cli", root, "preset", "fast");
    check_value("cli", root, "seed", "5");
    check_value("cli", root, "detail.iterations", "9");
    check_value("cli", root, "detail.displacement", "true");
    check_value("cli", root, "output.texture_size", "2048");
    check_value("cli", root, "base.iterations", "80");
    cJSON_Delete(root);
    /* a refused config is one line naming the file and the key, exit 1 */
    tu_write_text(cfg, "{\"detail\": {\"iteratons\": 9}}");
    snprintf(args, sizeof args, "stylize --print-settings --config %s", cfg);
    assert_int_equal(tu_run_tool_out(NULL, args, out, sizeof out, err, sizeof err), 1);
    assert_non_null(strstr(err, cfg));
    assert_non_null(strstr(err, "'detail.iteratons'"));
    assert_int_equal(strchr(err, '\n') - err, (long)strlen(err) - 1);
    /* without --preset the device decides, and the settings say which preset that was */
    assert_int_equal(tu_run_tool_out("T2S_PROFILE_KIND=cpu", "stylize --print-settings", out, sizeof out, err, sizeof err), 0);
    assert_non_null(root = cJSON_Parse(out));
    check_value("default on a CPU device", root, "preset", "fast");
    check_value("default on a CPU device", root, "base.iterations", "80");
    cJSON_Delete(root);
    assert_int_equal(tu_run_tool_out("T2S_PROFILE_KIND=gpu", "stylize --print-settings", out, sizeof out, err, sizeof err), 0);
    assert_non_null(root = cJSON_Parse(out));
    check_value("default on a GPU device", root, "preset", "best");
    check_value("default on a GPU device", root, "structure.poses", "20");
    cJSON_Delete(root);
    assert_int_equal(tu_run_tool_out(NULL, "stylize --print-settings-table", out, sizeof out, err, sizeof err), 0);
    char *table = t2s_settings_doc_table();
    assert_string_equal(out, table);
    free(table);
}

int main(void)
{
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_presets),
        cmocka_unit_test(test_paper_has_no_additions),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_nested_and_preset_key),
        cmocka_unit_test(test_resume_key_settings),
        cmocka_unit_test(test_docs_table),
        cmocka_unit_test(test_cli_prints),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

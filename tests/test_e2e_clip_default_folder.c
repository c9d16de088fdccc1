/* CLIP weights where tools/get-clip.sh puts them: with neither --clip nor T2S_CLIP the tool
 * uses ${XDG_DATA_HOME}/text2scene/clip-vit-base-patch32; the order is flag, environment,
 * default folder (T2S_CLIP set but empty: none); `info` (text and --json) says whether weights
 * were found, where and from which of the three, and whether they are usable; stylize loads a
 * usable default folder and says so, and an unusable one (a half-finished download) is named
 * with its problem while the run goes on colour-only. A tiny random CLIP model stands in for
 * the real weights (its tokenizer comes from the shared data; those parts skip without it). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "nn/clip_random.h"
#include "testutil.h"

static char tmp[512];

/* `info --json` under env (T2S_CLIP unset unless env sets it); returns its "clip" object's
 * fields copied into the out parameters. */
typedef struct clip_info { int found, usable; char source[16], dir[1024], problem[512], default_dir[1024]; } clip_info;

static void info_json(const char *env, const char *args, clip_info *ci)
{
    char out[16384], err[4096], prefix[2048], cmd[600];
    snprintf(prefix, sizeof prefix, "env -u T2S_CLIP %s", env);
    snprintf(cmd, sizeof cmd, "info --json %s", args ? args : "");
    int rc = tu_run_tool_out(prefix, cmd, out, sizeof out, err, sizeof err);
    if (rc != 0) fail_msg("info failed (%d): %s", rc, err);
    cJSON *j = cJSON_Parse(out);
    if (!j) fail_msg("info --json is not JSON: %.300s", out);
    const cJSON *c = cJSON_GetObjectItem(j, "clip");
    if (!c) fail_msg("info --json has no \"clip\" object");
    memset(ci, 0, sizeof *ci);
    ci->found = cJSON_IsTrue(cJSON_GetObjectItem(c, "found"));
    ci->usable = cJSON_IsTrue(cJSON_GetObjectItem(c, "usable"));
    const cJSON *v;
    if ((v = cJSON_GetObjectItem(c, "source")) && cJSON_IsString(v)) snprintf(ci->source, sizeof ci->source, "%s", v->valuestring);
    if ((v = cJSON_GetObjectItem(c, "dir")) && cJSON_IsString(v)) snprintf(ci->dir, sizeof ci->dir, "%s", v->valuestring);
    if ((v = cJSON_GetObjectItem(c, "problem")) && cJSON_IsString(v)) snprintf(ci->problem, sizeof ci->problem, "%s", v->valuestring);
    if ((v = cJSON_GetObjectItem(c, "default_dir")) && cJSON_IsString(v))
        snprintf(ci->default_dir, sizeof ci->default_dir, "%s", v->valuestring);
    cJSON_Delete(j);
}

static void info_text(const char *env, char *out, size_t n)
{
    char err[4096], prefix[2048];
    snprintf(prefix, sizeof prefix, "env -u T2S_CLIP %s", env);
    int rc = tu_run_tool_out(prefix, "info", out, n, err, sizeof err);
    if (rc != 0) fail_msg("info failed (%d): %s", rc, err);
}

/* A random tiny CLIP folder at dir; with_tokenizer copies the shared vocabulary into it
 * (returns 0 when the shared data is absent). */
static int make_clip(const char *dir, int with_tokenizer)
{
    clip_config cfg;
    clip_config_small(&cfg, 64, 2, 2, 64, 49408);
    assert_int_equal(clip_random_write(dir, &cfg, 5, CLIP_NAMING_HF, CLIP_DTYPE_F32), T2S_OK);
    if (!with_tokenizer) return 1;
    char vocab[700], cmd[2400];
    if (!tu_shared_data("clip_tokenizer/vocab.json", vocab, sizeof vocab)) return 0;
    char src[700];
    t2s_path_dirname(src, sizeof src, vocab);
    snprintf(cmd, sizeof cmd, "cp '%s/vocab.json' '%s/merges.txt' '%s/'", src, src, dir);
    assert_int_equal(system(cmd), 0);
    return 1;
}

static void test_no_default_folder(void **state)
{
    char env[1024], want[1024], text[8192];
    snprintf(env, sizeof env, "XDG_DATA_HOME=%s/empty", tmp);
    snprintf(want, sizeof want, "%s/empty/text2scene/clip-vit-base-patch32", tmp);
    clip_info ci;
    info_json(env, NULL, &ci);
    assert_false(ci.found);
    assert_string_equal(ci.source, "none");
    assert_string_equal(ci.default_dir, want);
    info_text(env, text, sizeof text);
    if (!strstr(text, "CLIP weights: none") || !strstr(text, want) || !strstr(text, "tools/get-clip.sh"))
        fail_msg("info does not say that no weights were found and where to put them:\n%s", text);
}

static void test_default_folder_found_and_order(void **state)
{
    char dflt[700], other[700], env[1024], text[8192];
    snprintf(dflt, sizeof dflt, "%s/xdg/text2scene/clip-vit-base-patch32", tmp);
    snprintf(other, sizeof other, "%s/other_clip", tmp);
    if (!make_clip(dflt, 1)) return; /* SKIP printed */
    make_clip(other, 1);
    snprintf(env, sizeof env, "XDG_DATA_HOME=%s/xdg", tmp);
    clip_info ci;
    info_json(env, NULL, &ci);
    assert_true(ci.found);
    if (!ci.usable) fail_msg("the random CLIP folder is reported unusable: %s", ci.problem);
    assert_string_equal(ci.source, "default");
    assert_string_equal(ci.dir, dflt);
    info_text(env, text, sizeof text);
    if (!strstr(text, dflt) || !strstr(text, "the default folder")) fail_msg("info does not name the default folder:\n%s", text);
    /* environment before the default folder, the flag before both, empty T2S_CLIP: none */
    char env2[2048], flag[800];
    snprintf(env2, sizeof env2, "%s T2S_CLIP=%s", env, other);
    info_json(env2, NULL, &ci);
    assert_string_equal(ci.source, "env");
    assert_string_equal(ci.dir, other);
    snprintf(flag, sizeof flag, "--clip %s", other);
    snprintf(env2, sizeof env2, "%s T2S_CLIP=%s/nonexistent", env, tmp);
    info_json(env2, flag, &ci);
    assert_string_equal(ci.source, "flag");
    assert_string_equal(ci.dir, other);
    snprintf(env2, sizeof env2, "%s T2S_CLIP=", env);
    info_json(env2, NULL, &ci);
    assert_false(ci.found);
    assert_string_equal(ci.source, "none");
}

static const char *small_scene(void)
{
    static char scene[700];
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    return scene;
}

static void test_stylize_uses_default_folder(void **state)
{
    char dflt[700], env[1024], args[3000], err[8192], out[700];
    snprintf(dflt, sizeof dflt, "%s/xdg/text2scene/clip-vit-base-patch32", tmp);
    if (!tu_shared_data("clip_tokenizer/vocab.json", out, sizeof out)) return; /* the folder of the previous test */
    snprintf(env, sizeof env, "env -u T2S_CLIP XDG_DATA_HOME=%s/xdg", tmp);
    snprintf(out, sizeof out, "%s/run_default", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s/assets/demo/target.png --style mid-century --preset tiny "
             "--stages structure --out %s", small_scene(), T2S_SOURCE_DIR, out);
    int rc = tu_run_tool(env, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize with the default CLIP folder failed (%d): %s", rc, err);
    if (!strstr(err, dflt) || !strstr(err, "the default folder")) fail_msg("stylize did not say it used %s:\n%s", dflt, err);
    assert_null(strstr(err, "text guidance is off"));
    cJSON *sum = tu_read_json(out, "summary.json");
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(sum, "clip")));
    cJSON_Delete(sum);
}

/* A default folder without model.safetensors (an interrupted download): info names the
 * problem; stylize names it too and runs colour-only. */
static void test_unusable_default_folder(void **state)
{
    char dflt[700], path[800], env[1024], args[3000], err[8192], out[700], text[8192];
    snprintf(dflt, sizeof dflt, "%s/broken_xdg/text2scene/clip-vit-base-patch32", tmp);
    make_clip(dflt, 0);
    snprintf(path, sizeof path, "%s/model.safetensors", dflt);
    assert_int_equal(remove(path), 0);
    snprintf(env, sizeof env, "XDG_DATA_HOME=%s/broken_xdg", tmp);
    clip_info ci;
    info_json(env, NULL, &ci);
    assert_true(ci.found);
    assert_false(ci.usable);
    assert_string_equal(ci.source, "default");
    if (!strstr(ci.problem, "model.safetensors")) fail_msg("info's problem does not name model.safetensors: %s", ci.problem);
    info_text(env, text, sizeof text);
    if (!strstr(text, "unusable") || !strstr(text, "model.safetensors")) fail_msg("info text does not say why:\n%s", text);
    char prefix[1100];
    snprintf(prefix, sizeof prefix, "env -u T2S_CLIP %s", env);
    snprintf(out, sizeof out, "%s/run_broken", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s/assets/demo/target.png --style mid-century --preset tiny "
             "--stages structure --out %s", small_scene(), T2S_SOURCE_DIR, out);
    int rc = tu_run_tool(prefix, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize with an unusable default folder failed (%d): %s", rc, err);
    if (!strstr(err, dflt) || !strstr(err, "unusable") || !strstr(err, "model.safetensors") ||
        !strstr(err, "text guidance is off"))
        fail_msg("stylize did not name the unusable default folder and go on colour-only:\n%s", err);
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_default_folder),
        cmocka_unit_test(test_default_folder_found_and_order),
        cmocka_unit_test(test_stylize_uses_default_folder),
        cmocka_unit_test(test_unusable_default_folder),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

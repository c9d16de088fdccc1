/* A device without fp16 (no shaderFloat16, no storageBuffer16BitAccess, no fp16 texel formats:
 * SwiftShader), forced on lavapipe with T2S_NO_FP16=1: the profile says so, nothing 16-bit is
 * enabled, CLIP runs with fp32 weights (the same numbers as without the override), and fp16
 * weights (clip --fp16, T2S_CLIP_FP16=1, stylize --clip-fp16) are refused with one line naming
 * the missing feature, exit 1, under both profile kinds. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "nn/clip_gpu.h"
#include "nn/clip_weights.h"
#include "nn/ops.h"
#include "testutil.h"

static char tmp[512], model[700];

static void test_profile_without_fp16(void **state)
{
    setenv("T2S_NO_FP16", "1", 1);
    for (int k = 0; k < 2; k++) {
        gpu_options opt = {.validate = 1, .profile = 0, .profile_kind = k ? "gpu" : "cpu"};
        gpu_ctx *g = NULL;
        assert_int_equal(gpu_create(&opt, &g), T2S_OK);
        const gpu_profile *p = gpu_get_profile(g);
        assert_true(p->fp16_forced_off);
        assert_false(p->fp16_arith || p->storage16 || p->texel_f16);
        assert_false(nn_gemm_f16_supported(p));
        const char *missing = nn_gemm_f16_missing(p);
        assert_non_null(missing);
        assert_non_null(strstr(missing, "storageBuffer16BitAccess"));
        if (model[0]) { /* the model loader refuses fp16 weights, and takes fp32 ones */
            clip_model *m = NULL;
            assert_int_equal(clip_model_load(model, &m), T2S_OK);
            clip_gpu *c = NULL;
            assert_int_equal(clip_gpu_load_ex(g, m, 1, &c), T2S_E_INPUT);
            assert_non_null(strstr(t2s_last_error(), "storageBuffer16BitAccess"));
            assert_null(strchr(t2s_last_error(), '\n'));
            assert_int_equal(clip_gpu_load_ex(g, m, 0, &c), T2S_OK);
            assert_false(clip_gpu_fp16(c));
            clip_gpu_free(c);
            clip_model_free(m);
        }
        assert_int_equal(gpu_validation_messages(g), 0);
        gpu_destroy(g);
    }
    unsetenv("T2S_NO_FP16");
}

/* the refusal: exit 1 and one line on stderr that names the feature */
static void check_refused(const char *env, const char *args)
{
    char err[8192];
    int rc = tu_run_tool(env, args, err, sizeof err);
    if (rc != 1) fail_msg("%s %s: exit %d, want 1: %s", env, args, rc, err);
    if (!strstr(err, "storageBuffer16BitAccess")) fail_msg("%s %s: the message names no feature: %s", env, args, err);
    int lines = 0;
    for (const char *c = err; *c; c++) lines += *c == '\n';
    if (lines != 1) fail_msg("%s %s: %d lines on stderr, want one: %s", env, args, lines, err);
}

static void test_tool_refuses_fp16_weights(void **state)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return; }
    if (!model[0]) { tu_skip_note(1, "no tiny CLIP model (shared vocabulary absent)"); return; }
    char args[4096];
    for (int k = 0; k < 2; k++) {
        const char *env = k ? "T2S_NO_FP16=1 T2S_PROFILE_KIND=gpu" : "T2S_NO_FP16=1";
        char env_fp16[128];
        snprintf(env_fp16, sizeof env_fp16, "%s T2S_CLIP_FP16=1", env);
        snprintf(args, sizeof args, "clip --model %s --text \"a wooden chair\" --fp16 --json >/dev/null", model);
        check_refused(env, args);
        snprintf(args, sizeof args, "clip --model %s --text \"a wooden chair\" --json >/dev/null", model);
        check_refused(env_fp16, args);
        snprintf(args, sizeof args,
                 "stylize %s/assets/demo/scene.json --target %s/assets/demo/target.png --style x --preset tiny --clip %s "
                 "--clip-fp16 --out %s/refused", T2S_SOURCE_DIR, T2S_SOURCE_DIR, model, tmp);
        check_refused(env, args);
    }
}

/* fp32 weights without fp16: the same embedding as on the device with its fp16 features */
static void test_fp32_weights_unchanged(void **state)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return; }
    if (!model[0]) { tu_skip_note(1, "no tiny CLIP model (shared vocabulary absent)"); return; }
    static char out[2][65536];
    char args[4096], err[4096];
    snprintf(args, sizeof args, "clip --model %s --text \"a wooden chair, mid-century style\" --json", model);
    for (int k = 0; k < 2; k++) {
        int rc = tu_run_tool_out(k ? "T2S_NO_FP16=1" : NULL, args, out[k], sizeof out[k], err, sizeof err);
        if (rc != 0) fail_msg("clip%s failed (%d): %s", k ? " with T2S_NO_FP16=1" : "", rc, err);
    }
    cJSON *j[2] = {cJSON_Parse(out[0]), cJSON_Parse(out[1])};
    assert_non_null(j[0]);
    assert_non_null(j[1]);
    assert_true(cJSON_IsFalse(cJSON_GetObjectItem(j[1], "fp16_weights")));
    char *e[2];
    for (int k = 0; k < 2; k++)
        e[k] = cJSON_PrintUnformatted(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(j[k], "texts"), 0),
                                                          "embedding"));
    assert_non_null(e[0]);
    assert_non_null(e[1]);
    assert_string_equal(e[0], e[1]);
    free(e[0]), free(e[1]);
    cJSON_Delete(j[0]), cJSON_Delete(j[1]);
    /* info says what it runs with */
    char info[16384];
    assert_int_equal(tu_run_tool_out("T2S_NO_FP16=1", "info", info, sizeof info, err, sizeof err), 0);
    assert_non_null(strstr(info, "storage16 no"));
    assert_non_null(strstr(info, "fp16 weights no"));
    assert_non_null(strstr(info, "T2S_NO_FP16"));
}

int main(void)
{
    tu_tmpdir(tmp, sizeof tmp);
    if (!tu_tiny_clip(tmp, model, sizeof model)) model[0] = 0;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_profile_without_fp16),
        cmocka_unit_test(test_tool_refuses_fp16_weights),
        cmocka_unit_test(test_fp32_weights_unchanged),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

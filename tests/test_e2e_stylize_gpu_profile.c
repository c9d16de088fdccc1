/* The GPU profile end to end: T2S_PROFILE_KIND=gpu makes lavapipe take every choice a discrete
 * GPU takes (shared-memory matmul tiles, the gemm attention, the generic LNSF ops, the direct
 * histogram kernels, CLIP's plain weight layout, device memory behind staging copies). A tiny
 * stylize of the demo (colour only) and of a small scene with a tiny random CLIP model (every
 * stage, displacement on) must land where the CPU profile's run lands:
 *  - the final L_hist (summary.json losses.hist_after) within 2 % of the CPU profile's;
 *  - renders/overview.png (grey before | stylized after, three poses) within a mean absolute
 *    difference of MAD_BOUND (sRGB values in [0, 1], over all pixels and channels).
 * Why those bounds: the two profiles do the same arithmetic in other orders (other matmul
 * tiles, histogram partials summed per chunk instead of contracted by a gemm), so the losses
 * differ in the last fp32 bits and the optimiser's path drifts a little from there; it must not
 * drift to another result. The stylization itself moves the overview by 0.11 (small scene) to
 * 0.16 (demo) (the after half against the before half; printed), so a drift of 0.02, an eighth
 * of that averaged over the whole image, would already be a visibly different result. Measured
 * on lavapipe: the final L_hist 3e-7 relative apart (demo), the overviews' MAD below 1e-5 (a few
 * 8-bit steps in a few pixels) for both scenes, though the scene.glb bytes differ. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "io/image.h"
#include "testutil.h"

#define HIST_REL_TOL 0.02
#define MAD_BOUND 0.02

static char tmp[512];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

static double hist_after(const char *dir)
{
    cJSON *sum = tu_read_json(dir, "summary.json");
    const cJSON *v = cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "hist_after");
    if (!cJSON_IsNumber(v)) fail_msg("%s/summary.json: no losses.hist_after", dir);
    double x = v->valuedouble;
    cJSON_Delete(sum);
    return x;
}

static t2s_image overview(const char *dir)
{
    char p[800];
    snprintf(p, sizeof p, "%s/renders/overview.png", dir);
    t2s_image img;
    if (t2s_image_load(p, &img) != T2S_OK) fail_msg("%s", t2s_last_error());
    return img;
}

/* Mean absolute RGB difference of a's and b's columns [x0, x0 + w) */
static double mad(const t2s_image *a, const t2s_image *b, uint32_t x0, uint32_t w)
{
    assert_int_equal(a->w, b->w);
    assert_int_equal(a->h, b->h);
    double s = 0;
    for (uint32_t y = 0; y < a->h; y++)
        for (uint32_t x = x0; x < x0 + w; x++)
            for (int k = 0; k < 3; k++) s += fabs(a->px[4 * ((size_t)y * a->w + x) + k] - b->px[4 * ((size_t)y * b->w + x) + k]);
    return s / ((double)a->h * w * 3);
}

/* The same stylize under each profile kind; compares the two results. */
static void compare_profiles(const char *what, const char *tag, const char *scene, const char *extra)
{
    char out[2][700], args[4096], err[4096];
    static const char *env[2] = {"T2S_PROFILE_KIND=cpu", "T2S_PROFILE_KIND=gpu"};
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/%s_%s", tmp, tag, k ? "gpu" : "cpu");
        snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 7 %s --out %s",
                 scene, target, extra, out[k]);
        int rc = tu_run_tool(env[k], args, err, sizeof err);
        if (rc != 0) fail_msg("%s: stylize with %s failed (%d): %s", what, env[k], rc, err);
    }
    double h[2] = {hist_after(out[0]), hist_after(out[1])};
    t2s_image o[2] = {overview(out[0]), overview(out[1])};
    uint32_t half = o[0].w / 2;
    double d_before = mad(&o[0], &o[1], 0, half), d_after = mad(&o[0], &o[1], half, half);
    double d_all = mad(&o[0], &o[1], 0, o[0].w);
    /* what the stylization itself changed: the cpu run's after half against its before half */
    double moved = 0;
    for (uint32_t y = 0; y < o[0].h; y++)
        for (uint32_t x = 0; x < half; x++)
            for (int k = 0; k < 3; k++)
                moved += fabs(o[0].px[4 * ((size_t)y * o[0].w + x + half) + k] - o[0].px[4 * ((size_t)y * o[0].w + x) + k]);
    moved /= (double)o[0].h * half * 3;
    double rel = fabs(h[1] - h[0]) / h[0];
    printf("%s: final L_hist cpu profile %.6f, gpu profile %.6f (%.3f %%); overview MAD %.5f (before %.5f, after %.5f); "
           "the stylization moved the overview by %.4f\n", what, h[0], h[1], 100 * rel, d_all, d_before, d_after, moved);
    if (rel > HIST_REL_TOL) fail_msg("%s: final L_hist differs by %.2f %% between the profiles (bound 2 %%)", what, 100 * rel);
    if (d_all > MAD_BOUND) fail_msg("%s: overview renders differ by MAD %.4f (bound %.3f)", what, d_all, MAD_BOUND);
    t2s_image_free(&o[0]);
    t2s_image_free(&o[1]);
}

static void test_info_says_forced(void **state)
{
    char out[16384], err[4096];
    assert_int_equal(tu_run_tool_out("T2S_PROFILE_KIND=gpu", "info", out, sizeof out, err, sizeof err), 0);
    if (!strstr(out, "profile: gpu (forced by T2S_PROFILE_KIND)")) fail_msg("info does not say the profile is forced: %s", out);
    assert_non_null(strstr(out, "kernels: shared-memory tiles"));
    assert_int_equal(tu_run_tool_out(NULL, "info", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, "(detected: the device type is"));
    assert_int_equal(tu_run_tool_out("T2S_PROFILE_KIND=fast", "info", out, sizeof out, err, sizeof err), 2);
    assert_non_null(strstr(err, "T2S_PROFILE_KIND=fast"));
}

static void test_demo_colour_only(void **state)
{
    compare_profiles("demo", "demo", T2S_SOURCE_DIR "/assets/demo/scene.json", "");
}

static void test_small_scene_random_clip(void **state)
{
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) { tu_skip_note(1, "no tiny CLIP model"); return; }
    char scene[600], json[4096], extra[1024];
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"},\n"
             "              {\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\", \"text\": \"a wooden chair\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    snprintf(extra, sizeof extra, "--displacement --clip %s", model);
    compare_profiles("small scene, random CLIP", "clip", scene, extra);
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return 77; }
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_info_says_forced),
        cmocka_unit_test(test_demo_colour_only),
        cmocka_unit_test(test_small_scene_random_clip),
    };
    const char *only = getenv("T2S_TEST_FILTER");
    if (only && *only) cmocka_set_test_filter(only);
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

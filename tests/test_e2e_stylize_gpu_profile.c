/* The GPU profile end to end: T2S_PROFILE_KIND=gpu makes lavapipe take every choice a discrete
 * GPU takes (shared-memory matmul tiles, the gemm attention, the generic LNSF ops, the direct
 * histogram kernels, CLIP's plain weight layout, device memory behind staging copies). A tiny
 * stylize of a small scene with a tiny random CLIP model (every stage, displacement on: every one
 * of those choices is taken) must land where the CPU profile's run lands:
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
 * 8-bit steps in a few pixels) for both scenes, though the scene.glb bytes differ. The demo's
 * colour-only run under both profiles was dropped from CI for time (it took the choices the small
 * scene takes, on more objects): with T2S_TEST_GPU_PROFILE_DEMO=1 the binary has that case too. */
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

/* The same stylize under each profile kind, both at once; compares the two results. */
static void compare_profiles(const char *what, const char *tag, const char *scene, const char *extra)
{
    char out[2][700], args[2][4096];
    static const char *const env[2] = {"T2S_PROFILE_KIND=cpu", "T2S_PROFILE_KIND=gpu"};
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/%s_%s", tmp, tag, k ? "gpu" : "cpu");
        snprintf(args[k], sizeof args[k], "stylize %s --target %s --style mid-century --preset tiny --seed 7 %s --out %s",
                 scene, target, extra, out[k]);
    }
    tu_run_tool_pair(what, env, (const char *const[2]){args[0], args[1]}, NULL, 0);
    double h[2] = {tu_run_hist_after(out[0]), tu_run_hist_after(out[1])};
    t2s_image o[2] = {tu_run_overview(out[0]), tu_run_overview(out[1])};
    assert_int_equal(o[0].w, o[1].w);
    uint32_t half = o[0].w / 2;
    double d_before = tu_image_mad(&o[0], 0, &o[1], 0, half), d_after = tu_image_mad(&o[0], half, &o[1], half, half);
    double d_all = tu_image_mad(&o[0], 0, &o[1], 0, o[0].w);
    /* what the stylization itself changed: the cpu run's after half against its before half */
    double moved = tu_image_mad(&o[0], half, &o[0], 0, half);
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
    char scene[600], extra[1024];
    tu_small_scene(tmp, scene, sizeof scene);
    snprintf(extra, sizeof extra, "--displacement --clip %s", model);
    compare_profiles("small scene, random CLIP", "clip", scene, extra);
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return 77; }
    tu_tmpdir(tmp, sizeof tmp);
    const char *demo = getenv("T2S_TEST_GPU_PROFILE_DEMO");
    const struct CMUnitTest all[] = {
        cmocka_unit_test(test_info_says_forced),
        cmocka_unit_test(test_small_scene_random_clip),
        cmocka_unit_test(test_demo_colour_only),
    };
    const char *only = getenv("T2S_TEST_FILTER");
    if (only && *only) cmocka_set_test_filter(only);
    int failed = tu_run_group(NULL, all, demo && strcmp(demo, "1") == 0 ? 3 : 2, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

/* The same tiny stylize on lavapipe and on a second Vulkan implementation (T2S_SECOND_ICD, an ICD
 * manifest; tools/test-swiftshader.sh sets it to SwiftShader's), colour-only (the demo) and with a
 * tiny random CLIP model through every stage: the final L_hist agrees within 2 % and the
 * overview (grey before | stylized after, sRGB in [0, 1]) within a mean absolute difference of
 * OVERVIEW_MAD. The two implementations round differently (fused multiply-adds, their own exp,
 * log, pow and sqrt), so bytes differ, but only where a last bit tips a decision: an edge sample
 * lands on the neighbouring triangle, a learned colour moves by a step; with CLIP guidance and
 * displacement such steps compound through the detail stage into colour shifts of a few 1/255
 * over whole parts. OVERVIEW_MAD = 0.02 (5/255 on average) allows that, and stays below what a
 * wrong kernel does (a lost carry or a visibility pass giving samples to the wrong triangle
 * repaints or moves whole surfaces).
 * In CI only the small scene runs (tools/test-swiftshader.sh runs this alone, after the whole
 * suite, and SwiftShader took 90 s for the demo's pair): it goes through every stage and kernel
 * the demo does, on fewer objects. T2S_TEST_SECOND_DEVICE_DEMO=1 adds the demo case.
 * Skips (77) where T2S_SECOND_ICD is unset or names no file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "testutil.h"
#include "io/image.h"

#define LHIST_REL_TOL 0.02
#define OVERVIEW_MAD 0.02 /* mean over every pixel and RGB channel of |a - b|, sRGB in [0, 1] */

static char tmp[512];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";
static const char *lavapipe_icd = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";

static int setup(void **state)
{
    if (!getenv("T2S_TOOL")) return -1;
    return tu_tmpdir(tmp, sizeof tmp) ? 0 : -1;
}

static int teardown(void **state)
{
    tu_rmtree(tmp);
    return 0;
}

static const char *second_icd(void)
{
    const char *icd = getenv("T2S_SECOND_ICD");
    if (!icd || !*icd || access(icd, R_OK)) {
        tu_skip_note(0, "T2S_SECOND_ICD names no ICD manifest (tools/test-swiftshader.sh sets it)");
        return NULL;
    }
    if (access(lavapipe_icd, R_OK)) {
        tu_skip_note(0, "lavapipe's ICD manifest %s is absent", lavapipe_icd);
        return NULL;
    }
    return icd;
}

/* args on lavapipe and on the second device at once (each with its own empty cache), then compare */
static void compare(const char *name, const char *args, const char *icd)
{
    char out[2][700], env[2][2000], a[2][4096], err[2][8192];
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/%s_%s", tmp, name, k ? "second" : "lavapipe");
        snprintf(env[k], sizeof env[k], "VK_ICD_FILENAMES=%s VK_DRIVER_FILES=%s XDG_CACHE_HOME=%s/cache_%s_%d XDG_DATA_HOME=%s/data",
                 k ? icd : lavapipe_icd, k ? icd : lavapipe_icd, tmp, name, k, tmp);
        snprintf(a[k], sizeof a[k], "%s --seed 7 --out %s", args, out[k]);
    }
    tu_run_tool_pair(name, (const char *const[2]){env[0], env[1]}, (const char *const[2]){a[0], a[1]},
                     (char *const[2]){err[0], err[1]}, sizeof err[0]);
    for (int k = 0; k < 2; k++)
        if (strstr(err[k], "vulkan validation")) fail_msg("%s on %s: validation messages: %s", name, k ? icd : "lavapipe", err[k]);
    double h0 = tu_run_hist_after(out[0]), h1 = tu_run_hist_after(out[1]), mad = tu_overview_mad(out[0], out[1]);
    double rel = fabs(h1 - h0) / h0;
    printf("%s: L_hist lavapipe %.6f, second device %.6f (%.3f %%); overview mean |difference| %.5f\n", name, h0, h1,
           100 * rel, mad);
    if (rel > LHIST_REL_TOL) fail_msg("%s: final L_hist differs by %.2f %% (> %.0f %%)", name, 100 * rel, 100 * LHIST_REL_TOL);
    if (mad > OVERVIEW_MAD) fail_msg("%s: overview mean absolute difference %.4f > %.4f", name, mad, OVERVIEW_MAD);
}

static void test_demo_colour_only(void **state)
{
    const char *icd = second_icd();
    if (!icd) skip();
    char args[2048];
    snprintf(args, sizeof args, "stylize %s/assets/demo/scene.json --target %s --style mid-century --preset tiny",
             T2S_SOURCE_DIR, target);
    compare("demo", args, icd);
}

static void test_tiny_random_clip(void **state)
{
    const char *icd = second_icd();
    if (!icd) skip();
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char scene[600], args[4096];
    tu_small_scene(tmp, scene, sizeof scene);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --displacement --clip %s", scene,
             target, model);
    compare("clip", args, icd);
}

int main(void)
{
    const char *demo = getenv("T2S_TEST_SECOND_DEVICE_DEMO");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tiny_random_clip),
        cmocka_unit_test(test_demo_colour_only),
    };
    return tu_exit(tu_run_group(NULL, tests, demo && !strcmp(demo, "1") ? 2 : 1, setup, teardown));
}

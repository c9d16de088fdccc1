/* A whole stylize on the kernels for devices without 64-bit integers or 64-bit atomics
 * (T2S_NO_INT64=1: the fixed-point scatters on 32-bit word pairs, the visibility in a depth pass
 * and an id pass) writes the same scene.glb bytes as on the 64-bit kernels, colour-only (the
 * demo at the tiny preset) and with a tiny random CLIP model through every stage (displacement
 * on: the position gradients and the augmentation backward too). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "core/fs.h"

static char tmp[512];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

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

static void *slurp(const char *dir, const char *rel, size_t *size)
{
    char path[900];
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    char *data = NULL;
    if (t2s_read_file(path, &data, size) != T2S_OK) fail_msg("cannot read %s", path);
    return data;
}

/* stylize args into tmp/<name>_64 and tmp/<name>_32, each with its own empty cache (segmentations
 * and pipelines from one run must not serve the other); the two scene.glb must be equal */
static void same_bytes(const char *name, const char *args)
{
    char out[2][700], env[1600], a[4096], err[4096];
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/%s_%s", tmp, name, k ? "32" : "64");
        snprintf(env, sizeof env, "XDG_CACHE_HOME=%s/cache_%s_%d XDG_DATA_HOME=%s/data %s", tmp, name, k, tmp,
                 k ? "T2S_NO_INT64=1" : "T2S_NO_INT64=0");
        snprintf(a, sizeof a, "%s --seed 7 --out %s", args, out[k]);
        int rc = tu_run_tool(env, a, err, sizeof err);
        if (rc != 0) fail_msg("%s (%s): stylize failed (%d): %s", name, k ? "T2S_NO_INT64=1" : "64-bit kernels", rc, err);
        if (strstr(err, "vulkan validation")) fail_msg("%s: validation messages: %s", name, err);
    }
    size_t n0, n1;
    char *g0 = slurp(out[0], "scene.glb", &n0), *g1 = slurp(out[1], "scene.glb", &n1);
    if (n0 != n1 || memcmp(g0, g1, n0)) fail_msg("%s: scene.glb differs between the 64-bit and the 32-bit kernels", name);
    free(g0), free(g1);
}

static void test_demo_colour_only(void **state)
{
    char args[2048];
    snprintf(args, sizeof args, "stylize %s/assets/demo/scene.json --target %s --style mid-century --preset tiny",
             T2S_SOURCE_DIR, target);
    same_bytes("demo", args);
}

static void test_tiny_random_clip(void **state)
{
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char scene[600], args[4096];
    tu_small_scene(tmp, scene, sizeof scene);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --displacement --clip %s", scene,
             target, model);
    same_bytes("clip", args);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_demo_colour_only),
        cmocka_unit_test(test_tiny_random_clip),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

/* Device limits forced small (T2S_MAX_STORAGE_RANGE, T2S_MAX_WORKGROUP_COUNT: src/gpu/device.c):
 * every plan that splits work at a limit (view groups, histogram passes and windows, material
 * batches, dispatches whose x spills into y or z) splits, and the result is the one the unforced
 * run gives, to the byte: the splits cut along independent work (views, pixels, chunks reduced in
 * slot order, elements) and never change a summation order. docs/requirements.md lists them.
 *  - `render` of the demo room, 3 views of 256 px at supersampling 2: 4 MiB of samples per view,
 *    so a 4 MiB binding takes one view at a time; and the same at 512 px, which no split covers
 *    (one view is not tiled), fails with exit 1 naming the limit and what to change;
 *  - a tiny stylize of the demo, colour only, at 4 MiB;
 *  - a tiny stylize of the small scene with the tiny random CLIP model and displacement, at
 *    16 MiB: the model's token embedding (49408 x 64 fp32, 12 MiB) is one binding, as ViT-B/32's
 *    96.5 MiB one is within the 128 MiB every device binds.
 * 1024 workgroups per dimension: 64 times under the 65535 Vulkan guarantees, and enough for the
 * 2D and 3D kernels, which take image rows (up to 512 samples here), views and batch images in y
 * and z unsplit. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#define FORCED "T2S_MAX_WORKGROUP_COUNT=1024 T2S_MAX_STORAGE_RANGE="

static char tmp[512];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc(len > 0 ? (size_t)len : 1);
    assert_non_null(b);
    *n = fread(b, 1, (size_t)len, f);
    fclose(f);
    return b;
}

/* dir_a/rel and dir_b/rel hold the same bytes */
static void assert_same_file(const char *dir_a, const char *dir_b, const char *rel)
{
    char pa[1024], pb[1024];
    snprintf(pa, sizeof pa, "%s/%s", dir_a, rel);
    snprintf(pb, sizeof pb, "%s/%s", dir_b, rel);
    size_t na, nb;
    unsigned char *a = slurp(pa, &na), *b = slurp(pb, &nb);
    int same = na == nb && memcmp(a, b, na) == 0;
    free(a);
    free(b);
    if (!same) fail_msg("%s differs between the unforced and the forced run (%zu vs %zu bytes)", rel, na, nb);
}

static void test_render_forced(void **state)
{
    char out[2][700], args[2][2048], err[4096];
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/render_%d", tmp, k);
        snprintf(args[k], sizeof args[k], "render %s --views 3 --size 256 --ss 2 --bg noise --out %s >/dev/null", demo, out[k]);
    }
    tu_run_tool_pair("render", (const char *const[2]){NULL, FORCED "4M"}, (const char *const[2]){args[0], args[1]}, NULL, 0);
    for (int v = 0; v < 3; v++) {
        char rel[64];
        snprintf(rel, sizeof rel, "view_%02d.png", v);
        assert_same_file(out[0], out[1], rel);
    }
    /* 512 px at supersampling 2: 16 MiB of samples for one view, more than the forced binding */
    snprintf(args[0], sizeof args[0], "render %s --views 1 --size 512 --ss 2 --out %s/render_big >/dev/null", demo, tmp);
    assert_int_equal(tu_run_tool(FORCED "4M", args[0], err, sizeof err), 1);
    if (!strstr(err, "maxStorageBufferRange 4 MiB") || !strstr(err, "supersampling"))
        fail_msg("the refusal does not name the limit and the setting: %s", err);
    if (strchr(err, '\n') != strrchr(err, '\n')) fail_msg("the refusal is more than one line: %s", err);
}

/* One stylize unforced and forced, both at once; the stylized scene, the overview and the final L_hist agree to the byte. */
static void compare_forced(const char *what, const char *tag, const char *scene, const char *extra, const char *range)
{
    char out[2][700], args[2][4096], env[128];
    snprintf(env, sizeof env, FORCED "%s", range);
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/%s_%d", tmp, tag, k);
        snprintf(args[k], sizeof args[k], "stylize %s --target %s --style mid-century --preset tiny --seed 7 %s --out %s",
                 scene, target, extra, out[k]);
    }
    tu_run_tool_pair(what, (const char *const[2]){NULL, env}, (const char *const[2]){args[0], args[1]}, NULL, 0);
    double h[2] = {tu_run_hist_after(out[0]), tu_run_hist_after(out[1])};
    printf("%s: final L_hist unforced %.9g, forced (%s) %.9g\n", what, h[0], env, h[1]);
    if (h[0] != h[1]) fail_msg("%s: the final L_hist differs (%.9g vs %.9g)", what, h[0], h[1]);
    assert_same_file(out[0], out[1], "scene.glb");
    assert_same_file(out[0], out[1], "renders/overview.png");
}

static void test_demo_colour_only(void **state)
{
    compare_forced("demo", "demo", demo, "", "4M");
}

static void test_small_scene_random_clip(void **state)
{
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) { tu_skip_note(1, "no tiny CLIP model"); return; }
    char scene[600], extra[1024];
    tu_small_scene(tmp, scene, sizeof scene);
    snprintf(extra, sizeof extra, "--displacement --clip %s", model);
    compare_forced("small scene, random CLIP", "clip", scene, extra, "16M");
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return 77; }
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_render_forced),
        cmocka_unit_test(test_demo_colour_only),
        cmocka_unit_test(test_small_scene_random_clip),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

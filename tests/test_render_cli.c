/* `text2scene render` end to end (the tool from T2S_TOOL): a coloured OFF mesh to PNGs, each
 * look, exit codes for bad usage (2) and bad input (1, nothing written). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "testutil.h"
#include "io/image.h"

/* `text2scene render args`, its output discarded; the exit code. */
static int run(const char *args)
{
    char cmd[2200];
    snprintf(cmd, sizeof cmd, "render %s >/dev/null", args);
    return tu_run_tool(NULL, cmd, NULL, 0);
}

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

static void test_render_cli(void **state)
{
    const char *tool = tu_tool();
    if (!tool) skip();
    char dir[512], mesh[600], out[700], png[800];
    tu_tmpdir(dir, sizeof dir);
    snprintf(mesh, sizeof mesh, "%s/tetra.off", dir);
    /* a coloured tetrahedron, two face groups via colours */
    tu_write_text(mesh, "COFF\n4 4 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n0 0 1 255 255 0 255\n"
                        "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
    char args[2048];
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(args, sizeof args, "%s --out %s --views 3 --size 64 --look vertex --bg checker", mesh, out);
    assert_int_equal(run(args), 0);
    snprintf(png, sizeof png, "%s/view_00_front.png", out);
    assert_true(exists(png));
    t2s_image im;
    assert_int_equal(t2s_image_load(png, &im), T2S_OK);
    assert_int_equal(im.w, 64);
    /* the mesh is in the middle: the centre pixel is not the checker background */
    const float *c = im.px + 4 * (32 * 64 + 32);
    float lo = c[0] < c[1] ? c[0] : c[1], hi = c[0] > c[1] ? c[0] : c[1];
    assert_true(hi - lo > 0.05f || c[2] > 0.3f);
    t2s_image_free(&im);
    snprintf(args, sizeof args, "%s --out %s/seg --views 2 --size 48 --look segments", mesh, dir);
    assert_int_equal(run(args), 0);
    /* usage errors: 2 */
    snprintf(args, sizeof args, "%s --out %s/x --look shiny", mesh, dir);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "%s", mesh);
    assert_int_equal(run(args), 2);
    /* bad input: 1, and no images */
    snprintf(args, sizeof args, "%s/missing.obj --out %s/bad", dir, dir);
    assert_int_equal(run(args), 1);
    snprintf(png, sizeof png, "%s/bad/view_00_front.png", dir);
    assert_false(exists(png));
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_render_cli)};
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

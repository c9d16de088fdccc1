/* `text2scene segment` and `text2scene segeval` end to end (the tool from T2S_TOOL) on a
 * Princeton benchmark cup from the shared data folder (skips clearly when it is absent):
 * labels per input face, a seg.glb that the Khronos glTF Validator accepts (when node and the
 * validator are installed), a cached second run, a Rand-index error against the humans, and the
 * error paths: one line on stderr and exit 1 for bad input, exit 2 for bad usage, --help. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>
#include <math.h>
#include <unistd.h>

#include "core/fs.h"
#include "geom/segeval.h"
#include "io/off.h"

static char g_dir[512];
static char g_tool[1024];

static int exists(const char *p) { struct stat st; return stat(p, &st) == 0; }

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(g_dir, sizeof g_dir);
    const char *t = tu_tool();
    snprintf(g_tool, sizeof g_tool, "%s", t ? t : "");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    tu_rmtree(g_dir);
    return 0;
}

/* Runs the tool with `args`; its stdout and stderr land in g_out and g_err. */
static char g_out[65536], g_err[65536];
static int run_tool(const char *args) { return tu_run_tool_out(NULL, args, g_out, sizeof g_out, g_err, sizeof g_err); }

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

/* stderr holds exactly one line that mentions `needle` */
static void assert_one_error_line(const char *needle)
{
    const char *e = g_err;
    if (count_lines(e) != 1 || !strstr(e, needle)) fail_msg("expected one error line naming '%s', got:\n%s", needle, e);
}

static void test_segment_and_segeval(void **state)
{
    (void)state;
    char mesh[1024], human[1024], args[6144], glb[600], labels[600];
    if (!*g_tool) { skip(); return; } /* tu_tool said why */
    if (!tu_shared_data("segbench/off/22.off", mesh, sizeof mesh) ||
        !tu_shared_data("segbench/seg/22", human, sizeof human)) {
        tu_skip_note(0, "shared data segbench/ absent (T2S_SHARED_DATA)");
        skip();
        return;
    }
    t2s_mesh m;
    assert_int_equal(t2s_off_load(mesh, &m), T2S_OK);
    snprintf(glb, sizeof glb, "%s/seg.glb", g_dir);
    snprintf(labels, sizeof labels, "%s/labels.txt", g_dir);
    for (int pass = 0; pass < 2; pass++) { /* the second run comes from the cache */
        snprintf(args, sizeof args, "segment '%s' --levels 1 --out '%s' --faces-out '%s' --json", mesh, glb, labels);
        assert_int_equal(run_tool(args), 0);
        const char *out = g_out;
        printf("segment: %s", out);
        cJSON *j = cJSON_Parse(out);
        assert_non_null(j);
        assert_true(cJSON_GetNumberValue(cJSON_GetObjectItem(j, "segments")) >= 1);
        assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetObjectItem(j, "faces")), (int)m.nf);
        if (pass) assert_true(cJSON_IsTrue(cJSON_GetObjectItem(j, "cached")));
        cJSON_Delete(j);
    }
    /* one label per input face */
    uint32_t *l = NULL;
    assert_int_equal(t2s_read_labels(labels, m.nf, &l), T2S_OK);
    uint32_t maxl = 0;
    for (uint32_t f = 0; f < m.nf; f++) if (l[f] > maxl) maxl = l[f];
    assert_true(maxl >= 1 && maxl < 64); /* a cup has a handle: at least two segments, not dust */
    free(l);
    tu_validate_gltf(glb);

    snprintf(args, sizeof args, "segeval --mesh '%s' --labels '%s' --human '%s' --json", mesh, labels, human);
    assert_int_equal(run_tool(args), 0);
    const char *out = g_out;
    printf("segeval: %s", out);
    cJSON *j = cJSON_Parse(out);
    if (!j) fail_msg("segeval --json is not JSON: %s", out);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(j, "mesh")), mesh);
    assert_true(cJSON_GetNumberValue(cJSON_GetObjectItem(j, "humans")) >= 2);
    assert_true(cJSON_GetNumberValue(cJSON_GetObjectItem(j, "segments")) >= 2);
    double e = cJSON_GetNumberValue(cJSON_GetObjectItem(j, "rand_index_error"));
    /* the coarse level on a cup: close to the humans (mean human-vs-human error about 0.11) */
    assert_true(e >= 0 && e < 0.3);
    assert_true(cJSON_GetNumberValue(cJSON_GetObjectItem(j, "min")) <= e && e <= cJSON_GetNumberValue(cJSON_GetObjectItem(j, "max")));
    const char *unit_keys[] = {"asa", "boundary_recall", "oracle_part_recovery"};
    for (int k = 0; k < 3; k++) {
        const double v = cJSON_GetNumberValue(cJSON_GetObjectItem(j, unit_keys[k]));
        if (!(v >= 0 && v <= 1)) fail_msg("segeval --json: %s = %g, not in [0, 1]", unit_keys[k], v);
    }
    cJSON_Delete(j);

    /* --benchmark --json over a one-mesh benchmark folder (links into the shared data) */
    char bench[600], link[700];
    snprintf(bench, sizeof bench, "%s/bench", g_dir);
    snprintf(link, sizeof link, "%s/off", bench);
    assert_int_equal(t2s_mkdir_p(link), T2S_OK);
    snprintf(link, sizeof link, "%s/seg", bench);
    assert_int_equal(t2s_mkdir_p(link), T2S_OK);
    snprintf(link, sizeof link, "%s/off/22.off", bench);
    assert_int_equal(symlink(mesh, link), 0);
    snprintf(link, sizeof link, "%s/seg/22", bench);
    assert_int_equal(symlink(human, link), 0);
    snprintf(args, sizeof args, "segeval --benchmark '%s' --levels 1 --humans --json", bench);
    assert_int_equal(run_tool(args), 0);
    printf("segeval --benchmark: %s", g_out);
    j = cJSON_Parse(g_out);
    if (!j) fail_msg("segeval --benchmark --json is not JSON: %s", g_out);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(j, "method")), "katz");
    assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetObjectItem(j, "levels")), 1);
    const cJSON *rows = cJSON_GetObjectItem(j, "meshes");
    assert_int_equal(cJSON_GetArraySize(rows), 2); /* the segmenter's row and the humans' */
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetArrayItem(rows, 0), "mesh")), "22");
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetArrayItem(rows, 1), "mesh")), "22 humans");
    assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetObjectItem(cJSON_GetArrayItem(rows, 0), "faces")), (int)m.nf);
    /* one mesh: the mean is that mesh's row, and the same scores as the single-mesh command */
    const cJSON *mean = cJSON_GetObjectItem(j, "mean");
    assert_true(fabs(cJSON_GetNumberValue(cJSON_GetObjectItem(mean, "rand_index_error")) - e) < 1e-9);
    assert_true(fabs(cJSON_GetNumberValue(cJSON_GetObjectItem(mean, "rand_index_error")) -
                     cJSON_GetNumberValue(cJSON_GetObjectItem(cJSON_GetArrayItem(rows, 0), "rand_index_error"))) < 1e-12);
    cJSON_Delete(j);

    /* bad input: exit 1, one line naming the file; no output left behind */
    char missing[600], bad[600], outf[600];
    snprintf(missing, sizeof missing, "%s/missing.off", g_dir);
    snprintf(outf, sizeof outf, "%s/never.txt", g_dir);
    snprintf(args, sizeof args, "segment '%s' --faces-out '%s'", missing, outf);
    assert_int_equal(run_tool(args), 1);
    assert_one_error_line("missing.off");
    assert_false(exists(outf));
    snprintf(bad, sizeof bad, "%s/short.txt", g_dir);
    tu_write_text(bad, "0\n1\n2\n");
    snprintf(args, sizeof args, "segeval --mesh '%s' --labels '%s' --human '%s'", mesh, bad, human);
    assert_int_equal(run_tool(args), 1);
    assert_one_error_line("short.txt");
    snprintf(args, sizeof args, "segeval --mesh '%s' --labels '%s' --human '%s'", mesh, labels, g_dir);
    assert_int_equal(run_tool(args), 1); /* no .seg files there */
    assert_one_error_line(g_dir);

    /* bad usage: exit 2 */
    snprintf(args, sizeof args, "segment '%s' --method nope", mesh);
    assert_int_equal(run_tool(args), 2);
    snprintf(args, sizeof args, "segment '%s' --levels 0", mesh);
    assert_int_equal(run_tool(args), 2);
    assert_int_equal(run_tool("segment"), 2);
    snprintf(args, sizeof args, "segeval --mesh '%s'", mesh);
    assert_int_equal(run_tool(args), 2);
    assert_int_equal(run_tool("segment --bogus x.off"), 2);
    /* --help */
    assert_int_equal(run_tool("segment --help"), 0);
    assert_non_null(strstr(g_out, "usage: text2scene segment"));
    assert_int_equal(run_tool("segeval --help"), 0);
    assert_non_null(strstr(g_out, "usage: text2scene segeval"));
    t2s_mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_segment_and_segeval),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

/* `text2scene segment` and `text2scene segeval` end to end (the tool from T2S_TOOL) on a
 * Princeton benchmark cup from the shared data folder (skips clearly when it is absent):
 * labels per input face, a seg.glb that the Khronos glTF Validator accepts (when node and the
 * validator are installed), a cached second run, a Rand-index error against the humans, and the
 * error paths: one line on stderr and exit 1 for bad input, exit 2 for bad usage, --help. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "geom/segeval.h"
#include "io/off.h"

static char g_dir[512];
static char g_tool[1024];

static int exists(const char *p) { struct stat st; return stat(p, &st) == 0; }

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(g_dir, sizeof g_dir);
    const char *t = getenv("T2S_TOOL");
    snprintf(g_tool, sizeof g_tool, "%s", t && *t ? t : "");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    if (system(cmd)) {}
    return 0;
}

/* Runs the tool with `args`; stdout and stderr land in g_dir/out.txt and g_dir/err.txt. */
static int run_tool(const char *args)
{
    char cmd[16384];
    snprintf(cmd, sizeof cmd, "'%s' %s >'%s/out.txt' 2>'%s/err.txt'", g_tool, args, g_dir, g_dir);
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static char *slurp(const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    size_t got = fread(s, 1, (size_t)n, f);
    s[got] = 0;
    fclose(f);
    return s;
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

/* stderr holds exactly one line that mentions `needle` */
static void assert_one_error_line(const char *needle)
{
    char *e = slurp("err.txt");
    assert_non_null(e);
    if (count_lines(e) != 1 || !strstr(e, needle)) fail_msg("expected one error line naming '%s', got:\n%s", needle, e);
    free(e);
}

/* 1: valid, 0: validator absent (SKIP printed once); fails the test on validation errors. */
static int validate(const char *file)
{
    static int warned;
    char mod[1024] = "", cmd[3072];
    const char *np = getenv("NODE_PATH"), *bd = getenv("T2S_BUILD_DIR");
    char script[1024];
    snprintf(script, sizeof script, "%s/tools/validate-gltf.js", T2S_SOURCE_DIR);
    if (np && *np) snprintf(mod, sizeof mod, "%s/gltf-validator", np);
    if (!*mod || !exists(mod)) snprintf(mod, sizeof mod, "%s/node/node_modules/gltf-validator", bd ? bd : "");
    if (!exists(mod)) snprintf(mod, sizeof mod, "%s/build/node/node_modules/gltf-validator", T2S_SOURCE_DIR);
    if (!exists(script) || system("command -v node >/dev/null 2>&1") != 0 || !exists(mod)) {
        if (!warned++) printf("SKIP: glTF validation of seg.glb (node, gltf-validator or tools/validate-gltf.js absent)\n");
        return 0;
    }
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", mod);
    *strrchr(dir, '/') = 0;
    snprintf(cmd, sizeof cmd, "NODE_PATH='%s' node '%s' '%s'", dir, script, file);
    int rc = system(cmd);
    if (rc != 0) fail_msg("glTF validator reports errors for %s (rc %d)", file, rc);
    return 1;
}

static void test_segment_and_segeval(void **state)
{
    (void)state;
    char mesh[1024], human[1024], args[6144], glb[600], labels[600];
    if (!*g_tool) { printf("SKIP: T2S_TOOL not set (run under ctest)\n"); skip(); return; }
    if (!tu_shared_data("segbench/off/22.off", mesh, sizeof mesh) ||
        !tu_shared_data("segbench/seg/22", human, sizeof human)) {
        printf("SKIP: shared data segbench/ absent (T2S_SHARED_DATA)\n");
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
        char *out = slurp("out.txt");
        assert_non_null(out);
        printf("segment: %s", out);
        assert_non_null(strstr(out, "\"segments\": "));
        assert_non_null(strstr(out, pass ? "\"cached\": true" : "\"faces\": "));
        free(out);
    }
    /* one label per input face */
    uint32_t *l = NULL;
    assert_int_equal(t2s_read_labels(labels, m.nf, &l), T2S_OK);
    uint32_t maxl = 0;
    for (uint32_t f = 0; f < m.nf; f++) if (l[f] > maxl) maxl = l[f];
    assert_true(maxl >= 1 && maxl < 64); /* a cup has a handle: at least two segments, not dust */
    free(l);
    validate(glb);

    snprintf(args, sizeof args, "segeval --mesh '%s' --labels '%s' --human '%s' --json", mesh, labels, human);
    assert_int_equal(run_tool(args), 0);
    char *out = slurp("out.txt");
    printf("segeval: %s", out);
    const char *p = strstr(out, "\"rand_index_error\": ");
    assert_non_null(p);
    double e = atof(p + strlen("\"rand_index_error\": "));
    /* the coarse level on a cup: close to the humans (mean human-vs-human error about 0.11) */
    assert_true(e >= 0 && e < 0.3);
    free(out);

    /* bad input: exit 1, one line naming the file; no output left behind */
    char missing[600], bad[600], outf[600];
    snprintf(missing, sizeof missing, "%s/missing.off", g_dir);
    snprintf(outf, sizeof outf, "%s/never.txt", g_dir);
    snprintf(args, sizeof args, "segment '%s' --faces-out '%s'", missing, outf);
    assert_int_equal(run_tool(args), 1);
    assert_one_error_line("missing.off");
    assert_false(exists(outf));
    snprintf(bad, sizeof bad, "%s/short.txt", g_dir);
    FILE *f = fopen(bad, "w");
    fprintf(f, "0\n1\n2\n");
    fclose(f);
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
    out = slurp("out.txt");
    assert_non_null(strstr(out, "usage: text2scene segment"));
    free(out);
    assert_int_equal(run_tool("segeval --help"), 0);
    out = slurp("out.txt");
    assert_non_null(strstr(out, "usage: text2scene segeval"));
    free(out);
    t2s_mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_segment_and_segeval),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}

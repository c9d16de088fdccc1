/* The report's 3D view in a real browser: stylize the demo bedroom (tiny preset, CLIP off), open
 * report.html in headless Chromium with WebGL on SwiftShader and take a --screenshot. The view
 * fails when the page logs an error (it marks console.error, uncaught exceptions and failed
 * loads with "T2S-ERROR", because Chromium logs every console level alike), when the viewer
 * never says it drew, or when its canvas is blank (too few pixels unlike the background). The
 * grey look (report.html#before) must be grey and the stylized look colourful. A copy of the
 * output with a corrupt scene.glb.js must fail the same check, so the check can fail. The
 * structure's normal maps must change the shaded pixels (report.html#flat drops them).
 * Chromium or the viewer bundle absent: skipped (exit 77) with a SKIP line; under CI=true that
 * is a failure instead. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512];
static char out_dir[700];

static int file_ok(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

/* What one screenshot run of the page showed. */
typedef struct page_result {
    char error[512];      /* first problem found, "" when the view is good */
    int ready;            /* the viewer logged that it drew */
    int x, y, w, h;       /* canvas rectangle in screenshot pixels */
    double filled;        /* fraction of canvas pixels unlike the background */
    double colourful;     /* fraction of canvas pixels with chroma > 16/255 */
    int normal_maps;      /* meshes drawn with a normal map (the ready line's normal_maps=) */
} page_result;

/* sRGB 0..255 of the screenshot at (x, y). */
static void pixel(const t2s_image *im, int x, int y, int rgb[3])
{
    const float *p = im->px + 4 * ((size_t)y * im->w + (size_t)x);
    for (int k = 0; k < 3; k++) rgb[k] = (int)(p[k] * 255.0f + 0.5f);
}

static void measure_canvas(const char *shot, page_result *r)
{
    t2s_image im;
    if (t2s_image_load(shot, &im) != T2S_OK) {
        snprintf(r->error, sizeof r->error, "no screenshot: %s", t2s_last_error());
        return;
    }
    if (!im.srgb) fail_msg("%s: expected an sRGB PNG", shot);
    int x1 = r->x + r->w < (int)im.w ? r->x + r->w : (int)im.w, y1 = r->y + r->h < (int)im.h ? r->y + r->h : (int)im.h;
    size_t n = 0, filled = 0, colourful = 0;
    for (int y = r->y + 2; y < y1 - 2; y++)
        for (int x = r->x + 2; x < x1 - 2; x++) {
            int c[3];
            pixel(&im, x, y, c);
            int lo = c[0], hi = c[0];
            for (int k = 1; k < 3; k++) lo = c[k] < lo ? c[k] : lo, hi = c[k] > hi ? c[k] : hi;
            /* backgrounds: the canvas's own #eeeeee (blank WebGL canvas and the scene's clear
             * colour) and the page's white */
            int bg = 1;
            for (int k = 0; k < 3; k++) bg &= abs(c[k] - 238) <= 6 || c[k] >= 250;
            n++;
            filled += !bg;
            colourful += hi - lo > 16;
        }
    t2s_image_free(&im);
    if (n < 10000) {
        snprintf(r->error, sizeof r->error, "canvas %dx%d at %d,%d is not on the screenshot", r->w, r->h, r->x, r->y);
        return;
    }
    r->filled = (double)filled / n;
    r->colourful = (double)colourful / n;
}

/* Open url in headless Chromium (WebGL through SwiftShader), screenshot into shot, and read the
 * console lines Chromium logged on stderr. */
static void view_page(const char *url, const char *shot, page_result *r)
{
    memset(r, 0, sizeof *r);
    char cmd[4096], log[700];
    snprintf(log, sizeof log, "%s/chromium.log", tmp);
    remove(shot);
    snprintf(cmd, sizeof cmd,
             "timeout 180 chromium --headless --no-sandbox --use-gl=angle --use-angle=swiftshader "
             "--enable-unsafe-swiftshader --disable-background-networking --disable-component-update --disable-sync "
             "--no-first-run --hide-scrollbars --user-data-dir=%s/chromium --window-size=1280,1000 "
             "--enable-logging=stderr --v=0 --screenshot=%s '%s' >/dev/null 2>%s",
             tmp, shot, url, log);
    int rc = system(cmd);
    char *text;
    size_t n;
    assert_int_equal(t2s_read_file(log, &text, &n), T2S_OK);
    /* Console lines: [pid:tid:time:INFO:CONSOLE:line] "message", source: url (line) */
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        char *m = strstr(line, ":CONSOLE");
        if (!m || !(m = strchr(m, '"'))) continue;
        m++;
        char *end = strstr(m, "\", source: ");
        if (end) *end = 0;
        printf("  console: %.300s\n", m);
        if (!r->error[0] && (!strncmp(m, "T2S-ERROR", 9) || !strncmp(m, "Uncaught", 8) || strstr(m, "WebGL")))
            snprintf(r->error, sizeof r->error, "page error: %.400s", m);
        if (!strncmp(m, "T2S-VIEWER ready", 16)) {
            r->ready = 1;
            const char *c = strstr(m, "canvas=");
            if (!c || sscanf(c, "canvas=%d,%d,%d,%d", &r->x, &r->y, &r->w, &r->h) != 4)
                snprintf(r->error, sizeof r->error, "ready line without the canvas rectangle: %.200s", m);
            const char *nm = strstr(m, "normal_maps=");
            r->normal_maps = nm ? atoi(nm + 12) : -1;
        }
    }
    free(text);
    if (r->error[0]) return;
    if (rc != 0) snprintf(r->error, sizeof r->error, "chromium exited with %d (see %.300s)", rc, log);
    else if (!r->ready) snprintf(r->error, sizeof r->error, "the viewer never said it drew the scene");
    else measure_canvas(shot, r);
    if (!r->error[0] && r->filled < 0.5)
        snprintf(r->error, sizeof r->error, "canvas nearly blank: %.1f%% of its pixels unlike the background", 100 * r->filled);
}

static void test_stylize_demo(void **state)
{
    char args[2048], err[4096];
    snprintf(out_dir, sizeof out_dir, "%s/demo", tmp);
    snprintf(args, sizeof args,
             "stylize %s/assets/demo/scene.json --target %s/assets/demo/target.png --style 'mid-century style' "
             "--preset tiny --seed 3 --out %s", T2S_SOURCE_DIR, T2S_SOURCE_DIR, out_dir);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize failed (%d): %s", rc, err);
    char p[900];
    static const char *files[] = {"viewer/t2s-viewer.js", "viewer/scene.glb.js", "scene.glb"};
    for (int i = 0; i < 3; i++) {
        snprintf(p, sizeof p, "%s/%s", out_dir, files[i]);
        if (!file_ok(p)) fail_msg("missing %s", p);
    }
    /* scene.glb.js holds all of scene.glb: 4/3 of its bytes as base64 plus the assignment */
    struct stat glb, js;
    snprintf(p, sizeof p, "%s/scene.glb", out_dir);
    stat(p, &glb);
    snprintf(p, sizeof p, "%s/viewer/scene.glb.js", out_dir);
    stat(p, &js);
    long want = (glb.st_size + 2) / 3 * 4;
    if (js.st_size < want || js.st_size > want + 64)
        fail_msg("scene.glb.js is %ld bytes for a %ld-byte glb (base64: %ld)", (long)js.st_size, (long)glb.st_size, want);
    char *html;
    size_t n;
    snprintf(p, sizeof p, "%s/report.html", out_dir);
    assert_int_equal(t2s_read_file(p, &html, &n), T2S_OK);
    assert_non_null(strstr(html, "data-t2s-viewer"));
    assert_null(strstr(html, "3D view not available"));
    free(html);
}

static void test_viewer_draws_both_looks(void **state)
{
    if (!out_dir[0]) fail_msg("no stylize output (previous test failed)");
    char url[900], shot[700];
    page_result after, before;
    snprintf(url, sizeof url, "file://%s/report.html", out_dir);
    snprintf(shot, sizeof shot, "%s/after.png", tmp);
    view_page(url, shot, &after);
    printf("after:  canvas %dx%d, %.1f%% drawn, %.1f%% colourful (%s)\n", after.w, after.h, 100 * after.filled,
           100 * after.colourful, shot);
    if (after.error[0]) fail_msg("stylized look: %s", after.error);
    snprintf(url, sizeof url, "file://%s/report.html#before", out_dir);
    snprintf(shot, sizeof shot, "%s/before.png", tmp);
    view_page(url, shot, &before);
    printf("before: canvas %dx%d, %.1f%% drawn, %.1f%% colourful (%s)\n", before.w, before.h, 100 * before.filled,
           100 * before.colourful, shot);
    if (before.error[0]) fail_msg("grey look: %s", before.error);
    if (before.colourful > 0.01) fail_msg("the grey look is not grey: %.1f%% colourful pixels", 100 * before.colourful);
    if (after.colourful < 0.2) fail_msg("the stylized look has few colours: %.1f%% colourful pixels", 100 * after.colourful);
}

/* Fraction of the canvas's pixels (inside a 2-pixel margin) that differ by more than 3/255 in
 * some channel between two screenshots of the same page. */
static double changed_fraction(const char *a_png, const char *b_png, const page_result *r)
{
    t2s_image a, b;
    if (t2s_image_load(a_png, &a) != T2S_OK || t2s_image_load(b_png, &b) != T2S_OK) fail_msg("%s", t2s_last_error());
    if (a.w != b.w || a.h != b.h) fail_msg("screenshots of different sizes");
    size_t n = 0, changed = 0;
    for (int y = r->y + 2; y < r->y + r->h - 2 && y < (int)a.h; y++)
        for (int x = r->x + 2; x < r->x + r->w - 2 && x < (int)a.w; x++) {
            int ca[3], cb[3], d = 0;
            pixel(&a, x, y, ca), pixel(&b, x, y, cb);
            for (int k = 0; k < 3; k++) d = abs(ca[k] - cb[k]) > d ? abs(ca[k] - cb[k]) : d;
            n++, changed += d > 3;
        }
    t2s_image_free(&a), t2s_image_free(&b);
    return n ? (double)changed / n : 0;
}

/* The structure's normal maps shade: the same view with them dropped (report.html#flat) differs
 * on a visible share of the canvas (the objects of the tiny run carry none: only the walls,
 * floor and ceiling can change). */
static void test_normal_maps_shade(void **state)
{
    if (!out_dir[0]) fail_msg("no stylize output (previous test failed)");
    char url[900], shot[700], flat_shot[700];
    page_result lit, flat;
    snprintf(url, sizeof url, "file://%s/report.html", out_dir);
    snprintf(shot, sizeof shot, "%s/after.png", tmp);
    view_page(url, shot, &lit);
    if (lit.error[0]) fail_msg("stylized look: %s", lit.error);
    snprintf(url, sizeof url, "file://%s/report.html#flat", out_dir);
    snprintf(flat_shot, sizeof flat_shot, "%s/flat.png", tmp);
    view_page(url, flat_shot, &flat);
    if (flat.error[0]) fail_msg("flat look: %s", flat.error);
    printf("normal maps: %d meshes with, %d in the flat view\n", lit.normal_maps, flat.normal_maps);
    if (lit.normal_maps < 1) fail_msg("no mesh of the stylized look has a normal map");
    if (flat.normal_maps != 0) fail_msg("report.html#flat still draws %d normal maps", flat.normal_maps);
    double f = changed_fraction(shot, flat_shot, &lit);
    printf("normal maps change %.1f%% of the canvas pixels\n", 100 * f);
    if (f < 0.02) fail_msg("the normal maps change only %.2f%% of the canvas pixels", 100 * f);
}

/* Negative control: the same check on a copy whose scene.glb.js holds bytes that are not a glb. */
static void test_broken_viewer_is_caught(void **state)
{
    if (!out_dir[0]) fail_msg("no stylize output (previous test failed)");
    char cmd[4096], broken[700], p[900], url[900], shot[700];
    snprintf(broken, sizeof broken, "%s/broken", tmp);
    assert_int_equal(tu_rmtree(broken), 0);
    snprintf(cmd, sizeof cmd, "cp -r '%s' '%s'", out_dir, broken);
    assert_int_equal(system(cmd), 0);
    snprintf(p, sizeof p, "%s/viewer/scene.glb.js", broken);
    tu_write_text(p, "window.T2S_SCENE_GLB=\"bm90IGEgZ2xiIGZpbGU=\";\n");
    snprintf(url, sizeof url, "file://%s/report.html", broken);
    snprintf(shot, sizeof shot, "%s/broken.png", tmp);
    page_result r;
    view_page(url, shot, &r);
    printf("broken copy: %s\n", r.error[0] ? r.error : "(no problem found)");
    if (!r.error[0]) fail_msg("a report whose scene.glb.js is not a glb passed the viewer check");
}

/* Prerequisites: 0 ready, 77 skip, 1 fail (CI=true makes an absent prerequisite a failure). */
static int prerequisites(void)
{
    const char *ci = getenv("CI");
    int strict = ci && !strcmp(ci, "true");
    char bundle[1024], why[1200] = "";
    const char *vd = getenv("T2S_VIEWER_DIR");
    if (vd && *vd) snprintf(bundle, sizeof bundle, "%s/t2s-viewer.js", vd);
    else snprintf(bundle, sizeof bundle, "%s/viewer/t2s-viewer.js", getenv("T2S_BUILD_DIR") ? getenv("T2S_BUILD_DIR") : "build");
    const char *tool = getenv("T2S_TOOL");
    if (!tool || !*tool) snprintf(why, sizeof why, "T2S_TOOL not set (run through ctest or tools/run-test.sh NAME)");
    else if (system("command -v chromium >/dev/null 2>&1") != 0) snprintf(why, sizeof why, "chromium is not installed (tools/deps.txt)");
    else if (!file_ok(bundle))
        snprintf(why, sizeof why, "no viewer bundle %s (tools/bootstrap.sh installs three.js + esbuild, then the build makes it)",
                 bundle);
    if (!why[0]) return 0;
    printf("%s: %s\n", strict ? "FAIL (CI=true)" : "SKIP", why);
    return strict ? 1 : 77;
}

int main(void)
{
    int pre = prerequisites();
    if (pre) return pre;
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stylize_demo),
        cmocka_unit_test(test_viewer_draws_both_looks),
        cmocka_unit_test(test_normal_maps_shade),
        cmocka_unit_test(test_broken_viewer_is_caught),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

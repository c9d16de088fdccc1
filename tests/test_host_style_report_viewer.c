/* The report's 3D-view files without a browser: base64 against the RFC 4648 test vectors and
 * against every byte value; t2s_report_viewer_install copies the bundle from T2S_VIEWER_DIR
 * and writes viewer/scene.glb.js holding exactly the glb's bytes; without a bundle it writes
 * nothing, removes a previous run's viewer files and leaves a note naming the missing file;
 * an unreadable glb is an error naming it; report.html has the viewer or the note. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "io/base64.h"
#include "style/job/report.h"
#include "style/job/report_viewer.h"
#include "testutil.h"

static void test_base64_vectors(void **state)
{
    static const char *in[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
    static const char *want[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
    for (int i = 0; i < 7; i++) {
        char *t;
        size_t n;
        assert_int_equal(t2s_base64_encode(in[i], strlen(in[i]), &t, &n), T2S_OK);
        assert_string_equal(t, want[i]);
        assert_int_equal(n, strlen(want[i]));
        free(t);
    }
}

/* Decode (only for checking): the standard alphabet, '=' padding. */
static size_t decode(const char *t, size_t n, unsigned char *out)
{
    static const char *alpha = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t k = 0;
    unsigned acc = 0;
    int bits = 0;
    for (size_t i = 0; i < n && t[i] != '='; i++) {
        const char *p = strchr(alpha, t[i]);
        if (!p || !t[i]) fail_msg("not base64 at %zu: '%c'", i, t[i]);
        acc = (acc << 6) | (unsigned)(p - alpha);
        bits += 6;
        if (bits >= 8) out[k++] = (unsigned char)(acc >> (bits -= 8));
    }
    return k;
}

static void test_base64_every_byte(void **state)
{
    unsigned char bytes[1000], back[1000];
    for (int i = 0; i < 1000; i++) bytes[i] = (unsigned char)(i * 7 + i / 256);
    char *t;
    size_t n;
    assert_int_equal(t2s_base64_encode(bytes, sizeof bytes, &t, &n), T2S_OK);
    assert_int_equal(n, (sizeof bytes + 2) / 3 * 4);
    assert_int_equal(decode(t, n, back), sizeof bytes);
    assert_memory_equal(back, bytes, sizeof bytes);
    free(t);
}

static int exists(const char *dir, const char *rel)
{
    char p[1200];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0;
}

static void test_install_with_and_without_bundle(void **state)
{
    char tmp[512], bundle_dir[700], out[700], p[1200];
    tu_tmpdir(tmp, sizeof tmp);
    snprintf(bundle_dir, sizeof bundle_dir, "%s/bundle", tmp);
    snprintf(out, sizeof out, "%s/out", tmp);
    assert_int_equal(t2s_mkdir_p(bundle_dir), T2S_OK);
    assert_int_equal(t2s_mkdir_p(out), T2S_OK);
    static const char js[] = "/* a viewer */ window.x = 1;\n";
    snprintf(p, sizeof p, "%s/t2s-viewer.js", bundle_dir);
    tu_write_text(p, js);
    unsigned char glb[301];
    for (int i = 0; i < 301; i++) glb[i] = (unsigned char)(255 - i);
    snprintf(p, sizeof p, "%s/scene.glb", out);
    tu_write_file(p, glb, sizeof glb);

    setenv("T2S_VIEWER_DIR", bundle_dir, 1);
    assert_string_equal(t2s_report_viewer_dir(), bundle_dir);
    t2s_report_viewer v;
    assert_int_equal(t2s_report_viewer_install(out, "scene.glb", &v), T2S_OK);
    assert_true(v.available);
    char *text;
    size_t n;
    snprintf(p, sizeof p, "%s/viewer/t2s-viewer.js", out);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    assert_string_equal(text, js);
    free(text);
    snprintf(p, sizeof p, "%s/viewer/scene.glb.js", out);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    static const char head[] = "window.T2S_SCENE_GLB=\"";
    assert_int_equal(strncmp(text, head, strlen(head)), 0);
    char *end = strchr(text + strlen(head), '"');
    assert_non_null(end);
    assert_string_equal(end, "\";\n");
    unsigned char back[400];
    assert_int_equal(decode(text + strlen(head), (size_t)(end - text) - strlen(head), back), sizeof glb);
    assert_memory_equal(back, glb, sizeof glb);
    free(text);

    /* the report of this run has the viewer */
    t2s_report r = {.scene_name = "s", .scene_glb = "scene.glb", .settings_json = "{}"};
    snprintf(p, sizeof p, "%s/report.html", out);
    assert_int_equal(t2s_report_write(p, &r), T2S_OK);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    assert_non_null(strstr(text, "data-t2s-viewer"));
    assert_non_null(strstr(text, "viewer/t2s-viewer.js"));
    free(text);

    /* a glb that is not there: an error naming it */
    assert_int_equal(t2s_report_viewer_install(out, "missing.glb", &v), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "missing.glb"));

    /* no bundle: nothing written, the previous run's viewer files gone, a note naming the file */
    snprintf(p, sizeof p, "%s/nowhere", tmp);
    setenv("T2S_VIEWER_DIR", p, 1);
    assert_int_equal(t2s_report_viewer_install(out, "scene.glb", &v), T2S_OK);
    assert_false(v.available);
    assert_non_null(strstr(v.note, "nowhere/t2s-viewer.js"));
    assert_non_null(strstr(v.note, "tools/bootstrap.sh"));
    assert_false(exists(out, "viewer/scene.glb.js"));
    assert_false(exists(out, "viewer/t2s-viewer.js"));
    snprintf(p, sizeof p, "%s/report.html", out);
    assert_int_equal(t2s_report_write(p, &r), T2S_OK);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    assert_null(strstr(text, "data-t2s-viewer"));
    assert_non_null(strstr(text, "3D view not available"));
    free(text);
    unsetenv("T2S_VIEWER_DIR");
    assert_int_equal(tu_rmtree(tmp), 0);
}

/* The settings show as a table, one row per key, escaped; text that is not a JSON object stays readable. */
static void test_settings_table(void **state)
{
    (void)state;
    char tmp[512];
    tu_tmpdir(tmp, sizeof tmp);
    char p[1024], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/report.html", tmp);
    t2s_report r = {.scene_name = "s",
                    .settings_json = "{\"preset\":\"fast\",\"seed\":12345678901,\"lr\":0.20000000298023224,\"style.prompt\":\"<b>&\",\"stages\":[1,2]}"};
    assert_int_equal(t2s_report_write(p, &r), T2S_OK);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    assert_non_null(strstr(text, "<tr><td>preset</td><td>fast</td></tr>"));
    assert_non_null(strstr(text, "<tr><td>seed</td><td>12345678901</td></tr>"));
    assert_non_null(strstr(text, "<tr><td>lr</td><td>0.2</td></tr>"));
    assert_non_null(strstr(text, "<tr><td>style.prompt</td><td>&lt;b&gt;&amp;</td></tr>"));
    assert_non_null(strstr(text, "<tr><td>stages</td><td>[1,2]</td></tr>"));
    free(text);
    r.settings_json = "not json <x>";
    assert_int_equal(t2s_report_write(p, &r), T2S_OK);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    assert_non_null(strstr(text, "<pre>not json &lt;x&gt;</pre>"));
    free(text);
    assert_int_equal(tu_rmtree(tmp), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_base64_vectors),
        cmocka_unit_test(test_base64_every_byte),
        cmocka_unit_test(test_install_with_and_without_bundle),
        cmocka_unit_test(test_settings_table),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

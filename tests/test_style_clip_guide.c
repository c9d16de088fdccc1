/* A prompt longer than CLIP's 77-token context is cut: the guide tells its on_cut once per
 * distinct prompt (the whole length and the tokens kept), and the tool says so in one line on
 * stderr: per distinct text in `clip` and `tokenize`, once per run in `stylize`. A random tiny CLIP with the real vocabulary (tu_tiny_clip). */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/loss/clip_guide.h"

typedef struct heard {
    int calls;
    int tokens[8], kept[8];
    char prompt[8][64];
} heard;

static void on_cut(void *user, const char *prompt, int tokens, int kept)
{
    heard *h = user;
    if (h->calls < 8) {
        snprintf(h->prompt[h->calls], sizeof h->prompt[0], "%s", prompt);
        h->tokens[h->calls] = tokens, h->kept[h->calls] = kept;
    }
    h->calls++;
}

static char *repeat(const char *word, int n)
{
    char *s = malloc(strlen(word) * (size_t)n + 1);
    assert_non_null(s);
    s[0] = 0;
    for (int i = 0; i < n; i++) strcat(s, word);
    return s;
}

/* One tiny model for both tests (writing it is most of their time). */
static char g_dir[512], g_model[1024];
static const char *model(void)
{
    if (!g_dir[0]) {
        tu_tmpdir(g_dir, sizeof g_dir);
        if (!tu_tiny_clip(g_dir, g_model, sizeof g_model)) g_model[0] = 0;
    }
    return g_model[0] ? g_model : NULL;
}

static int teardown(void **state)
{
    if (g_dir[0]) tu_rmtree(g_dir);
    return tu_gpu_teardown(state);
}

static int count(const char *text, const char *needle)
{
    int n = 0;
    for (const char *p = strstr(text, needle); p; p = strstr(p + 1, needle)) n++;
    return n;
}

static void test_cut_prompts_heard_once(void **state)
{
    (void)state;
    if (!model()) skip();
    t2s_clip_guide *g;
    if (t2s_clip_guide_open(tu_gpu, model(), 0, &g) != T2S_OK) fail_msg("%s", t2s_last_error());
    heard h = {0};
    g->on_cut = on_cut, g->on_cut_user = &h;
    char *cats = repeat("cat ", 100), *dogs = repeat("dog ", 90), *fit = repeat("cat ", 75);
    const size_t P = (size_t)g->proj_dim;
    float *emb = malloc(sizeof(float) * P * 3);
    assert_non_null(emb);
    assert_int_equal(t2s_clip_guide_text(g, cats, emb), T2S_OK);
    assert_int_equal(t2s_clip_guide_text(g, "a chair, mid-century style", emb + 2 * P), T2S_OK);
    assert_int_equal(t2s_clip_guide_text(g, fit, emb + 2 * P), T2S_OK); /* exactly 77: not cut */
    assert_int_equal(t2s_clip_guide_text(g, dogs, emb + 2 * P), T2S_OK);
    assert_int_equal(t2s_clip_guide_text(g, cats, emb + P), T2S_OK); /* heard already */
    assert_int_equal(h.calls, 2);
    assert_int_equal(h.tokens[0], 102);
    assert_int_equal(h.kept[0], 77);
    assert_true(!strncmp(h.prompt[0], "cat cat", 7));
    assert_int_equal(h.tokens[1], 92);
    assert_int_equal(h.kept[1], 77);
    assert_true(!strncmp(h.prompt[1], "dog dog", 7));
    /* the cut prompt is still encoded (its first 77 tokens), the same both times */
    assert_memory_equal(emb, emb + P, sizeof(float) * P);
    free(emb), free(cats), free(dogs), free(fit);
    t2s_clip_guide_close(g);
    tu_assert_no_validation_messages();
}

/* What the user sees: one warning line per distinct text, naming it and the tokens used. */
static void test_tool_warns_once_per_text(void **state)
{
    (void)state;
    if (!getenv("T2S_TOOL")) {
        tu_skip_note(0, "T2S_TOOL not set (run through ctest)");
        skip();
    }
    if (!model()) skip();
    char *cats = repeat("cat ", 100);
    char args[4096], err[8192];
    snprintf(args, sizeof args, "clip --model '%s' --text '%s' --text 'a short one' --text '%s' >/dev/null", model(), cats,
             cats);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("clip failed (%d): %s", rc, err);
    assert_int_equal(count(err, "warning:"), 1);
    assert_int_equal(count(err, "text2scene: warning: CLIP reads 77 tokens; the text \"cat cat"), 1);
    assert_int_equal(count(err, "\" has 102: only its first 77 tokens are used\n"), 1);
    snprintf(args, sizeof args, "tokenize --vocab '%s' '%s' 'short' >/dev/null", model(), cats);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("tokenize failed (%d): %s", rc, err);
    assert_int_equal(count(err, "has 102: only its first 77 tokens are used"), 1);
    free(cats);
}

/* stylize builds many prompts from one style text (each object's, each view's): a long style
 * text is said once per run, not once per prompt. */
static void test_stylize_warns_once(void **state)
{
    (void)state;
    if (!getenv("T2S_TOOL")) {
        tu_skip_note(0, "T2S_TOOL not set (run through ctest)");
        skip();
    }
    if (!model()) skip();
    char scene[700], out[700], json[2048];
    snprintf(scene, sizeof scene, "%s/two.json", g_dir);
    snprintf(out, sizeof out, "%s/run", g_dir);
    snprintf(json, sizeof json,
             "{\"name\": \"two\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"},\n"
             "              {\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(scene, json);
    char *cats = repeat("cat ", 100);
    char args[4096], err[16384];
    snprintf(args, sizeof args, "stylize '%s' --target %s/assets/demo/target.png --style '%s' --preset tiny --stages parts,base --clip '%s' --out '%s'",
             scene, T2S_SOURCE_DIR, cats, model(), out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize failed (%d): %s", rc, err);
    assert_int_equal(count(err, "only its first 77 tokens are used"), 1);
    free(cats);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cut_prompts_heard_once),
        cmocka_unit_test(test_tool_warns_once_per_text),
        cmocka_unit_test(test_stylize_warns_once),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, teardown));
}

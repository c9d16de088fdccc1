/* CLIP tokenizer: published ids, both vocabulary formats agree, normalisation rules, truncation,
 * decode round trips, BPE merge order on a hand-made vocabulary, load errors, load time. */
#define _XOPEN_SOURCE 700
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "testutil.h"

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "nn/clip_tokenizer.h"

static clip_tokenizer *tok_hf, *tok_oa;
static double load_seconds_hf, load_seconds_oa;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static int setup(void **state)
{
    char buf[4096];
    if (!tu_shared_data("clip_tokenizer/vocab.json", buf, sizeof buf)) return 0;
    double t0 = now();
    if (tu_shared_data("clip_tokenizer", buf, sizeof buf) && clip_tokenizer_load(buf, &tok_hf) != T2S_OK) {
        fprintf(stderr, "load %s: %s\n", buf, t2s_last_error());
        return -1;
    }
    load_seconds_hf = now() - t0;
    t0 = now();
    if (tu_shared_data("clip_tokenizer/bpe_simple_vocab_16e6.txt.gz", buf, sizeof buf) &&
        clip_tokenizer_load(buf, &tok_oa) != T2S_OK) {
        fprintf(stderr, "load %s: %s\n", buf, t2s_last_error());
        return -1;
    }
    load_seconds_oa = now() - t0;
    return 0;
}

static int teardown(void **state)
{
    clip_tokenizer_free(tok_hf);
    clip_tokenizer_free(tok_oa);
    return 0;
}

#define NEED_VOCAB() do { if (!tok_hf || !tok_oa) { tu_skip_note(1, "CLIP vocabulary (shared data) absent"); skip(); } } while (0)

static void expect_ids(const clip_tokenizer *t, const char *text, const int32_t *want, int n_want)
{
    int32_t ids[CLIP_CONTEXT_LENGTH];
    int n;
    assert_int_equal(clip_tokenize(t, text, ids, &n), T2S_OK);
    if (n != n_want || memcmp(ids, want, (size_t)n * sizeof *ids)) {
        char got[1024] = "";
        for (int i = 0; i < n; i++) snprintf(got + strlen(got), sizeof got - strlen(got), " %d", (int)ids[i]);
        fail_msg("\"%s\": got%s", text, got);
    }
    for (int i = n; i < CLIP_CONTEXT_LENGTH; i++) assert_int_equal(ids[i], 0); /* zero padding */
}

/* The ids published for openai/clip-vit-base-patch32 (../shared/data/README.md). */
static void test_published_ids(void **state)
{
    NEED_VOCAB();
    static const int32_t cat[] = {49406, 320, 1125, 539, 320, 2368, 49407};
    static const int32_t dog[] = {49406, 320, 1125, 539, 320, 1929, 49407};
    static const int32_t empty[] = {49406, 49407};
    const clip_tokenizer *both[2] = {tok_hf, tok_oa};
    for (int k = 0; k < 2; k++) {
        expect_ids(both[k], "a photo of a cat", cat, 7);
        expect_ids(both[k], "a photo of a dog", dog, 7);
        expect_ids(both[k], "", empty, 2);
        /* normalisation reaches the same ids */
        expect_ids(both[k], "  A  PHOTO\tof\n a Cat ", cat, 7);
        expect_ids(both[k], "a&nbsp;photo of a cat", cat, 7);
        expect_ids(both[k], "a photo of&#32;a &#x63;at", cat, 7);
        expect_ids(both[k], "a \xEF\xBD\x90hoto of a cat", cat, 7);        /* full-width p */
        expect_ids(both[k], "a photo\xE2\x80\x83of a cat", cat, 7);        /* em space */
        expect_ids(both[k], "   ", empty, 2);
    }
    assert_int_equal(clip_tokenizer_sot(tok_hf), CLIP_SOT_TOKEN);
    assert_int_equal(clip_tokenizer_eot(tok_hf), CLIP_EOT_TOKEN);
    assert_int_equal(clip_tokenizer_sot(tok_oa), CLIP_SOT_TOKEN);
    assert_int_equal(clip_tokenizer_eot(tok_oa), CLIP_EOT_TOKEN);
}

/* The OpenAI .txt.gz and the Hugging Face vocab.json + merges.txt are the same tokenizer. */
static void test_formats_agree(void **state)
{
    NEED_VOCAB();
    assert_int_equal(clip_tokenizer_vocab_size(tok_hf), 49408);
    assert_int_equal(clip_tokenizer_vocab_size(tok_oa), 49408);
    assert_int_equal(clip_tokenizer_merge_count(tok_hf), 48894);
    assert_int_equal(clip_tokenizer_merge_count(tok_oa), 48894);
    for (int id = 0; id < 49408; id++) {
        const char *a = clip_tokenizer_token_text(tok_hf, id), *b = clip_tokenizer_token_text(tok_oa, id);
        if (strcmp(a, b)) fail_msg("token %d: vocab.json \"%s\" vs bpe_simple_vocab \"%s\"", id, a, b);
        assert_int_equal(clip_tokenizer_token_id(tok_oa, a), id);
    }
    assert_int_equal(clip_tokenizer_merge_rank(tok_hf, "i", "n"), 0);
    assert_int_equal(clip_tokenizer_merge_rank(tok_oa, "i", "n"), 0);
    assert_int_equal(clip_tokenizer_merge_rank(tok_hf, "t", "h"), 1);
    assert_int_equal(clip_tokenizer_merge_rank(tok_hf, "jeky", "ll</w>"), 48893); /* the last line */
    assert_int_equal(clip_tokenizer_merge_rank(tok_oa, "jeky", "ll</w>"), 48893);
    assert_int_equal(clip_tokenizer_merge_rank(tok_hf, "ll</w>", "jeky"), -1);
    assert_null(clip_tokenizer_token_text(tok_hf, 49408));
    assert_null(clip_tokenizer_token_text(tok_hf, -1));
    static const char *texts[] = {
        "a mid-century style bedroom with a velvet sofa", "The QUICK brown fox's 3 jumps!!",
        "caf\xC3\xA9 na\xC3\xAFve r\xC3\xA9sum\xC3\xA9", "\xE6\x9D\xB1\xE4\xBA\xAC\xE3\x82\xBF\xE3\x83\xAF\xE3\x83\xBC",
        "\xF0\x9F\x98\x80\xF0\x9F\x9B\x8B\xEF\xB8\x8F emoji", "x86_64 C++ e-mail @user #tag 1,000.50 <3 :-)",
        "don't we've they'll she'd I'm you're it's", "\xD0\xBF\xD1\x80\xD0\xB8\xD0\xB2\xD0\xB5\xD1\x82 \xD0\xBC\xD0\xB8\xD1\x80",
    };
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        int32_t *a, *b;
        int na, nb;
        assert_int_equal(clip_encode(tok_hf, texts[i], &a, &na), T2S_OK);
        assert_int_equal(clip_encode(tok_oa, texts[i], &b, &nb), T2S_OK);
        assert_int_equal(na, nb);
        assert_memory_equal(a, b, (size_t)na * sizeof *a);
        assert_true(na > 0);
        free(a);
        free(b);
    }
}

static void expect_norm(const char *in, const char *want)
{
    char *got;
    assert_int_equal(clip_normalize_text(in, &got), T2S_OK);
    if (strcmp(got, want)) fail_msg("normalise \"%s\": got \"%s\", want \"%s\"", in, got, want);
    free(got);
}

/* ftfy subset + html.unescape + whitespace + Python lower(). */
static void test_normalisation(void **state)
{
    expect_norm("  Hello \t\n World  ", "hello world");
    expect_norm("Tom &amp; Jerry &lt;3", "tom & jerry <3");
    expect_norm("&amp;amp;", "&");                            /* unescaped repeatedly (ftfy + html twice) */
    expect_norm("<b>&amp;amp;amp;</b>", "<b>&amp;</b>");      /* with '<' ftfy leaves HTML alone: only twice */
    /* HTML5 names beyond HTML 4's (the full table from Python's html.entities): one, two and
     * three code points; the ftfy rule for an all-capitals spelling (str.upper: "SZLIG" is "SS") */
    expect_norm("&check; &bigstar; &hookrightarrow;", "\xE2\x9C\x93 \xE2\x98\x85 \xE2\x86\xAA");
    expect_norm("&NotEqualTilde;", "\xE2\x89\x82\xCC\xB8");
    expect_norm("&fjlig;", "fj");
    expect_norm("&SZLIG; &EACUTE;", "ss \xC3\xA9");
    expect_norm("&checkmark &check", "&checkmark &check"); /* not legacy names: no ';', no match */
    expect_norm("&copy 2023 &notanentity; &eacute;", "\xC2\xA9 2023 \xC2\xAC" "anentity; \xC3\xA9"); /* legacy prefix rule */
    expect_norm("&#65;&#x42;&#0;", "ab\xEF\xBF\xBD");
    expect_norm("&#128;", "\xE2\x82\xAC");                    /* cp1252 for C1 references */
    expect_norm("don\xE2\x80\x99t \xE2\x80\x9Cquoted\xE2\x80\x9D", "don't \"quoted\"");
    expect_norm("\xEF\xAC\x81sh", "fish");                    /* U+FB01 ligature */
    expect_norm("\xEF\xBC\xA3\xEF\xBC\xA1\xEF\xBC\xB4", "cat"); /* full-width */
    expect_norm("cafe\xCC\x81", "caf\xC3\xA9");               /* NFC */
    expect_norm("\xC4\xB0stanbul", "i\xCC\x87stanbul");       /* U+0130 lower-cases to i + U+0307 */
    expect_norm("\xCE\x9F\xCE\x94\xCE\x9F\xCE\xA3 \xCE\xA3",  /* final sigma: ΟΔΟΣ Σ -> οδος σ */
                "\xCE\xBF\xCE\xB4\xCE\xBF\xCF\x82 \xCF\x83");
    expect_norm("a\x01" "b\x1b[31mred\x1b[0m", "abred");        /* control chars, terminal escapes */
    expect_norm("STRASSE Stra\xC3\x9F" "e", "strasse stra\xC3\x9F" "e");
    char *bad;
    assert_int_equal(clip_normalize_text("bad \xC3\x28 utf8", &bad), T2S_E_INPUT);
    assert_int_equal(clip_normalize_text("\xED\xA0\x80", &bad), T2S_E_INPUT); /* a UTF-8 encoded surrogate */
}

/* Special-token literals in text become the special ids (they are in OpenAI's pattern). */
static void test_special_literals(void **state)
{
    NEED_VOCAB();
    static const int32_t want[] = {49406, 320, 2368, 49407, 49407};
    expect_ids(tok_hf, "a cat<|endoftext|>", want, 5);
}

static void test_truncation(void **state)
{
    NEED_VOCAB();
    char text[4096] = "";
    for (int i = 0; i < 100; i++) strcat(text, "cat ");
    int32_t ids[CLIP_CONTEXT_LENGTH];
    int n, cut = 0;
    assert_int_equal(clip_tokenize_ctx(tok_hf, text, 0, ids, &n, &cut), T2S_OK);
    assert_int_equal(n, 77);
    assert_int_equal(cut, 102); /* the whole text's length, start and end tokens included */
    assert_int_equal(ids[0], 49406);
    assert_int_equal(ids[76], 49407);
    for (int i = 1; i < 76; i++) assert_int_equal(ids[i], 2368);
    /* exactly 75 tokens fit without a cut */
    text[0] = 0;
    for (int i = 0; i < 75; i++) strcat(text, "cat ");
    assert_int_equal(clip_tokenize_ctx(tok_hf, text, 0, ids, &n, &cut), T2S_OK);
    assert_int_equal(n, 77);
    assert_false(cut);
    /* a shorter context */
    int32_t small[5];
    assert_int_equal(clip_tokenize_ctx(tok_hf, "a photo of a cat", 5, small, &n, &cut), T2S_OK);
    assert_int_equal(cut, 7);
    static const int32_t want[] = {49406, 320, 1125, 539, 49407};
    assert_int_equal(n, 5);
    assert_memory_equal(small, want, sizeof want);
    assert_int_equal(clip_tokenize_ctx(tok_hf, "a", 1, small, &n, &cut), T2S_E_USAGE);
}

static char *strip_spaces(const char *s)
{
    char *o = malloc(strlen(s) + 1), *p = o;
    for (; *s; s++)
        if (*s != ' ') *p++ = *s;
    *p = 0;
    return o;
}

/* decode(encode(x)) gives back the normalised text byte for byte (up to the word spaces BPE
 * adds), and re-encoding the decoded text gives the same ids. */
static void test_round_trip(void **state)
{
    NEED_VOCAB();
    static const char *texts[] = {
        "a photo of a cat", "A mid-century style bedroom, with a velvet sofa!", "it's 2023: 100% caf\xC3\xA9 ~ na\xC3\xAFve",
        "\xE6\x9D\xB1\xE4\xBA\xAC \xF0\x9F\x98\x80\xF0\x9F\x9B\x8B\xEF\xB8\x8F \xD9\x85\xD8\xB1\xD8\xAD\xD8\xA8\xD8\xA7",
        "C++/x86_64 e-mail@example.com #hashtag", "\xE0\xA4\xB9\xE0\xA4\xBF\xE0\xA4\xA8\xE0\xA5\x8D\xE0\xA4\xA6\xE0\xA5\x80 \xED\x95\x9C\xEA\xB5\xAD\xEC\x96\xB4",
    };
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        int32_t ids[CLIP_CONTEXT_LENGTH], *again;
        int n, m;
        assert_int_equal(clip_tokenize(tok_hf, texts[i], ids, &n), T2S_OK);
        char *dec, *norm, *full;
        assert_int_equal(clip_detokenize(tok_hf, ids, CLIP_CONTEXT_LENGTH, CLIP_DECODE_SKIP_SPECIAL, &dec), T2S_OK);
        assert_int_equal(clip_normalize_text(texts[i], &norm), T2S_OK);
        char *a = strip_spaces(dec), *b = strip_spaces(norm);
        if (strcmp(a, b)) fail_msg("round trip of \"%s\": \"%s\" vs \"%s\"", texts[i], dec, norm);
        assert_int_equal(clip_encode(tok_hf, dec, &again, &m), T2S_OK);
        assert_int_equal(m, n - 2);
        assert_memory_equal(again, ids + 1, (size_t)m * sizeof *again);
        assert_int_equal(clip_detokenize(tok_hf, ids, n, 0, &full), T2S_OK);
        assert_true(!strncmp(full, "<|startoftext|>", 15));
        assert_non_null(strstr(full, "<|endoftext|>"));
        free(a);
        free(b);
        free(dec);
        free(norm);
        free(full);
        free(again);
    }
    char *dec;
    static const int32_t cat[] = {49406, 320, 1125, 539, 320, 2368, 49407};
    assert_int_equal(clip_detokenize(tok_hf, cat, 7, CLIP_DECODE_SKIP_SPECIAL, &dec), T2S_OK);
    assert_string_equal(dec, "a photo of a cat ");
    free(dec);
    int32_t bad = 49408;
    assert_int_equal(clip_detokenize(tok_hf, &bad, 1, 0, &dec), T2S_E_INPUT);
    /* a lone continuation byte token decodes to U+FFFD (Python errors="replace") */
    int32_t byte_a9 = clip_tokenizer_token_id(tok_hf, "\xC2\xA9"); /* byte 0xA9 is its own symbol U+00A9 */
    assert_true(byte_a9 >= 0);
    assert_int_equal(clip_detokenize(tok_hf, &byte_a9, 1, 0, &dec), T2S_OK);
    assert_string_equal(dec, "\xEF\xBF\xBD");
    free(dec);
}

/* BPE semantics on a hand-made vocabulary: lowest rank first, each merge left to right without
 * overlap, </w> on the last symbol. */
static void write_tiny_vocab(const char *dir, const char *const *merges, int n_merges)
{
    /* bytes_to_unicode, written independently of the tokenizer */
    int cs[256], k = 0, used[256] = {0};
    for (int b = '!'; b <= '~'; b++) used[b] = 1;
    for (int b = 0xA1; b <= 0xAC; b++) used[b] = 1;
    for (int b = 0xAE; b <= 0xFF; b++) used[b] = 1;
    for (int b = 0; b < 256; b++) cs[b] = used[b] ? b : 256 + k++;
    char path[4096];
    if (snprintf(path, sizeof path, "%s/vocab.json", dir) >= (int)sizeof path) fail_msg("path too long: %s", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "{");
    int id = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int b = 0; b < 256; b++) {
            char u[8];
            int c = cs[b], n;
            if (c < 0x80) { u[0] = (char)c; n = 1; }
            else { u[0] = (char)(0xC0 | (c >> 6)); u[1] = (char)(0x80 | (c & 0x3F)); n = 2; }
            if (c == '"' || c == '\\') fprintf(f, "\"\\%c%s\": %d, ", c, pass ? "</w>" : "", id++);
            else fprintf(f, "\"%.*s%s\": %d, ", n, u, pass ? "</w>" : "", id++);
        }
    for (int i = 0; i < n_merges; i++) {
        char joined[64];
        const char *sp = strchr(merges[i], ' ');
        snprintf(joined, sizeof joined, "%.*s%s", (int)(sp - merges[i]), merges[i], sp + 1);
        fprintf(f, "\"%s\": %d, ", joined, id++);
    }
    fprintf(f, "\"<|startoftext|>\": %d, \"<|endoftext|>\": %d}", id, id + 1);
    fclose(f);
    if (snprintf(path, sizeof path, "%s/merges.txt", dir) >= (int)sizeof path) fail_msg("path too long: %s", dir);
    f = fopen(path, "w");
    fprintf(f, "#version: 0.2\n");
    for (int i = 0; i < n_merges; i++) fprintf(f, "%s\n", merges[i]);
    fclose(f);
}

static void expect_pieces(const clip_tokenizer *t, const char *text, const char *want)
{
    int32_t *ids;
    int n;
    assert_int_equal(clip_encode(t, text, &ids, &n), T2S_OK);
    char got[512] = "";
    for (int i = 0; i < n; i++) snprintf(got + strlen(got), sizeof got - strlen(got), "%s%s", i ? " " : "", clip_tokenizer_token_text(t, ids[i]));
    free(ids);
    if (strcmp(got, want)) fail_msg("\"%s\": got [%s], want [%s]", text, got, want);
}

static void test_bpe_rules(void **state)
{
    char dir[4096];
    tu_tmpdir(dir, sizeof dir);
    static const char *const merges[] = {"a a", "aa a</w>", "b c</w>", "a b", "ab c</w>"};
    write_tiny_vocab(dir, merges, 5);
    clip_tokenizer *t;
    if (clip_tokenizer_load(dir, &t) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(clip_tokenizer_vocab_size(t), 512 + 5 + 2);
    expect_pieces(t, "aaa", "aaa</w>");    /* a a a</w> -> aa a</w> -> aaa</w> */
    expect_pieces(t, "aaaa", "aa a a</w>"); /* "a a" applies left to right without overlap: (a a) a a</w> */
    expect_pieces(t, "abc", "a bc</w>");    /* rank 2 "b c</w>" beats rank 3 "a b" */
    expect_pieces(t, "a", "a</w>");
    expect_pieces(t, "a's", "a</w> ' s</w>"); /* pre-split pieces "a" and "'s"; no merge for ' s</w> here */
    clip_tokenizer_free(t);
    tu_rmtree(dir);
}

static void test_load_errors(void **state)
{
    clip_tokenizer *t;
    assert_int_equal(clip_tokenizer_load("/nonexistent/clip-vocab", &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "/nonexistent/clip-vocab"));
    char dir[4096], path[4200];
    tu_tmpdir(dir, sizeof dir);
    static const char *const merges[] = {"a a", "aa a</w>"};
    write_tiny_vocab(dir, merges, 2);
    if (snprintf(path, sizeof path, "%s/merges.txt", dir) >= (int)sizeof path) fail_msg("path too long: %s", dir);
    FILE *f = fopen(path, "a");
    fprintf(f, "zz q\n");
    fclose(f);
    assert_int_equal(clip_tokenizer_load(dir, &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "merges.txt:4"));
    if (snprintf(path, sizeof path, "%s/vocab.json", dir) >= (int)sizeof path) fail_msg("path too long: %s", dir);
    tu_write_text(path, "{\"a\": 0, ");
    assert_int_equal(clip_tokenizer_load(dir, &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "vocab.json"));
    snprintf(path, sizeof path, "%s/broken.txt.gz", dir);
    tu_write_text(path, "not gzip at all\n");
    assert_int_equal(clip_tokenizer_load(path, &t), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "broken.txt.gz"));
    tu_rmtree(dir);
}

static void test_load_time(void **state)
{
    NEED_VOCAB();
    printf("vocabulary load: vocab.json + merges.txt %.3f s, bpe_simple_vocab_16e6.txt.gz %.3f s\n", load_seconds_hf,
           load_seconds_oa);
#if defined(__SANITIZE_ADDRESS__)
    const double limit = 10.0; /* ASan+UBSan builds run several times slower */
#else
    const double limit = 1.0;
#endif
    assert_true(load_seconds_hf < limit);
    assert_true(load_seconds_oa < limit);
}

/* The command: text2scene tokenize (T2S_TOOL is set by ctest). */
static int run_tool(const char *args, char *out, size_t size)
{
    char cmd[8300];
    snprintf(cmd, sizeof cmd, "tokenize %s", args);
    return tu_run_tool_out(NULL, cmd, out, size, NULL, 0);
}

static void test_command(void **state)
{
    NEED_VOCAB();
    const char *tool = tu_tool();
    if (!tool) skip();
    char dir[4096], args[8192], out[8192];
    tu_shared_data("clip_tokenizer", dir, sizeof dir);
    snprintf(args, sizeof args, "--vocab '%s' 'a photo of a cat' 'a photo of a dog' ''", dir);
    assert_int_equal(run_tool(args, out, sizeof out), 0);
    assert_string_equal(out, "49406 320 1125 539 320 2368 49407\n49406 320 1125 539 320 1929 49407\n49406 49407\n");
    /* --json is JSON (cJSON builds it): a text with quotes and a backslash comes back intact */
    snprintf(args, sizeof args,
             "--vocab '%s/bpe_simple_vocab_16e6.txt.gz' --json --tokens 'a photo of a cat' 'say \"hi\" \\ back'",
             dir);
    assert_int_equal(run_tool(args, out, sizeof out), 0);
    cJSON *j = cJSON_Parse(out);
    if (!j) fail_msg("tokenize --json is not JSON: %s", out);
    const cJSON *texts = cJSON_GetObjectItemCaseSensitive(j, "texts");
    assert_int_equal(cJSON_GetArraySize(texts), 2);
    const cJSON *t0 = cJSON_GetArrayItem(texts, 0), *t1 = cJSON_GetArrayItem(texts, 1);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(t0, "text")), "a photo of a cat");
    const int want[7] = {49406, 320, 1125, 539, 320, 2368, 49407};
    const cJSON *ids = cJSON_GetObjectItemCaseSensitive(t0, "ids"), *toks = cJSON_GetObjectItemCaseSensitive(t0, "tokens");
    assert_int_equal(cJSON_GetArraySize(ids), 7);
    assert_int_equal(cJSON_GetArraySize(toks), 7);
    for (int k = 0; k < 7; k++) assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetArrayItem(ids, k)), want[k]);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetArrayItem(toks, 1)), "a</w>");
    assert_true(cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(t0, "truncated")));
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(t1, "text")), "say \"hi\" \\ back");
    cJSON_Delete(j);
    assert_int_equal(run_tool("--vocab /nonexistent/vocab 'x'", out, sizeof out), 1);
    assert_string_equal(out, "");
    assert_int_equal(run_tool("'x'", out, sizeof out) != 0, 1);
    snprintf(args, sizeof args, "--vocab '%s'", dir);
    assert_int_equal(run_tool(args, out, sizeof out), 2);
    assert_int_equal(run_tool("--bogus x", out, sizeof out), 2);
    assert_int_equal(run_tool("--help", out, sizeof out), 0);
    assert_non_null(strstr(out, "usage: text2scene tokenize"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_published_ids), cmocka_unit_test(test_formats_agree),
        cmocka_unit_test(test_normalisation), cmocka_unit_test(test_special_literals),
        cmocka_unit_test(test_truncation), cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_bpe_rules), cmocka_unit_test(test_load_errors),
        cmocka_unit_test(test_load_time), cmocka_unit_test(test_command),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

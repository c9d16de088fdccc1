/* CLIP tokenizer loading: the Hugging Face files (vocab.json + merges.txt) or OpenAI's gzip'd
 * merges list, into the tables of clip_tokenizer_vocab.c; the tokenizer's lifetime. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <utf8proc.h>
#include <zlib.h>

#include "core/fs.h"
#include "nn/clip_tokenizer_internal.h"

void clip_tokenizer_free(clip_tokenizer *t)
{
    if (!t) return;
    free(t->strings);
    free(t->offset);
    t2s_hmap_free(&t->ids);
    t2s_hmap_free(&t->pair_ids);
    free(t->pairs);
    clip_presplit_free(t->presplit);
    free(t);
}

/* Split text into lines in place (\n or \r\n); returns the count. */
static int split_lines(char *text, size_t size, char ***lines, size_t **lens)
{
    int cap = 1024, n = 0;
    *lines = malloc((size_t)cap * sizeof **lines);
    *lens = malloc((size_t)cap * sizeof **lens);
    if (!*lines || !*lens) return -1;
    size_t i = 0;
    while (i < size) {
        char *s = text + i;
        char *e = memchr(s, '\n', size - i);
        size_t len = e ? (size_t)(e - s) : size - i;
        i += len + (e ? 1 : 0);
        if (len && s[len - 1] == '\r') len--;
        if (n == cap) {
            cap *= 2;
            char **l2 = realloc(*lines, (size_t)cap * sizeof **lines);
            size_t *n2 = realloc(*lens, (size_t)cap * sizeof **lens);
            if (l2) *lines = l2;
            if (n2) *lens = n2;
            if (!l2 || !n2) return -1;
        }
        (*lines)[n] = s;
        (*lens)[n] = len;
        s[len] = 0;
        n++;
    }
    return n;
}

static t2s_status load_hf(clip_tokenizer *t, const char *vocab_path, const char *merges_path)
{
    char *text = NULL;
    size_t size;
    T2S_TRY(t2s_read_file(vocab_path, &text, &size));
    cJSON *root = cJSON_ParseWithLength(text, size);
    free(text);
    if (!root || !cJSON_IsObject(root)) {
        cJSON_Delete(root);
        return t2s_fail(T2S_E_INPUT, "%s: not a JSON object of token -> id", vocab_path);
    }
    int n = cJSON_GetArraySize(root);
    t2s_status st = T2S_OK;
    if (n < 258 || !clip_vocab_alloc(t, n)) {
        cJSON_Delete(root);
        return n < 258 ? t2s_fail(T2S_E_INPUT, "%s: only %d tokens", vocab_path, n)
                       : t2s_fail(T2S_E_RUNTIME, "%s: out of memory", vocab_path);
    }
    unsigned char *seen = calloc((size_t)n, 1);
    if (!seen) st = T2S_NOMEM("calloc(seen)");
    for (cJSON *e = root->child; e && st == T2S_OK; e = e->next) {
        double v = cJSON_IsNumber(e) ? e->valuedouble : -1;
        if (v < 0 || v >= n || v != (int)v)
            st = t2s_fail(T2S_E_INPUT, "%s: token \"%s\": id must be an integer in [0, %d)", vocab_path, e->string, n);
        else if (seen[(int)v])
            st = t2s_fail(T2S_E_INPUT, "%s: token \"%s\": id %d used twice", vocab_path, e->string, (int)v);
        else {
            seen[(int)v] = 1;
            if (!clip_vocab_add(t, (int32_t)v, e->string, strlen(e->string)))
                st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", vocab_path);
        }
    }
    free(seen);
    cJSON_Delete(root);
    T2S_TRY(st);
    T2S_TRY(clip_vocab_find_specials(t, vocab_path));

    T2S_TRY(t2s_read_file(merges_path, &text, &size));
    char **lines;
    size_t *lens;
    int nl = split_lines(text, size, &lines, &lens);
    if (nl < 0) { free(text); free(lines); free(lens); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", merges_path); }
    int first = (nl > 0 && !strncmp(lines[0], "#version", 8)) ? 1 : 0;
    int count = nl - first;
    while (count > 0 && lens[first + count - 1] == 0) count--; /* trailing empty lines */
    st = clip_vocab_add_merges(t, merges_path, lines + first, lens + first, count, first + 1);
    free(lines);
    free(lens);
    free(text);
    return st;
}

/* The OpenAI format: a gzip'd merges list; the vocabulary is built from it exactly as
 * SimpleTokenizer does: 256 byte symbols, the same with </w>, the first 48,894 merges joined,
 * then <|startoftext|> and <|endoftext|>. */
static t2s_status load_openai(clip_tokenizer *t, const char *path)
{
    gzFile f = gzopen(path, "rb");
    if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open: %s", path, strerror(errno));
    gzbuffer(f, 1 << 17);
    size_t cap = 4 << 20, size = 0;
    char *text = malloc(cap);
    for (;;) {
        if (!text) { gzclose(f); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
        if (size + (1 << 20) > cap) {
            char *p = realloc(text, cap * 2);
            if (!p) { free(text); text = NULL; continue; }
            text = p;
            cap *= 2;
        }
        int r = gzread(f, text + size, 1 << 20);
        if (r < 0) {
            int err;
            const char *msg = gzerror(f, &err);
            t2s_status st = t2s_fail(T2S_E_INPUT, "%s: not a valid gzip file (%s)", path, msg);
            free(text);
            gzclose(f);
            return st;
        }
        if (r == 0) break;
        size += (size_t)r;
    }
    gzclose(f);
    char **lines;
    size_t *lens;
    int nl = split_lines(text, size, &lines, &lens);
    const int n_merges = 49152 - 256 - 2; /* OpenAI: merges[1 : 49152-256-2+1] */
    t2s_status st = T2S_OK;
    if (nl < 0) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    else if (nl < n_merges + 1)
        st = t2s_fail(T2S_E_INPUT, "%s: %d lines, expected at least %d merges after the version line", path, nl, n_merges);
    int n_vocab = 512 + n_merges + 2;
    if (st == T2S_OK && !clip_vocab_alloc(t, n_vocab)) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    if (st == T2S_OK) {
        int32_t enc[256];
        uint8_t order[256];
        clip_byte_unicode_table(enc, order);
        char s[1024];
        for (int i = 0; i < 256 && st == T2S_OK; i++) {
            int n = (int)utf8proc_encode_char(enc[order[i]], (utf8proc_uint8_t *)s);
            memcpy(s + n, "</w>", 4);
            if (!clip_vocab_add(t, i, s, (size_t)n) || !clip_vocab_add(t, 256 + i, s, (size_t)n + 4))
                st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        for (int r = 0; r < n_merges && st == T2S_OK; r++) {
            size_t sp, n = lens[1 + r];
            if (!clip_split_merge(lines[1 + r], n, &sp) || n >= sizeof s) {
                st = t2s_fail(T2S_E_INPUT, "%s:%d: not a merge line \"a b\"", path, r + 2);
                break;
            }
            memcpy(s, lines[1 + r], sp);
            memcpy(s + sp, lines[1 + r] + sp + 1, n - sp - 1);
            if (!clip_vocab_add(t, 512 + r, s, n - 1)) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        if (st == T2S_OK && (!clip_vocab_add(t, n_vocab - 2, "<|startoftext|>", 15) || !clip_vocab_add(t, n_vocab - 1, "<|endoftext|>", 13)))
            st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    }
    if (st == T2S_OK) st = clip_vocab_find_specials(t, path);
    if (st == T2S_OK) st = clip_vocab_add_merges(t, path, lines + 1, lens + 1, n_merges, 2);
    free(lines);
    free(lens);
    free(text);
    return st;
}

static int is_dir(const char *p)
{
    struct stat s;
    return stat(p, &s) == 0 && S_ISDIR(s.st_mode);
}

static int is_file(const char *p)
{
    struct stat s;
    return stat(p, &s) == 0 && S_ISREG(s.st_mode);
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && !strcmp(s + a - b, suffix);
}

t2s_status clip_tokenizer_load(const char *path, clip_tokenizer **out)
{
    *out = NULL;
    char vocab[4096], merges[4096], gz[4096], dir[4096];
    const char *hf_vocab = NULL, *hf_merges = NULL, *oa = NULL;
    if (is_dir(path)) {
        t2s_path_join(vocab, sizeof vocab, path, "vocab.json");
        t2s_path_join(merges, sizeof merges, path, "merges.txt");
        t2s_path_join(gz, sizeof gz, path, "bpe_simple_vocab_16e6.txt.gz");
        if (is_file(vocab) || is_file(merges)) {
            hf_vocab = vocab;
            hf_merges = merges;
        } else if (is_file(gz)) oa = gz;
        else
            return t2s_fail(T2S_E_INPUT, "%s: no CLIP vocabulary here (vocab.json + merges.txt or bpe_simple_vocab_16e6.txt.gz)", path);
    } else if (!is_file(path)) {
        return t2s_fail(T2S_E_INPUT, "%s: no such file or directory", path);
    } else if (ends_with(path, ".gz")) {
        oa = path;
    } else if (ends_with(path, ".json")) {
        t2s_path_dirname(dir, sizeof dir, path);
        t2s_path_join(merges, sizeof merges, dir, "merges.txt");
        hf_vocab = path;
        hf_merges = merges;
    } else {
        return t2s_fail(T2S_E_INPUT, "%s: expected a folder, vocab.json or a .txt.gz BPE file", path);
    }
    clip_tokenizer *t = calloc(1, sizeof *t);
    if (!t) return T2S_NOMEM("allocation");
    t2s_status st = oa ? load_openai(t, oa) : load_hf(t, hf_vocab, hf_merges);
    if (st == T2S_OK) st = clip_presplit_new(&t->presplit);
    if (st != T2S_OK) { clip_tokenizer_free(t); return st; }
    *out = t;
    return T2S_OK;
}

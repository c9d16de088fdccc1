/* CLIP BPE tokenizer: vocabulary and merges (Hugging Face or OpenAI files), the pre-split, byte
 * pair encoding and decoding; see clip_tokenizer.h for the exact behaviour being reproduced.
 * The text normalisation before the pre-split is clip_normalize.c. */
#define _POSIX_C_SOURCE 200809L
#define PCRE2_CODE_UNIT_WIDTH 8
#include "nn/clip_tokenizer.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <pcre2.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <utf8proc.h>
#include <zlib.h>

#include "core/fs.h"
#include "core/hmap.h"
#include "core/log.h"

/* ------------------------------------------------------------------------------------------ */
/* Vocabulary                                                                                  */

typedef struct pair_slot {
    int32_t rank, merged;
} pair_slot;

struct clip_tokenizer {
    int n_vocab, n_merges;
    char *strings;       /* all token strings, NUL-separated */
    size_t strings_size, strings_cap;
    size_t *offset;      /* offset[id] into strings */
    t2s_hmap ids;        /* token string -> id */
    t2s_hmap pair_ids;   /* (a, b) symbol ids -> index in pairs */
    pair_slot *pairs;
    size_t n_pairs;
    int32_t byte_id[256], byte_eow_id[256]; /* the initial symbols of every byte */
    int sot, eot;
    pcre2_code *re;
};

/* GPT-2/CLIP bytes_to_unicode: printable Latin-1 bytes map to themselves, the rest to 256+n.
 * order[i] is the byte of the i-th table entry (the order of the OpenAI base vocabulary). */
static void byte_unicode_table(int32_t enc[256], uint8_t order[256])
{
    int k = 0, n = 0;
    int in[256] = {0};
    for (int b = '!'; b <= '~'; b++) in[b] = 1;
    for (int b = 0xA1; b <= 0xAC; b++) in[b] = 1;
    for (int b = 0xAE; b <= 0xFF; b++) in[b] = 1;
    for (int b = 0; b < 256; b++)
        if (in[b]) { enc[b] = b; order[k++] = (uint8_t)b; }
    for (int b = 0; b < 256; b++)
        if (!in[b]) { enc[b] = 256 + n++; order[k++] = (uint8_t)b; }
}

static int32_t vocab_find(const clip_tokenizer *t, const char *s, size_t n)
{
    uint32_t id = t2s_hmap_get(&t->ids, s, n);
    return id == T2S_HMAP_NONE ? -1 : (int32_t)id;
}

/* Set the string of id (ids are assigned by the caller; the last definition of a string wins
 * the string -> id map, as a Python dict built from the same list would). */
static int vocab_add(clip_tokenizer *t, int32_t id, const char *s, size_t n)
{
    if (t->strings_size + n + 1 > t->strings_cap) {
        size_t cap = t->strings_cap ? t->strings_cap * 2 : 1 << 20;
        while (cap < t->strings_size + n + 1) cap *= 2;
        char *p = realloc(t->strings, cap);
        if (!p) return 0;
        t->strings = p;
        t->strings_cap = cap;
    }
    t->offset[id] = t->strings_size;
    memcpy(t->strings + t->strings_size, s, n);
    t->strings[t->strings_size + n] = 0;
    t->strings_size += n + 1;
    if (t2s_hmap_put(&t->ids, s, n, (uint32_t)id) != T2S_OK) { t2s_clear_error(); return 0; }
    return 1;
}

static int vocab_alloc(clip_tokenizer *t, int n)
{
    t->n_vocab = n;
    t->offset = calloc((size_t)n, sizeof *t->offset);
    if (!t->offset || t2s_hmap_init(&t->ids, 0, (size_t)n) != T2S_OK) { t2s_clear_error(); return 0; }
    return 1;
}

static int pairs_alloc(clip_tokenizer *t, size_t n)
{
    t->pairs = calloc(n ? n : 1, sizeof *t->pairs);
    if (!t->pairs || t2s_hmap_init(&t->pair_ids, 2 * sizeof(int32_t), n) != T2S_OK) { t2s_clear_error(); return 0; }
    return 1;
}

/* n_pairs grows by one per new pair: pairs_alloc sized pairs for every merges line */
static int pair_put(clip_tokenizer *t, int32_t a, int32_t b, int32_t rank, int32_t merged)
{
    int32_t key[2] = {a, b};
    uint32_t i;
    int added;
    if (t2s_hmap_get_or_put(&t->pair_ids, key, 0, (uint32_t)t->n_pairs, &i, &added) != T2S_OK) return 0;
    if (added) t->n_pairs++;
    t->pairs[i] = (pair_slot){rank, merged}; /* a repeated merge: the last rank wins */
    return 1;
}

static const pair_slot *pair_get(const clip_tokenizer *t, int32_t a, int32_t b)
{
    int32_t key[2] = {a, b};
    uint32_t i = t2s_hmap_get(&t->pair_ids, key, 0);
    return i == T2S_HMAP_NONE ? NULL : &t->pairs[i];
}

void clip_tokenizer_free(clip_tokenizer *t)
{
    if (!t) return;
    free(t->strings);
    free(t->offset);
    t2s_hmap_free(&t->ids);
    t2s_hmap_free(&t->pair_ids);
    free(t->pairs);
    if (t->re) pcre2_code_free(t->re);
    free(t);
}

/* A merges line "a b": split at the single space (CLIP symbols never contain a space: the
 * byte-to-unicode map sends ' ' to U+0120). */
static int split_merge(const char *line, size_t n, size_t *sp)
{
    const char *p = memchr(line, ' ', n);
    if (!p || p == line || (size_t)(p - line) + 1 >= n || memchr(p + 1, ' ', n - (size_t)(p - line) - 1)) return 0;
    *sp = (size_t)(p - line);
    return 1;
}

/* Register merges from lines[0..count); the merged token must be in the vocabulary. */
static t2s_status add_merges(clip_tokenizer *t, const char *path, char **lines, size_t *lens, int count,
                             int first_line_no)
{
    if (!pairs_alloc(t, (size_t)count)) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    char buf[1024];
    for (int r = 0; r < count; r++) {
        size_t sp, n = lens[r];
        if (!split_merge(lines[r], n, &sp) || n >= sizeof buf)
            return t2s_fail(T2S_E_INPUT, "%s:%d: not a merge line \"a b\"", path, first_line_no + r);
        int32_t a = vocab_find(t, lines[r], sp), b = vocab_find(t, lines[r] + sp + 1, n - sp - 1);
        memcpy(buf, lines[r], sp);
        memcpy(buf + sp, lines[r] + sp + 1, n - sp - 1);
        int32_t m = vocab_find(t, buf, n - 1);
        if (a < 0 || b < 0 || m < 0)
            return t2s_fail(T2S_E_INPUT, "%s:%d: merge \"%.*s\": %s not in the vocabulary", path,
                            first_line_no + r, (int)n, lines[r],
                            a < 0 ? "first part" : b < 0 ? "second part" : "merged token");
        if (!pair_put(t, a, b, r, m)) { t2s_clear_error(); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
    }
    t->n_merges = count;
    return T2S_OK;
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

static t2s_status find_specials(clip_tokenizer *t, const char *path)
{
    t->sot = vocab_find(t, "<|startoftext|>", 15);
    t->eot = vocab_find(t, "<|endoftext|>", 13);
    if (t->sot < 0 || t->eot < 0)
        return t2s_fail(T2S_E_INPUT, "%s: vocabulary has no %s token", path, t->sot < 0 ? "<|startoftext|>" : "<|endoftext|>");
    int32_t enc[256];
    uint8_t order[256];
    byte_unicode_table(enc, order);
    for (int b = 0; b < 256; b++) {
        char s[16];
        int n = (int)utf8proc_encode_char(enc[b], (utf8proc_uint8_t *)s);
        t->byte_id[b] = vocab_find(t, s, (size_t)n);
        memcpy(s + n, "</w>", 4);
        t->byte_eow_id[b] = vocab_find(t, s, (size_t)n + 4);
        if (t->byte_id[b] < 0 || t->byte_eow_id[b] < 0)
            return t2s_fail(T2S_E_INPUT, "%s: vocabulary lacks the symbol of byte 0x%02x%s", path, b,
                            t->byte_id[b] < 0 ? "" : " with </w>");
    }
    return T2S_OK;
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
    if (n < 258 || !vocab_alloc(t, n)) {
        cJSON_Delete(root);
        return n < 258 ? t2s_fail(T2S_E_INPUT, "%s: only %d tokens", vocab_path, n)
                       : t2s_fail(T2S_E_RUNTIME, "%s: out of memory", vocab_path);
    }
    unsigned char *seen = calloc((size_t)n, 1);
    for (cJSON *e = root->child; e && st == T2S_OK; e = e->next) {
        double v = cJSON_IsNumber(e) ? e->valuedouble : -1;
        if (v < 0 || v >= n || v != (int)v)
            st = t2s_fail(T2S_E_INPUT, "%s: token \"%s\": id must be an integer in [0, %d)", vocab_path, e->string, n);
        else if (seen[(int)v])
            st = t2s_fail(T2S_E_INPUT, "%s: token \"%s\": id %d used twice", vocab_path, e->string, (int)v);
        else {
            seen[(int)v] = 1;
            if (!vocab_add(t, (int32_t)v, e->string, strlen(e->string)))
                st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", vocab_path);
        }
    }
    free(seen);
    cJSON_Delete(root);
    T2S_TRY(st);
    T2S_TRY(find_specials(t, vocab_path));

    T2S_TRY(t2s_read_file(merges_path, &text, &size));
    char **lines;
    size_t *lens;
    int nl = split_lines(text, size, &lines, &lens);
    if (nl < 0) { free(text); free(lines); free(lens); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", merges_path); }
    int first = (nl > 0 && !strncmp(lines[0], "#version", 8)) ? 1 : 0;
    int count = nl - first;
    while (count > 0 && lens[first + count - 1] == 0) count--; /* trailing empty lines */
    st = add_merges(t, merges_path, lines + first, lens + first, count, first + 1);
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
    if (st == T2S_OK && !vocab_alloc(t, n_vocab)) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    if (st == T2S_OK) {
        int32_t enc[256];
        uint8_t order[256];
        byte_unicode_table(enc, order);
        char s[1024];
        for (int i = 0; i < 256 && st == T2S_OK; i++) {
            int n = (int)utf8proc_encode_char(enc[order[i]], (utf8proc_uint8_t *)s);
            memcpy(s + n, "</w>", 4);
            if (!vocab_add(t, i, s, (size_t)n) || !vocab_add(t, 256 + i, s, (size_t)n + 4))
                st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        for (int r = 0; r < n_merges && st == T2S_OK; r++) {
            size_t sp, n = lens[1 + r];
            if (!split_merge(lines[1 + r], n, &sp) || n >= sizeof s) {
                st = t2s_fail(T2S_E_INPUT, "%s:%d: not a merge line \"a b\"", path, r + 2);
                break;
            }
            memcpy(s, lines[1 + r], sp);
            memcpy(s + sp, lines[1 + r] + sp + 1, n - sp - 1);
            if (!vocab_add(t, 512 + r, s, n - 1)) st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
        }
        if (st == T2S_OK && (!vocab_add(t, n_vocab - 2, "<|startoftext|>", 15) || !vocab_add(t, n_vocab - 1, "<|endoftext|>", 13)))
            st = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    }
    if (st == T2S_OK) st = find_specials(t, path);
    if (st == T2S_OK) st = add_merges(t, path, lines + 1, lens + 1, n_merges, 2);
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
    if (!t) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    t2s_status st = oa ? load_openai(t, oa) : load_hf(t, hf_vocab, hf_merges);
    if (st == T2S_OK) {
        static const char pattern[] =
            "<\\|startoftext\\|>|<\\|endoftext\\|>|'s|'t|'re|'ve|'m|'ll|'d|[\\p{L}]+|[\\p{N}]|[^\\s\\p{L}\\p{N}]+";
        int err;
        PCRE2_SIZE off;
        t->re = pcre2_compile((PCRE2_SPTR)pattern, PCRE2_ZERO_TERMINATED, PCRE2_UTF | PCRE2_UCP | PCRE2_CASELESS,
                              &err, &off, NULL);
        if (!t->re) st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: cannot compile the pre-split pattern (PCRE2 error %d)", err);
        else pcre2_jit_compile(t->re, PCRE2_JIT_COMPLETE); /* optional speed-up; falls back to the interpreter */
    }
    if (st != T2S_OK) { clip_tokenizer_free(t); return st; }
    *out = t;
    return T2S_OK;
}

int clip_tokenizer_vocab_size(const clip_tokenizer *t) { return t->n_vocab; }
int clip_tokenizer_merge_count(const clip_tokenizer *t) { return t->n_merges; }
int clip_tokenizer_sot(const clip_tokenizer *t) { return t->sot; }
int clip_tokenizer_eot(const clip_tokenizer *t) { return t->eot; }

const char *clip_tokenizer_token_text(const clip_tokenizer *t, int id)
{
    return id >= 0 && id < t->n_vocab ? t->strings + t->offset[id] : NULL;
}

int clip_tokenizer_token_id(const clip_tokenizer *t, const char *text) { return vocab_find(t, text, strlen(text)); }

int clip_tokenizer_merge_rank(const clip_tokenizer *t, const char *a, const char *b)
{
    int32_t ia = vocab_find(t, a, strlen(a)), ib = vocab_find(t, b, strlen(b));
    if (ia < 0 || ib < 0) return -1;
    const pair_slot *p = pair_get(t, ia, ib);
    return p ? p->rank : -1;
}

/* ------------------------------------------------------------------------------------------ */
/* Encoding                                                                                    */

typedef struct idbuf {
    int32_t *v;
    int n, cap;
} idbuf;

static int id_push(idbuf *b, int32_t id)
{
    if (b->n == b->cap) {
        int cap = b->cap ? 2 * b->cap : 64;
        int32_t *v = realloc(b->v, (size_t)cap * sizeof *v);
        if (!v) return 0;
        b->v = v;
        b->cap = cap;
    }
    b->v[b->n++] = id;
    return 1;
}

/* BPE of one pre-split piece (raw UTF-8 bytes): merge the lowest-ranked adjacent pair, every
 * non-overlapping occurrence left to right, until no adjacent pair is a merge. */
static int bpe_piece(const clip_tokenizer *t, const unsigned char *s, size_t n, int32_t *work, idbuf *out)
{
    size_t m = n;
    for (size_t i = 0; i < n; i++) work[i] = i + 1 < n ? t->byte_id[s[i]] : t->byte_eow_id[s[i]];
    while (m > 1) {
        int32_t best = INT32_MAX, a = -1, b = -1, merged = -1;
        for (size_t i = 0; i + 1 < m; i++) {
            const pair_slot *p = pair_get(t, work[i], work[i + 1]);
            if (p && p->rank < best) { best = p->rank; a = work[i]; b = work[i + 1]; merged = p->merged; }
        }
        if (merged < 0) break;
        size_t w = 0;
        for (size_t i = 0; i < m;) {
            if (i + 1 < m && work[i] == a && work[i + 1] == b) { work[w++] = merged; i += 2; }
            else work[w++] = work[i++];
        }
        m = w;
    }
    for (size_t i = 0; i < m; i++)
        if (!id_push(out, work[i])) return 0;
    return 1;
}

t2s_status clip_encode(const clip_tokenizer *t, const char *text, int32_t **ids, int *n)
{
    *ids = NULL;
    *n = 0;
    char *norm;
    T2S_TRY(clip_normalize_text(text, &norm));
    size_t len = strlen(norm);
    pcre2_match_data *md = pcre2_match_data_create_from_pattern(t->re, NULL);
    int32_t *work = malloc((len + 1) * sizeof *work);
    idbuf out = {0};
    t2s_status st = T2S_OK;
    if (!md || !work) st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
    PCRE2_SIZE pos = 0;
    while (st == T2S_OK && pos < len) {
        int rc = pcre2_match(t->re, (PCRE2_SPTR)norm, len, pos, 0, md, NULL);
        if (rc == PCRE2_ERROR_NOMATCH) break; /* only whitespace is left */
        if (rc < 0) { st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: PCRE2 match error %d", rc); break; }
        PCRE2_SIZE *ov = pcre2_get_ovector_pointer(md);
        size_t a = ov[0], b = ov[1];
        if (b <= a) { st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: empty pre-split match"); break; }
        if (b - a == 15 && !memcmp(norm + a, "<|startoftext|>", 15)) {
            if (!id_push(&out, t->sot)) st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
        } else if (b - a == 13 && !memcmp(norm + a, "<|endoftext|>", 13)) {
            if (!id_push(&out, t->eot)) st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
        } else if (!bpe_piece(t, (const unsigned char *)norm + a, b - a, work, &out)) {
            st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
        }
        pos = b;
    }
    pcre2_match_data_free(md);
    free(work);
    free(norm);
    if (st != T2S_OK) { free(out.v); return st; }
    *ids = out.v;
    *n = out.n;
    return T2S_OK;
}

t2s_status clip_tokenize_ctx(const clip_tokenizer *t, const char *text, int context, int32_t *ids, int *n,
                             int *truncated)
{
    if (context == 0) context = CLIP_CONTEXT_LENGTH;
    *n = 0;
    if (truncated) *truncated = 0;
    if (context < 2) return t2s_fail(T2S_E_USAGE, "clip_tokenize: context %d is shorter than 2", context);
    int32_t *bpe;
    int m;
    T2S_TRY(clip_encode(t, text, &bpe, &m));
    int keep = m;
    if (m + 2 > context) {
        keep = context - 2;
        int shown = (int)strlen(text);
        if (shown > 60) {
            shown = 60;
            while (shown > 0 && ((unsigned char)text[shown] & 0xC0) == 0x80) shown--; /* whole characters */
        }
        T2S_WARN("CLIP text longer than %d tokens (%d): cut to %d tokens (\"%.*s%s\")", context, m + 2, context, shown,
                 text, text[shown] ? "..." : "");
        if (truncated) *truncated = 1;
    }
    memset(ids, 0, (size_t)context * sizeof *ids);
    ids[0] = t->sot;
    if (keep) memcpy(ids + 1, bpe, (size_t)keep * sizeof *ids);
    ids[keep + 1] = t->eot;
    *n = keep + 2;
    free(bpe);
    return T2S_OK;
}

t2s_status clip_tokenize(const clip_tokenizer *t, const char *text, int32_t ids[CLIP_CONTEXT_LENGTH], int *n)
{
    return clip_tokenize_ctx(t, text, CLIP_CONTEXT_LENGTH, ids, n, NULL);
}

/* ------------------------------------------------------------------------------------------ */
/* Decoding                                                                                    */

/* Append bytes of UTF-8 text s[0..n) to out, replacing each maximal invalid subsequence with
 * U+FFFD (Python's errors="replace"). */
static size_t utf8_replace(const unsigned char *s, size_t n, char *out)
{
    size_t o = 0, i = 0;
    while (i < n) {
        unsigned char c = s[i];
        int need;
        unsigned char lo = 0x80, hi = 0xBF;
        if (c < 0x80) { out[o++] = (char)c; i++; continue; }
        else if (c >= 0xC2 && c <= 0xDF) need = 1;
        else if (c >= 0xE0 && c <= 0xEF) { need = 2; if (c == 0xE0) lo = 0xA0; if (c == 0xED) hi = 0x9F; }
        else if (c >= 0xF0 && c <= 0xF4) { need = 3; if (c == 0xF0) lo = 0x90; if (c == 0xF4) hi = 0x8F; }
        else { memcpy(out + o, "\xEF\xBF\xBD", 3); o += 3; i++; continue; }
        size_t k = 1;
        while ((int)k <= need && i + k < n && s[i + k] >= (k == 1 ? lo : 0x80) && s[i + k] <= (k == 1 ? hi : 0xBF)) k++;
        if ((int)k == need + 1) { memcpy(out + o, s + i, k); o += k; }
        else { memcpy(out + o, "\xEF\xBF\xBD", 3); o += 3; }
        i += k;
    }
    return o;
}

t2s_status clip_detokenize(const clip_tokenizer *t, const int32_t *ids, int n, int flags, char **out)
{
    *out = NULL;
    int32_t enc[256];
    uint8_t order[256];
    int16_t dec[512];
    byte_unicode_table(enc, order);
    for (int i = 0; i < 512; i++) dec[i] = -1;
    for (int b = 0; b < 256; b++) dec[enc[b]] = (int16_t)b;
    size_t cap = 64, len = 0;
    for (int i = 0; i < n; i++) {
        if (ids[i] < 0 || ids[i] >= t->n_vocab)
            return t2s_fail(T2S_E_INPUT, "token id %d is outside the vocabulary (0..%d)", ids[i], t->n_vocab - 1);
        cap += strlen(t->strings + t->offset[ids[i]]);
    }
    unsigned char *raw = malloc(cap);
    if (!raw) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    for (int i = 0; i < n; i++) {
        if (flags & CLIP_DECODE_SKIP_SPECIAL) {
            if (ids[i] == t->eot) break; /* what follows is padding */
            if (ids[i] == t->sot) continue;
        }
        const char *s = t->strings + t->offset[ids[i]];
        size_t sl = strlen(s);
        for (size_t k = 0; k < sl;) {
            utf8proc_int32_t c;
            utf8proc_ssize_t r = utf8proc_iterate((const utf8proc_uint8_t *)s + k, (utf8proc_ssize_t)(sl - k), &c);
            if (r <= 0 || c >= 512 || dec[c] < 0) {
                free(raw);
                return t2s_fail(T2S_E_INPUT, "token %d (\"%s\") has a character outside the byte-to-unicode map", ids[i], s);
            }
            raw[len++] = (unsigned char)dec[c];
            k += (size_t)r;
        }
    }
    /* "</w>" -> " " (on the joined bytes, as OpenAI's decode does) */
    size_t w = 0;
    for (size_t i = 0; i < len;) {
        if (i + 4 <= len && !memcmp(raw + i, "</w>", 4)) { raw[w++] = ' '; i += 4; }
        else raw[w++] = raw[i++];
    }
    char *text = malloc(3 * w + 1);
    if (!text) { free(raw); return t2s_fail(T2S_E_RUNTIME, "out of memory"); }
    size_t o = utf8_replace(raw, w, text);
    text[o] = 0;
    free(raw);
    *out = text;
    return T2S_OK;
}

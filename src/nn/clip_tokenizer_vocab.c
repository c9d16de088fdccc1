/* CLIP tokenizer tables: token strings <-> ids, the merge pairs by symbol ids, every byte's
 * initial symbols, and the public look-ups on them. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <utf8proc.h>

#include "nn/clip_tokenizer_internal.h"

void clip_byte_unicode_table(int32_t enc[256], uint8_t order[256])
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

int32_t clip_vocab_find(const clip_tokenizer *t, const char *s, size_t n)
{
    uint32_t id = t2s_hmap_get(&t->ids, s, n);
    return id == T2S_HMAP_NONE ? -1 : (int32_t)id;
}

int clip_vocab_add(clip_tokenizer *t, int32_t id, const char *s, size_t n)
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

int clip_vocab_alloc(clip_tokenizer *t, int n)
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
    t->pairs[i] = (clip_pair){rank, merged}; /* a repeated merge: the last rank wins */
    return 1;
}

const clip_pair *clip_pair_get(const clip_tokenizer *t, int32_t a, int32_t b)
{
    int32_t key[2] = {a, b};
    uint32_t i = t2s_hmap_get(&t->pair_ids, key, 0);
    return i == T2S_HMAP_NONE ? NULL : &t->pairs[i];
}

/* CLIP symbols never contain a space: the byte-to-unicode map sends ' ' to U+0120. */
int clip_split_merge(const char *line, size_t n, size_t *sp)
{
    const char *p = memchr(line, ' ', n);
    if (!p || p == line || (size_t)(p - line) + 1 >= n || memchr(p + 1, ' ', n - (size_t)(p - line) - 1)) return 0;
    *sp = (size_t)(p - line);
    return 1;
}

t2s_status clip_vocab_add_merges(clip_tokenizer *t, const char *path, char **lines, size_t *lens, int count,
                                 int first_line_no)
{
    if (!pairs_alloc(t, (size_t)count)) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    char buf[1024];
    for (int r = 0; r < count; r++) {
        size_t sp, n = lens[r];
        if (!clip_split_merge(lines[r], n, &sp) || n >= sizeof buf)
            return t2s_fail(T2S_E_INPUT, "%s:%d: not a merge line \"a b\"", path, first_line_no + r);
        int32_t a = clip_vocab_find(t, lines[r], sp), b = clip_vocab_find(t, lines[r] + sp + 1, n - sp - 1);
        memcpy(buf, lines[r], sp);
        memcpy(buf + sp, lines[r] + sp + 1, n - sp - 1);
        int32_t m = clip_vocab_find(t, buf, n - 1);
        if (a < 0 || b < 0 || m < 0)
            return t2s_fail(T2S_E_INPUT, "%s:%d: merge \"%.*s\": %s not in the vocabulary", path,
                            first_line_no + r, (int)n, lines[r],
                            a < 0 ? "first part" : b < 0 ? "second part" : "merged token");
        if (!pair_put(t, a, b, r, m)) { t2s_clear_error(); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
    }
    t->n_merges = count;
    return T2S_OK;
}

t2s_status clip_vocab_find_specials(clip_tokenizer *t, const char *path)
{
    t->sot = clip_vocab_find(t, "<|startoftext|>", 15);
    t->eot = clip_vocab_find(t, "<|endoftext|>", 13);
    if (t->sot < 0 || t->eot < 0)
        return t2s_fail(T2S_E_INPUT, "%s: vocabulary has no %s token", path, t->sot < 0 ? "<|startoftext|>" : "<|endoftext|>");
    int32_t enc[256];
    uint8_t order[256];
    clip_byte_unicode_table(enc, order);
    for (int b = 0; b < 256; b++) {
        char s[16];
        int n = (int)utf8proc_encode_char(enc[b], (utf8proc_uint8_t *)s);
        t->byte_id[b] = clip_vocab_find(t, s, (size_t)n);
        memcpy(s + n, "</w>", 4);
        t->byte_eow_id[b] = clip_vocab_find(t, s, (size_t)n + 4);
        if (t->byte_id[b] < 0 || t->byte_eow_id[b] < 0)
            return t2s_fail(T2S_E_INPUT, "%s: vocabulary lacks the symbol of byte 0x%02x%s", path, b,
                            t->byte_id[b] < 0 ? "" : " with </w>");
    }
    return T2S_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Public look-ups                                                                             */

int clip_tokenizer_vocab_size(const clip_tokenizer *t) { return t->n_vocab; }
int clip_tokenizer_merge_count(const clip_tokenizer *t) { return t->n_merges; }
int clip_tokenizer_sot(const clip_tokenizer *t) { return t->sot; }
int clip_tokenizer_eot(const clip_tokenizer *t) { return t->eot; }

const char *clip_tokenizer_token_text(const clip_tokenizer *t, int id)
{
    return id >= 0 && id < t->n_vocab ? t->strings + t->offset[id] : NULL;
}

int clip_tokenizer_token_id(const clip_tokenizer *t, const char *text) { return clip_vocab_find(t, text, strlen(text)); }

int clip_tokenizer_merge_rank(const clip_tokenizer *t, const char *a, const char *b)
{
    int32_t ia = clip_vocab_find(t, a, strlen(a)), ib = clip_vocab_find(t, b, strlen(b));
    if (ia < 0 || ib < 0) return -1;
    const clip_pair *p = clip_pair_get(t, ia, ib);
    return p ? p->rank : -1;
}

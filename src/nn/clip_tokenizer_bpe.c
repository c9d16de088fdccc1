/* CLIP byte pair encoding: each pre-split piece's bytes merged by rank, the special tokens, the
 * sequence cut to the context, and decoding ids back to text (clip_tokenizer.h). */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <utf8proc.h>

#include "nn/clip_normalize.h"
#include "core/vec_i32.h"
#include "nn/clip_tokenizer_internal.h"

/* ------------------------------------------------------------------------------------------ */
/* Encoding                                                                                    */

typedef t2s_vec_i32 idbuf; /* token ids */
#define id_push t2s_vec_i32_push

/* BPE of one pre-split piece (raw UTF-8 bytes): merge the lowest-ranked adjacent pair, every
 * non-overlapping occurrence left to right, until no adjacent pair is a merge. */
static int bpe_piece(const clip_tokenizer *t, const unsigned char *s, size_t n, int32_t *work, idbuf *out)
{
    size_t m = n;
    for (size_t i = 0; i < n; i++) work[i] = i + 1 < n ? t->byte_id[s[i]] : t->byte_eow_id[s[i]];
    while (m > 1) {
        int32_t best = INT32_MAX, a = -1, b = -1, merged = -1;
        for (size_t i = 0; i + 1 < m; i++) {
            const clip_pair *p = clip_pair_get(t, work[i], work[i + 1]);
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

typedef struct encode_state {
    const clip_tokenizer *t;
    int32_t *work; /* bpe_piece's symbols: room for the whole text */
    idbuf out;
} encode_state;

static t2s_status encode_piece(void *ctx, const char *piece, size_t n)
{
    encode_state *e = ctx;
    int ok;
    if (n == 15 && !memcmp(piece, "<|startoftext|>", 15)) ok = id_push(&e->out, e->t->sot);
    else if (n == 13 && !memcmp(piece, "<|endoftext|>", 13)) ok = id_push(&e->out, e->t->eot);
    else ok = bpe_piece(e->t, (const unsigned char *)piece, n, e->work, &e->out);
    return ok ? T2S_OK : t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
}

t2s_status clip_encode(const clip_tokenizer *t, const char *text, int32_t **ids, int *n)
{
    *ids = NULL;
    *n = 0;
    char *norm;
    T2S_TRY(clip_normalize_text(text, &norm));
    size_t len = strlen(norm);
    encode_state e = {t, malloc((len + 1) * sizeof *e.work), {0}};
    t2s_status st = e.work ? clip_presplit_each(t->presplit, norm, len, encode_piece, &e)
                           : t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
    free(e.work);
    free(norm);
    if (st != T2S_OK) { free(e.out.v); return st; }
    *ids = e.out.v;
    *n = (int)e.out.n;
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
        if (truncated) *truncated = m + 2;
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
    clip_byte_unicode_table(enc, order);
    for (int i = 0; i < 512; i++) dec[i] = -1;
    for (int b = 0; b < 256; b++) dec[enc[b]] = (int16_t)b;
    size_t cap = 64, len = 0;
    for (int i = 0; i < n; i++) {
        if (ids[i] < 0 || ids[i] >= t->n_vocab)
            return t2s_fail(T2S_E_INPUT, "token id %d is outside the vocabulary (0..%d)", ids[i], t->n_vocab - 1);
        cap += strlen(t->strings + t->offset[ids[i]]);
    }
    unsigned char *raw = malloc(cap);
    if (!raw) return T2S_NOMEM("allocation");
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
    if (!text) { free(raw); return T2S_NOMEM("allocation"); }
    size_t o = utf8_replace(raw, w, text);
    text[o] = 0;
    free(raw);
    *out = text;
    return T2S_OK;
}

/* CLIP BPE tokenizer: see clip_tokenizer.h for the exact behaviour being reproduced. */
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
#include "core/log.h"

/* ------------------------------------------------------------------------------------------ */
/* Small containers                                                                            */

typedef struct cpbuf { /* a growable array of Unicode code points */
    int32_t *v;
    size_t n, cap;
} cpbuf;

static int cp_push(cpbuf *b, int32_t c)
{
    if (b->n == b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 64;
        int32_t *v = realloc(b->v, cap * sizeof *v);
        if (!v) return 0;
        b->v = v;
        b->cap = cap;
    }
    b->v[b->n++] = c;
    return 1;
}

static void cp_swap(cpbuf *a, cpbuf *b)
{
    cpbuf t = *a;
    *a = *b;
    *b = t;
}

static int cp_equal(const cpbuf *a, const cpbuf *b)
{
    return a->n == b->n && (a->n == 0 || !memcmp(a->v, b->v, a->n * sizeof *a->v));
}

static t2s_status utf8_to_cp(const char *s, size_t len, cpbuf *out)
{
    out->n = 0;
    size_t i = 0;
    while (i < len) {
        utf8proc_int32_t c;
        utf8proc_ssize_t k = utf8proc_iterate((const utf8proc_uint8_t *)s + i, (utf8proc_ssize_t)(len - i), &c);
        if (k <= 0) return t2s_fail(T2S_E_INPUT, "text is not valid UTF-8 (byte %zu)", i);
        if (!cp_push(out, c)) return t2s_fail(T2S_E_RUNTIME, "out of memory");
        i += (size_t)k;
    }
    return T2S_OK;
}

static char *cp_to_utf8(const cpbuf *b)
{
    char *s = malloc(4 * b->n + 1);
    if (!s) return NULL;
    size_t n = 0;
    for (size_t i = 0; i < b->n; i++) n += (size_t)utf8proc_encode_char(b->v[i], (utf8proc_uint8_t *)s + n);
    s[n] = 0;
    return s;
}

/* ------------------------------------------------------------------------------------------ */
/* HTML entities (Python's html.unescape and ftfy's stricter variant)                         */

/* The HTML5 named character references, generated at build time from Python's html.entities
 * (tools/gen_html_entities.py): names as html.unescape looks them up, "amp;" and the legacy
 * "amp" separately; values of one to three code points. Sorted by name (strcmp). */
typedef struct html_entity {
    const char *name;
    int32_t cp[3];
} html_entity;
#include "html_entities.inc"

static const html_entity *entity_find(const html_entity *t, size_t n, const char *key)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        const size_t mid = (lo + hi) / 2;
        const int c = strcmp(t[mid].name, key);
        if (!c) return &t[mid];
        if (c < 0) lo = mid + 1;
        else hi = mid;
    }
    return NULL;
}

/* Windows-1252 for 0x80..0x9F (undefined bytes map to themselves, as Python's html module and
 * ftfy's "sloppy" codec do). */
static const uint16_t cp1252_c1[32] = {
    0x20AC, 0x81, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
    0x2039, 0x0152, 0x8D, 0x017D, 0x8F, 0x90, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
    0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0x9D, 0x017E, 0x0178};

/* The entity `name` (n code points, without ';') followed by ';' when semi (html5 table), or
 * its upper-case spelling that ftfy decodes (upper). NULL when unknown. */
static const html_entity *entity_lookup(const int32_t *name, size_t n, int semi, int upper)
{
    char buf[40];
    if (n == 0 || n + 2 >= sizeof buf) return NULL;
    for (size_t i = 0; i < n; i++) {
        if (name[i] <= 0 || name[i] > 127) return NULL;
        buf[i] = (char)name[i];
    }
    buf[n] = ';';
    buf[n + (size_t)semi] = 0;
    return upper ? entity_find(ftfy_upper_entities, sizeof ftfy_upper_entities / sizeof ftfy_upper_entities[0], buf)
                 : entity_find(html5_entities, sizeof html5_entities / sizeof html5_entities[0], buf);
}

static int push_entity(cpbuf *out, const html_entity *e)
{
    for (int k = 0; k < 3 && e->cp[k]; k++)
        if (!cp_push(out, e->cp[k])) return 0;
    return 1;
}

/* Python html._replace_charref for a numeric reference: appends the replacement. */
static int push_charref(cpbuf *out, uint64_t num)
{
    if (num == 0) return cp_push(out, 0xFFFD);
    if (num == 0x0D) return cp_push(out, '\r');
    if (num >= 0x80 && num <= 0x9F) return cp_push(out, cp1252_c1[num - 0x80]);
    if ((num >= 0xD800 && num <= 0xDFFF) || num > 0x10FFFF) return cp_push(out, 0xFFFD);
    if ((num >= 0x1 && num <= 0x8) || (num >= 0xE && num <= 0x1F) || (num >= 0x7F && num <= 0x9F) ||
        (num >= 0xFDD0 && num <= 0xFDEF) || num == 0xB || (num & 0xFFFE) == 0xFFFE)
        return 1; /* invalid code points are dropped */
    return cp_push(out, (int32_t)num);
}

static int is_digit_cp(int32_t c) { return c >= '0' && c <= '9'; }
static int is_hex_cp(int32_t c) { return is_digit_cp(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }
static int is_alnum_ascii(int32_t c) { return is_digit_cp(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

/* Parse digits starting at p (hex or decimal); saturates above 0x10FFFF. */
static uint64_t parse_num(const int32_t *p, size_t n, int hex)
{
    uint64_t v = 0;
    for (size_t i = 0; i < n; i++) {
        int32_t c = p[i];
        int d = is_digit_cp(c) ? c - '0' : (c | 0x20) - 'a' + 10;
        v = v * (hex ? 16 : 10) + (uint64_t)d;
        if (v > 0x10FFFF) v = 0x110000;
    }
    return v;
}

/* html.unescape: re.sub(r'&(#[0-9]+;?|#[xX][0-9a-fA-F]+;?|[^\t\n\f <&#;]{1,32};?)', ...). */
static int html_unescape(const cpbuf *in, cpbuf *out)
{
    out->n = 0;
    const int32_t *s = in->v;
    size_t n = in->n, i = 0;
    while (i < n) {
        if (s[i] != '&') {
            if (!cp_push(out, s[i++])) return 0;
            continue;
        }
        size_t j = i + 1;
        if (j < n && s[j] == '#') {
            int hex = j + 1 < n && (s[j + 1] == 'x' || s[j + 1] == 'X');
            size_t d0 = j + 1 + (size_t)hex, d = d0;
            while (d < n && (hex ? is_hex_cp(s[d]) : is_digit_cp(s[d]))) d++;
            if (d == d0 && hex) { /* "&#x" without hex digits: "&#" + "x..." is not a reference */
                hex = 0;
                d0 = d = j + 1;
            }
            if (d == d0) { /* no digits: '&' stays */
                if (!cp_push(out, s[i++])) return 0;
                continue;
            }
            if (!push_charref(out, parse_num(s + d0, d - d0, hex))) return 0;
            i = d < n && s[d] == ';' ? d + 1 : d;
            continue;
        }
        size_t k = j;
        while (k < n && k - j < 32 && s[k] != '\t' && s[k] != '\n' && s[k] != '\f' && s[k] != ' ' &&
               s[k] != '<' && s[k] != '&' && s[k] != '#' && s[k] != ';')
            k++;
        if (k == j) {
            if (!cp_push(out, s[i++])) return 0;
            continue;
        }
        int semi = k < n && s[k] == ';';
        size_t end = k + (size_t)semi; /* the match is s[j..end) */
        const html_entity *e = entity_lookup(s + j, k - j, semi, 0);
        if (e) {
            if (!push_entity(out, e)) return 0;
            i = end;
            continue;
        }
        /* the longest name without ';' that is a prefix (at least 2 characters), rest kept */
        size_t len = end - j, x;
        for (x = len - 1; x >= 2; x--) {
            if (x > k - j) continue;
            if ((e = entity_lookup(s + j, x, 0, 0)) != NULL) break;
        }
        if (x >= 2 && e) {
            if (!push_entity(out, e)) return 0;
            i = j + x;
            continue;
        }
        for (size_t t = i; t < end; t++)
            if (!cp_push(out, s[t])) return 0;
        i = end;
    }
    return 1;
}

/* ftfy's unescape_html: only &name; / &#..; with ';' (regex &#?[0-9A-Za-z]{1,24};), names
 * case-sensitive, an all-upper-case spelling of a name gives the upper-case character. */
static int ftfy_unescape(const cpbuf *in, cpbuf *out)
{
    out->n = 0;
    const int32_t *s = in->v;
    size_t n = in->n, i = 0;
    while (i < n) {
        if (s[i] == '&') {
            size_t j = i + 1, numeric = j < n && s[j] == '#';
            size_t k = j + numeric;
            while (k < n && k - (j + numeric) < 24 && is_alnum_ascii(s[k])) k++;
            if (k > j + numeric && k < n && s[k] == ';') {
                const int32_t *name = s + j + numeric;
                size_t len = k - j - numeric;
                if (numeric) {
                    int hex = name[0] == 'x' || name[0] == 'X';
                    int ok = len > (size_t)hex;
                    for (size_t t = (size_t)hex; t < len && ok; t++) ok = hex ? is_hex_cp(name[t]) : is_digit_cp(name[t]);
                    if (ok) {
                        if (!push_charref(out, parse_num(name + hex, len - hex, hex))) return 0;
                        i = k + 1;
                        continue;
                    }
                } else {
                    /* the names that end in ';', or an all-capitals spelling of a lower-case one */
                    const html_entity *e = entity_lookup(name, len, 1, 0);
                    if (!e) e = entity_lookup(name, len, 1, 1);
                    if (e) {
                        if (!push_entity(out, e)) return 0;
                        i = k + 1;
                        continue;
                    }
                }
            }
        }
        if (!cp_push(out, s[i++])) return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------------------------------ */
/* Text normalisation                                                                          */

/* Python str.isspace(): bidi class WS/B/S or category Zs. */
static int py_isspace(int32_t c)
{
    return (c >= 0x09 && c <= 0x0D) || (c >= 0x1C && c <= 0x20) || c == 0x85 || c == 0xA0 ||
           c == 0x1680 || (c >= 0x2000 && c <= 0x200A) || c == 0x2028 || c == 0x2029 || c == 0x202F ||
           c == 0x205F || c == 0x3000;
}

/* ftfy remove_control_chars */
static int ftfy_control(int32_t c)
{
    return (c >= 0 && c <= 8) || c == 0x0B || (c >= 0x0E && c <= 0x1F) || c == 0x7F ||
           (c >= 0x206A && c <= 0x206F) || c == 0xFEFF || (c >= 0xFFF9 && c <= 0xFFFC);
}

static int ftfy_ligature(int32_t c)
{
    return c == 0x132 || c == 0x133 || c == 0x149 || (c >= 0x1C4 && c <= 0x1CC) ||
           (c >= 0x1F1 && c <= 0x1F3) || (c >= 0xFB00 && c <= 0xFB06);
}

/* Append the NFKC form of one code point. */
static int push_nfkc(cpbuf *out, int32_t c)
{
    utf8proc_uint8_t u[8];
    utf8proc_ssize_t k = utf8proc_encode_char(c, u);
    u[k] = 0;
    utf8proc_uint8_t *m = utf8proc_NFKC(u);
    if (!m) return cp_push(out, c);
    const utf8proc_uint8_t *p = m;
    while (*p) {
        utf8proc_int32_t d;
        utf8proc_ssize_t r = utf8proc_iterate(p, -1, &d);
        if (r <= 0) break;
        if (!cp_push(out, d)) { free(m); return 0; }
        p += r;
    }
    free(m);
    return 1;
}

/* One pass of the ftfy fixers that apply to already-decoded text (see the header). */
static int ftfy_pass(const cpbuf *in, cpbuf *out, int unescape)
{
    cpbuf tmp = {0};
    const cpbuf *src = in;
    if (unescape) {
        if (!ftfy_unescape(in, &tmp)) { free(tmp.v); return 0; }
        src = &tmp;
    }
    out->n = 0;
    const int32_t *s = src->v;
    size_t n = src->n;
    int ok = 1;
    for (size_t i = 0; i < n && ok; i++) {
        int32_t c = s[i];
        if (c == 0x1B && i + 1 < n && s[i + 1] == '[') { /* terminal escape \033[ (digits|;)* letter */
            size_t k = i + 2;
            while (k < n && (is_digit_cp(s[k]) || s[k] == ';')) k++;
            if (k < n && ((s[k] >= 'a' && s[k] <= 'z') || (s[k] >= 'A' && s[k] <= 'Z'))) {
                i = k;
                continue;
            }
        }
        if (c >= 0x80 && c <= 0x9F) c = cp1252_c1[c - 0x80];
        if (c == '\r') { /* line breaks: \r\n and \r -> \n */
            if (i + 1 < n && s[i + 1] == '\n') i++;
            c = '\n';
        }
        if (c == 0x2028 || c == 0x2029 || c == 0x85) c = '\n';
        if (c == 0x02BC || (c >= 0x2018 && c <= 0x201B)) c = '\'';
        if (c >= 0x201C && c <= 0x201F) c = '"';
        if (ftfy_control(c)) continue;
        if (c == 0x3000) c = ' ';
        if (ftfy_ligature(c) || (c >= 0xFF01 && c <= 0xFFEF)) ok = push_nfkc(out, c);
        else ok = cp_push(out, c);
    }
    free(tmp.v);
    return ok;
}

/* utf8proc NFC of a code point buffer, in place. */
static int nfc(cpbuf *b)
{
    char *u = cp_to_utf8(b);
    if (!u) return 0;
    utf8proc_uint8_t *m = utf8proc_NFC((const utf8proc_uint8_t *)u);
    free(u);
    if (!m) return 0;
    t2s_status s = utf8_to_cp((const char *)m, strlen((const char *)m), b);
    free(m);
    return s == T2S_OK;
}

static int is_cased(int32_t c)
{
    utf8proc_category_t k = utf8proc_category(c);
    return k == UTF8PROC_CATEGORY_LU || k == UTF8PROC_CATEGORY_LL || k == UTF8PROC_CATEGORY_LT;
}

static int is_case_ignorable(int32_t c)
{
    utf8proc_category_t k = utf8proc_category(c);
    if (k == UTF8PROC_CATEGORY_MN || k == UTF8PROC_CATEGORY_ME || k == UTF8PROC_CATEGORY_CF ||
        k == UTF8PROC_CATEGORY_LM || k == UTF8PROC_CATEGORY_SK)
        return 1;
    return c == '\'' || c == '.' || c == ':' || c == 0xB7 || c == 0x387 || c == 0x5F4 || c == 0x2018 ||
           c == 0x2019 || c == 0x2024 || c == 0x2027 || c == 0xFE13 || c == 0xFE52 || c == 0xFE55 ||
           c == 0xFF07 || c == 0xFF0E || c == 0xFF1A;
}

/* Python str.lower(): utf8proc's simple mapping plus U+0130 and the final-sigma rule. */
static int py_lower(const cpbuf *in, cpbuf *out)
{
    out->n = 0;
    for (size_t i = 0; i < in->n; i++) {
        int32_t c = in->v[i];
        if (c == 0x130) {
            if (!cp_push(out, 'i') || !cp_push(out, 0x307)) return 0;
            continue;
        }
        if (c == 0x3A3) {
            size_t j = i;
            int before = 0, after = 0;
            while (j > 0 && is_case_ignorable(in->v[j - 1])) j--;
            before = j > 0 && is_cased(in->v[j - 1]);
            j = i + 1;
            while (j < in->n && is_case_ignorable(in->v[j])) j++;
            after = j < in->n && is_cased(in->v[j]);
            if (!cp_push(out, before && !after ? 0x3C2 : 0x3C3)) return 0;
            continue;
        }
        if (!cp_push(out, utf8proc_tolower(c))) return 0;
    }
    return 1;
}

t2s_status clip_normalize_text(const char *text, char **out)
{
    *out = NULL;
    cpbuf a = {0}, b = {0};
    t2s_status st = utf8_to_cp(text, strlen(text), &a);
    if (st != T2S_OK) { free(a.v); return st; }
    int ok = 1;
    /* ftfy.fix_text: repeat the fixers until nothing changes; HTML unescaping only when the
     * text has no '<' (ftfy's "auto": it might be real HTML otherwise). */
    int unescape = !strchr(text, '<');
    for (int round = 0; round < 16 && ok; round++) {
        ok = ftfy_pass(&a, &b, unescape) && nfc(&b);
        if (!ok) break;
        int same = cp_equal(&a, &b);
        cp_swap(&a, &b);
        if (same) break;
    }
    /* html.unescape(html.unescape(text)) */
    ok = ok && html_unescape(&a, &b);
    ok = ok && html_unescape(&b, &a);
    /* collapse whitespace runs to one space, strip */
    if (ok) {
        b.n = 0;
        int pending = 0;
        for (size_t i = 0; i < a.n && ok; i++) {
            if (py_isspace(a.v[i])) { pending = b.n > 0; continue; }
            if (pending) ok = cp_push(&b, ' ');
            pending = 0;
            ok = ok && cp_push(&b, a.v[i]);
        }
    }
    ok = ok && py_lower(&b, &a);
    char *s = ok ? cp_to_utf8(&a) : NULL;
    free(a.v);
    free(b.v);
    if (!s) return t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
    *out = s;
    return T2S_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Vocabulary                                                                                  */

typedef struct pair_slot {
    uint64_t key; /* (a << 32 | b) + 1; 0 = empty */
    int32_t rank, merged;
} pair_slot;

struct clip_tokenizer {
    int n_vocab, n_merges;
    char *strings;       /* all token strings, NUL-separated */
    size_t strings_size, strings_cap;
    size_t *offset;      /* offset[id] into strings */
    int32_t *str_table;  /* hash of strings -> id (-1 empty) */
    size_t str_mask;
    pair_slot *pairs;
    size_t pair_mask;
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

static uint64_t str_hash(const char *s, size_t n)
{
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < n; i++) { h ^= (unsigned char)s[i]; h *= 1099511628211ULL; }
    return h ^ (h >> 29);
}

static int32_t vocab_find(const clip_tokenizer *t, const char *s, size_t n)
{
    for (size_t h = str_hash(s, n) & t->str_mask;; h = (h + 1) & t->str_mask) {
        int32_t id = t->str_table[h];
        if (id < 0) return -1;
        const char *u = t->strings + t->offset[id];
        if (strlen(u) == n && !memcmp(u, s, n)) return id;
    }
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
    size_t h = str_hash(s, n) & t->str_mask;
    for (;; h = (h + 1) & t->str_mask) {
        int32_t o = t->str_table[h];
        if (o < 0) break;
        const char *u = t->strings + t->offset[o];
        if (o != id && strlen(u) == n && !memcmp(u, s, n)) break;
    }
    t->str_table[h] = id;
    return 1;
}

static int vocab_alloc(clip_tokenizer *t, int n)
{
    t->n_vocab = n;
    t->offset = calloc((size_t)n, sizeof *t->offset);
    size_t cap = 1;
    while (cap < (size_t)n * 2 + 16) cap <<= 1;
    t->str_table = malloc(cap * sizeof *t->str_table);
    t->str_mask = cap - 1;
    if (!t->offset || !t->str_table) return 0;
    memset(t->str_table, 0xFF, cap * sizeof *t->str_table);
    return 1;
}

static int pairs_alloc(clip_tokenizer *t, size_t n)
{
    size_t cap = 1;
    while (cap < n * 2 + 16) cap <<= 1;
    t->pairs = calloc(cap, sizeof *t->pairs);
    t->pair_mask = cap - 1;
    return t->pairs != NULL;
}

static size_t pair_hash(uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return (size_t)k;
}

static void pair_put(clip_tokenizer *t, int32_t a, int32_t b, int32_t rank, int32_t merged)
{
    uint64_t key = (((uint64_t)(uint32_t)a << 32) | (uint32_t)b) + 1;
    for (size_t h = pair_hash(key) & t->pair_mask;; h = (h + 1) & t->pair_mask) {
        if (t->pairs[h].key == 0 || t->pairs[h].key == key) { /* a repeated merge: the last rank wins */
            t->pairs[h].key = key;
            t->pairs[h].rank = rank;
            t->pairs[h].merged = merged;
            return;
        }
    }
}

static const pair_slot *pair_get(const clip_tokenizer *t, int32_t a, int32_t b)
{
    uint64_t key = (((uint64_t)(uint32_t)a << 32) | (uint32_t)b) + 1;
    for (size_t h = pair_hash(key) & t->pair_mask;; h = (h + 1) & t->pair_mask) {
        if (t->pairs[h].key == key) return &t->pairs[h];
        if (t->pairs[h].key == 0) return NULL;
    }
}

void clip_tokenizer_free(clip_tokenizer *t)
{
    if (!t) return;
    free(t->strings);
    free(t->offset);
    free(t->str_table);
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
        pair_put(t, a, b, r, m);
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

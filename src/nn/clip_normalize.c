/* CLIP text normalisation (steps 1-3 of clip_tokenizer.h): ftfy's fixes, HTML unescaping with
 * Python's full HTML5 entity table, whitespace collapsing and Python's str.lower, on Unicode
 * code points (utf8proc). */
#define _POSIX_C_SOURCE 200809L
#include "nn/clip_normalize.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <utf8proc.h>

#include "core/vec_i32.h"

/* ------------------------------------------------------------------------------------------ */
/* Small containers                                                                            */

typedef t2s_vec_i32 cpbuf; /* a growable array of Unicode code points */
#define cp_push t2s_vec_i32_push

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
        if (!cp_push(out, c)) return T2S_NOMEM("allocation");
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

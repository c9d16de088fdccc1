/* Room types (io/room_type.h). */
#include "io/room_type.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

static const char *const NAMES[T2S_N_ROOM_TYPES] = {
#define T2S_ROOM_TYPE(id, name, words) [T2S_ROOM_##id] = name,
#include "io/room_types.def"
#undef T2S_ROOM_TYPE
};
static const char *const WORDS[T2S_N_ROOM_TYPES] = {
#define T2S_ROOM_TYPE(id, name, words) [T2S_ROOM_##id] = words,
#include "io/room_types.def"
#undef T2S_ROOM_TYPE
};

const char *t2s_room_type_name(int room) { return room >= 0 && room < T2S_N_ROOM_TYPES ? NAMES[room] : NULL; }

/* Length of the match of phrase p (n bytes; words separated by single spaces) at s, or 0: the
 * same letters case-insensitively, any run of non-letters where the phrase has a space, and no
 * letter right after it. */
static size_t phrase_at(const char *s, const char *p, size_t n)
{
    const char *q = s;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == ' ') {
            if (isalpha((unsigned char)*q) || !*q) return 0;
            while (*q && !isalpha((unsigned char)*q)) q++;
        } else if (tolower((unsigned char)*q) == tolower((unsigned char)p[i])) {
            q++;
        } else {
            return 0;
        }
    }
    return isalpha((unsigned char)*q) ? 0 : (size_t)(q - s);
}

/* The longest name or word of any room type matching at s: its room type, *len its length. */
static int match_at(const char *s, size_t *len)
{
    int best = T2S_ROOM_UNKNOWN;
    *len = 0;
    for (int r = 0; r < T2S_N_ROOM_TYPES; r++) {
        size_t k = phrase_at(s, NAMES[r], strlen(NAMES[r]));
        if (k > *len) *len = k, best = r;
        for (const char *p = WORDS[r]; *p;) {
            size_t n = strcspn(p, "|");
            k = phrase_at(s, p, n);
            if (k > *len) *len = k, best = r;
            p += n + (p[n] == '|');
        }
    }
    return best;
}

int t2s_room_type_parse(const char *word)
{
    if (!word) return T2S_ROOM_UNKNOWN;
    while (*word == ' ') word++;
    size_t len, n = strlen(word);
    while (n && word[n - 1] == ' ') n--;
    int r = match_at(word, &len);
    return len == n && n ? r : T2S_ROOM_UNKNOWN;
}

int t2s_room_type_in_text(const char *text)
{
    if (!text) return T2S_ROOM_UNKNOWN;
    for (const char *s = text; *s; s++) {
        if (!isalpha((unsigned char)*s) || (s > text && isalpha((unsigned char)s[-1]))) continue;
        size_t len;
        int r = match_at(s, &len);
        if (len) return r;
    }
    return T2S_ROOM_UNKNOWN;
}

void t2s_room_type_list(char *buf, size_t size, const char *sep)
{
    size_t n = 0;
    if (size) buf[0] = '\0';
    for (int r = 0; r < T2S_N_ROOM_TYPES && n < size; r++) {
        int k = snprintf(buf + n, size - n, "%s%s", r ? sep : "", NAMES[r]);
        if (k < 0) break;
        n += (size_t)k;
    }
}

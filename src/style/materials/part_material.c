#include "style/materials/part_material.h"

#include <ctype.h>
#include <stddef.h>
#include <string.h>

static const t2s_partmat partmat_rows[T2S_PARTMAT_COUNT] = {
#define T2S_PART_MATERIAL(id, rough, metal, words) {#id, rough, metal, words},
#include "style/materials/part_materials.def"
#undef T2S_PART_MATERIAL
};

static const struct { const char *words; int material; } partmat_classes[] = {
#define T2S_PART_CLASS(words, material) {words, T2S_PARTMAT_##material},
#include "style/materials/part_classes.def"
#undef T2S_PART_CLASS
};

const t2s_partmat *t2s_partmat_row(int i) { return i >= 0 && i < T2S_PARTMAT_COUNT ? &partmat_rows[i] : NULL; }

/* Does the space-separated list hold a word w (length n) begins with (prefix = 1), or that
 * equals w, a trailing "s" of w ignored (prefix = 0)? */
static int list_matches(const char *list, const char *w, size_t n, int prefix)
{
    for (const char *p = list; *p;) {
        while (*p == ' ') p++;
        size_t k = 0;
        while (p[k] && p[k] != ' ') k++;
        if (k) {
            if (prefix ? k <= n && !memcmp(p, w, k)
                       : (k == n && !memcmp(p, w, k)) || (k + 1 == n && w[k] == 's' && !memcmp(p, w, k)))
                return 1;
        }
        p += k;
    }
    return 0;
}

/* The words of a name, lower case: split at every non-letter and where a lower-case letter is
 * followed by an upper-case one. Calls fn on each in order until it returns >= 0. */
static int each_word(const char *name, int (*fn)(const char *w, size_t n))
{
    char w[128];
    size_t n = 0;
    for (const char *p = name;; p++) {
        const int letter = isalpha((unsigned char)*p);
        const int split = !letter || (n && isupper((unsigned char)*p) && islower((unsigned char)p[-1]));
        if (split && n) {
            int r = fn(w, n);
            if (r >= 0) return r;
            n = 0;
        }
        if (!*p) return -1;
        if (letter && n < sizeof w) w[n++] = (char)tolower((unsigned char)*p);
    }
}

static int material_word(const char *w, size_t n)
{
    for (int i = 0; i < T2S_PARTMAT_COUNT; i++)
        if (list_matches(partmat_rows[i].words, w, n, 1)) return i;
    return -1;
}

int t2s_partmat_of_name(const char *name) { return name && *name ? each_word(name, material_word) : -1; }

static int class_word(const char *w, size_t n)
{
    for (size_t i = 0; i < sizeof partmat_classes / sizeof partmat_classes[0]; i++)
        if (list_matches(partmat_classes[i].words, w, n, 0)) return partmat_classes[i].material;
    return -1;
}

int t2s_partmat_of_class(const char *cls)
{
    if (!cls) return -1;
    /* the head noun comes last in English ("side table", "dining chair"): words from the end */
    const char *end = cls + strlen(cls);
    while (end > cls) {
        while (end > cls && !isalpha((unsigned char)end[-1])) end--;
        const char *b = end;
        while (b > cls && isalpha((unsigned char)b[-1])) b--;
        char w[128];
        size_t n = 0;
        for (const char *p = b; p < end && n < sizeof w; p++) w[n++] = (char)tolower((unsigned char)*p);
        if (n) {
            int r = class_word(w, n);
            if (r >= 0) return r;
        }
        end = b;
    }
    return -1;
}

t2s_partmat_pick t2s_partmat_pick_for(const char *cls, const char *const *names, uint32_t n_names)
{
    for (uint32_t i = 0; names && i < n_names; i++) {
        int m = t2s_partmat_of_name(names[i]);
        if (m >= 0) return (t2s_partmat_pick){m, partmat_rows[m].roughness, partmat_rows[m].metallic, T2S_PARTMAT_FROM_NAME};
    }
    int m = t2s_partmat_of_class(cls);
    if (m >= 0) return (t2s_partmat_pick){m, partmat_rows[m].roughness, 0.0f, T2S_PARTMAT_FROM_CLASS};
    return (t2s_partmat_pick){-1, T2S_PART_DEFAULT_ROUGHNESS, 0.0f, T2S_PARTMAT_FROM_DEFAULT};
}

const char *t2s_partmat_from_name(t2s_partmat_from from)
{
    return from == T2S_PARTMAT_FROM_NAME ? "name" : from == T2S_PARTMAT_FROM_CLASS ? "class" : "default";
}

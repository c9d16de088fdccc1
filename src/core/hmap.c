#include "core/hmap.h"

#include <stdlib.h>
#include <string.h>

#include "core/hash.h"

static uint64_t key_hash(const t2s_hmap *m, const void *key, size_t len)
{
    return t2s_hash64(0, key, m->key_size ? m->key_size : len);
}

static int key_equal(const t2s_hmap *m, size_t slot, const void *key, size_t len)
{
    if (m->key_size) return !memcmp(m->key + slot * m->key_size, key, m->key_size);
    const char *s = m->str + m->str_off[slot];
    size_t n;
    memcpy(&n, s + ((len + 7) & ~(size_t)7), sizeof n); /* length stored after the bytes */
    return n == len && !memcmp(s, key, len);
}

/* The slot holding key, or the empty slot where it would go. */
static size_t find_slot(const t2s_hmap *m, uint64_t h, const void *key, size_t len)
{
    size_t mask = m->cap - 1;
    for (size_t s = (size_t)h & mask;; s = (s + 1) & mask)
        if (m->val[s] == T2S_HMAP_NONE || (m->hash[s] == h && key_equal(m, s, key, len))) return s;
}

static t2s_status alloc_slots(t2s_hmap *m, size_t cap)
{
    m->cap = cap;
    m->val = malloc(sizeof *m->val * cap);
    m->hash = malloc(sizeof *m->hash * cap);
    if (m->key_size) m->key = malloc(m->key_size * cap);
    else m->str_off = malloc(sizeof *m->str_off * cap);
    if (!m->val || !m->hash || (m->key_size ? !m->key : !m->str_off)) return t2s_fail(T2S_E_RUNTIME, "hash map: out of memory");
    memset(m->val, 0xff, sizeof *m->val * cap);
    return T2S_OK;
}

t2s_status t2s_hmap_init(t2s_hmap *m, size_t key_size, size_t expected)
{
    memset(m, 0, sizeof *m);
    m->key_size = key_size;
    size_t cap = 16;
    while (cap < 2 * expected) cap <<= 1;
    t2s_status s = alloc_slots(m, cap);
    if (s != T2S_OK) t2s_hmap_free(m);
    return s;
}

void t2s_hmap_free(t2s_hmap *m)
{
    free(m->val), free(m->hash), free(m->key), free(m->str_off), free(m->str);
    memset(m, 0, sizeof *m);
}

static t2s_status grow(t2s_hmap *m)
{
    t2s_hmap old = *m;
    m->val = NULL, m->hash = NULL, m->key = NULL, m->str_off = NULL;
    t2s_status s = alloc_slots(m, old.cap * 2);
    if (s != T2S_OK) {
        free(m->val), free(m->hash), free(m->key), free(m->str_off);
        m->val = old.val, m->hash = old.hash, m->key = old.key, m->str_off = old.str_off, m->cap = old.cap;
        return s;
    }
    size_t mask = m->cap - 1;
    for (size_t i = 0; i < old.cap; i++) {
        if (old.val[i] == T2S_HMAP_NONE) continue;
        size_t t = (size_t)old.hash[i] & mask;
        while (m->val[t] != T2S_HMAP_NONE) t = (t + 1) & mask;
        m->val[t] = old.val[i];
        m->hash[t] = old.hash[i];
        if (m->key_size) memcpy(m->key + t * m->key_size, old.key + i * m->key_size, m->key_size);
        else m->str_off[t] = old.str_off[i];
    }
    free(old.val), free(old.hash), free(old.key), free(old.str_off);
    return T2S_OK;
}

/* string keys: bytes padded to 8, then the length */
static t2s_status store_string(t2s_hmap *m, const void *key, size_t len, size_t *off)
{
    size_t need = ((len + 7) & ~(size_t)7) + sizeof(size_t);
    if (m->str_n + need > m->str_cap) {
        size_t cap = m->str_cap ? m->str_cap : 4096;
        while (cap < m->str_n + need) cap *= 2;
        char *p = realloc(m->str, cap);
        if (!p) return t2s_fail(T2S_E_RUNTIME, "hash map: out of memory");
        m->str = p, m->str_cap = cap;
    }
    *off = m->str_n;
    memcpy(m->str + m->str_n, key, len);
    memset(m->str + m->str_n + len, 0, need - sizeof(size_t) - len);
    memcpy(m->str + m->str_n + need - sizeof(size_t), &len, sizeof len);
    m->str_n += need;
    return T2S_OK;
}

uint32_t t2s_hmap_get(const t2s_hmap *m, const void *key, size_t len)
{
    if (!m->cap) return T2S_HMAP_NONE;
    return m->val[find_slot(m, key_hash(m, key, len), key, len)];
}

static t2s_status insert(t2s_hmap *m, const void *key, size_t len, uint32_t val, int replace, uint32_t *out, int *added)
{
    if (val == T2S_HMAP_NONE) return t2s_fail(T2S_E_RUNTIME, "hash map: value %u is reserved", val);
    uint64_t h = key_hash(m, key, len);
    size_t s = find_slot(m, h, key, len);
    if (m->val[s] != T2S_HMAP_NONE) {
        if (replace) m->val[s] = val;
        if (out) *out = m->val[s];
        if (added) *added = 0;
        return T2S_OK;
    }
    if (2 * (m->n + 1) > m->cap) {
        T2S_TRY(grow(m));
        s = find_slot(m, h, key, len);
    }
    if (m->key_size) memcpy(m->key + s * m->key_size, key, m->key_size);
    else T2S_TRY(store_string(m, key, len, &m->str_off[s]));
    m->hash[s] = h;
    m->val[s] = val;
    m->n++;
    if (out) *out = val;
    if (added) *added = 1;
    return T2S_OK;
}

t2s_status t2s_hmap_put(t2s_hmap *m, const void *key, size_t len, uint32_t val)
{
    return insert(m, key, len, val, 1, NULL, NULL);
}

t2s_status t2s_hmap_get_or_put(t2s_hmap *m, const void *key, size_t len, uint32_t val, uint32_t *out, int *added)
{
    return insert(m, key, len, val, 0, out, added);
}

/* The project's hash map: open addressing with linear probing, XXH3 (core/hash.h) buckets, kept
 * at most half full. Values are uint32_t (usually an index into the caller's arrays); keys are
 * either fixed-size byte strings (key_size > 0 at init: ints, pairs, coordinate triples; pad
 * and normalise them so that equal keys have equal bytes) or strings of any length
 * (key_size 0: the map keeps its own copy of each key). */
#ifndef T2S_CORE_HMAP_H
#define T2S_CORE_HMAP_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#define T2S_HMAP_NONE UINT32_MAX /* "no value"; never stored */

typedef struct t2s_hmap {
    size_t key_size;     /* 0: string keys */
    size_t cap, n;       /* slots (a power of two), entries */
    uint32_t *val;       /* cap; T2S_HMAP_NONE: empty slot */
    uint64_t *hash;      /* cap: each slot's key hash (skips most key comparisons) */
    unsigned char *key;  /* fixed keys: cap * key_size */
    size_t *str_off;     /* string keys: cap offsets into str (the key's bytes, then its length) */
    char *str;           /* string keys' bytes */
    size_t str_n, str_cap;
} t2s_hmap;

/* key_size: bytes per key, 0 for string keys; expected: entries to size for (grows past it). */
t2s_status t2s_hmap_init(t2s_hmap *m, size_t key_size, size_t expected);
void t2s_hmap_free(t2s_hmap *m);
/* The value of key (len bytes; fixed-size maps ignore len), or T2S_HMAP_NONE. */
uint32_t t2s_hmap_get(const t2s_hmap *m, const void *key, size_t len);
/* Set key to val (replacing any value). val must not be T2S_HMAP_NONE. */
t2s_status t2s_hmap_put(t2s_hmap *m, const void *key, size_t len, uint32_t val);
/* The value of key if present, else insert val: *out gets the value the map holds afterwards,
 * *added (may be NULL) whether val was inserted. */
t2s_status t2s_hmap_get_or_put(t2s_hmap *m, const void *key, size_t len, uint32_t val, uint32_t *out, int *added);

#endif

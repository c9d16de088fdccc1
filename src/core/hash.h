/* Content hashes and cache keys: xxHash's XXH3 (libxxhash), 64 bits. One hash for the whole
 * project (checkpoint entries, run inputs, cache keys, hash map buckets). */
#ifndef T2S_CORE_HASH_H
#define T2S_CORE_HASH_H

#include <stddef.h>
#include <stdint.h>

/* XXH3-64 of data, seeded with h: chain by passing the previous hash (start with 0). */
uint64_t t2s_hash64(uint64_t h, const void *data, size_t size);

/* The start of an on-disk cache key: the cache's kind (e.g. "segment") and the algorithm
 * version of what it stores (a T2S_ALGO_* string from the generated core/algo_versions.h: a hash
 * of the sources that compute it, so a change to them misses every older entry). Chain the
 * input content onto it with t2s_hash64. */
uint64_t t2s_cache_key(const char *kind, const char *algorithm_version);

#endif

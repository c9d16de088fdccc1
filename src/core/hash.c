#include "core/hash.h"

#include <string.h>
#include <xxhash.h>

uint64_t t2s_hash64(uint64_t h, const void *data, size_t size)
{
    return XXH3_64bits_withSeed(data, size, h);
}

uint64_t t2s_cache_key(const char *kind, const char *algorithm_version)
{
    /* with the NULs, so that ("ab", "c") and ("a", "bc") differ */
    uint64_t h = t2s_hash64(0, kind, strlen(kind) + 1);
    return t2s_hash64(h, algorithm_version, strlen(algorithm_version) + 1);
}

#include "core/rng.h"

#include <math.h>

void t2s_philox4x32(uint64_t key, uint64_t counter_lo, uint64_t counter_hi, uint32_t out[4])
{
    uint32_t c0 = (uint32_t)counter_lo, c1 = (uint32_t)(counter_lo >> 32);
    uint32_t c2 = (uint32_t)counter_hi, c3 = (uint32_t)(counter_hi >> 32);
    uint32_t k0 = (uint32_t)key, k1 = (uint32_t)(key >> 32);
    for (int round = 0; round < 10; round++) {
        uint64_t p0 = (uint64_t)0xD2511F53u * c0;
        uint64_t p1 = (uint64_t)0xCD9E8D57u * c2;
        uint32_t n0 = (uint32_t)(p1 >> 32) ^ c1 ^ k0;
        uint32_t n1 = (uint32_t)p1;
        uint32_t n2 = (uint32_t)(p0 >> 32) ^ c3 ^ k1;
        uint32_t n3 = (uint32_t)p0;
        c0 = n0; c1 = n1; c2 = n2; c3 = n3;
        k0 += 0x9E3779B9u;
        k1 += 0xBB67AE85u;
    }
    out[0] = c0; out[1] = c1; out[2] = c2; out[3] = c3;
}

static uint64_t splitmix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

uint64_t t2s_rng_key(uint64_t seed, uint64_t stream_a, uint64_t stream_b)
{
    return splitmix64(splitmix64(splitmix64(seed) ^ stream_a) ^ stream_b);
}

void t2s_rng_init(t2s_rng *r, uint64_t key)
{
    r->key = key;
    r->counter = 0;
    r->left = 0;
}

uint32_t t2s_rng_u32(t2s_rng *r)
{
    if (r->left == 0) {
        t2s_philox4x32(r->key, r->counter++, 0, r->buf);
        r->left = 4;
    }
    return r->buf[--r->left];
}

float t2s_rng_uniform(t2s_rng *r) { return (float)(t2s_rng_u32(r) >> 8) * (1.0f / 16777216.0f); }

float t2s_rng_normal(t2s_rng *r)
{
    /* u1 in (0, 1] so log() is finite */
    float u1 = ((float)(t2s_rng_u32(r) >> 8) + 1.0f) * (1.0f / 16777216.0f);
    float u2 = t2s_rng_uniform(r);
    return sqrtf(-2.0f * logf(u1)) * cosf(6.28318530718f * u2);
}

uint32_t t2s_rng_below(t2s_rng *r, uint32_t n)
{
    return (uint32_t)(((uint64_t)t2s_rng_u32(r) * n) >> 32);
}

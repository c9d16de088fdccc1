/* Counter-based random numbers (Philox4x32-10): the value at (key, counter) never depends on
 * how many numbers were drawn before, so a resumed run draws exactly what an uninterrupted one
 * would. Derive one key per (seed, stage, step) with t2s_rng_key. */
#ifndef T2S_CORE_RNG_H
#define T2S_CORE_RNG_H

#include <stdint.h>

typedef struct t2s_rng {
    uint64_t key;
    uint64_t counter; /* advanced by each draw of 4 words */
    uint32_t buf[4];
    int left;         /* words left in buf */
} t2s_rng;

/* Philox4x32-10 block: 4 random words for (key, counter). */
void t2s_philox4x32(uint64_t key, uint64_t counter_lo, uint64_t counter_hi, uint32_t out[4]);
/* Mix seed and stream identifiers (stage id, step, object index...) into one key. */
uint64_t t2s_rng_key(uint64_t seed, uint64_t stream_a, uint64_t stream_b);

void t2s_rng_init(t2s_rng *r, uint64_t key);
uint32_t t2s_rng_u32(t2s_rng *r);
float t2s_rng_uniform(t2s_rng *r);               /* [0, 1) with 24 random bits */
float t2s_rng_normal(t2s_rng *r);                /* N(0, 1), Box-Muller */
uint32_t t2s_rng_below(t2s_rng *r, uint32_t n);  /* [0, n) */

#endif

/* A growable array of int32 (code points, token ids): push doubles the storage when full. */
#ifndef T2S_CORE_VEC_I32_H
#define T2S_CORE_VEC_I32_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct t2s_vec_i32 {
    int32_t *v;
    size_t n, cap;
} t2s_vec_i32;

/* Append x; 0 when the storage could not grow (the array is left as it was). */
static inline int t2s_vec_i32_push(t2s_vec_i32 *b, int32_t x)
{
    if (b->n == b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 64;
        int32_t *v = realloc(b->v, cap * sizeof *v);
        if (!v) return 0;
        b->v = v;
        b->cap = cap;
    }
    b->v[b->n++] = x;
    return 1;
}

#endif

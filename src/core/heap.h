/* The project's binary heap (a priority queue of plain structs), typed per use:
 *   T2S_HEAP_DEFINE(edge_heap, edge_entry, edge_before)
 * defines `edge_heap` {e, n, cap} and static edge_heap_push (0, or -1 when out of memory),
 * edge_heap_pop (the first entry by `before`; the heap must not be empty) and edge_heap_free.
 * before(const T *x, const T *y) says x comes out first; make it a total order (break ties on
 * indices) so that the order of pops depends only on the entries, never on the heap's history. */
#ifndef T2S_CORE_HEAP_H
#define T2S_CORE_HEAP_H

#include <stddef.h>
#include <stdlib.h>

#define T2S_HEAP_DEFINE(name, T, before)                                                   \
    typedef struct name { T *e; size_t n, cap; } name;                                     \
    static inline int name##_push(name *h, T v)                                            \
    {                                                                                      \
        if (h->n == h->cap) {                                                              \
            size_t cap_ = h->cap ? 2 * h->cap : 256;                                       \
            T *e_ = (T *)realloc(h->e, sizeof(T) * cap_);                                  \
            if (!e_) return -1;                                                            \
            h->e = e_, h->cap = cap_;                                                      \
        }                                                                                  \
        size_t i_ = h->n++;                                                                \
        while (i_) {                                                                       \
            size_t p_ = (i_ - 1) / 2;                                                      \
            if (!before(&v, &h->e[p_])) break;                                             \
            h->e[i_] = h->e[p_];                                                           \
            i_ = p_;                                                                       \
        }                                                                                  \
        h->e[i_] = v;                                                                      \
        return 0;                                                                          \
    }                                                                                      \
    static inline T name##_pop(name *h)                                                    \
    {                                                                                      \
        T top_ = h->e[0], last_ = h->e[--h->n];                                            \
        size_t i_ = 0;                                                                     \
        for (;;) {                                                                         \
            size_t c_ = 2 * i_ + 1;                                                        \
            if (c_ >= h->n) break;                                                         \
            if (c_ + 1 < h->n && before(&h->e[c_ + 1], &h->e[c_])) c_++;                   \
            if (!before(&h->e[c_], &last_)) break;                                         \
            h->e[i_] = h->e[c_];                                                           \
            i_ = c_;                                                                       \
        }                                                                                  \
        if (h->n) h->e[i_] = last_;                                                        \
        return top_;                                                                       \
    }                                                                                      \
    static inline void name##_free(name *h)                                                \
    {                                                                                      \
        free(h->e);                                                                        \
        h->e = NULL, h->n = h->cap = 0;                                                    \
    }

#endif

#include "core/union_find.h"

void t2s_uf_init(uint32_t *parent, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) parent[i] = i;
}

uint32_t t2s_uf_find(uint32_t *parent, uint32_t x)
{
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

uint32_t t2s_uf_union(uint32_t *parent, uint32_t a, uint32_t b)
{
    a = t2s_uf_find(parent, a);
    b = t2s_uf_find(parent, b);
    if (a < b) parent[b] = a;
    else if (b < a) parent[a] = b;
    return a < b ? a : b;
}

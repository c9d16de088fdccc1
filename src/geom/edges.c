#include "geom/edges.h"

#include <stdlib.h>
#include <string.h>

typedef struct half { uint64_t key; uint32_t face, side; } half;

/* LSD radix sort on the 64-bit key (8 passes of 8 bits would be slow for small inputs; use
 * 4 passes of 16 bits over the two 32-bit halves actually in use). Stable, so faces stay
 * increasing within an edge. */
static int radix_sort(half *a, size_t n)
{
    half *tmp = malloc(sizeof(half) * (n ? n : 1));
    uint32_t *cnt = malloc(sizeof(uint32_t) * 65536);
    if (!tmp || !cnt) { free(tmp); free(cnt); return 0; }
    half *src = a, *dst = tmp;
    for (int pass = 0; pass < 4; pass++) {
        int sh = 16 * pass;
        memset(cnt, 0, sizeof(uint32_t) * 65536);
        for (size_t i = 0; i < n; i++) cnt[(src[i].key >> sh) & 0xffff]++;
        uint32_t s = 0;
        for (int b = 0; b < 65536; b++) { uint32_t c = cnt[b]; cnt[b] = s; s += c; }
        for (size_t i = 0; i < n; i++) dst[cnt[(src[i].key >> sh) & 0xffff]++] = src[i];
        half *t = src; src = dst; dst = t;
    }
    /* after 4 passes the data is back in a */
    free(tmp);
    free(cnt);
    return 1;
}

t2s_status t2s_edges_build(const uint32_t *tri, uint32_t nf, t2s_edges *e)
{
    memset(e, 0, sizeof *e);
    size_t nh = (size_t)nf * 3;
    half *h = malloc(sizeof(half) * (nh ? nh : 1));
    if (!h) return t2s_fail(T2S_E_RUNTIME, "out of memory building edges of %u triangles", nf);
    for (uint32_t f = 0; f < nf; f++)
        for (uint32_t k = 0; k < 3; k++) {
            uint32_t a = tri[3 * f + k], b = tri[3 * f + (k + 1) % 3];
            if (a > b) { uint32_t t = a; a = b; b = t; }
            h[3 * f + k] = (half){ ((uint64_t)a << 32) | b, f, k };
        }
    if (!radix_sort(h, nh)) { free(h); return t2s_fail(T2S_E_RUNTIME, "out of memory sorting edges"); }
    uint32_t ne = 0;
    for (size_t i = 0; i < nh; i++)
        if (i == 0 || h[i].key != h[i - 1].key) ne++;
    e->n = ne;
    e->v = malloc(sizeof(uint32_t) * 2 * (ne + 1));
    e->off = malloc(sizeof(uint32_t) * (ne + 1));
    e->face = malloc(sizeof(uint32_t) * (nh + 1));
    e->fe = malloc(sizeof(uint32_t) * (nh + 1));
    if (!e->v || !e->off || !e->face || !e->fe) {
        free(h);
        t2s_edges_free(e);
        return t2s_fail(T2S_E_RUNTIME, "out of memory building edges");
    }
    uint32_t k = 0, nfc = 0;
    for (size_t i = 0; i < nh; i++) {
        if (i == 0 || h[i].key != h[i - 1].key) {
            e->v[2 * k] = (uint32_t)(h[i].key >> 32);
            e->v[2 * k + 1] = (uint32_t)h[i].key;
            e->off[k] = nfc;
            k++;
        }
        /* a face lists an edge once even if degenerate (a,a,b) sides repeat it */
        if (!(nfc > e->off[k - 1] && e->face[nfc - 1] == h[i].face)) e->face[nfc++] = h[i].face;
        e->fe[3 * h[i].face + h[i].side] = k - 1;
    }
    e->off[ne] = nfc;
    free(h);
    return T2S_OK;
}

void t2s_edges_free(t2s_edges *e)
{
    free(e->v);
    free(e->off);
    free(e->face);
    free(e->fe);
    memset(e, 0, sizeof *e);
}

int t2s_tri_edge_dir(const uint32_t *t, uint32_t a, uint32_t b)
{
    for (int k = 0; k < 3; k++) {
        if (t[k] == a && t[(k + 1) % 3] == b) return 1;
        if (t[k] == b && t[(k + 1) % 3] == a) return -1;
    }
    return 0;
}

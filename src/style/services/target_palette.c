#include "style/services/target_palette.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/colour.h"
#include "core/rng.h"
#include "style/services/util.h"

enum { SAMPLE_SIDE = 64, ITERATIONS = 24 };

static float dist2(const float *a, const float *b)
{
    float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
    return d0 * d0 + d1 * d1 + d2 * d2;
}

t2s_status stz_target_palette_compute(const t2s_image *target, uint32_t k, uint64_t key, stz_target_palette *out)
{
    memset(out, 0, sizeof *out);
    if (k < 1 || k > STZ_PALETTE_MAX) return t2s_fail(T2S_E_USAGE, "palette: %u colours (1..%d)", k, STZ_PALETTE_MAX);
    t2s_image small;
    T2S_TRY(t2s_image_resize(target, SAMPLE_SIDE, SAMPLE_SIDE, &small));
    const uint32_t n = SAMPLE_SIDE * SAMPLE_SIDE;
    float *lin = malloc(sizeof(float) * 3 * n), *lab = malloc(sizeof(float) * 3 * n), *d = malloc(sizeof(float) * n);
    uint32_t *assign = calloc(n, sizeof *assign);
    if (!lin || !lab || !d || !assign) {
        free(lin), free(lab), free(d), free(assign), t2s_image_free(&small);
        return T2S_NOMEM("allocation");
    }
    for (uint32_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            float v = small.px[4 * i + c];
            lin[3 * i + c] = small.srgb ? t2s_srgb_to_linear(v < 0 ? 0 : v > 1 ? 1 : v) : v;
        }
        t2s_linear_to_lab(lin + 3 * i, lab + 3 * i);
    }
    t2s_image_free(&small);
    /* k-means++ seeding: each new centre drawn with probability ∝ squared distance */
    float centre[STZ_PALETTE_MAX][3];
    t2s_rng r;
    t2s_rng_init(&r, key);
    memcpy(centre[0], lab + 3 * t2s_rng_below(&r, n), sizeof centre[0]);
    uint32_t kk = 1;
    for (; kk < k; kk++) {
        double total = 0;
        for (uint32_t i = 0; i < n; i++) {
            float best = INFINITY;
            for (uint32_t j = 0; j < kk; j++) best = fminf(best, dist2(lab + 3 * i, centre[j]));
            d[i] = best;
            total += best;
        }
        if (total <= 1e-6) break; /* fewer distinct colours than k */
        double u = t2s_rng_uniform(&r) * total, acc = 0;
        uint32_t pick = n - 1;
        for (uint32_t i = 0; i < n; i++)
            if ((acc += d[i]) >= u) { pick = i; break; }
        memcpy(centre[kk], lab + 3 * pick, sizeof centre[kk]);
    }
    uint32_t count[STZ_PALETTE_MAX];
    double sum_lin[STZ_PALETTE_MAX][3];
    for (int it = 0; it < ITERATIONS; it++) {
        double sum_lab[STZ_PALETTE_MAX][3] = {{0}};
        memset(count, 0, sizeof count);
        memset(sum_lin, 0, sizeof sum_lin);
        for (uint32_t i = 0; i < n; i++) {
            uint32_t best = 0;
            for (uint32_t j = 1; j < kk; j++)
                if (dist2(lab + 3 * i, centre[j]) < dist2(lab + 3 * i, centre[best])) best = j;
            assign[i] = best;
            count[best]++;
            for (int c = 0; c < 3; c++) sum_lab[best][c] += lab[3 * i + c], sum_lin[best][c] += lin[3 * i + c];
        }
        for (uint32_t j = 0; j < kk; j++)
            if (count[j])
                for (int c = 0; c < 3; c++) centre[j][c] = (float)(sum_lab[j][c] / count[j]);
    }
    /* the clusters' mean linear colours, most frequent first (a stable selection sort) */
    int used[STZ_PALETTE_MAX] = {0};
    for (uint32_t o = 0; o < kk; o++) {
        int best = -1;
        for (uint32_t j = 0; j < kk; j++)
            if (!used[j] && count[j] && (best < 0 || count[j] > count[best])) best = (int)j;
        if (best < 0) break;
        used[best] = 1;
        for (int c = 0; c < 3; c++) out->color[out->n][c] = (float)(sum_lin[best][c] / count[best]);
        out->share[out->n] = (float)count[best] / (float)n;
        out->n++;
    }
    free(lin), free(lab), free(d), free(assign);
    return T2S_OK;
}

void stz_target_palette_assign(const stz_target_palette *p, uint64_t key, uint32_t n_parts, const float *part_weight,
                               float *colors)
{
    uint32_t *order = malloc(sizeof(uint32_t) * (n_parts ? n_parts : 1));
    if (!order || p->n == 0) { /* no palette: grey */
        for (uint32_t i = 0; i < 3 * n_parts; i++) colors[i] = 0.5f;
        free(order);
        return;
    }
    for (uint32_t i = 0; i < n_parts; i++) order[i] = i;
    for (uint32_t i = 1; i < n_parts; i++) /* insertion sort: largest part first, ties by index */
        for (uint32_t j = i; j > 0 && part_weight[order[j]] > part_weight[order[j - 1]]; j--) {
            uint32_t t = order[j];
            order[j] = order[j - 1], order[j - 1] = t;
        }
    t2s_rng r;
    t2s_rng_init(&r, key);
    int taken[STZ_PALETTE_MAX] = {0};
    uint32_t n_taken = 0;
    for (uint32_t i = 0; i < n_parts; i++) {
        if (n_taken == p->n) memset(taken, 0, sizeof taken), n_taken = 0; /* palette used up: start over */
        double total = 0;
        for (uint32_t j = 0; j < p->n; j++) total += taken[j] ? 0 : p->share[j];
        double u = t2s_rng_uniform(&r) * total, acc = 0;
        uint32_t pick = 0;
        for (uint32_t j = 0; j < p->n; j++) {
            if (taken[j]) continue;
            pick = j;
            if ((acc += p->share[j]) >= u) break;
        }
        taken[pick] = 1, n_taken++;
        memcpy(colors + 3 * order[i], p->color[pick], sizeof(float) * 3);
    }
    free(order);
}

/* LNSF's initial parameters and Fourier matrix B, drawn on the host from the config's seed
 * (what t2s_lnsf_create uploads; the tests start the C reference from the same numbers). */
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "style/field/lnsf.h"

#define W T2S_LNSF_WIDTH
#define LNSF_STREAM 0x4c4e5346u /* "LNSF": RNG stream id */

void t2s_lnsf_init_host(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *L, float *p, float *bmat)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(cfg->seed, LNSF_STREAM, 0));
    for (int i = 0; i < T2S_LNSF_FOURIER * 3; i++) bmat[i] = T2S_LNSF_SIGMA * t2s_rng_normal(&r);
    t2s_rng_init(&r, t2s_rng_key(cfg->seed, LNSF_STREAM, 1));
    memset(p, 0, sizeof(float) * L->total);
    /* rows x cols at stride ld, drawn in row-major order whatever the stride (the padding stays 0) */
#define UNIFORM(off, rows, cols, ld, fan_in)                                                         \
    for (uint32_t i = 0; i < (rows); i++)                                                            \
        for (uint32_t j = 0; j < (cols); j++)                                                        \
            p[(off) + (size_t)i * (ld) + j] = (2.0f * t2s_rng_uniform(&r) - 1.0f) / sqrtf((float)(fan_in))
    UNIFORM(L->w[1], W, T2S_LNSF_IN, L->w_ld[1], T2S_LNSF_IN);
    UNIFORM(L->b[1], 1, W, W, T2S_LNSF_IN);
    UNIFORM(L->emb, cfg->n_parts, W, W, T2S_LNSF_IN); /* as the one-hot columns of layer 1 would be */
    for (int k = 2; k <= 5; k++) {
        UNIFORM(L->w[k], W, W, L->w_ld[k], W);
        UNIFORM(L->b[k], 1, W, W, W);
    }
    if (cfg->displacement) {
        UNIFORM(L->dw5, W, W, L->dw5_ld, W);
        UNIFORM(L->db5, 1, W, W, W);
    }
#undef UNIFORM
    /* output layers stay zero: training starts at the base colours / zero offset */
}

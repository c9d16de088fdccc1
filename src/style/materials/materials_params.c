/* Parameter sampling of the procedural families and the tint table (Material library: see
 * src/style/materials/materials.h). Palettes are sRGB values of real materials (paint charts, common
 * brick/tile/wood tones), jittered a little per variant and stored linear. Sizes are chosen so
 * one texture covers a plausible patch: a brick course ~7.5 cm, boards 10-22 cm wide, etc. */
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "io/image.h"
#include "style/materials/materials_internal.h"

typedef struct { float c[3]; } srgb3;

static const srgb3 WOOD[] = { {{0.74f, 0.55f, 0.35f}}, {{0.42f, 0.28f, 0.18f}}, {{0.86f, 0.72f, 0.52f}},
                              {{0.64f, 0.38f, 0.24f}}, {{0.82f, 0.74f, 0.62f}}, {{0.66f, 0.62f, 0.56f}},
                              {{0.30f, 0.20f, 0.14f}}, {{0.60f, 0.42f, 0.24f}}, {{0.88f, 0.70f, 0.45f}} };
static const srgb3 TILE[] = { {{0.93f, 0.93f, 0.91f}}, {{0.92f, 0.88f, 0.78f}}, {{0.78f, 0.78f, 0.77f}},
                              {{0.25f, 0.26f, 0.27f}}, {{0.10f, 0.10f, 0.11f}}, {{0.64f, 0.71f, 0.60f}},
                              {{0.17f, 0.24f, 0.38f}}, {{0.15f, 0.42f, 0.44f}}, {{0.74f, 0.42f, 0.29f}},
                              {{0.90f, 0.74f, 0.70f}}, {{0.80f, 0.62f, 0.30f}}, {{0.64f, 0.78f, 0.86f}} };
static const srgb3 GROUT[] = { {{0.78f, 0.77f, 0.74f}}, {{0.90f, 0.90f, 0.88f}}, {{0.50f, 0.50f, 0.49f}},
                               {{0.22f, 0.22f, 0.22f}} };
/* marble: base, veins, clouds */
static const srgb3 MARBLE[][3] = {
    { {{0.90f, 0.90f, 0.89f}}, {{0.45f, 0.47f, 0.51f}}, {{0.80f, 0.81f, 0.83f}} }, /* carrara */
    { {{0.94f, 0.92f, 0.88f}}, {{0.60f, 0.52f, 0.42f}}, {{0.88f, 0.86f, 0.82f}} }, /* calacatta */
    { {{0.08f, 0.08f, 0.09f}}, {{0.85f, 0.85f, 0.84f}}, {{0.15f, 0.15f, 0.16f}} }, /* nero marquina */
    { {{0.12f, 0.26f, 0.21f}}, {{0.75f, 0.82f, 0.78f}}, {{0.18f, 0.33f, 0.27f}} }, /* verde */
    { {{0.88f, 0.76f, 0.72f}}, {{0.62f, 0.48f, 0.46f}}, {{0.93f, 0.85f, 0.81f}} }, /* rosa */
    { {{0.88f, 0.80f, 0.66f}}, {{0.66f, 0.54f, 0.40f}}, {{0.84f, 0.75f, 0.60f}} }, /* crema */
    { {{0.55f, 0.56f, 0.57f}}, {{0.86f, 0.86f, 0.86f}}, {{0.48f, 0.49f, 0.50f}} }, /* bardiglio */
};
static const srgb3 PAINT[] = { {{0.95f, 0.94f, 0.92f}}, {{0.93f, 0.90f, 0.84f}}, {{0.78f, 0.74f, 0.68f}},
                               {{0.66f, 0.63f, 0.60f}}, {{0.70f, 0.74f, 0.64f}}, {{0.60f, 0.68f, 0.76f}},
                               {{0.20f, 0.26f, 0.36f}}, {{0.78f, 0.52f, 0.40f}}, {{0.84f, 0.68f, 0.36f}},
                               {{0.90f, 0.78f, 0.74f}}, {{0.26f, 0.27f, 0.28f}}, {{0.22f, 0.33f, 0.27f}},
                               {{0.86f, 0.82f, 0.74f}} };
static const srgb3 ACCENT[] = { {{0.76f, 0.62f, 0.36f}}, {{0.92f, 0.89f, 0.80f}}, {{0.70f, 0.71f, 0.73f}},
                                {{0.45f, 0.18f, 0.20f}}, {{0.20f, 0.30f, 0.45f}}, {{0.30f, 0.42f, 0.32f}} };
static const srgb3 BRICK[] = { {{0.62f, 0.30f, 0.22f}}, {{0.72f, 0.40f, 0.27f}}, {{0.46f, 0.28f, 0.20f}},
                               {{0.80f, 0.68f, 0.50f}}, {{0.82f, 0.72f, 0.58f}}, {{0.32f, 0.25f, 0.23f}},
                               {{0.90f, 0.89f, 0.86f}}, {{0.60f, 0.58f, 0.55f}} };
static const srgb3 MORTAR[] = { {{0.78f, 0.76f, 0.72f}}, {{0.62f, 0.60f, 0.57f}}, {{0.88f, 0.87f, 0.84f}},
                                {{0.32f, 0.32f, 0.31f}} };
static const srgb3 CONCRETE[] = { {{0.62f, 0.61f, 0.59f}}, {{0.55f, 0.54f, 0.52f}}, {{0.66f, 0.63f, 0.58f}},
                                  {{0.42f, 0.42f, 0.42f}}, {{0.74f, 0.73f, 0.71f}} };
static const srgb3 CARPET[] = { {{0.76f, 0.70f, 0.60f}}, {{0.55f, 0.55f, 0.54f}}, {{0.27f, 0.27f, 0.28f}},
                                {{0.18f, 0.22f, 0.34f}}, {{0.45f, 0.15f, 0.17f}}, {{0.22f, 0.33f, 0.25f}},
                                {{0.82f, 0.78f, 0.70f}}, {{0.60f, 0.36f, 0.24f}} };
static const srgb3 FABRIC[] = { {{0.78f, 0.72f, 0.62f}}, {{0.84f, 0.80f, 0.72f}}, {{0.60f, 0.60f, 0.60f}},
                                {{0.22f, 0.26f, 0.38f}}, {{0.46f, 0.46f, 0.32f}}, {{0.80f, 0.64f, 0.34f}},
                                {{0.86f, 0.72f, 0.70f}}, {{0.40f, 0.24f, 0.22f}} };
/* stone: two stone tones and a joint colour */
static const srgb3 STONE[][3] = {
    { {{0.38f, 0.40f, 0.42f}}, {{0.28f, 0.30f, 0.32f}}, {{0.55f, 0.53f, 0.50f}} }, /* slate */
    { {{0.80f, 0.68f, 0.52f}}, {{0.70f, 0.56f, 0.40f}}, {{0.75f, 0.72f, 0.66f}} }, /* sandstone */
    { {{0.84f, 0.80f, 0.70f}}, {{0.76f, 0.72f, 0.62f}}, {{0.62f, 0.60f, 0.56f}} }, /* limestone */
    { {{0.56f, 0.56f, 0.55f}}, {{0.46f, 0.46f, 0.47f}}, {{0.35f, 0.34f, 0.33f}} }, /* granite */
    { {{0.86f, 0.78f, 0.64f}}, {{0.78f, 0.68f, 0.52f}}, {{0.72f, 0.68f, 0.60f}} }, /* travertine */
    { {{0.24f, 0.24f, 0.25f}}, {{0.32f, 0.32f, 0.33f}}, {{0.55f, 0.54f, 0.52f}} }, /* basalt */
};
static const srgb3 TERRAZZO_BASE[] = { {{0.90f, 0.89f, 0.86f}}, {{0.70f, 0.70f, 0.68f}}, {{0.90f, 0.80f, 0.76f}},
                                       {{0.26f, 0.26f, 0.27f}}, {{0.86f, 0.79f, 0.67f}}, {{0.62f, 0.69f, 0.61f}} };
static const srgb3 CHIPS[] = { {{0.12f, 0.12f, 0.13f}}, {{0.95f, 0.95f, 0.94f}}, {{0.55f, 0.55f, 0.55f}},
                               {{0.72f, 0.40f, 0.28f}}, {{0.82f, 0.64f, 0.30f}}, {{0.35f, 0.52f, 0.40f}},
                               {{0.66f, 0.22f, 0.20f}}, {{0.30f, 0.42f, 0.62f}}, {{0.90f, 0.84f, 0.70f}} };
#define N_OF(a) ((uint32_t)(sizeof(a) / sizeof((a)[0])))

static float uni(t2s_rng *r, float lo, float hi) { return lo + (hi - lo) * t2s_rng_uniform(r); }
static int pick(t2s_rng *r, int lo, int hi) { return lo + (int)t2s_rng_below(r, (uint32_t)(hi - lo + 1)); }
static void setp(uint32_t *w, int k, float v) { w[MATW_PARAM + k] = t2s_mat_f2u(v); }

/* Colour k from an sRGB palette entry, brightness and per-channel jitter applied in sRGB
 * (where equal steps look equal), stored linear. */
static void setc(uint32_t *w, int k, srgb3 c, float scale, float jitter, t2s_rng *r)
{
    float b = scale * (1.0f + jitter * uni(r, -1.0f, 1.0f));
    for (int j = 0; j < 3; j++) {
        float v = c.c[j] * b * (1.0f + 0.3f * jitter * uni(r, -1.0f, 1.0f));
        w[MATW_COLOUR + 3 * k + j] = t2s_mat_f2u(t2s_srgb_to_linear(v));
    }
}
/* Linear colour k as a multiple of linear colour j (darker/lighter of the same tone). */
static void setc_ratio(uint32_t *w, int k, int j, float f0, float f1, float f2)
{
    float f[3] = { f0, f1, f2 };
    for (int c = 0; c < 3; c++)
        w[MATW_COLOUR + 3 * k + c] = t2s_mat_f2u(fminf(1.0f, t2s_mat_u2f(w[MATW_COLOUR + 3 * j + c]) * f[c]));
}

static float sample_planks(uint32_t *w, t2s_rng *r)
{
    int rows = pick(r, 5, 9);
    float width = uni(r, 0.10f, 0.22f);
    srgb3 c = WOOD[t2s_rng_below(r, N_OF(WOOD))];
    setc(w, 0, c, 1.0f, 0.05f, r);
    setc(w, 1, c, uni(r, 0.82f, 1.05f), 0.04f, r);
    float dk = uni(r, 0.45f, 0.7f);
    w[MATW_COLOUR + 6] = t2s_mat_f2u(dk), w[MATW_COLOUR + 7] = t2s_mat_f2u(dk * 0.85f),
    w[MATW_COLOUR + 8] = t2s_mat_f2u(dk * 0.75f);
    setp(w, 0, (float)rows);
    setp(w, 1, (float)pick(r, 1, 2));
    setp(w, 2, uni(r, 0.012f, 0.03f));
    setp(w, 3, uni(r, 2.5f, 7.0f));
    setp(w, 4, uni(r, 0.5f, 0.9f));
    setp(w, 5, uni(r, 0.0f, 1.0f));
    w[MATW_FLAGS] = t2s_rng_below(r, 2);
    return rows * width;
}

static float sample_parquet(uint32_t *w, t2s_rng *r)
{
    int basket = t2s_rng_uniform(r) < 0.3f;
    int ratio = basket ? pick(r, 3, 4) : pick(r, 3, 5), periods = pick(r, 1, 2);
    float width = uni(r, 0.06f, 0.09f);
    srgb3 c = WOOD[t2s_rng_below(r, N_OF(WOOD))];
    setc(w, 0, c, 1.0f, 0.05f, r);
    setc(w, 1, c, uni(r, 0.85f, 1.05f), 0.04f, r);
    float dk = uni(r, 0.5f, 0.72f);
    w[MATW_COLOUR + 6] = t2s_mat_f2u(dk), w[MATW_COLOUR + 7] = t2s_mat_f2u(dk * 0.85f),
    w[MATW_COLOUR + 8] = t2s_mat_f2u(dk * 0.75f);
    setp(w, 0, basket ? 3.0f : 2.0f);
    setp(w, 1, (float)ratio);
    setp(w, 2, (float)periods);
    setp(w, 3, uni(r, 0.02f, 0.045f));
    setp(w, 4, uni(r, 2.0f, 5.0f));
    setp(w, 5, uni(r, 0.4f, 0.8f));
    setp(w, 6, uni(r, 0.03f, 0.1f));
    return 2.0f * ratio * periods * width;
}

static float sample_tiles(uint32_t *w, t2s_rng *r)
{
    int layout = pick(r, 0, 2), ratio = 1, tx, ty;
    float unit;
    if (layout == 0) {
        static const float sizes[] = { 0.1f, 0.15f, 0.2f, 0.3f, 0.45f, 0.6f };
        unit = sizes[t2s_rng_below(r, 6)];
        tx = ty = (int)fmaxf(2.0f, fminf(10.0f, roundf(1.2f / unit)));
    } else if (layout == 1) {
        ratio = pick(r, 2, 3);
        unit = uni(r, 0.065f, 0.15f);
        int k = (int)fmaxf(1.0f, roundf(1.2f / (unit * 2 * ratio)));
        ty = 2 * ratio * k;
        tx = ty / ratio;
    } else {
        ratio = pick(r, 2, 3);
        unit = uni(r, 0.05f, 0.1f);
        tx = ty = (int)fmaxf(1.0f, roundf(1.0f / (unit * 2 * ratio)));
    }
    srgb3 c = TILE[t2s_rng_below(r, N_OF(TILE))];
    setc(w, 0, c, 1.0f, 0.04f, r);
    setc(w, 1, c, uni(r, 0.8f, 1.05f), 0.08f, r);
    setc(w, 2, GROUT[t2s_rng_below(r, N_OF(GROUT))], 1.0f, 0.03f, r);
    setp(w, 0, (float)layout);
    setp(w, 1, (float)ratio);
    setp(w, 2, (float)tx);
    setp(w, 3, (float)ty);
    setp(w, 4, uni(r, 0.002f, 0.005f) / unit);
    setp(w, 5, uni(r, 0.1f, 0.8f));
    setp(w, 6, t2s_rng_uniform(r) < 0.3f ? uni(r, 0.1f, 0.4f) : 0.0f);
    setp(w, 7, uni(r, 0.2f, 1.0f));
    float units_y = layout == 2 ? (float)(2 * ratio * ty) : (float)ty;
    return units_y * unit;
}

static float sample_marble(uint32_t *w, t2s_rng *r)
{
    const srgb3 *m = MARBLE[t2s_rng_below(r, N_OF(MARBLE))];
    setc(w, 0, m[0], 1.0f, 0.02f, r);
    setc(w, 1, m[1], 1.0f, 0.04f, r);
    setc(w, 2, m[2], 1.0f, 0.02f, r);
    int ka = pick(r, 1, 2), kb = pick(r, -2, 2);
    setp(w, 0, (float)ka);
    setp(w, 1, (float)kb);
    setp(w, 2, uni(r, 0.5f, 1.3f));
    setp(w, 3, uni(r, 0.12f, 0.35f));
    setp(w, 4, uni(r, 0.6f, 1.0f));
    setp(w, 5, uni(r, 0.3f, 0.9f));
    setp(w, 6, uni(r, 0.2f, 0.6f));
    return uni(r, 1.2f, 2.4f);
}

static float sample_plaster(uint32_t *w, t2s_rng *r)
{
    float u = t2s_rng_uniform(r);
    int mode = u < 0.5f ? 0 : (u < 0.75f ? 1 : 2);
    setc(w, 0, PAINT[t2s_rng_below(r, N_OF(PAINT))], 1.0f, 0.03f, r);
    setp(w, 0, (float)mode);
    setp(w, 1, mode == 0 ? uni(r, 0.02f, 0.05f) : (mode == 1 ? uni(r, 0.06f, 0.12f) : uni(r, 0.04f, 0.08f)));
    setp(w, 2, uni(r, 0.5f, 1.5f));
    return uni(r, 1.5f, 2.5f);
}

static float sample_stripes(uint32_t *w, t2s_rng *r)
{
    float period = uni(r, 0.06f, 0.3f);
    int n = (int)fmaxf(3.0f, roundf(1.2f / period));
    setc(w, 0, PAINT[t2s_rng_below(r, N_OF(PAINT))], 1.0f, 0.03f, r);
    if (t2s_rng_uniform(r) < 0.5f) setc(w, 1, PAINT[t2s_rng_below(r, N_OF(PAINT))], 1.0f, 0.03f, r);
    else setc_ratio(w, 1, 0, 0.75f, 0.75f, 0.75f);
    setc(w, 2, ACCENT[t2s_rng_below(r, N_OF(ACCENT))], 1.0f, 0.03f, r);
    setp(w, 0, (float)n);
    setp(w, 1, uni(r, 0.3f, 0.6f));
    setp(w, 2, t2s_rng_uniform(r) < 0.4f ? uni(r, 0.012f, 0.025f) : 0.0f);
    setp(w, 3, t2s_rng_uniform(r) < 0.3f ? uni(r, 0.04f, 0.1f) : 0.0f);
    w[MATW_FLAGS] = t2s_rng_uniform(r) < 0.2f;
    return n * period;
}

static float sample_damask(uint32_t *w, t2s_rng *r)
{
    float motif = uni(r, 0.35f, 0.6f);
    setc(w, 0, PAINT[t2s_rng_below(r, N_OF(PAINT))], 1.0f, 0.03f, r);
    if (t2s_rng_uniform(r) < 0.6f) {
        float f = t2s_rng_uniform(r) < 0.5f ? uni(r, 0.7f, 0.85f) : uni(r, 1.15f, 1.35f);
        setc_ratio(w, 1, 0, f, f, f);
    } else {
        setc(w, 1, ACCENT[t2s_rng_below(r, N_OF(ACCENT))], 1.0f, 0.03f, r);
    }
    setp(w, 0, 2.0f);
    for (int k = 1; k <= 5; k++) setp(w, k, uni(r, 0.75f, 1.25f));
    setp(w, 6, uni(r, 0.0f, 1.0f));
    return 2.0f * motif;
}

static float sample_brick(uint32_t *w, t2s_rng *r)
{
    static const int courses[] = { 12, 14, 16, 18 };
    int nr = courses[t2s_rng_below(r, 4)];
    float course = uni(r, 0.065f, 0.09f), tile = nr * course;
    int nb = (int)fmaxf(2.0f, roundf(tile / (course * 3.0f)));
    uint32_t bi = t2s_rng_below(r, N_OF(BRICK));
    setc(w, 0, BRICK[bi], 1.0f, 0.04f, r);
    setc(w, 1, BRICK[bi], uni(r, 0.7f, 0.9f), 0.06f, r);
    if (bi == 6) setc_ratio(w, 2, 0, 0.97f, 0.97f, 0.97f); /* painted brick: mortar painted too */
    else setc(w, 2, MORTAR[t2s_rng_below(r, N_OF(MORTAR))], 1.0f, 0.03f, r);
    setp(w, 0, (float)nb);
    setp(w, 1, (float)nr);
    setp(w, 2, uni(r, 0.1f, 0.2f));
    setp(w, 3, uni(r, 0.2f, 0.6f));
    setp(w, 4, uni(r, 0.3f, 1.0f));
    setp(w, 5, uni(r, 0.3f, 1.0f));
    setp(w, 6, (float)nr / (float)nb);
    return tile;
}

static float sample_concrete(uint32_t *w, t2s_rng *r)
{
    setc(w, 0, CONCRETE[t2s_rng_below(r, N_OF(CONCRETE))], 1.0f, 0.03f, r);
    float st = uni(r, 0.8f, 0.92f);
    w[MATW_COLOUR + 3] = t2s_mat_f2u(st), w[MATW_COLOUR + 4] = t2s_mat_f2u(st),
    w[MATW_COLOUR + 5] = t2s_mat_f2u(st * 0.97f);
    setp(w, 0, uni(r, 0.6f, 1.4f));
    setp(w, 1, uni(r, 0.02f, 0.08f));
    int panels = t2s_rng_uniform(r) < 0.4f ? 1 : 0;
    setp(w, 2, (float)panels);
    return panels ? 2.4f : uni(r, 2.0f, 3.0f);
}

static float sample_carpet(uint32_t *w, t2s_rng *r)
{
    srgb3 c = CARPET[t2s_rng_below(r, N_OF(CARPET))];
    setc(w, 0, c, 1.0f, 0.04f, r);
    setc(w, 1, c, uni(r, 1.2f, 1.4f), 0.05f, r);
    setc(w, 2, c, uni(r, 0.55f, 0.75f), 0.05f, r);
    setp(w, 0, (float)pick(r, 0, 2));
    setp(w, 1, uni(r, 0.05f, 0.3f));
    setp(w, 2, (float)pick(r, 40, 72));
    return uni(r, 0.5f, 0.8f);
}

static float sample_fabric(uint32_t *w, t2s_rng *r)
{
    static const int threads[] = { 48, 64, 80, 96 };
    int n = threads[t2s_rng_below(r, 4)];
    srgb3 c = FABRIC[t2s_rng_below(r, N_OF(FABRIC))];
    setc(w, 0, c, 1.0f, 0.04f, r);
    if (t2s_rng_uniform(r) < 0.3f) setc(w, 1, FABRIC[t2s_rng_below(r, N_OF(FABRIC))], 1.0f, 0.04f, r);
    else setc(w, 1, c, uni(r, 0.85f, 1.1f), 0.04f, r);
    setp(w, 0, (float)n);
    setp(w, 1, (float)pick(r, 0, 3));
    setp(w, 2, uni(r, 0.2f, 1.0f));
    return n * uni(r, 0.002f, 0.0045f);
}

static float sample_stone(uint32_t *w, t2s_rng *r)
{
    const srgb3 *s = STONE[t2s_rng_below(r, N_OF(STONE))];
    setc(w, 0, s[0], 1.0f, 0.04f, r);
    setc(w, 1, s[1], 1.0f, 0.04f, r);
    setc(w, 2, s[2], 1.0f, 0.03f, r);
    int per = pick(r, 3, 6);
    setp(w, 0, (float)per);
    setp(w, 1, uni(r, 0.6f, 0.95f));
    setp(w, 2, uni(r, 0.03f, 0.08f));
    setp(w, 3, uni(r, 0.1f, 0.4f));
    setp(w, 4, uni(r, 0.1f, 0.35f));
    return per * uni(r, 0.4f, 0.6f);
}

static float sample_terrazzo(uint32_t *w, t2s_rng *r)
{
    setc(w, 0, TERRAZZO_BASE[t2s_rng_below(r, N_OF(TERRAZZO_BASE))], 1.0f, 0.03f, r);
    for (int k = 1; k <= 3; k++) setc(w, k, CHIPS[t2s_rng_below(r, N_OF(CHIPS))], 1.0f, 0.05f, r);
    int big = pick(r, 8, 16);
    setp(w, 0, uni(r, 0.35f, 0.75f));
    setp(w, 1, (float)big);
    setp(w, 2, uni(r, 0.06f, 0.2f));
    setp(w, 3, (float)(big * pick(r, 2, 4)));
    return uni(r, 0.6f, 1.2f);
}

void t2s_mat_sample(uint32_t family, uint32_t variant, uint64_t seed, uint32_t *w, float *tile_m)
{
    typedef float (*sampler)(uint32_t *, t2s_rng *);
    static const sampler fn[T2S_MAT_FAMILIES] = {
#define T2S_MAT_FAMILY(id, name, surfaces, sampler, ...) [T2S_MAT_##id] = sampler,
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
    };
    GPU_ASSERT(family < T2S_MAT_FAMILIES, "family %u", family);
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 0x4D4154u, family * 64u + variant));
    memset(w, 0, sizeof(uint32_t) * T2S_MAT_PARAM_WORDS);
    w[MATW_FAMILY] = family;
    w[MATW_SEED] = t2s_rng_u32(&r);
    *tile_m = fn[family](w, &r);
}

static const struct { const char *name; float gain[3], hue_deg, sat, value; } TINTS[T2S_MAT_TINTS] = {
    { "original", { 1, 1, 1 }, 0, 1, 1 },          { "warm", { 1.10f, 1.00f, 0.84f }, 0, 1, 1 },
    { "cool", { 0.88f, 0.97f, 1.12f }, 0, 1, 1 },  { "light", { 1, 1, 1 }, 0, 0.85f, 1.30f },
    { "dark", { 1, 1, 1 }, 0, 1.05f, 0.62f },      { "muted", { 1, 1, 1 }, 0, 0.45f, 1 },
    { "hue +25", { 1, 1, 1 }, 25, 1, 1 },          { "hue -25", { 1, 1, 1 }, -25, 1, 1 },
};

const char *t2s_mat_tint_name(uint32_t tint) { return tint < T2S_MAT_TINTS ? TINTS[tint].name : "?"; }

static void mat3_mul(const double a[9], const double b[9], double out[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(out, t, sizeof t);
}

void t2s_mat_tint_matrix(uint32_t tint, float m[9])
{
    GPU_ASSERT(tint < T2S_MAT_TINTS, "tint %u", tint);
    const double lw[3] = { 0.2126, 0.7152, 0.0722 };
    double g[9] = { TINTS[tint].gain[0], 0, 0, 0, TINTS[tint].gain[1], 0, 0, 0, TINTS[tint].gain[2] };
    /* Rodrigues rotation about k = (1,1,1)/sqrt 3: R = cI + s[k]x + (1-c) k k^T */
    double a = TINTS[tint].hue_deg * 3.14159265358979 / 180.0, c = cos(a), s = sin(a) / sqrt(3.0), o = (1 - c) / 3;
    double h[9] = { c + o, o - s, o + s, o + s, c + o, o - s, o - s, o + s, c + o };
    double sv = TINTS[tint].sat, sat[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) sat[3 * i + j] = (i == j ? sv : 0) + (1 - sv) * lw[j];
    double t[9];
    mat3_mul(h, g, t);
    mat3_mul(sat, t, t);
    for (int i = 0; i < 9; i++) m[i] = (float)(t[i] * TINTS[tint].value);
}

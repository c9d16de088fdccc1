/* Plain C mirror of shaders/style/material.comp for the brick family and the tint (Material
 * library: see src/style/materials/materials.h). The noise functions are integer-hashed, so host and
 * device agree up to float rounding; edges are smoothsteps, so a rounding difference never
 * flips a texel between brick and mortar. Keep in step with material_noise.glsl. */
#include <math.h>
#include <stdlib.h>

#include "style/materials/materials_internal.h"

typedef struct { float x, y; } v2;

static uint32_t mix32(uint32_t x)
{
    x ^= x >> 16; x *= 0x7feb352du;
    x ^= x >> 15; x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}
static uint32_t hash3(uint32_t a, uint32_t b, uint32_t c) { return mix32(a ^ mix32(b ^ mix32(c))); }
static float u01(uint32_t h) { return (float)(h >> 8) * (1.0f / 16777216.0f); }
static float rand3(uint32_t a, uint32_t b, uint32_t c) { return u01(hash3(a, b, c)); }
static int wrap(int a, int n) { int r = a % n; return r < 0 ? r + n : r; }
static float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }
static float smooth(float e0, float e1, float x)
{
    float t = clampf((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

static float grad(int cx, int cy, int px, int py, uint32_t s, float dx, float dy)
{
    uint32_t h = hash3((uint32_t)wrap(cx, px), (uint32_t)wrap(cy, py), s);
    float gx = (float)(h & 0xffffu) * (2.0f / 65535.0f) - 1.0f, gy = (float)(h >> 16) * (2.0f / 65535.0f) - 1.0f;
    return gx * dx + gy * dy;
}
static float gnoise(v2 p, int px, int py, uint32_t s)
{
    float ix = floorf(p.x), iy = floorf(p.y), fx = p.x - ix, fy = p.y - iy;
    int cx = (int)ix, cy = (int)iy;
    float ux = fx * fx * fx * (fx * (fx * 6.0f - 15.0f) + 10.0f);
    float uy = fy * fy * fy * (fy * (fy * 6.0f - 15.0f) + 10.0f);
    float n00 = grad(cx, cy, px, py, s, fx, fy), n10 = grad(cx + 1, cy, px, py, s, fx - 1.0f, fy);
    float n01 = grad(cx, cy + 1, px, py, s, fx, fy - 1.0f), n11 = grad(cx + 1, cy + 1, px, py, s, fx - 1.0f, fy - 1.0f);
    float nx0 = n00 + (n10 - n00) * ux, nx1 = n01 + (n11 - n01) * ux;
    return 1.5f * (nx0 + (nx1 - nx0) * uy);
}
static float fbm(v2 uv, int freq, int oct, float gain, uint32_t s)
{
    float sum = 0, amp = 1, norm = 0;
    int f = freq;
    for (int k = 0; k < oct; k++) {
        v2 p = { uv.x * (float)f, uv.y * (float)f };
        sum += amp * gnoise(p, f, f, s + (uint32_t)k * 7919u);
        norm += amp;
        amp *= gain;
        f *= 2;
    }
    return sum / norm;
}

static void brick(const uint32_t *w, v2 uv, float px, float out[3])
{
#define P(k) t2s_mat_u2f(w[MATW_PARAM + (k)])
#define CC(k, c) t2s_mat_u2f(w[MATW_COLOUR + 3 * (k) + (c)])
    uint32_t s = w[MATW_SEED];
    int nb = (int)P(0), nr = (int)P(1);
    float py = uv.y * (float)nr, row = floorf(py);
    int r = (int)row;
    float xr = uv.x * (float)nb - (wrap(r, 2) == 1 ? 0.5f : 0.0f), colf = floorf(xr);
    uint32_t id = hash3((uint32_t)wrap((int)colf, nb), (uint32_t)wrap(r, nr), s);
    float lu = xr - colf, lv = py - row;
    float d = fminf(fminf(lu, 1.0f - lu) * P(6), fminf(lv, 1.0f - lv));
    d += P(4) * 0.06f * fbm(uv, 32, 3, 0.5f, s + 3u);
    float m = smooth(P(2) * 0.5f - px * (float)nr, P(2) * 0.5f + px * (float)nr, d);
    float t = rand3(id, 1u, s);
    float k1 = 1.0f - P(3) * 0.5f + P(3) * rand3(id, 2u, s);
    float k2 = 1.0f + P(5) * 0.25f * fbm(uv, 16, 4, 0.55f, s + 11u);
    v2 p256 = { uv.x * 256.0f, uv.y * 256.0f };
    float k3 = 1.0f + 0.07f * gnoise(p256, 256, 256, s + 17u);
    float k4 = 0.9f + 0.1f * smooth(P(2) * 0.5f, P(2) * 0.5f + 0.15f, d);
    float km = 0.9f + 0.1f * fbm(uv, 64, 2, 0.5f, s + 23u);
    for (int c = 0; c < 3; c++) {
        float bc = CC(0, c) + (CC(1, c) - CC(0, c)) * t;
        bc = bc * k1 * k2 * k3 * k4;
        float mc = CC(2, c) * km;
        out[c] = mc + (bc - mc) * m;
    }
#undef P
#undef CC
}

t2s_status t2s_matlib_ref(const uint32_t *w, uint32_t size, float *out)
{
    if (w[MATW_FAMILY] != T2S_MAT_BRICK)
        return t2s_fail(T2S_E_USAGE, "material reference: family %u has no C reference (brick only)", w[MATW_FAMILY]);
    float px = 1.0f / (float)size, m[9];
    for (int k = 0; k < 9; k++) m[k] = t2s_mat_u2f(w[MATW_TINT + k]);
    size_t plane = (size_t)size * size;
    for (uint32_t y = 0; y < size; y++)
        for (uint32_t x = 0; x < size; x++) {
            v2 uv = { ((float)x + 0.5f) * px, ((float)y + 0.5f) * px };
            float c[3];
            brick(w, uv, px, c);
            for (int i = 0; i < 3; i++)
                out[i * plane + (size_t)y * size + x] = clampf(m[3 * i] * c[0] + m[3 * i + 1] * c[1] + m[3 * i + 2] * c[2], 0.0f, 1.0f);
        }
    return T2S_OK;
}

/* The pbr variant's relief_brick: height, joint mask, variation (material.comp). */
static void brick_relief(const uint32_t *w, v2 uv, float px, float out[3])
{
#define P(k) t2s_mat_u2f(w[MATW_PARAM + (k)])
    uint32_t s = w[MATW_SEED];
    int nb = (int)P(0), nr = (int)P(1);
    float py = uv.y * (float)nr, row = floorf(py);
    int r = (int)row;
    float xr = uv.x * (float)nb - (wrap(r, 2) == 1 ? 0.5f : 0.0f), colf = floorf(xr);
    float lu = xr - colf, lv = py - row;
    float d = fminf(fminf(lu, 1.0f - lu) * P(6), fminf(lv, 1.0f - lv));
    d += P(4) * 0.06f * fbm(uv, 32, 3, 0.5f, s + 3u);
    float cpx = px * (float)nr, g = P(2) * 0.5f;
    float face = fbm(uv, 16, 4, 0.55f, s + 11u);
    out[0] = clampf(smooth(g - cpx, g + 0.1f + cpx, d) * (0.9f + 0.1f * face), 0.0f, 1.0f);
    out[1] = clampf(1.0f - smooth(g - cpx, g + cpx, d), 0.0f, 1.0f);
    out[2] = clampf(face, -1.0f, 1.0f);
#undef P
}

t2s_status t2s_matlib_relief_ref(const uint32_t *w, uint32_t size, float *out)
{
    if (w[MATW_FAMILY] != T2S_MAT_BRICK)
        return t2s_fail(T2S_E_USAGE, "material relief reference: family %u has no C reference (brick only)", w[MATW_FAMILY]);
    float px = 1.0f / (float)size;
    size_t plane = (size_t)size * size;
    for (uint32_t y = 0; y < size; y++)
        for (uint32_t x = 0; x < size; x++) {
            v2 uv = { ((float)x + 0.5f) * px, ((float)y + 0.5f) * px };
            float r[3];
            brick_relief(w, uv, px, r);
            for (int i = 0; i < 3; i++) out[i * plane + (size_t)y * size + x] = r[i];
        }
    return T2S_OK;
}

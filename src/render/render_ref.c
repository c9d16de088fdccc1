/* C reference rasterizer: the algorithm of shaders/render/ in plain loops. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/render_ref.h"

typedef struct v4 { float x, y, z, w; } v4;

static v4 clip_of(const float m[16], const float *p)
{
    v4 r;
    r.x = m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12];
    r.y = m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13];
    r.z = m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14];
    r.w = m[3] * p[0] + m[7] * p[1] + m[11] * p[2] + m[15];
    return r;
}

/* inverse of the 3x3 matrix with columns (x,y,w) of the vertices; returns det */
static float inv3(const v4 c[3], float mi[3][3] /* [col][row] */)
{
    float m[3][3] = {{c[0].x, c[0].y, c[0].w}, {c[1].x, c[1].y, c[1].w}, {c[2].x, c[2].y, c[2].w}}; /* [col][row] */
#define M(r, cc) m[cc][r]
    float det = M(0, 0) * (M(1, 1) * M(2, 2) - M(2, 1) * M(1, 2)) - M(0, 1) * (M(1, 0) * M(2, 2) - M(2, 0) * M(1, 2)) +
                M(0, 2) * (M(1, 0) * M(2, 1) - M(2, 0) * M(1, 1));
    float id = 1.0f / det;
    float r[3][3]; /* [row][col] of the inverse */
    r[0][0] = (M(1, 1) * M(2, 2) - M(1, 2) * M(2, 1)) * id;
    r[0][1] = (M(0, 2) * M(2, 1) - M(0, 1) * M(2, 2)) * id;
    r[0][2] = (M(0, 1) * M(1, 2) - M(0, 2) * M(1, 1)) * id;
    r[1][0] = (M(1, 2) * M(2, 0) - M(1, 0) * M(2, 2)) * id;
    r[1][1] = (M(0, 0) * M(2, 2) - M(0, 2) * M(2, 0)) * id;
    r[1][2] = (M(0, 2) * M(1, 0) - M(0, 0) * M(1, 2)) * id;
    r[2][0] = (M(1, 0) * M(2, 1) - M(1, 1) * M(2, 0)) * id;
    r[2][1] = (M(0, 1) * M(2, 0) - M(0, 0) * M(2, 1)) * id;
    r[2][2] = (M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0)) * id;
#undef M
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) mi[j][i] = r[i][j];
    return det;
}

static void bbox_add(v4 v, uint32_t sw, uint32_t sh, float lo[2], float hi[2])
{
    float q[2] = {(v.x / v.w + 1.0f) * 0.5f * sw, (1.0f - v.y / v.w) * 0.5f * sh};
    float lim[2] = {(float)sw + 2, (float)sh + 2};
    for (int i = 0; i < 2; i++) {
        q[i] = fminf(fmaxf(q[i], -2.0f), lim[i]);
        lo[i] = fminf(lo[i], q[i]);
        hi[i] = fmaxf(hi[i], q[i]);
    }
}

static int tri_bbox(const v4 c[3], float near, uint32_t sw, uint32_t sh, int bb[4])
{
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    int any = 0;
    for (int i = 0; i < 3; i++) {
        v4 a = c[i], b = c[(i + 1) % 3];
        int ain = a.w >= near, bin = b.w >= near;
        if (ain) { bbox_add(a, sw, sh, lo, hi); any = 1; }
        if (ain != bin) {
            float t = (near - a.w) / (b.w - a.w);
            v4 m = {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), 0, near};
            bbox_add(m, sw, sh, lo, hi);
        }
    }
    if (!any) return 0;
    if (c[0].x > c[0].w && c[1].x > c[1].w && c[2].x > c[2].w) return 0;
    if (c[0].x < -c[0].w && c[1].x < -c[1].w && c[2].x < -c[2].w) return 0;
    if (c[0].y > c[0].w && c[1].y > c[1].w && c[2].y > c[2].w) return 0;
    if (c[0].y < -c[0].w && c[1].y < -c[1].w && c[2].y < -c[2].w) return 0;
    bb[0] = (int)floorf(lo[0] - 0.5f); bb[1] = (int)floorf(lo[1] - 0.5f);
    bb[2] = (int)ceilf(hi[0] - 0.5f); bb[3] = (int)ceilf(hi[1] - 0.5f);
    if (bb[0] < 0) bb[0] = 0;
    if (bb[1] < 0) bb[1] = 0;
    if (bb[2] > (int)sw - 1) bb[2] = (int)sw - 1;
    if (bb[3] > (int)sh - 1) bb[3] = (int)sh - 1;
    return bb[0] <= bb[2] && bb[1] <= bb[3];
}

static void u_at(float mi[3][3], uint32_t sx, uint32_t sy, uint32_t sw, uint32_t sh, float u[3])
{
    float px = (2.0f * sx + 1.0f) / sw - 1.0f, py = 1.0f - (2.0f * sy + 1.0f) / sh;
    for (int r = 0; r < 3; r++) u[r] = mi[0][r] * px + mi[1][r] * py + mi[2][r];
}

t2s_status t2s_render_ref_visibility(const t2s_ref_geom *g, const t2s_render_view *views, uint32_t n_view,
                                     uint32_t w, uint32_t h, uint32_t ss, const t2s_render_opts *o,
                                     uint32_t *tri_out, float *lambda_out)
{
    uint32_t sw = w * ss, sh = h * ss;
    size_t n = (size_t)sw * sh;
    uint64_t *key = malloc(n * sizeof *key);
    if (!key) return t2s_fail(T2S_E_RUNTIME, "render reference: out of memory");
    for (uint32_t v = 0; v < n_view; v++) {
        for (size_t i = 0; i < n; i++) key[i] = UINT64_MAX;
        for (uint32_t t = 0; t < g->nf; t++) {
            v4 c[3];
            for (int k = 0; k < 3; k++) c[k] = clip_of(views[v].mvp, g->pos + 3 * (size_t)g->tri[3 * (size_t)t + k]);
            int bb[4];
            if (!tri_bbox(c, o->near, sw, sh, bb)) continue;
            float mi[3][3];
            float det = inv3(c, mi);
            if (det == 0 || isnan(det) || (o->cull_backfaces && det < 0)) continue;
            for (int sy = bb[1]; sy <= bb[3]; sy++)
                for (int sx = bb[0]; sx <= bb[2]; sx++) {
                    float u[3];
                    u_at(mi, sx, sy, sw, sh, u);
                    float s = u[0] + u[1] + u[2];
                    if (fminf(fminf(u[0], u[1]), u[2]) < 0 || !(s > 0)) continue;
                    float depth = 1.0f / s;
                    if (!(depth >= o->near)) continue;
                    uint32_t bits;
                    memcpy(&bits, &depth, 4);
                    uint64_t k = ((uint64_t)bits << 32) | t;
                    size_t idx = (size_t)sy * sw + sx;
                    if (k < key[idx]) key[idx] = k;
                }
        }
        for (uint32_t sy = 0; sy < sh; sy++)
            for (uint32_t sx = 0; sx < sw; sx++) {
                size_t idx = (size_t)sy * sw + sx, o_idx = (size_t)v * n + idx;
                uint32_t t = key[idx] == UINT64_MAX ? UINT32_MAX : (uint32_t)key[idx];
                tri_out[o_idx] = t;
                if (!lambda_out) continue;
                float *l = lambda_out + 3 * o_idx;
                l[0] = l[1] = l[2] = 0;
                if (t == UINT32_MAX) continue;
                v4 c[3];
                for (int k = 0; k < 3; k++) c[k] = clip_of(views[v].mvp, g->pos + 3 * (size_t)g->tri[3 * (size_t)t + k]);
                float mi[3][3], u[3];
                inv3(c, mi);
                u_at(mi, sx, sy, sw, sh, u);
                for (int k = 0; k < 3; k++) u[k] = fmaxf(u[k], 0);
                float s = u[0] + u[1] + u[2];
                for (int k = 0; k < 3; k++) l[k] = u[k] / s;
            }
    }
    free(key);
    return T2S_OK;
}

static float srgb_enc(float v)
{
    v = fminf(fmaxf(v, 0), 1);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
}
static float srgb_dec(float v)
{
    v = fminf(fmaxf(v, 0), 1);
    return v <= 0.04045f ? v / 12.92f : powf((v + 0.055f) / 1.055f, 2.4f);
}

static uint32_t hash_u32(uint32_t x)
{
    x = x * 747796405u + 2891336453u;
    x = ((x >> ((x >> 28u) + 4u)) ^ x) * 277803737u;
    return (x >> 22u) ^ x;
}

static float hash_normal(uint32_t seed, uint32_t px, uint32_t py, uint32_t ch)
{
    uint32_t h1 = hash_u32(seed ^ hash_u32(px * 0x9E3779B9u ^ hash_u32(py * 0x85EBCA6Bu ^ hash_u32(ch))));
    uint32_t h2 = hash_u32(h1 ^ 0x68E31DA4u);
    float u1 = ((float)(h1 >> 8) + 1.0f) * (1.0f / 16777217.0f);
    float u2 = (float)(h2 >> 8) * (1.0f / 16777216.0f);
    return sqrtf(-2.0f * logf(u1)) * cosf(6.2831853f * u2);
}

static void background(const t2s_render_view *v, const float *bgimg, uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                       float out[3])
{
    switch (v->bg_i[0]) {
    case T2S_BG_CHECKER: {
        uint32_t cell = v->bg_i[2] ? v->bg_i[2] : 1;
        const float *c = ((x / cell + y / cell) & 1) == 0 ? v->bg_a : v->bg_b;
        for (int i = 0; i < 3; i++) out[i] = c[i];
        return;
    }
    case T2S_BG_NOISE:
        for (uint32_t i = 0; i < 3; i++) out[i] = srgb_dec(v->bg_a[i] + v->bg_b[0] * hash_normal(v->bg_i[1], x, y, i));
        return;
    case T2S_BG_IMAGE: {
        size_t base = (size_t)v->bg_i[2] * 3 * w * h + (size_t)y * w + x;
        for (int i = 0; i < 3; i++) out[i] = bgimg ? bgimg[base + (size_t)i * w * h] : 0;
        return;
    }
    default:
        for (int i = 0; i < 3; i++) out[i] = v->bg_a[i];
    }
}

static void map_texel(const t2s_render_material *m, const float *tx, int x, int y, float out[4])
{
    const float *p = tx + m->tex_off + 4 * ((size_t)y * m->tex_w + x);
    for (int k = 0; k < 4; k++) out[k] = p[k];
}

/* bilinear, repeating (pbr_samples.comp) */
static void map_sample(const t2s_render_material *m, const float *tx, float u, float v, float out[4])
{
    float x = (u - floorf(u)) * m->tex_w - 0.5f, y = (v - floorf(v)) * m->tex_h - 0.5f;
    float fx = floorf(x), fy = floorf(y), ax = x - fx, ay = y - fy;
    int w = (int)m->tex_w, h = (int)m->tex_h;
    int x0 = (((int)fx % w) + w) % w, y0 = (((int)fy % h) + h) % h, x1 = (x0 + 1) % w, y1 = (y0 + 1) % h;
    float a[4], b[4], c[4], d[4];
    map_texel(m, tx, x0, y0, a), map_texel(m, tx, x1, y0, b), map_texel(m, tx, x0, y1, c), map_texel(m, tx, x1, y1, d);
    for (int k = 0; k < 4; k++) out[k] = (1 - ay) * (a[k] + ax * (b[k] - a[k])) + ay * (c[k] + ax * (d[k] - c[k]));
}

static float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void normalize3(float a[3])
{
    float n = sqrtf(dot3(a, a));
    for (int k = 0; k < 3; k++) a[k] /= n;
}

/* The PBR light factor and highlight of one sample (shaders/render/pbr_samples.comp): pw, nw the
 * interpolated world position and normal, V the view, flip the two-sided flip, l the unit light. */
static void pbr_shade(const t2s_ref_geom *g, uint32_t t, const float pw[3], const float nw_in[3], const float *V,
                      float flip, const float l[3], const t2s_render_opts *o, float *L, float *S)
{
    const t2s_render_material *m = &g->pbr_mats[g->tri_pbr[t]];
    float n[3] = {nw_in[0], nw_in[1], nw_in[2]}, tx[4];
    *S = 0;
    if (dot3(n, n) == 0) return;
    normalize3(n);
    if (m->mode == 1) {
        float w[3], ws = 0, k = m->axis_u[0], a[4], b[4], c[4];
        for (int q = 0; q < 3; q++) w[q] = powf(fabsf(n[q]) + 1e-6f, 4.0f), ws += w[q];
        map_sample(m, g->pbr_texels, pw[2] * k, pw[1] * k, a);
        map_sample(m, g->pbr_texels, pw[0] * k, pw[2] * k, b);
        map_sample(m, g->pbr_texels, pw[0] * k, pw[1] * k, c);
        for (int q = 0; q < 4; q++) tx[q] = (w[0] * a[q] + w[1] * b[q] + w[2] * c[q]) / ws;
    } else {
        map_sample(m, g->pbr_texels, dot3(pw, m->axis_u) + m->axis_u[3], dot3(pw, m->axis_v) + m->axis_v[3], tx);
        float gu[3], gv[3], du = dot3(n, m->axis_u), dv = dot3(n, m->axis_v);
        for (int q = 0; q < 3; q++) gu[q] = m->axis_u[q] - n[q] * du, gv[q] = m->axis_v[q] - n[q] * dv;
        if (dot3(gu, gu) > 0) {
            normalize3(gu);
            float B[3] = {n[1] * gu[2] - n[2] * gu[1], n[2] * gu[0] - n[0] * gu[2], n[0] * gu[1] - n[1] * gu[0]}, bent[3];
            if (dot3(B, gv) > 0)
                for (int q = 0; q < 3; q++) B[q] = -B[q];
            for (int q = 0; q < 3; q++) bent[q] = tx[0] * gu[q] + tx[1] * B[q] + tx[2] * n[q];
            if (dot3(bent, bent) > 0) memcpy(n, bent, sizeof n), normalize3(n);
        }
    }
    float nc[3], pv[3], h[3];
    for (int r = 0; r < 3; r++) {
        nc[r] = flip * (V[r] * n[0] + V[4 + r] * n[1] + V[8 + r] * n[2]);
        pv[r] = V[r] * pw[0] + V[4 + r] * pw[1] + V[8 + r] * pw[2] + V[12 + r];
    }
    normalize3(nc);
    for (int r = 0; r < 3; r++) pv[r] = -pv[r];
    normalize3(pv);
    for (int r = 0; r < 3; r++) h[r] = l[r] + pv[r];
    normalize3(h);
    float nl = dot3(nc, l), nh = fmaxf(dot3(nc, h), 0);
    float rough = fmaxf(tx[3], o->rough_min), a = rough * rough, e = 2 / (a * a) - 2;
    *S = nl > 0 ? o->diffuse * o->spec_f0 * (e + 8) * 0.125f * powf(nh, e) * nl : 0;
    *L = o->ambient + o->diffuse * fmaxf(nl, 0);
}

t2s_status t2s_render_ref(const t2s_ref_geom *g, const t2s_render_view *views, uint32_t n_view, uint32_t w,
                          uint32_t h, uint32_t ss, const t2s_render_opts *o, const float *bgimg, float *img,
                          float *mask)
{
    uint32_t sw = w * ss, sh = h * ss;
    size_t ns = (size_t)n_view * sw * sh;
    uint32_t *tri = malloc(ns * sizeof *tri);
    float *lam = malloc(ns * 3 * sizeof *lam);
    if (!tri || !lam) { free(tri); free(lam); return t2s_fail(T2S_E_RUNTIME, "render reference: out of memory"); }
    t2s_status st = t2s_render_ref_visibility(g, views, n_view, w, h, ss, o, tri, lam);
    float ln = sqrtf(o->light[0] * o->light[0] + o->light[1] * o->light[1] + o->light[2] * o->light[2]);
    float l[3] = {o->light[0] / ln, o->light[1] / ln, o->light[2] / ln};
    for (uint32_t v = 0; v < n_view && !st; v++) {
        const float *V = views[v].view;
        for (uint32_t y = 0; y < h; y++)
            for (uint32_t x = 0; x < w; x++) {
                float acc[3] = {0, 0, 0};
                uint32_t hits = 0;
                for (uint32_t j = 0; j < ss; j++)
                    for (uint32_t i = 0; i < ss; i++) {
                        size_t si = ((size_t)v * sh + y * ss + j) * sw + x * ss + i;
                        if (tri[si] == UINT32_MAX) continue;
                        const uint32_t *t = g->tri + 3 * (size_t)tri[si];
                        const float *lm = lam + 3 * si;
                        float c[3] = {0, 0, 0}, nw[3] = {0, 0, 0}, pw[3] = {0, 0, 0};
                        for (int k = 0; k < 3; k++)
                            for (int q = 0; q < 3; q++) {
                                c[q] += lm[k] * g->col[3 * (size_t)t[k] + q];
                                nw[q] += lm[k] * g->nrm[3 * (size_t)t[k] + q];
                                pw[q] += lm[k] * g->pos[3 * (size_t)t[k] + q];
                            }
                        float n[3], p[3];
                        for (int r = 0; r < 3; r++) {
                            n[r] = V[r] * nw[0] + V[4 + r] * nw[1] + V[8 + r] * nw[2];
                            p[r] = V[r] * pw[0] + V[4 + r] * pw[1] + V[8 + r] * pw[2] + V[12 + r];
                        }
                        /* two-sided: the triangle oriented by its vertex normals, facing the eye? */
                        const float *q0 = g->pos + 3 * (size_t)t[0], *q1 = g->pos + 3 * (size_t)t[1],
                                    *q2 = g->pos + 3 * (size_t)t[2];
                        float e1[3], e2[3], fn[3], ns[3], fc[3];
                        for (int q = 0; q < 3; q++) {
                            e1[q] = q1[q] - q0[q];
                            e2[q] = q2[q] - q0[q];
                            ns[q] = g->nrm[3 * (size_t)t[0] + q] + g->nrm[3 * (size_t)t[1] + q] + g->nrm[3 * (size_t)t[2] + q];
                        }
                        fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
                        fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
                        fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
                        if (fn[0] * ns[0] + fn[1] * ns[1] + fn[2] * ns[2] < 0)
                            for (int q = 0; q < 3; q++) fn[q] = -fn[q];
                        for (int q = 0; q < 3; q++) fc[q] = V[q] * fn[0] + V[4 + q] * fn[1] + V[8 + q] * fn[2];
                        float flip = (fc[0] * -p[0] + fc[1] * -p[1] + fc[2] * -p[2]) < 0 ? -1.0f : 1.0f;
                        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                        float d = len > 0 ? flip * (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / len : 0;
                        float L = o->ambient + o->diffuse * fmaxf(d, 0), S = 0;
                        if (g->tri_pbr && g->tri_pbr[tri[si]] != UINT32_MAX) pbr_shade(g, tri[si], pw, nw, V, flip, l, o, &L, &S);
                        for (int q = 0; q < 3; q++) acc[q] += fminf(fmaxf(c[q] * L + S, 0), 1);
                        hits++;
                    }
                uint32_t nsamp = ss * ss;
                if (hits < nsamp) {
                    float bg[3];
                    background(&views[v], bgimg, x, y, w, h, bg);
                    for (int q = 0; q < 3; q++) acc[q] += (float)(nsamp - hits) * bg[q];
                }
                size_t plane = (size_t)w * h;
                for (int q = 0; q < 3; q++)
                    img[(size_t)v * 3 * plane + q * plane + (size_t)y * w + x] = srgb_enc(acc[q] / nsamp);
                if (mask) mask[(size_t)v * plane + (size_t)y * w + x] = (float)hits / nsamp;
            }
    }
    free(tri);
    free(lam);
    return st;
}

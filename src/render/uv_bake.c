/* UV-space rasterization, vertex-colour baking with dilation, and uv maps for the renderer. */
#include "render/uv_bake.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void t2s_uv_texels_free(t2s_uv_texels *t)
{
    free(t->tri);
    free(t->bary);
    memset(t, 0, sizeof *t);
}

/* The orthographic view that maps uv tile (tx, ty) of `tile` texels onto the whole sample grid:
 * pixel (x, y) of the tile sees uv ((tx*tile + x + 0.5)/size, (ty*tile + y + 0.5)/size). The
 * geometry is uploaded as (u, v, 0); clip w = 1 everywhere, so "view depth" is 1 for the near test
 * and the barycentrics are the affine ones. */
static void tile_view(uint32_t size, uint32_t tile, uint32_t tx, uint32_t ty, t2s_render_view *v)
{
    memset(v, 0, sizeof *v);
    const float s = (float)size / (float)tile;
    /* ndc x = 2 (u*size - tx*tile)/tile - 1; ndc y = 1 - 2 (v*size - ty*tile)/tile */
    v->mvp[0] = 2.0f * s;
    v->mvp[5] = -2.0f * s;
    v->mvp[12] = -2.0f * (float)tx - 1.0f;
    v->mvp[13] = 2.0f * (float)ty + 1.0f;
    v->mvp[15] = 1.0f;
    for (int k = 0; k < 4; k++) v->view[5 * k] = 1.0f;
    t2s_render_view_bg_solid(v, 0, 0, 0);
}

t2s_status t2s_uv_rasterize(gpu_ctx *g, const t2s_mesh *m, uint32_t size, t2s_uv_texels *out)
{
    memset(out, 0, sizeof *out);
    if (!m->uv) return t2s_fail(T2S_E_USAGE, "uv rasterize: the mesh has no uv");
    if (size == 0 || size > 16384) return t2s_fail(T2S_E_USAGE, "uv rasterize: bad texture size %u", size);
    const uint32_t tile = size < T2S_UV_TILE ? size : T2S_UV_TILE;
    const uint32_t nt = (size + tile - 1) / tile, n_view = nt * nt;
    t2s_mesh flat = {.nv = m->nv, .nf = m->nf, .tri = m->tri};
    flat.pos = malloc(sizeof(float) * 3 * (m->nv ? m->nv : 1));
    t2s_render_view *views = malloc(sizeof *views * n_view);
    out->tri = malloc(sizeof(uint32_t) * (size_t)size * size);
    out->bary = malloc(sizeof(float) * 2 * (size_t)size * size);
    uint32_t *rec = malloc(sizeof(uint32_t) * 4 * (size_t)tile * tile);
    if (!flat.pos || !views || !out->tri || !out->bary || !rec) {
        free(flat.pos), free(views), free(rec);
        t2s_uv_texels_free(out);
        return t2s_fail(T2S_E_RUNTIME, "uv rasterize: out of memory for a %u² texture", size);
    }
    out->size = size;
    for (uint32_t v = 0; v < m->nv; v++) {
        flat.pos[3 * v] = m->uv[2 * v];
        flat.pos[3 * v + 1] = m->uv[2 * v + 1];
        flat.pos[3 * v + 2] = 0.0f;
    }
    for (uint32_t ty = 0; ty < nt; ty++)
        for (uint32_t tx = 0; tx < nt; tx++) tile_view(size, tile, tx, ty, &views[ty * nt + tx]);
    t2s_render_geom geom = {0};
    t2s_viewset vs = {0};
    t2s_render_opts o;
    t2s_render_opts_default(&o);
    t2s_status s = t2s_render_geom_upload(g, &flat, &geom);
    if (!s) s = t2s_viewset_create(g, n_view, tile, tile, 1, &vs);
    if (!s) s = t2s_viewset_set_views(&vs, views);
    if (!s) s = t2s_render_visibility(&vs, &geom, &o);
    for (uint32_t lv = 0; !s && lv < n_view; lv++) {
        const uint32_t grp = lv / vs.group_views, in_grp = lv % vs.group_views;
        const uint64_t bytes = 16ull * tile * tile;
        s = gpu_download(g, vs.bary[grp], bytes * in_grp, rec, bytes);
        const uint32_t tx = lv % nt, ty = lv / nt;
        for (uint32_t y = 0; !s && y < tile; y++)
            for (uint32_t x = 0; x < tile; x++) {
                const uint32_t gx = tx * tile + x, gy = ty * tile + y;
                if (gx >= size || gy >= size) continue;
                const uint32_t *r = rec + 4 * ((size_t)y * tile + x);
                const size_t i = (size_t)gy * size + gx;
                out->tri[i] = r[0];
                float l0, l1;
                memcpy(&l0, &r[1], 4);
                memcpy(&l1, &r[2], 4);
                out->bary[2 * i] = r[0] == UINT32_MAX ? 0.0f : l0;
                out->bary[2 * i + 1] = r[0] == UINT32_MAX ? 0.0f : l1;
                out->covered += r[0] != UINT32_MAX;
            }
    }
    t2s_viewset_destroy(&vs);
    t2s_render_geom_free(g, &geom);
    free(flat.pos), free(views), free(rec);
    if (s) t2s_uv_texels_free(out);
    return s;
}

/* Empty texels take the mean of their filled 8-neighbours, one ring per pass: the charts' own
 * colours spread outwards, so filtering across a chart border meets the border's colour. */
static void dilate(float *rgb, uint8_t *filled, uint32_t size, uint32_t passes)
{
    uint8_t *next = malloc((size_t)size * size);
    if (!next) return; /* the texture is still right inside the charts; the mean fills the rest */
    for (uint32_t p = 0; p < passes; p++) {
        memcpy(next, filled, (size_t)size * size);
        int grew = 0;
        for (uint32_t y = 0; y < size; y++)
            for (uint32_t x = 0; x < size; x++) {
                const size_t i = (size_t)y * size + x;
                if (filled[i]) continue;
                float acc[3] = {0, 0, 0};
                int n = 0;
                for (int dy = -1; dy <= 1; dy++)
                    for (int dx = -1; dx <= 1; dx++) {
                        const int xx = (int)x + dx, yy = (int)y + dy;
                        if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= (int)size || yy >= (int)size) continue;
                        const size_t j = (size_t)yy * size + (size_t)xx;
                        if (filled[j] != 1 && filled[j] != 2) continue;
                        for (int k = 0; k < 3; k++) acc[k] += rgb[3 * j + k];
                        n++;
                    }
                if (!n) continue;
                for (int k = 0; k < 3; k++) rgb[3 * i + k] = acc[k] / (float)n;
                next[i] = 3; /* filled this pass: readable from the next pass on */
                grew = 1;
            }
        for (size_t i = 0; i < (size_t)size * size; i++) filled[i] = next[i] == 3 ? 2 : next[i];
        if (!grew) break;
    }
    free(next);
}

t2s_status t2s_uv_bake_colors(gpu_ctx *g, const t2s_mesh *m, uint32_t size, uint32_t dilate_px, t2s_image *out,
                              float *covered_share)
{
    memset(out, 0, sizeof *out);
    if (!m->col) return t2s_fail(T2S_E_USAGE, "uv bake: the mesh has no vertex colours");
    t2s_uv_texels tx;
    T2S_TRY(t2s_uv_rasterize(g, m, size, &tx));
    const size_t n = (size_t)size * size;
    float *rgb = malloc(sizeof(float) * 3 * n);
    uint8_t *filled = calloc(n, 1);
    t2s_status s = rgb && filled ? t2s_image_alloc(out, size, size, 0)
                                 : t2s_fail(T2S_E_RUNTIME, "uv bake: out of memory for a %u² texture", size);
    if (s) { free(rgb), free(filled), t2s_uv_texels_free(&tx); return s; }
    double mean[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++) {
        const uint32_t t = tx.tri[i];
        if (t == UINT32_MAX) { rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = 0.0f; continue; }
        const float l[3] = {tx.bary[2 * i], tx.bary[2 * i + 1], 1.0f - tx.bary[2 * i] - tx.bary[2 * i + 1]};
        for (int k = 0; k < 3; k++) {
            float c = 0.0f;
            for (int j = 0; j < 3; j++) c += l[j] * m->col[4 * m->tri[3 * t + j] + k];
            rgb[3 * i + k] = c;
            mean[k] += c;
        }
        filled[i] = 1;
    }
    dilate(rgb, filled, size, dilate_px);
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 4; k++)
            out->px[4 * i + k] = k == 3 ? 1.0f
                                 : filled[i] ? rgb[3 * i + k]
                                 : tx.covered ? (float)(mean[k] / tx.covered) : 0.5f;
    if (covered_share) *covered_share = (float)tx.covered / (float)n;
    free(rgb), free(filled);
    t2s_uv_texels_free(&tx);
    return T2S_OK;
}

void t2s_render_materials_from_uv(const t2s_mesh *m, uint32_t tex_off, uint32_t tex_w, uint32_t tex_h,
                                  t2s_render_material *mats)
{
    for (uint32_t f = 0; f < m->nf; f++) {
        t2s_render_material *r = &mats[f];
        memset(r, 0, sizeof *r);
        r->tex_off = tex_off, r->tex_w = tex_w, r->tex_h = tex_h, r->mode = 0;
        const uint32_t *t = m->tri + 3 * f;
        double p[3][3], uv[3][2];
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 3; k++) p[j][k] = m->pos[3 * t[j] + k];
        for (int j = 0; j < 3; j++) uv[j][0] = m->uv[2 * t[j]], uv[j][1] = m->uv[2 * t[j] + 1];
        /* uv(p) = uv0 + G (p - p0) with G the 2x3 gradient in the triangle's plane:
         * with e1, e2 the edges, G = [du1 du2; dv1 dv2] * inverse Gram of (e1, e2) * [e1; e2]. */
        double e1[3], e2[3];
        for (int k = 0; k < 3; k++) e1[k] = p[1][k] - p[0][k], e2[k] = p[2][k] - p[0][k];
        const double a = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2];
        const double b = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
        const double c = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
        const double det = a * c - b * b;
        double gu[3] = {0, 0, 0}, gv[3] = {0, 0, 0};
        if (det > 1e-30 * (a * c + 1e-300)) {
            const double du1 = uv[1][0] - uv[0][0], du2 = uv[2][0] - uv[0][0];
            const double dv1 = uv[1][1] - uv[0][1], dv2 = uv[2][1] - uv[0][1];
            /* coefficients of e1 and e2: [x1 x2] = [d1 d2] * inv([[a b][b c]]) */
            const double iu1 = (du1 * c - du2 * b) / det, iu2 = (du2 * a - du1 * b) / det;
            const double iv1 = (dv1 * c - dv2 * b) / det, iv2 = (dv2 * a - dv1 * b) / det;
            for (int k = 0; k < 3; k++) gu[k] = iu1 * e1[k] + iu2 * e2[k], gv[k] = iv1 * e1[k] + iv2 * e2[k];
        }
        /* degenerate triangle: constant uv of its first corner */
        double wu = uv[0][0], wv = uv[0][1];
        for (int k = 0; k < 3; k++) {
            r->axis_u[k] = (float)gu[k];
            r->axis_v[k] = (float)gv[k];
            wu -= gu[k] * p[0][k];
            wv -= gv[k] * p[0][k];
        }
        r->axis_u[3] = (float)wu;
        r->axis_v[3] = (float)wv;
    }
}

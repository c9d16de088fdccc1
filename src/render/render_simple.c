#include "render/render_simple.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "io/image.h"
#include "render/uv_bake.h"

/* The 4-float PBR map of texture t (tangent-space normal, roughness) at the size of its normal
 * map, else of its roughness map; the other map is read at the same uv (bilinear, repeating). */
static uint32_t pbr_map_w(const t2s_render_look *L, uint32_t t)
{
    const t2s_image *n = L->normal_maps ? L->normal_maps[t] : NULL, *r = L->mr_maps ? L->mr_maps[t] : NULL;
    return n && n->w ? n->w : r && r->w ? r->w : 0;
}
static uint32_t pbr_map_h(const t2s_render_look *L, uint32_t t)
{
    const t2s_image *n = L->normal_maps ? L->normal_maps[t] : NULL, *r = L->mr_maps ? L->mr_maps[t] : NULL;
    return n && n->w ? n->h : r && r->w ? r->h : 0;
}

static float image_bilinear(const t2s_image *im, float u, float v, int ch)
{
    float x = (u - floorf(u)) * im->w - 0.5f, y = (v - floorf(v)) * im->h - 0.5f;
    float fx = floorf(x), fy = floorf(y), ax = x - fx, ay = y - fy;
    int w = (int)im->w, h = (int)im->h;
    int x0 = (((int)fx % w) + w) % w, y0 = (((int)fy % h) + h) % h, x1 = (x0 + 1) % w, y1 = (y0 + 1) % h;
#define P(xx, yy) im->px[4 * ((size_t)(yy) * w + (xx)) + ch]
    return (1 - ay) * ((1 - ax) * P(x0, y0) + ax * P(x1, y0)) + ay * ((1 - ax) * P(x0, y1) + ax * P(x1, y1));
#undef P
}

static void pbr_map_fill(const t2s_render_look *L, uint32_t t, float *out)
{
    const t2s_image *n = L->normal_maps ? L->normal_maps[t] : NULL, *r = L->mr_maps ? L->mr_maps[t] : NULL;
    if (n && !n->w) n = NULL;
    if (r && !r->w) r = NULL;
    const uint32_t w = pbr_map_w(L, t), h = pbr_map_h(L, t);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            float *o = out + 4 * ((size_t)y * w + x), u = (x + 0.5f) / w, v = (y + 0.5f) / h;
            float nx = 0, ny = 0, nz = 1;
            if (n) {
                const float *px = n->px + 4 * ((size_t)y * w + x);
                nx = 2 * px[0] - 1, ny = 2 * px[1] - 1, nz = 2 * px[2] - 1;
            }
            o[0] = nx, o[1] = ny, o[2] = nz;
            o[3] = !r ? 1.0f : n && (r->w != w || r->h != h) ? image_bilinear(r, u, v, 1) : r->px[4 * ((size_t)y * w + x) + 1];
        }
}

/* tri_pbr, materials and maps of the faces whose texture has PBR maps; *any = 0 when none has */
static t2s_status upload_pbr(gpu_ctx *g, const t2s_mesh *m, const t2s_render_look *L, const t2s_render_material *mats,
                             const uint32_t *tri_mat, const int32_t *face_tex, gpu_buf *trib, gpu_buf *matb,
                             gpu_buf *texb, int *any)
{
    *any = 0;
    uint64_t nt = 0;
    uint64_t *off = calloc(L->n_textures, sizeof *off);
    if (!off) return T2S_NOMEM("allocation");
    for (uint32_t t = 0; t < L->n_textures; t++) off[t] = 4 * nt, nt += (uint64_t)pbr_map_w(L, t) * pbr_map_h(L, t);
    if (!nt || 4 * nt > UINT32_MAX) { free(off); return nt ? t2s_fail(T2S_E_INPUT, "render: PBR maps too large") : T2S_OK; }
    float *texels = malloc(sizeof(float) * 4 * nt);
    uint32_t *tri_pbr = malloc(sizeof(uint32_t) * (m->nf ? m->nf : 1));
    t2s_render_material *pm = malloc(sizeof *pm * (m->nf ? m->nf : 1));
    t2s_status s = texels && tri_pbr && pm ? T2S_OK : T2S_NOMEM("allocation");
    for (uint32_t t = 0; !s && t < L->n_textures; t++)
        if (pbr_map_w(L, t)) pbr_map_fill(L, t, texels + off[t]);
    for (uint32_t f = 0; !s && f < m->nf; f++) {
        const int32_t t = face_tex ? face_tex[f] : 0;
        tri_pbr[f] = UINT32_MAX;
        if (tri_mat[f] == UINT32_MAX || t < 0 || (uint32_t)t >= L->n_textures || !pbr_map_w(L, (uint32_t)t)) continue;
        pm[f] = mats[f];
        pm[f].tex_off = (uint32_t)off[t], pm[f].tex_w = pbr_map_w(L, (uint32_t)t), pm[f].tex_h = pbr_map_h(L, (uint32_t)t);
        tri_pbr[f] = f;
        *any = 1;
    }
    if (!s && *any) s = gpu_alloc(g, (uint64_t)m->nf * 4, trib);
    if (!s && *any) s = gpu_upload(g, *trib, 0, tri_pbr, (uint64_t)m->nf * 4);
    if (!s && *any) s = gpu_alloc(g, (uint64_t)m->nf * sizeof *pm, matb);
    if (!s && *any) s = gpu_upload(g, *matb, 0, pm, (uint64_t)m->nf * sizeof *pm);
    if (!s && *any) s = gpu_alloc(g, nt * 16, texb);
    if (!s && *any) s = gpu_upload(g, *texb, 0, texels, nt * 16);
    free(off), free(texels), free(tri_pbr), free(pm);
    return s;
}

/* The look with every texture and map halved `level` times (scaled holds the copies): one
 * binding holds all the textures (12 bytes a texel) and one all the maps (16), and a scene's
 * textures at the export's size can exceed what the device binds. */
typedef struct scaled_look {
    t2s_render_look look;
    t2s_image *img;                      /* 3 per texture: colour, normal, metallic-roughness */
    const t2s_image **tex, **nrm, **mr;
} scaled_look;

static void scaled_free(scaled_look *S, uint32_t n)
{
    for (uint32_t i = 0; S->img && i < 3 * n; i++) t2s_image_free(&S->img[i]);
    free(S->img), free(S->tex), free(S->nrm), free(S->mr);
}

static uint32_t halved(uint32_t v, uint32_t level) { return v >> level ? v >> level : 1; }

static t2s_status scale_look(const t2s_render_look *L, uint32_t level, scaled_look *S)
{
    memset(S, 0, sizeof *S);
    S->look = *L;
    const uint32_t n = L->n_textures;
    S->img = calloc(3 * (size_t)n, sizeof *S->img);
    S->tex = calloc(n, sizeof *S->tex), S->nrm = calloc(n, sizeof *S->nrm), S->mr = calloc(n, sizeof *S->mr);
    if (!S->img || !S->tex || !S->nrm || !S->mr) return T2S_NOMEM("calloc(scaled textures)");
    for (uint32_t t = 0; t < n; t++) {
        const t2s_image *src[3] = {L->textures[t], L->normal_maps ? L->normal_maps[t] : NULL, L->mr_maps ? L->mr_maps[t] : NULL};
        const t2s_image **dst[3] = {&S->tex[t], &S->nrm[t], &S->mr[t]};
        for (int k = 0; k < 3; k++) {
            if (!src[k] || !src[k]->w) { *dst[k] = src[k]; continue; }
            T2S_TRY(t2s_image_resize(src[k], halved(src[k]->w, level), halved(src[k]->h, level), &S->img[3 * t + k]));
            *dst[k] = &S->img[3 * t + k];
        }
    }
    S->look.textures = S->tex;
    if (L->normal_maps) S->look.normal_maps = S->nrm;
    if (L->mr_maps) S->look.mr_maps = S->mr;
    return T2S_OK;
}

t2s_status t2s_render_mesh_images(gpu_ctx *g, const t2s_mesh *m, const t2s_render_look *look_in,
                                  const t2s_render_view *views, uint32_t n_view, uint32_t size, uint32_t ss,
                                  float *out, float *mask)
{
    /* the largest textures that fit one binding each (colours, maps) */
    const uint64_t range = gpu_get_profile(g)->max_storage_range;
    uint32_t level = 0;
    for (;; level++) {
        uint64_t colour = 0, maps = 0;
        int any_big = 0;
        for (uint32_t t = 0; t < look_in->n_textures; t++) {
            const t2s_image *im = look_in->textures[t];
            colour += (uint64_t)halved(im->w, level) * halved(im->h, level) * 12;
            any_big |= im->w >> level > 1 || im->h >> level > 1;
            const t2s_image *n = look_in->normal_maps ? look_in->normal_maps[t] : NULL,
                            *r = look_in->mr_maps ? look_in->mr_maps[t] : NULL, *p = n && n->w ? n : r && r->w ? r : NULL;
            if (p) maps += (uint64_t)halved(p->w, level) * halved(p->h, level) * 16;
        }
        if ((colour <= range && maps <= range) || !any_big) break;
    }
    scaled_look scaled = {0};
    if (level) {
        T2S_WARN("render: the textures need more than the device binds (%llu MiB): rendered at 1/%u of their size",
                 (unsigned long long)(range >> 20), 1u << level);
        t2s_status st = scale_look(look_in, level, &scaled);
        if (st) { scaled_free(&scaled, look_in->n_textures); return st; }
    }
    const t2s_render_look *look = level ? &scaled.look : look_in;
    const float *col3 = look->col3;
    const int textured = look->n_textures > 0;
    if (textured && !m->uv) return t2s_fail(T2S_E_USAGE, "render: textures need uv");
    t2s_render_geom geom = {0};
    t2s_viewset vs = {0};
    gpu_buf colb = {0}, img = {0}, mb = {0}, trim = {0}, matb = {0}, texb = {0}, ptri = {0}, pmat = {0}, ptex = {0};
    gpu_seq *q = NULL;
    float *grey = NULL, *texels = NULL;
    uint32_t *tri_mat = NULL;
    t2s_render_material *mats = NULL;
    t2s_render_opts ro;
    t2s_render_opts_default(&ro);
    const uint64_t px = (uint64_t)n_view * size * size;
    t2s_status s = t2s_render_geom_upload(g, m, &geom);
    if (!s) s = gpu_alloc(g, (uint64_t)m->nv * 12, &colb);
    if (!s && col3) s = gpu_upload(g, colb, 0, col3, (uint64_t)m->nv * 12);
    if (!s && !col3) {
        grey = malloc(sizeof(float) * 3 * (m->nv ? m->nv : 1));
        if (grey)
            for (uint32_t i = 0; i < 3 * m->nv; i++) grey[i] = 0.7f;
        s = grey ? gpu_upload(g, colb, 0, grey, (uint64_t)m->nv * 12) : t2s_fail(T2S_E_RUNTIME, "render: out of memory");
    }
    if (!s) s = gpu_alloc(g, px * 12, &img);
    if (!s) s = gpu_alloc(g, px * 4, &mb);
    if (!s) s = t2s_viewset_create(g, n_view, size, size, ss, &vs);
    if (!s) s = t2s_viewset_set_views(&vs, views);
    if (!s) s = t2s_render_visibility(&vs, &geom, &ro);
    if (!s) s = gpu_seq_create(g, &q);
    if (!s && textured) {
        uint64_t nt = 0;
        uint32_t *off = calloc(look->n_textures, sizeof *off);
        for (uint32_t t = 0; off && t < look->n_textures; t++) off[t] = (uint32_t)(3 * nt), nt += (uint64_t)look->textures[t]->w * look->textures[t]->h;
        tri_mat = malloc(sizeof(uint32_t) * (m->nf ? m->nf : 1));
        mats = malloc(sizeof *mats * (m->nf ? m->nf : 1));
        texels = malloc(sizeof(float) * 3 * (nt ? nt : 1));
        if (!off || !tri_mat || !mats || !texels || 3 * nt > UINT32_MAX) s = t2s_fail(T2S_E_RUNTIME, "render: out of memory");
        for (uint32_t t = 0; !s && t < look->n_textures; t++) {
            const t2s_image *im = look->textures[t];
            for (uint64_t i = 0; i < (uint64_t)im->w * im->h; i++)
                for (int k = 0; k < 3; k++)
                    texels[off[t] + 3 * i + k] = im->srgb ? t2s_srgb_to_linear(im->px[4 * i + k]) : im->px[4 * i + k];
        }
        if (!s) {
            t2s_render_materials_from_uv(m, 0, 1, 1, mats);
            for (uint32_t f = 0; f < m->nf; f++) {
                const int32_t t = look->face_texture ? look->face_texture[f] : 0;
                if (t < 0 || (uint32_t)t >= look->n_textures) { tri_mat[f] = UINT32_MAX; continue; }
                tri_mat[f] = f;
                mats[f].tex_off = off[t], mats[f].tex_w = look->textures[t]->w, mats[f].tex_h = look->textures[t]->h;
            }
        }
        free(off);
        if (!s) s = gpu_alloc(g, (uint64_t)m->nf * 4, &trim);
        if (!s) s = gpu_upload(g, trim, 0, tri_mat, (uint64_t)m->nf * 4);
        if (!s) s = gpu_alloc(g, (uint64_t)m->nf * sizeof *mats, &matb);
        if (!s) s = gpu_upload(g, matb, 0, mats, (uint64_t)m->nf * sizeof *mats);
        if (!s) s = gpu_alloc(g, nt * 12, &texb);
        if (!s) s = gpu_upload(g, texb, 0, texels, nt * 12);
        if (!s) s = t2s_viewset_enable_textures(&vs);
        if (!s) t2s_render_record_textures(q, &vs, &geom, trim, matb, texb);
        int pbr = 0;
        if (!s && (look->normal_maps || look->mr_maps))
            s = upload_pbr(g, m, look, mats, tri_mat, look->face_texture, &ptri, &pmat, &ptex, &pbr);
        if (!s && pbr) s = t2s_viewset_enable_pbr(&vs);
        if (!s && pbr) t2s_render_record_pbr(q, &vs, &geom, ptri, pmat, ptex, &ro);
    }
    if (!s) {
        t2s_render_record_shade(q, &vs, &geom, colb, (gpu_buf){0}, img, mb, &ro);
        s = gpu_seq_run(q);
    }
    if (!s) s = gpu_download(g, img, 0, out, px * 12);
    if (!s && mask) s = gpu_download(g, mb, 0, mask, px * 4);
    gpu_seq_destroy(q);
    t2s_viewset_destroy(&vs);
    gpu_free(g, &colb), gpu_free(g, &img), gpu_free(g, &mb), gpu_free(g, &trim), gpu_free(g, &matb), gpu_free(g, &texb);
    gpu_free(g, &ptri), gpu_free(g, &pmat), gpu_free(g, &ptex);
    t2s_render_geom_free(g, &geom);
    free(grey), free(texels), free(tri_mat), free(mats);
    if (level) scaled_free(&scaled, look_in->n_textures);
    return s;
}

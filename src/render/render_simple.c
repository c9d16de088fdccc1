#include "render/render_simple.h"

#include <stdlib.h>
#include <string.h>

#include "io/image.h"
#include "render/uv_bake.h"

t2s_status t2s_render_mesh_images(gpu_ctx *g, const t2s_mesh *m, const t2s_render_look *look,
                                  const t2s_render_view *views, uint32_t n_view, uint32_t size, uint32_t ss,
                                  float *out, float *mask)
{
    const float *col3 = look->col3;
    const int textured = look->n_textures > 0;
    if (textured && !m->uv) return t2s_fail(T2S_E_USAGE, "render: textures need uv");
    t2s_render_geom geom = {0};
    t2s_viewset vs = {0};
    gpu_buf colb = {0}, img = {0}, mb = {0}, trim = {0}, matb = {0}, texb = {0};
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
    t2s_render_geom_free(g, &geom);
    free(grey), free(texels), free(tri_mat), free(mats);
    return s;
}

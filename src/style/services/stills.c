#include "style/services/stills.h"

#include <stdlib.h>
#include <string.h>

t2s_status stz_render_stills(gpu_ctx *g, const t2s_mesh *m, const float *col, const t2s_render_view *views,
                             uint32_t n_views, uint32_t size, uint32_t ss, float **images, float **mask)
{
    *images = NULL;
    if (mask) *mask = NULL;
    t2s_render_opts ro;
    t2s_render_opts_default(&ro);
    t2s_render_geom geom = {0};
    t2s_viewset vs = {0};
    gpu_buf gcol = {0}, img = {0}, msk = {0};
    gpu_seq *seq = NULL;
    const uint64_t px = (uint64_t)n_views * size * size;
    t2s_status s = t2s_render_geom_upload(g, m, &geom);
    if (s == T2S_OK) s = t2s_viewset_create(g, n_views, size, size, ss, &vs);
    if (s == T2S_OK) s = t2s_viewset_set_views(&vs, views);
    if (s == T2S_OK) s = t2s_render_visibility(&vs, &geom, &ro);
    if (s == T2S_OK) s = gpu_alloc(g, (uint64_t)m->nv * 12, &gcol);
    if (s == T2S_OK) s = gpu_upload(g, gcol, 0, col, (uint64_t)m->nv * 12);
    if (s == T2S_OK) s = gpu_alloc(g, px * 12, &img);
    if (s == T2S_OK) s = gpu_alloc(g, px * 4, &msk);
    if (s == T2S_OK) s = gpu_seq_create(g, &seq);
    if (s == T2S_OK) {
        t2s_render_record_shade(seq, &vs, &geom, gcol, (gpu_buf){0}, img, msk, &ro);
        s = gpu_seq_run(seq);
    }
    if (s == T2S_OK) {
        *images = malloc(px * 12);
        if (!*images) s = T2S_NOMEM("allocation");
        else s = gpu_download(g, img, 0, *images, px * 12);
    }
    if (s == T2S_OK && mask) {
        *mask = malloc(px * 4);
        if (!*mask) s = T2S_NOMEM("allocation");
        else s = gpu_download(g, msk, 0, *mask, px * 4);
    }
    if (s != T2S_OK) {
        free(*images), *images = NULL;
        if (mask) free(*mask), *mask = NULL;
    }
    gpu_seq_destroy(seq);
    gpu_free(g, &gcol);
    gpu_free(g, &img);
    gpu_free(g, &msk);
    if (vs.gpu) t2s_viewset_destroy(&vs);
    t2s_render_geom_free(g, &geom);
    return s;
}

t2s_status stz_planar_to_image(const float *planar, uint32_t b, uint32_t w, uint32_t h, t2s_image *out)
{
    T2S_TRY(t2s_image_alloc(out, w, h, 1));
    const float *base = planar + (size_t)b * 3 * w * h;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            for (int k = 0; k < 3; k++) out->px[4 * (y * w + x) + k] = base[((size_t)k * h + y) * w + x];
            out->px[4 * (y * w + x) + 3] = 1.0f;
        }
    return T2S_OK;
}

t2s_status stz_write_planar_png(const char *path, const float *planar, uint32_t b, uint32_t w, uint32_t h)
{
    t2s_image im;
    T2S_TRY(stz_planar_to_image(planar, b, w, h, &im));
    t2s_status s = t2s_image_write_png(path, &im, 0);
    t2s_image_free(&im);
    return s;
}

/* Recording of the rasterizer passes (see render.h for the data flow). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/render.h"

_Static_assert(sizeof(t2s_render_view) == 176, "t2s_render_view must match struct View in render_common.glsl");

void t2s_render_opts_default(t2s_render_opts *o)
{
    memset(o, 0, sizeof *o);
    o->near = 0.01f;
    o->ambient = 0.45f;
    o->diffuse = 0.6f;
    o->light[0] = 0.2f;
    o->light[1] = 0.4f;
    o->light[2] = 1.0f;
    o->grad_scale = 4294967296.0f;
    o->spec_f0 = 0.04f;
    o->rough_min = 0.3f;
}

static const t2s_render_opts *opts_or_default(const t2s_render_opts *o, t2s_render_opts *tmp)
{
    if (o) return o;
    t2s_render_opts_default(tmp);
    return tmp;
}

void t2s_render_view_bg_solid(t2s_render_view *v, float r, float g, float b)
{
    v->bg_i[0] = T2S_BG_SOLID;
    v->bg_a[0] = r; v->bg_a[1] = g; v->bg_a[2] = b; v->bg_a[3] = 1;
}

void t2s_render_view_bg_checker(t2s_render_view *v, const float a[3], const float b[3], uint32_t cell_px)
{
    v->bg_i[0] = T2S_BG_CHECKER;
    v->bg_i[2] = cell_px ? cell_px : 1;
    for (int i = 0; i < 3; i++) { v->bg_a[i] = a[i]; v->bg_b[i] = b[i]; }
}

void t2s_render_view_bg_noise(t2s_render_view *v, float mean_srgb, float sigma_srgb, uint32_t seed)
{
    v->bg_i[0] = T2S_BG_NOISE;
    v->bg_i[1] = seed;
    for (int i = 0; i < 3; i++) v->bg_a[i] = mean_srgb;
    v->bg_b[0] = sigma_srgb;
}

void t2s_render_view_bg_image(t2s_render_view *v, uint32_t index)
{
    v->bg_i[0] = T2S_BG_IMAGE;
    v->bg_i[2] = index;
}

gpu_buf t2s_render_bind_range(const gpu_ctx *g, gpu_buf b, uint64_t byte_off, uint64_t bytes, uint32_t *elem_base)
{
    uint64_t align = gpu_get_profile(g)->storage_align;
    GPU_ASSERT(b.offset % align == 0, "render: buffer offset %llu is not aligned", (unsigned long long)b.offset);
    GPU_ASSERT(byte_off % 4 == 0 && byte_off + bytes <= b.size, "render: bad range");
    uint64_t delta = byte_off % align;
    *elem_base = (uint32_t)(delta / 4);
    return gpu_view(b, byte_off - delta, bytes + delta);
}

/* ---- view sets ---- */

void t2s_viewset_destroy(t2s_viewset *vs)
{
    if (!vs->gpu) return;
    for (uint32_t i = 0; i < vs->n_groups; i++) {
        if (vs->vis) gpu_free(vs->gpu, &vs->vis[i]);
        if (vs->bary) gpu_free(vs->gpu, &vs->bary[i]);
        if (vs->chunks) gpu_free(vs->gpu, &vs->chunks[i]);
        if (vs->counter) gpu_free(vs->gpu, &vs->counter[i]);
        if (vs->albedo) gpu_free(vs->gpu, &vs->albedo[i]);
        if (vs->spec) gpu_free(vs->gpu, &vs->spec[i]);
    }
    free(vs->vis); free(vs->bary); free(vs->chunks); free(vs->counter); free(vs->albedo); free(vs->spec);
    gpu_free(vs->gpu, &vs->views);
    gpu_free(vs->gpu, &vs->dummy);
    gpu_free(vs->gpu, &vs->mask_scratch);
    memset(vs, 0, sizeof *vs);
}

static uint32_t group_size(const t2s_viewset *vs, uint32_t v0) { return v0 + vs->group_views <= vs->n_view ? vs->group_views : vs->n_view - v0; }

static t2s_status alloc_chunks(t2s_viewset *vs, uint32_t cap)
{
    for (uint32_t i = 0; i < vs->n_groups; i++) {
        gpu_free(vs->gpu, &vs->chunks[i]);
        T2S_TRY(gpu_alloc(vs->gpu, (uint64_t)cap * 16, &vs->chunks[i]));
    }
    vs->chunk_cap = cap;
    return T2S_OK;
}

/* The largest side (output size x supersampling) of a square view whose samples fit range */
static uint32_t max_side(uint64_t range)
{
    uint64_t samples = range / 16, side = 1;
    while ((side + 1) * (side + 1) <= samples) side++;
    return (uint32_t)side;
}

t2s_status t2s_viewset_create(gpu_ctx *g, uint32_t n_view, uint32_t w, uint32_t h, uint32_t ss, t2s_viewset *out)
{
    return t2s_viewset_create_grouped(g, n_view, w, h, ss, 0, out);
}

t2s_status t2s_viewset_create_grouped(gpu_ctx *g, uint32_t n_view, uint32_t w, uint32_t h, uint32_t ss,
                                      uint32_t max_group, t2s_viewset *out)
{
    memset(out, 0, sizeof *out);
    if (!n_view || !w || !h || !ss || w * ss > 32768 || h * ss > 32768)
        return t2s_fail(T2S_E_USAGE, "render: bad view set %u views of %ux%u, supersampling %u", n_view, w, h, ss);
    const gpu_profile *p = gpu_get_profile(g);
    uint64_t per_view = (uint64_t)w * h * ss * ss * 16; /* the barycentric buffer: the largest per sample */
    /* views split into groups, each group's samples one binding; one view is not split into tiles
     * (docs/requirements.md) */
    if (per_view > p->max_storage_range)
        return t2s_fail(T2S_E_RUNTIME, "render: %ux%u with supersampling %u needs %llu MiB per view, more than the device's "
                        "maxStorageBufferRange %llu MiB: a smaller size or supersampling fits (size x supersampling "
                        "at most %u for square views)", w, h, ss, (unsigned long long)(per_view >> 20),
                        (unsigned long long)(p->max_storage_range >> 20), max_side(p->max_storage_range));
    out->gpu = g;
    out->n_view = n_view; out->w = w; out->h = h; out->ss = ss;
    uint64_t gv = p->max_storage_range / per_view;
    out->group_views = gv >= n_view ? n_view : (uint32_t)gv;
    if (max_group && out->group_views > max_group) out->group_views = max_group;
    out->n_groups = (n_view + out->group_views - 1) / out->group_views;
    out->vis = calloc(out->n_groups, sizeof(gpu_buf));
    out->bary = calloc(out->n_groups, sizeof(gpu_buf));
    out->chunks = calloc(out->n_groups, sizeof(gpu_buf));
    out->counter = calloc(out->n_groups, sizeof(gpu_buf));
    t2s_status s = (out->vis && out->bary && out->chunks && out->counter) ? T2S_OK
                 : t2s_fail(T2S_E_RUNTIME, "render: out of memory");
    if (!s) s = gpu_alloc(g, (uint64_t)n_view * sizeof(t2s_render_view), &out->views);
    if (!s) s = gpu_alloc(g, 256, &out->dummy);
    if (!s) s = gpu_alloc(g, (uint64_t)out->group_views * w * h * 4 + 256, &out->mask_scratch);
    for (uint32_t i = 0; i < out->n_groups && !s; i++) {
        uint64_t samples = (uint64_t)group_size(out, i * out->group_views) * w * h * ss * ss;
        s = gpu_alloc(g, samples * 8, &out->vis[i]);
        if (!s) s = gpu_alloc(g, samples * 16, &out->bary[i]);
        if (!s) s = gpu_alloc(g, 64, &out->counter[i]);
    }
    /* big-triangle chunks of ~256 samples: room for 4x overdraw of big triangles; grows on demand */
    uint64_t cap = (uint64_t)out->group_views * w * h * ss * ss / 64 + 4096;
    if (cap * 16 > p->max_storage_range) cap = p->max_storage_range / 16;
    if (!s) s = alloc_chunks(out, (uint32_t)cap);
    if (s) t2s_viewset_destroy(out);
    return s;
}

t2s_status t2s_viewset_set_views(t2s_viewset *vs, const t2s_render_view *views)
{
    return gpu_upload(vs->gpu, vs->views, 0, views, (uint64_t)vs->n_view * sizeof *views);
}

/* ---- visibility ---- */

/* pad: the *_w32 kernels' pass (0 depth, 1 triangle id); the 64-bit kernels ignore it */
typedef struct raster_push { uint32_t n_tri, n_view, view_base, sw, sh, chunk_cap, cull, pad; float near; } raster_push;
typedef struct bary_push { uint32_t sw, sh, n_view, view_base; float ka, kd, lx, ly, lz; } bary_push;

void t2s_render_record_visibility(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom,
                                  const t2s_render_opts *o_)
{
    t2s_render_opts tmp;
    const t2s_render_opts *o = opts_or_default(o_, &tmp);
    uint32_t sw = vs->w * vs->ss, sh = vs->h * vs->ss;
    /* without 64-bit atomics the (depth, triangle) key is minimised in two passes of 32-bit
     * words, a depth pass and an id pass (shaders/render/raster_common.glsl): the same winners */
    const int words = gpu_get_profile(vs->gpu)->fixed_words;
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t v0 = gi * vs->group_views, nv = group_size(vs, v0);
        gpu_cmd_fill(s, vs->vis[gi], 0xffffffffu);
        gpu_cmd_fill(s, vs->counter[gi], 0);
        raster_push rp = {geom->nf, nv, v0, sw, sh, vs->chunk_cap, (uint32_t)o->cull_backfaces, 0, o->near};
        gpu_buf b[6] = {geom->pos, geom->tri, vs->views, vs->vis[gi], vs->chunks[gi], vs->counter[gi]};
        for (uint32_t pass = 0; pass < (words ? 2u : 1u); pass++) {
            rp.pad = pass;
            gpu_cmd_dispatch_wide(s, words ? GPU_OP_render_raster_w32 : GPU_OP_render_raster, NULL, 0, b, 6, &rp, sizeof rp,
                                  geom->nf, nv, 2);
            gpu_cmd_dispatch_wide(s, words ? GPU_OP_render_raster_chunks_w32 : GPU_OP_render_raster_chunks, NULL, 0, b, 6, &rp,
                                  sizeof rp, vs->chunk_cap, 1, 1);
        }
        bary_push bp = {sw, sh, nv, v0, o->ambient, o->diffuse, o->light[0], o->light[1], o->light[2]};
        gpu_buf bb[6] = {geom->pos, geom->tri, geom->nrm, vs->views, vs->vis[gi], vs->bary[gi]};
        gpu_cmd_dispatch(s, words ? GPU_OP_render_vis_bary_w32 : GPU_OP_render_vis_bary, bb, 6, &bp, sizeof bp, sw, sh, nv);
    }
}

t2s_status t2s_render_chunk_overflow(const t2s_viewset *vs, uint32_t *needed)
{
    *needed = 0;
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t c;
        T2S_TRY(gpu_download(vs->gpu, vs->counter[gi], 0, &c, 4));
        if (c > vs->chunk_cap && c > *needed) *needed = c;
    }
    return T2S_OK;
}

t2s_status t2s_render_visibility(t2s_viewset *vs, const t2s_render_geom *geom, const t2s_render_opts *o)
{
    gpu_seq *s;
    T2S_TRY(gpu_seq_create(vs->gpu, &s));
    for (int attempt = 0; attempt < 2; attempt++) {
        t2s_render_record_visibility(s, vs, geom, o);
        t2s_status st = gpu_seq_run(s);
        uint32_t needed = 0;
        if (!st) st = t2s_render_chunk_overflow(vs, &needed);
        if (!st && needed) {
            uint64_t max_cap = gpu_get_profile(vs->gpu)->max_storage_range / 16;
            if (attempt == 1 || needed > max_cap)
                st = t2s_fail(T2S_E_RUNTIME, "render: %u large-triangle chunks needed, more than fit (%u)", needed,
                              vs->chunk_cap);
            else st = alloc_chunks(vs, needed + needed / 4);
            if (!st) st = gpu_seq_reset(s);
            if (!st) continue;
        }
        gpu_seq_destroy(s);
        return st;
    }
    gpu_seq_destroy(s);
    return T2S_OK;
}

/* ---- shading ---- */

typedef struct shade_push {
    uint32_t w, h, ss, n_view, view_base, out_base, mask_base, use_albedo;
    float ka, kd, lx, ly, lz;
    uint32_t use_spec;
} shade_push;
typedef struct shade_bwd_push {
    uint32_t w, h, ss, n_view, view_base, gout_base, use_albedo, use_spec;
    float ka, kd, lx, ly, lz, scale;
} shade_bwd_push;
typedef struct conv_push { uint32_t n; float inv_scale; } conv_push;

void t2s_render_record_shade(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf col,
                             gpu_buf bgimg, gpu_buf img, gpu_buf mask, const t2s_render_opts *o_)
{
    t2s_render_opts tmp;
    const t2s_render_opts *o = opts_or_default(o_, &tmp);
    uint64_t plane = (uint64_t)vs->w * vs->h;
    GPU_ASSERT(img.size >= vs->n_view * plane * 12, "render: image buffer too small");
    GPU_ASSERT(col.size >= (uint64_t)geom->nv * 12, "render: colour buffer too small");
    gpu_buf bg = bgimg.chunk ? bgimg : vs->dummy;
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t v0 = gi * vs->group_views, nv = group_size(vs, v0);
        shade_push p = {vs->w, vs->h, vs->ss, nv, v0, 0, 0, (uint32_t)vs->use_albedo,
                        o->ambient, o->diffuse, o->light[0], o->light[1], o->light[2], (uint32_t)vs->use_spec};
        gpu_buf out = t2s_render_bind_range(vs->gpu, img, v0 * plane * 12, nv * plane * 12, &p.out_base);
        gpu_buf mk;
        if (mask.chunk) mk = t2s_render_bind_range(vs->gpu, mask, v0 * plane * 4, nv * plane * 4, &p.mask_base);
        else mk = vs->mask_scratch; /* no mask wanted: the op always writes one */
        gpu_buf alb = vs->use_albedo ? vs->albedo[gi] : vs->dummy, sp = vs->use_spec ? vs->spec[gi] : vs->dummy;
        gpu_buf b[11] = {vs->bary[gi], geom->tri, col, geom->nrm, geom->pos, vs->views, bg, out, mk, alb, sp};
        gpu_cmd_dispatch(s, GPU_OP_render_shade, b, 11, &p, sizeof p, vs->w, vs->h, nv);
    }
}

t2s_status t2s_render_grad_alloc(gpu_ctx *g, uint32_t nv, int disp, t2s_render_grad *out)
{
    memset(out, 0, sizeof *out);
    out->nv = nv;
    out->disp = disp;
    T2S_TRY(gpu_alloc(g, (uint64_t)nv * 24, &out->gcol_fixed));
    if (disp) {
        t2s_status s = gpu_alloc(g, (uint64_t)nv * 24, &out->gpos_fixed);
        if (s) { gpu_free(g, &out->gcol_fixed); return s; }
    }
    return T2S_OK;
}

void t2s_render_grad_free(gpu_ctx *g, t2s_render_grad *gr)
{
    gpu_free(g, &gr->gcol_fixed);
    gpu_free(g, &gr->gpos_fixed);
}

void t2s_render_record_backward(gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf col,
                                gpu_buf bgimg, gpu_buf gimg, const t2s_render_grad *gr, gpu_buf gcol, gpu_buf goff,
                                const t2s_render_opts *o_)
{
    t2s_render_opts tmp;
    const t2s_render_opts *o = opts_or_default(o_, &tmp);
    uint64_t plane = (uint64_t)vs->w * vs->h;
    GPU_ASSERT(gr->nv == geom->nv, "render backward: accumulators for %u vertices, geometry has %u", gr->nv, geom->nv);
    GPU_ASSERT(!(gr->disp && vs->use_spec), "render backward: the displacement gradient does not take the PBR shading");
    gpu_buf bg = bgimg.chunk ? bgimg : vs->dummy;
    const int words = gpu_get_profile(vs->gpu)->fixed_words; /* no 64-bit atomics: word pairs, same bytes */
    gpu_cmd_fill(s, gr->gcol_fixed, 0);
    if (gr->disp) gpu_cmd_fill(s, gr->gpos_fixed, 0);
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t v0 = gi * vs->group_views, nv = group_size(vs, v0);
        shade_bwd_push p = {vs->w, vs->h, vs->ss, nv, v0, 0, (uint32_t)vs->use_albedo, (uint32_t)vs->use_spec,
                            o->ambient, o->diffuse, o->light[0], o->light[1], o->light[2], o->grad_scale};
        gpu_buf gv = t2s_render_bind_range(vs->gpu, gimg, v0 * plane * 12, nv * plane * 12, &p.gout_base);
        gpu_buf alb = vs->use_albedo ? vs->albedo[gi] : vs->dummy, sp = vs->use_spec ? vs->spec[gi] : vs->dummy;
        gpu_buf b[12] = {vs->bary[gi], geom->tri, col, geom->nrm, geom->pos, vs->views, bg, gv, gr->gcol_fixed,
                         alb, sp, gr->gpos_fixed};
        if (gr->disp)
            gpu_cmd_dispatch(s, words ? GPU_OP_render_shade_bwd_disp_w32 : GPU_OP_render_shade_bwd_disp, b, 12, &p, sizeof p,
                             vs->w, vs->h, nv);
        else gpu_cmd_dispatch(s, words ? GPU_OP_render_shade_bwd_w32 : GPU_OP_render_shade_bwd, b, 11, &p, sizeof p, vs->w, vs->h, nv);
    }
    conv_push cp = {geom->nv * 3, 1.0f / o->grad_scale};
    gpu_buf cb[2] = {gr->gcol_fixed, gcol};
    gpu_cmd_dispatch_wide(s, words ? GPU_OP_render_fixed_to_float_w32 : GPU_OP_render_fixed_to_float, NULL, 0, cb, 2, &cp,
                          sizeof cp, geom->nv * 3ull, 1, 1);
    if (gr->disp) {
        conv_push op = {geom->nv, 1.0f / o->grad_scale};
        gpu_buf ob[3] = {gr->gpos_fixed, geom->nrm, goff};
        gpu_cmd_dispatch_wide(s, words ? GPU_OP_render_pos_grad_to_offset_w32 : GPU_OP_render_pos_grad_to_offset, NULL, 0, ob,
                              3, &op, sizeof op, geom->nv, 1, 1);
    }
}

_Static_assert(sizeof(t2s_render_material) == 48, "t2s_render_material must match Material in texture_samples.comp");

/* One buffer per view group of bytes_per_sample per supersample: the optional per-sample planes
 * (texture colour, highlight), made once. */
static t2s_status alloc_sample_planes(t2s_viewset *vs, uint64_t bytes_per_sample, gpu_buf **planes)
{
    if (*planes) return T2S_OK;
    *planes = calloc(vs->n_groups, sizeof(gpu_buf));
    if (!*planes) return t2s_fail(T2S_E_RUNTIME, "render: out of memory");
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint64_t samples = (uint64_t)group_size(vs, gi * vs->group_views) * vs->w * vs->h * vs->ss * vs->ss;
        T2S_TRY(gpu_alloc(vs->gpu, samples * bytes_per_sample, &(*planes)[gi]));
    }
    return T2S_OK;
}

t2s_status t2s_viewset_enable_textures(t2s_viewset *vs) { return alloc_sample_planes(vs, 16, &vs->albedo); }

typedef struct tex_push { uint32_t n_samples, pad0, pad1, pad2; } tex_push;

void t2s_render_record_textures(gpu_seq *s, t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf tri_mat,
                                gpu_buf materials, gpu_buf texels)
{
    GPU_ASSERT(vs->albedo, "render: call t2s_viewset_enable_textures first");
    GPU_ASSERT(tri_mat.size >= (uint64_t)geom->nf * 4, "render: tri_mat needs one entry per triangle");
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t ns = group_size(vs, gi * vs->group_views) * vs->w * vs->h * vs->ss * vs->ss;
        tex_push p = {ns, 0, 0, 0};
        gpu_buf b[8] = {vs->bary[gi], geom->pos, geom->nrm, geom->tri, tri_mat, materials, texels, vs->albedo[gi]};
        gpu_cmd_dispatch_wide(s, GPU_OP_render_texture_samples, NULL, 0, b, 8, &p, sizeof p, ns, 1, 1);
    }
    vs->use_albedo = 1;
}

t2s_status t2s_viewset_enable_pbr(t2s_viewset *vs) { return alloc_sample_planes(vs, 4, &vs->spec); }

typedef struct pbr_push {
    uint32_t sw, sh, n_view, view_base;
    float ka, kd, lx, ly, lz, f0, rough_min;
} pbr_push;

void t2s_render_record_pbr(gpu_seq *s, t2s_viewset *vs, const t2s_render_geom *geom, gpu_buf tri_pbr,
                           gpu_buf materials, gpu_buf texels, const t2s_render_opts *o_)
{
    t2s_render_opts tmp;
    const t2s_render_opts *o = opts_or_default(o_, &tmp);
    GPU_ASSERT(vs->spec, "render: call t2s_viewset_enable_pbr first");
    GPU_ASSERT(tri_pbr.size >= (uint64_t)geom->nf * 4, "render: tri_pbr needs one entry per triangle");
    const uint32_t sw = vs->w * vs->ss, sh = vs->h * vs->ss;
    for (uint32_t gi = 0; gi < vs->n_groups; gi++) {
        uint32_t v0 = gi * vs->group_views, nv = group_size(vs, v0);
        pbr_push p = {sw, sh, nv, v0, o->ambient, o->diffuse, o->light[0], o->light[1], o->light[2], o->spec_f0,
                      o->rough_min};
        gpu_buf b[9] = {vs->bary[gi], geom->pos, geom->nrm, geom->tri, vs->views, tri_pbr, materials, texels, vs->spec[gi]};
        gpu_cmd_dispatch(s, GPU_OP_render_pbr_samples, b, 9, &p, sizeof p, sw, sh, nv);
    }
    vs->use_spec = 1;
}

typedef struct displace_push { uint32_t n; } displace_push;

void t2s_render_record_displace(gpu_seq *s, uint32_t nv, gpu_buf p0, gpu_buf dir, gpu_buf off, gpu_buf pos)
{
    displace_push p = {nv};
    gpu_buf b[4] = {p0, dir, off, pos};
    gpu_cmd_dispatch_wide(s, GPU_OP_render_displace, NULL, 0, b, 4, &p, sizeof p, nv, 1, 1);
}

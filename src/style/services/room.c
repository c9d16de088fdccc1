/* The room service (services/room.h): the material library, structure groups, and each element's
 * chosen texture baked into the vertex colours of a subdivided copy. */
#include "style/services/room.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "geom/subdivide.h"
#include "style/services/target_surfaces.h"
#include "style/services/util.h"
#include "style/stylize_internal.h"

/* FINAL_TEX: texels per side of a library texture as the export and the renders use it (the
 * search scores smaller ones) */
enum { DEFAULT_TEX = 128, BAKE_FACES_PER_M2 = 600, FINAL_TEX = 512 };

/* Neutral off-white plaster: low-amplitude value noise, tileable (lattice wraps). */
static t2s_status default_texture(t2s_image *img)
{
    T2S_TRY(t2s_image_alloc(img, DEFAULT_TEX, DEFAULT_TEX, 0));
    enum { L = 16 };
    float lat[L][L];
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(0x91a57e4, 0, 0));
    for (int y = 0; y < L; y++)
        for (int x = 0; x < L; x++) lat[y][x] = t2s_rng_uniform(&r);
    for (int y = 0; y < DEFAULT_TEX; y++)
        for (int x = 0; x < DEFAULT_TEX; x++) {
            float fx = (float)x * L / DEFAULT_TEX, fy = (float)y * L / DEFAULT_TEX;
            int x0 = (int)fx, y0 = (int)fy;
            float tx = fx - x0, ty = fy - y0;
            float a = lat[y0 % L][x0 % L], b = lat[y0 % L][(x0 + 1) % L];
            float cc = lat[(y0 + 1) % L][x0 % L], d = lat[(y0 + 1) % L][(x0 + 1) % L];
            float n = (a * (1 - tx) + b * tx) * (1 - ty) + (cc * (1 - tx) + d * tx) * ty;
            float v = 0.62f + 0.05f * (n - 0.5f);
            float *px = img->px + 4 * (y * DEFAULT_TEX + x);
            px[0] = v * 1.00f, px[1] = v * 0.97f, px[2] = v * 0.92f, px[3] = 1;
        }
    return T2S_OK;
}

/* Bilinear, wrapping (textures tile). img linear. */
static void sample_repeat(const t2s_image *img, float u, float v, float out[3])
{
    float fx = (u - floorf(u)) * img->w - 0.5f, fy = (v - floorf(v)) * img->h - 0.5f;
    int x0 = (int)floorf(fx), y0 = (int)floorf(fy);
    float tx = fx - x0, ty = fy - y0;
    int w = (int)img->w, h = (int)img->h;
    for (int k = 0; k < 3; k++) {
        float acc = 0;
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 2; i++) {
                int xx = ((x0 + i) % w + w) % w, yy = ((y0 + j) % h + h) % h;
                float wgt = (i ? tx : 1 - tx) * (j ? ty : 1 - ty);
                acc += wgt * img->px[4 * (yy * w + xx) + k];
            }
        out[k] = acc;
    }
}

static double mesh_area(const t2s_mesh *m)
{
    double a = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        const float *p0 = m->pos + 3 * m->tri[3 * f], *p1 = m->pos + 3 * m->tri[3 * f + 1], *p2 = m->pos + 3 * m->tri[3 * f + 2];
        double e1[3], e2[3];
        for (int k = 0; k < 3; k++) e1[k] = p1[k] - p0[k], e2[k] = p2[k] - p0[k];
        double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
        a += 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
    }
    return a;
}

/* Texture of material `index` (or the default) for element j. */
static t2s_status make_texture(stz_ctx *c, int index, t2s_image *img, float *tile)
{
    if (index < 0) { *tile = 1.0f; return default_texture(img); }
    return stz_material_texture(c, index, img, tile);
}

uint32_t stz_structure_bake_faces(const t2s_mesh *m, int structure_size)
{
    double per_m2 = BAKE_FACES_PER_M2 * (structure_size >= 160 ? 2.0 : 1.0);
    return (uint32_t)fmin(200000.0, fmax((double)m->nf, mesh_area(m) * per_m2));
}

/* Element j with planar UVs in metres, subdivided to ~BAKE_FACES_PER_M2 faces per m² so a
 * texture can be baked into its vertex colours (the geometry is the same for every material). */
t2s_status stz_structure_bake_mesh(stz_ctx *c, uint32_t j, t2s_mesh *out)
{
    const t2s_mesh *m = &c->scene.structure[j].mesh;
    t2s_mesh uvm;
    T2S_TRY(stz_planar_uv_mesh(m, 1.0f, &uvm));
    uint32_t target = stz_structure_bake_faces(m, c->S->structure_size);
    t2s_subdiv sd;
    t2s_status s = t2s_geom_subdivide(&uvm, target, &sd);
    t2s_mesh_free(&uvm);
    T2S_TRY(s);
    *out = sd.mesh;
    sd.mesh = (t2s_mesh){0};
    t2s_subdiv_free(&sd);
    return T2S_OK;
}

/* Vertex colours of a bake mesh for texture tex (linear) with tiles of tile_m metres. */
void stz_bake_colors(const t2s_mesh *bm, const t2s_image *tex, float tile_m, float *col)
{
    for (uint32_t v = 0; v < bm->nv; v++) sample_repeat(tex, bm->uv[2 * v] / tile_m, bm->uv[2 * v + 1] / tile_m, col + 3 * v);
}

static t2s_status ensure_choice(stz_ctx *c, uint32_t j)
{
    stz_structure_choice *ch = &c->structure[j];
    if (ch->texture.px) return T2S_OK;
    T2S_TRY(make_texture(c, ch->material, &ch->texture, &ch->tile_m));
    t2s_image_to_linear(&ch->texture);
    T2S_TRY(stz_structure_bake_mesh(c, j, &ch->baked));
    ch->baked_col = malloc(sizeof(float) * 3 * ch->baked.nv);
    if (!ch->baked_col) return T2S_NOMEM("allocation");
    stz_bake_colors(&ch->baked, &ch->texture, ch->tile_m, ch->baked_col);
    return T2S_OK;
}

t2s_status stz_structure_baked(stz_ctx *c, uint32_t j, t2s_mesh *mesh, float **colors)
{
    T2S_TRY(ensure_choice(c, j));
    const stz_structure_choice *ch = &c->structure[j];
    T2S_TRY(t2s_mesh_copy(&ch->baked, mesh));
    *colors = malloc(sizeof(float) * 3 * (ch->baked.nv ? ch->baked.nv : 1));
    if (!*colors) { t2s_mesh_free(mesh); return T2S_NOMEM("malloc(baked colours)"); }
    memcpy(*colors, ch->baked_col, sizeof(float) * 3 * ch->baked.nv);
    return T2S_OK;
}

t2s_status stz_structure_texture(stz_ctx *c, uint32_t j, t2s_image *img, float *tile_m)
{
    T2S_TRY(ensure_choice(c, j));
    const stz_structure_choice *ch = &c->structure[j];
    T2S_TRY(t2s_image_alloc(img, ch->texture.w, ch->texture.h, ch->texture.srgb));
    memcpy(img->px, ch->texture.px, sizeof(float) * 4 * ch->texture.w * ch->texture.h);
    *tile_m = ch->tile_m;
    return T2S_OK;
}

void stz_structure_reset(stz_ctx *c, uint32_t j)
{
    t2s_mesh_free(&c->structure[j].baked);
    free(c->structure[j].baked_col);
    c->structure[j].baked_col = NULL;
    t2s_image_free(&c->structure[j].texture);
}

void stz_room_free(stz_ctx *c)
{
    for (uint32_t j = 0; c->structure && j < c->scene.n_structure; j++) {
        t2s_mesh_free(&c->structure[j].baked);
        free(c->structure[j].baked_col);
        t2s_image_free(&c->structure[j].texture);
    }
    t2s_matlib_destroy(c->matlib);
    c->matlib = NULL;
}

/* ---- the material library ---- */

/* The matched candidates: every untinted candidate that suits a wall or a ceiling, white-balanced
 * so that its mean colour, shaded as a wall of the renders typically is, becomes the dominant
 * colour of that surface's band of the target. Walls and ceilings are painted or papered in any
 * colour; a floor's wood, stone or tiles bring their own, and a wood recoloured to a photograph's
 * floor looked less like wood than the library's own woods did. The procedural palettes reach a target's paint colour only
 * by chance (a beige in shadow is no plaster's), and the log-chroma histograms then prefer a
 * brick or a wood in the right hue to a plain paint in a wrong one; with the matched candidates
 * every material is tried in the target's colour, and its pattern, the region term's colour
 * spread and CLIP decide. MATCH_SHADE: the mean linear shading of wall pixels in the scene
 * poses (ambient 0.45 plus the diffuse term; the `shade` of the log's structure_choice events:
 * 0.86 on the demo at the tiny and fast presets). */
#define MATCH_SHADE 0.86f
#define MATCH_GAIN_MAX 8.0f
#define MATCH_MAX 0.85f
#define MATCH_CHROMA_OFF 0.02 /* the largest miss of the target's chromaticity r, g, b / (r + g + b) */
t2s_status stz_add_matched(gpu_ctx *gpu, const t2s_image *target, t2s_matlib *lib)
{
    enum { N = 256, SIZE = 32 };
    static const uint32_t surf[3] = { T2S_SURF_FLOOR, T2S_SURF_WALL, T2S_SURF_CEILING };
    const uint32_t n_base = t2s_matlib_count(lib) / T2S_MAT_TINTS, hw = SIZE * SIZE; /* tint 0 first */
    float want[3][3] = { { 0 } }, *mask = malloc(sizeof(float) * N * N), *px = malloc(sizeof(float) * 3 * hw * n_base);
    uint32_t *base = malloc(sizeof(uint32_t) * 3 * n_base), *surface = malloc(sizeof(uint32_t) * 3 * n_base), n = 0;
    float (*gain)[3] = malloc(sizeof(float) * 9 * n_base);
    gpu_buf b = { 0 };
    t2s_status s = mask && px && base && surface && gain ? T2S_OK : T2S_NOMEM("allocation");
    for (int r = 1; r < 3 && s == T2S_OK; r++) {
        t2s_image band = stz_target_band(target, r), small;
        double share;
        if ((s = t2s_image_resize(&band, N, N, &small)) != T2S_OK) break;
        s = stz_surface_mask(&small, r, mask, &share, NULL, want[r]);
        t2s_image_free(&small);
        /* a light target (cream paint in sunlight) is brighter than any albedo renders under the
         * scene light: keep its chromaticity, which is what the histograms compare, and bring
         * its brightest channel to MATCH_MAX, which leaves a pattern's light parts room below 1 */
        float top = 0;
        for (int k = 0; k < 3; k++) want[r][k] /= MATCH_SHADE, top = fmaxf(top, want[r][k]);
        if (top > MATCH_MAX)
            for (int k = 0; k < 3; k++) want[r][k] *= MATCH_MAX / top;
    }
    /* the untinted candidates' mean colours, from one small render each */
    uint32_t batch = t2s_matlib_max_batch(lib, SIZE) < n_base ? t2s_matlib_max_batch(lib, SIZE) : n_base;
    if (!batch) batch = 1; /* a texture over one binding: the render call fails, naming the limit */
    if (s == T2S_OK) s = gpu_alloc(gpu, (uint64_t)batch * 3 * hw * 4, &b);
    for (uint32_t first = 0; s == T2S_OK && first < n_base; first += batch) {
        uint32_t k = n_base - first < batch ? n_base - first : batch;
        s = t2s_matlib_render_batch(lib, first, k, SIZE, b);
        if (s == T2S_OK) s = gpu_download(gpu, b, 0, px + (size_t)first * 3 * hw, (uint64_t)k * 3 * hw * 4);
    }
    for (uint32_t i = 0; s == T2S_OK && i < n_base; i++) {
        double mean[3] = { 0, 0, 0 };
        for (int ch = 0; ch < 3; ch++)
            for (uint32_t p = 0; p < hw; p++) mean[ch] += px[((size_t)i * 3 + ch) * hw + p] / (double)hw;
        for (int r = 1; r < 3; r++) { /* walls, ceilings */
            if (!t2s_matlib_suits(lib, i, surf[r])) continue;
            int reach = 1;
            for (int ch = 0; ch < 3; ch++) {
                double g = want[r][ch] / (mean[ch] > 1e-3 ? mean[ch] : 1e-3);
                reach &= g >= 1.0 / MATCH_GAIN_MAX && g <= MATCH_GAIN_MAX;
                gain[n][ch] = (float)g;
            }
            /* the colour it reaches: its texels clamp at 1 (a white thread of a blue weave made
             * cream), so the mean moves less than the gain says */
            double got[3] = { 0, 0, 0 }, sg = 0, sw = 0, off = 0;
            for (int ch = 0; ch < 3; ch++) {
                for (uint32_t p = 0; p < hw; p++) got[ch] += fmin(1.0, px[((size_t)i * 3 + ch) * hw + p] * gain[n][ch]) / hw;
                sg += got[ch], sw += want[r][ch];
            }
            for (int ch = 0; ch < 3 && sg > 0 && sw > 0; ch++) off = fmax(off, fabs(got[ch] / sg - want[r][ch] / sw));
            /* a base that needs more gain (a navy paint for a cream wall), or whose light parts
             * clamp before its mean gets there, would come out neither in the target's colour nor
             * in its own (its grain magnified): none is offered */
            if (reach && off <= MATCH_CHROMA_OFF) base[n] = i, surface[n] = surf[r], n++;
        }
    }
    if (s == T2S_OK) s = t2s_matlib_add_matched(lib, n, base, (const float (*)[3])gain, surface);
    gpu_free(gpu, &b);
    free(mask), free(px), free(base), free(surface), free(gain);
    return s;
}

/* With the region term the library holds the matched candidates too: they depend only on the
 * target and the library, so a resumed run that skips the search re-makes the same ones. */
t2s_status stz_room_library(stz_ctx *c, t2s_matlib **out)
{
    if (!c->matlib) {
        T2S_TRY(t2s_matlib_create(c->gpu, c->job->materials_dir, c->S->seed, &c->matlib));
        if (c->S->structure_region_weight > 0 && c->S->structure_match_colours)
            T2S_TRY(stz_add_matched(c->gpu, &c->target, c->matlib));
    }
    *out = c->matlib;
    return T2S_OK;
}

t2s_status stz_material_texture(stz_ctx *c, int index, t2s_image *img, float *tile_m)
{
    t2s_matlib *lib;
    T2S_TRY(stz_room_library(c, &lib));
    return t2s_matlib_render(lib, (uint32_t)index, FINAL_TEX, img, tile_m);
}

/* The neutral plaster's maps: its value noise as a faint relief (the plaster family's depth and
 * roughness), so the default surface is no flatter than a library one. */
static t2s_status default_pbr(stz_ctx *c, uint32_t j, t2s_image *nrm, t2s_image *mr)
{
    T2S_TRY(ensure_choice(c, j));
    const t2s_image *tex = &c->structure[j].texture;
    const uint32_t n = tex->w;
    const size_t plane = (size_t)n * n;
    float *h = malloc(sizeof(float) * plane), lo = INFINITY, hi = -INFINITY;
    if (!h) return T2S_NOMEM("malloc(default relief)");
    for (size_t t = 0; t < plane; t++) h[t] = tex->px[4 * t + 1], lo = fminf(lo, h[t]), hi = fmaxf(hi, h[t]);
    for (size_t t = 0; t < plane; t++) h[t] = hi > lo ? (h[t] - lo) / (hi - lo) : 0.5f;
    const t2s_mat_pbr p = t2s_mat_family_pbr(T2S_MAT_PLASTER);
    t2s_status s = t2s_image_alloc(nrm, n, n, 1);
    if (s == T2S_OK && (s = t2s_image_alloc(mr, n, n, 1)) != T2S_OK) t2s_image_free(nrm);
    if (s == T2S_OK) {
        t2s_mat_normal_from_height(h, n, c->structure[j].tile_m / (float)n, p.relief_mm * 1e-3f, nrm);
        for (size_t t = 0; t < plane; t++) {
            float *px = mr->px + 4 * t;
            px[0] = 1.0f, px[1] = p.rough, px[2] = 0.0f, px[3] = 1.0f;
        }
    }
    free(h);
    return s;
}

t2s_status stz_structure_pbr_maps(stz_ctx *c, uint32_t j, t2s_image *nrm, t2s_image *mr)
{
    const int index = c->structure[j].material;
    if (index < 0) return default_pbr(c, j, nrm, mr);
    t2s_matlib *lib;
    T2S_TRY(stz_room_library(c, &lib));
    return t2s_matlib_render_pbr(lib, (uint32_t)index, FINAL_TEX, nrm, mr);
}

t2s_status stz_structure_pbr(stz_ctx *c, uint32_t j, stz_pbr_pngs *out)
{
    *out = (stz_pbr_pngs){ .roughness = 1.0f };
    t2s_image nrm, mr;
    T2S_TRY(stz_structure_pbr_maps(c, j, &nrm, &mr));
    const int index = c->structure[j].material;
    if (index >= 0) out->metallic = t2s_matlib_metallic_factor(c->matlib, (uint32_t)index);
    t2s_status s = t2s_image_encode_png(&nrm, 0, &out->normal, &out->normal_size);
    if (s == T2S_OK) s = t2s_image_encode_png(&mr, 0, &out->mr, &out->mr_size);
    t2s_image_free(&nrm), t2s_image_free(&mr);
    if (s != T2S_OK) stz_pbr_pngs_free(out);
    return s;
}

void stz_pbr_pngs_free(stz_pbr_pngs *p)
{
    free(p->normal), free(p->mr);
    p->normal = p->mr = NULL;
    p->normal_size = p->mr_size = 0;
}

t2s_status stz_material_name(stz_ctx *c, int index, char *name, size_t size)
{
    t2s_matlib *lib;
    T2S_TRY(stz_room_library(c, &lib));
    return t2s_matlib_name(lib, (uint32_t)index, name, size);
}

const char *stz_structure_group(const stz_ctx *c, uint32_t j)
{
    const t2s_scene_structure *e = &c->scene.structure[j];
    if (c->S->structure_per_element) return e->name;
    return e->group ? e->group : t2s_structure_class_name(e->cls);
}

const char *stz_material_family(const stz_ctx *c, int index)
{
    t2s_mat_info in;
    if (index < 0) return "default";
    if (!c->matlib || t2s_matlib_info(c->matlib, (uint32_t)index, &in) != T2S_OK) return "?";
    return t2s_matlib_family_name(in.family);
}

/* text2scene render: pictures of a mesh or a scene from the compute rasterizer, as PNGs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/app.h"
#include "core/fs.h"
#include "core/rng.h"
#include "gpu/gpu.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh.h"
#include "io/scene.h"
#include "render/camera.h"
#include "render/render.h"
#include "render/render_simple.h"

static const char *usage_text =
    "usage: text2scene render SCENE|MESH --out DIR [--views N] [--size PX] [--look original|vertex|segments]\n"
    "                         [--ss K] [--bg white|black|noise|checker] [--seed S] [--scene] [--pbr on|off]\n"
    "  Renders a mesh (.off .obj .gltf .glb; normalised to the unit box, views on a ring around\n"
    "  its front at 30 degrees elevation, radius 2) or a scene (.json manifest, or a labeled .glb\n"
    "  with --scene; views inside the room looking inwards) and writes DIR/view_NN[_label].png.\n"
    "  --views N   number of views (default 8 for a mesh, 20 for a scene)\n"
    "  --size PX   image side in pixels (default 512)\n"
    "  --look      original: the file's base-colour textures (glTF) or vertex colours, grey where\n"
    "              it has neither; vertex: the\n"
    "              same, but it is an error when the file has none; segments: one colour per\n"
    "              face group (part) (default original)\n"
    "  --ss K      supersampling factor per axis (default 2)\n"
    "  --bg        background (default white)\n"
    "  --pbr       on: a glTF's normal and metallic-roughness maps bend the shading normal and\n"
    "              add a specular highlight (docs/pbr.md); off: base colour only (default on)\n";

typedef enum { LOOK_ORIGINAL, LOOK_VERTEX, LOOK_SEGMENTS } look_kind;

/* distinct, saturated colour for group g (golden-ratio hue steps), linear RGB */
static void group_colour(uint32_t g, float out[3])
{
    float h = fmodf(0.13f + 0.618034f * (float)g, 1.0f), s = 0.65f, v = 0.9f;
    float k[3] = {5, 3, 1};
    for (int i = 0; i < 3; i++) {
        float t = fmodf(k[i] + h * 6.0f, 6.0f);
        float c = v - v * s * fmaxf(0.0f, fminf(fminf(t, 4.0f - t), 1.0f));
        out[i] = t2s_srgb_to_linear(c);
    }
}

/* Append src (transformed by scale/offset) to dst with per-vertex linear colours col3. For the
 * segments look every face gets its own three vertices, coloured by its group. */
static t2s_status append_mesh(t2s_mesh *dst, float **col, const t2s_mesh *src, look_kind look, uint32_t group_base,
                              const float fallback[3], const char *what)
{
    if (look == LOOK_VERTEX && !src->col)
        return t2s_fail(T2S_E_INPUT, "%s: has no vertex colours (use --look original or segments)", what);
    int split = look == LOOK_SEGMENTS;
    uint32_t nv = split ? 3 * src->nf : src->nv;
    float *pos = realloc(dst->pos, ((size_t)dst->nv + nv) * 12);
    if (pos) dst->pos = pos;
    float *c = realloc(*col, ((size_t)dst->nv + nv) * 12);
    if (c) *col = c;
    uint32_t *tri = realloc(dst->tri, ((size_t)dst->nf + src->nf) * 12);
    if (tri) dst->tri = tri;
    if (!pos || !c || !tri) return t2s_fail(T2S_E_RUNTIME, "render: out of memory");
    for (uint32_t f = 0; f < src->nf; f++)
        for (int k = 0; k < 3; k++) {
            uint32_t v = src->tri[3 * (size_t)f + k];
            uint32_t o = split ? 3 * f + k : v;
            dst->tri[3 * ((size_t)dst->nf + f) + k] = dst->nv + o;
            if (!split) continue;
            float gc[3];
            group_colour(group_base + (src->face_group ? src->face_group[f] : 0), gc);
            memcpy(dst->pos + 3 * ((size_t)dst->nv + o), src->pos + 3 * (size_t)v, 12);
            memcpy(*col + 3 * ((size_t)dst->nv + o), gc, 12);
        }
    if (!split)
        for (uint32_t v = 0; v < src->nv; v++) {
            memcpy(dst->pos + 3 * ((size_t)dst->nv + v), src->pos + 3 * (size_t)v, 12);
            for (int i = 0; i < 3; i++) (*col)[3 * ((size_t)dst->nv + v) + i] = src->col ? src->col[4 * (size_t)v + i] : fallback[i];
        }
    dst->nv += nv;
    dst->nf += src->nf;
    return T2S_OK;
}

/* A glTF file with what it looks like: every primitive in one mesh (world space), its base-colour
 * texture per face (-1: vertex colours, or the base colour factor), the structure's bounds (nodes
 * with t2s_structure extras) for scene cameras. */
typedef struct gltf_look {
    t2s_gltf_scene sc;
    t2s_mesh all;
    float *col;
    int32_t *face_tex;
    const t2s_image **textures;
    uint32_t n_textures;
    const t2s_image **normal_maps, **mr_maps; /* per texture (NULL: none), the first primitive's maps */
    t2s_image *roughness_scaled;              /* per texture: its map times roughnessFactor when that is not 1 */
    float room_lo[3], room_hi[3];
    int has_room;
} gltf_look;

/* The PBR maps of base-colour image tex, from the first primitive that uses it (the renderer keys
 * the maps by the colour texture); roughnessFactor is folded into a copy of the map. */
static t2s_status add_maps(gltf_look *L, const t2s_gltf_prim *p, int tex)
{
    if (tex < 0 || L->normal_maps[tex] || L->mr_maps[tex]) return T2S_OK;
    if (p->normal_image >= 0) L->normal_maps[tex] = &L->sc.images[p->normal_image];
    if (p->mr_image < 0) return T2S_OK;
    const t2s_image *mr = &L->sc.images[p->mr_image];
    if (p->roughness == 1.0f) { L->mr_maps[tex] = mr; return T2S_OK; }
    t2s_image *r = &L->roughness_scaled[tex];
    T2S_TRY(t2s_image_alloc(r, mr->w, mr->h, mr->srgb));
    for (size_t i = 0; i < (size_t)mr->w * mr->h; i++)
        for (int k = 0; k < 4; k++) r->px[4 * i + k] = mr->px[4 * i + k] * (k == 1 ? p->roughness : 1.0f);
    L->mr_maps[tex] = r;
    return T2S_OK;
}

static t2s_status load_gltf_look(const char *path, gltf_look *L)
{
    memset(L, 0, sizeof *L);
    T2S_TRY(t2s_gltf_load(path, &L->sc));
    uint32_t nv = 0, nf = 0;
    int any_tex = 0;
    for (uint32_t i = 0; i < L->sc.n_nodes; i++)
        for (uint32_t k = 0; k < L->sc.nodes[i].n_prims; k++) {
            const t2s_gltf_prim *p = &L->sc.nodes[i].prims[k];
            nv += p->mesh.nv, nf += p->mesh.nf;
            any_tex |= p->texture >= 0 && p->mesh.uv;
        }
    L->all.pos = malloc(sizeof(float) * 3 * (nv ? nv : 1));
    L->all.uv = any_tex ? calloc((size_t)2 * (nv ? nv : 1), sizeof(float)) : NULL;
    L->all.tri = malloc(sizeof(uint32_t) * 3 * (nf ? nf : 1));
    L->col = malloc(sizeof(float) * 3 * (nv ? nv : 1));
    L->face_tex = malloc(sizeof(int32_t) * (nf ? nf : 1));
    L->textures = calloc(L->sc.n_images ? L->sc.n_images : 1, sizeof *L->textures);
    L->normal_maps = calloc(L->sc.n_images ? L->sc.n_images : 1, sizeof *L->normal_maps);
    L->mr_maps = calloc(L->sc.n_images ? L->sc.n_images : 1, sizeof *L->mr_maps);
    L->roughness_scaled = calloc(L->sc.n_images ? L->sc.n_images : 1, sizeof *L->roughness_scaled);
    if (!L->all.pos || (any_tex && !L->all.uv) || !L->all.tri || !L->col || !L->face_tex || !L->textures ||
        !L->normal_maps || !L->mr_maps || !L->roughness_scaled)
        return t2s_fail(T2S_E_RUNTIME, "render: out of memory");
    for (uint32_t i = 0; i < L->sc.n_images; i++) L->textures[i] = &L->sc.images[i];
    L->n_textures = any_tex ? L->sc.n_images : 0;
    for (int a = 0; a < 3; a++) L->room_lo[a] = INFINITY, L->room_hi[a] = -INFINITY;
    for (uint32_t i = 0; i < L->sc.n_nodes; i++) {
        const t2s_gltf_node *nd = &L->sc.nodes[i];
        for (uint32_t k = 0; k < nd->n_prims; k++) {
            const t2s_gltf_prim *p = &nd->prims[k];
            const int tex = p->texture >= 0 && p->mesh.uv && L->sc.images[p->texture].w ? p->texture : -1;
            T2S_TRY(add_maps(L, p, tex));
            const uint32_t v0 = L->all.nv;
            memcpy(L->all.pos + 3 * (size_t)v0, p->mesh.pos, sizeof(float) * 3 * p->mesh.nv);
            if (L->all.uv && p->mesh.uv) memcpy(L->all.uv + 2 * (size_t)v0, p->mesh.uv, sizeof(float) * 2 * p->mesh.nv);
            for (uint32_t v = 0; v < p->mesh.nv; v++)
                for (int c = 0; c < 3; c++)
                    L->col[3 * ((size_t)v0 + v) + c] = p->mesh.col ? p->mesh.col[4 * (size_t)v + c] * p->base_color[c]
                                                       : p->material >= 0 ? p->base_color[c] : 0.7f;
            for (uint32_t f = 0; f < p->mesh.nf; f++) {
                for (int c = 0; c < 3; c++) L->all.tri[3 * ((size_t)L->all.nf + f) + c] = v0 + p->mesh.tri[3 * (size_t)f + c];
                L->face_tex[L->all.nf + f] = tex;
            }
            if (nd->t2s_structure) {
                float l[3], h[3];
                t2s_mesh_bounds(&p->mesh, l, h);
                for (int a = 0; a < 3; a++) L->room_lo[a] = fminf(L->room_lo[a], l[a]), L->room_hi[a] = fmaxf(L->room_hi[a], h[a]);
                L->has_room = 1;
            }
            L->all.nv += p->mesh.nv, L->all.nf += p->mesh.nf;
        }
    }
    if (!L->all.nf) return t2s_fail(T2S_E_INPUT, "%s: no triangles to render", path);
    if (!L->has_room) t2s_mesh_bounds(&L->all, L->room_lo, L->room_hi);
    return T2S_OK;
}

static void gltf_look_free(gltf_look *L)
{
    for (uint32_t i = 0; L->roughness_scaled && i < L->sc.n_images; i++) t2s_image_free(&L->roughness_scaled[i]);
    t2s_gltf_free(&L->sc);
    t2s_mesh_free(&L->all);
    free(L->col), free(L->face_tex), free(L->textures), free(L->normal_maps), free(L->mr_maps), free(L->roughness_scaled);
}

/* A mesh alone: moved into the unit box, cameras on a ring around its front at 30 degrees. */
static void object_ring(t2s_mesh *all, uint32_t n_views, t2s_camera *cams)
{
    float lo[3], hi[3], c[3], sc;
    t2s_mesh_bounds(all, lo, hi);
    t2s_unit_box_transform(lo, hi, c, &sc);
    for (uint32_t v = 0; v < all->nv; v++)
        for (int a = 0; a < 3; a++) all->pos[3 * (size_t)v + a] = (all->pos[3 * (size_t)v + a] - c[a]) * sc;
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    t2s_cameras_object_ring(n_views, 30.0f * 3.14159265f / 180, &vo, cams);
}

static void remove_written(char paths[][1100], int n)
{
    for (int i = 0; i < n; i++) unlink(paths[i]);
}

int cmd_render(int argc, char **argv)
{
    const char *out = NULL, *views_s = NULL, *size_s = NULL, *look_s = "original", *ss_s = "2", *bg_s = "white",
               *seed_s = "0", *pbr_s = "on";
    int scene_flag = 0;
    app_opt opts[] = {{"out", 1, &out}, {"views", 1, &views_s}, {"size", 1, &size_s}, {"look", 1, &look_s},
                      {"ss", 1, &ss_s}, {"bg", 1, &bg_s}, {"seed", 1, &seed_s}, {"scene", 0, NULL, &scene_flag},
                      {"pbr", 1, &pbr_s}};
    const char *pos[1];
    int n_pos = 0;
    int rc = app_parse("render", argc, argv, opts, 9, pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos != 1) return app_usage_error("render", "expected one SCENE or MESH file");
    if (!out) return app_usage_error("render", "--out DIR is required");
    look_kind look;
    if (!strcmp(look_s, "original")) look = LOOK_ORIGINAL;
    else if (!strcmp(look_s, "vertex")) look = LOOK_VERTEX;
    else if (!strcmp(look_s, "segments")) look = LOOK_SEGMENTS;
    else return app_usage_error("render", "--look must be original, vertex or segments, not '%s'", look_s);
    uint32_t size = 512, ss;
    if (size_s && !app_parse_u32_range(size_s, 16, 4096, &size))
        return app_usage_error("render", "--size must be 16..4096, got '%s'", size_s);
    if (!app_parse_u32_range(ss_s, 1, 4, &ss)) return app_usage_error("render", "--ss must be 1..4, got '%s'", ss_s);
    uint64_t seed;
    if (!app_parse_u64(seed_s, UINT64_MAX, &seed))
        return app_usage_error("render", "--seed needs a non-negative whole number, not '%s'", seed_s);
    int bg = !strcmp(bg_s, "white") ? 0 : !strcmp(bg_s, "black") ? 1 : !strcmp(bg_s, "noise") ? 2 : !strcmp(bg_s, "checker") ? 3 : -1;
    if (bg < 0) return app_usage_error("render", "--bg must be white, black, noise or checker");
    const int pbr = !strcmp(pbr_s, "on") ? 1 : !strcmp(pbr_s, "off") ? 0 : -1;
    if (pbr < 0) return app_usage_error("render", "--pbr must be on or off, not '%s'", pbr_s);

    const char *path = pos[0];
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    int is_scene = scene_flag || !strcmp(ext, "json");
    /* glTF with the original look goes through the glTF reader, which keeps the textures */
    const int gltf_path = look == LOOK_ORIGINAL && (!strcmp(ext, "glb") || !strcmp(ext, "gltf"));
    uint32_t n_views = is_scene ? 20 : 8;
    if (views_s && !app_parse_u32_range(views_s, 1, 1000, &n_views))
        return app_usage_error("render", "--views must be 1..1000, got '%s'", views_s);

    /* ---- load into one world-space mesh with linear vertex colours ---- */
    t2s_mesh all;
    memset(&all, 0, sizeof all);
    float *col = NULL;
    t2s_status s = T2S_OK;
    float lo[3], hi[3];
    t2s_camera *cams = calloc((size_t)n_views, sizeof *cams);
    float near = 0.01f;
    if (!cams) return app_fail("render", T2S_NOMEM("allocation"));
    gltf_look gl;
    memset(&gl, 0, sizeof gl);
    if (gltf_path) {
        s = load_gltf_look(path, &gl);
        if (!s) {
            all = gl.all, gl.all = (t2s_mesh){0};
            col = gl.col, gl.col = NULL;
        }
        if (!s && is_scene) {
            memcpy(lo, gl.room_lo, sizeof lo), memcpy(hi, gl.room_hi, sizeof hi);
            s = t2s_cameras_scene(t2s_rng_key(seed, 0x52454e44, 0), lo, hi, (uint32_t)n_views, 60.0f * 3.14159265f / 180,
                                  cams);
            near = 0.05f;
        } else if (!s) {
            object_ring(&all, (uint32_t)n_views, cams);
        }
    } else if (is_scene) {
        t2s_scene sc;
        s = t2s_scene_load(path, NULL, &sc);
        if (s) { free(cams); return app_fail("render", s); }
        uint32_t groups = 0;
        static const float struct_grey[3][3] = {{0.55f, 0.55f, 0.52f}, {0.35f, 0.3f, 0.25f}, {0.8f, 0.8f, 0.8f}};
        for (uint32_t i = 0; i < sc.n_structure && !s; i++) {
            t2s_scene_structure *st = &sc.structure[i];
            s = append_mesh(&all, &col, &st->mesh, look == LOOK_VERTEX && !st->mesh.col ? LOOK_ORIGINAL : look, groups,
                            struct_grey[st->cls], st->source);
            groups += 1000;
        }
        float ob[3] = {0.7f, 0.7f, 0.7f};
        for (uint32_t i = 0; i < sc.n_objects && !s; i++) {
            s = append_mesh(&all, &col, &sc.objects[i].mesh, look, groups, ob, sc.objects[i].source);
            groups += sc.objects[i].n_parts + 7;
        }
        if (!s && !all.nf) s = t2s_fail(T2S_E_INPUT, "%s: the scene has no triangles", path);
        if (!s) {
            /* the room: bounds of the structure, or of everything when there is none */
            if (sc.n_structure) {
                for (int a = 0; a < 3; a++) { lo[a] = INFINITY; hi[a] = -INFINITY; }
                for (uint32_t i = 0; i < sc.n_structure; i++) {
                    float l[3], h[3];
                    t2s_mesh_bounds(&sc.structure[i].mesh, l, h);
                    for (int a = 0; a < 3; a++) { lo[a] = fminf(lo[a], l[a]); hi[a] = fmaxf(hi[a], h[a]); }
                }
            } else t2s_scene_bounds(&sc, lo, hi);
            s = t2s_cameras_scene(t2s_rng_key(seed, 0x52454e44, 0), lo, hi, (uint32_t)n_views, 60.0f * 3.14159265f / 180,
                                  cams);
        }
        near = 0.05f;
        t2s_scene_free(&sc);
    } else {
        t2s_mesh m;
        s = t2s_mesh_load(path, &m);
        if (s) { free(cams); return app_fail("render", s); }
        float grey[3] = {0.7f, 0.7f, 0.7f};
        s = append_mesh(&all, &col, &m, look, 0, grey, path);
        t2s_mesh_free(&m);
        if (!s) {
            object_ring(&all, (uint32_t)n_views, cams);
        }
    }
    if (!s) s = t2s_mkdir_p(out);

    /* ---- render in batches of views (bounded memory), write PNGs ---- */
    gpu_ctx *g = NULL;
    if (!s) s = gpu_create(NULL, &g);
    uint32_t W = (uint32_t)size, batch = (uint32_t)(n_views < 4 ? n_views : 4);
    float *host = malloc((size_t)batch * 3 * W * W * 4);
    char (*written)[1100] = calloc((size_t)n_views, sizeof *written);
    int n_written = 0;
    if (!s && (!host || !written)) s = T2S_NOMEM("allocation");
    t2s_render_look rl = {.col3 = col, .textures = gl.textures, .n_textures = gl.n_textures, .face_texture = gl.face_tex,
                          .normal_maps = pbr ? gl.normal_maps : NULL, .mr_maps = pbr ? gl.mr_maps : NULL};
    for (uint32_t v0 = 0; v0 < (uint32_t)n_views && !s; v0 += batch) {
        uint32_t nb = (uint32_t)n_views - v0 < batch ? (uint32_t)n_views - v0 : batch;
        t2s_render_view rv[4];
        for (uint32_t i = 0; i < nb; i++) {
            t2s_render_view_from_camera(&cams[v0 + i], 1.0f, near, 1000.0f, &rv[i]);
            float white[3] = {1, 1, 1}, grey[3] = {0.2f, 0.2f, 0.2f};
            if (bg == 1) t2s_render_view_bg_solid(&rv[i], 0, 0, 0);
            if (bg == 2) t2s_render_view_bg_noise(&rv[i], 0.5f, 0.25f, (uint32_t)(seed * 977 + v0 + i));
            if (bg == 3) t2s_render_view_bg_checker(&rv[i], white, grey, W / 16 ? W / 16 : 1);
        }
        s = t2s_render_mesh_images(g, &all, &rl, rv, nb, W, (uint32_t)ss, host, NULL);
        for (uint32_t i = 0; i < nb && !s; i++) {
            t2s_image im;
            s = t2s_image_alloc(&im, W, W, 1);
            if (s) break;
            size_t plane = (size_t)W * W;
            for (size_t p = 0; p < plane; p++) {
                for (int c = 0; c < 3; c++) im.px[4 * p + c] = host[(size_t)i * 3 * plane + c * plane + p];
                im.px[4 * p + 3] = 1.0f;
            }
            const char *label = t2s_view_label_name(cams[v0 + i].label);
            snprintf(written[n_written], sizeof written[0], "%s/view_%02u%s%s.png", out, v0 + i, *label ? "_" : "", label);
            s = t2s_image_write_png(written[n_written], &im, 0);
            if (!s) n_written++;
            t2s_image_free(&im);
        }
    }
    if (s) remove_written(written, n_written); /* no partial set left behind as if complete */
    else fprintf(stdout, "wrote %d views of %ux%u to %s\n", n_written, W, W, out);
    free(host);
    free(written);
    free(cams);
    free(col);
    t2s_mesh_free(&all);
    gltf_look_free(&gl);
    if (g) gpu_destroy(g);
    return s ? app_fail("render", s) : EXIT_OK;
}

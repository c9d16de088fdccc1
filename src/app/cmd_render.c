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
#include "io/image.h"
#include "io/mesh.h"
#include "io/scene.h"
#include "render/camera.h"
#include "render/render.h"

static const char *usage_text =
    "usage: text2scene render SCENE|MESH --out DIR [--views N] [--size PX] [--look original|vertex|segments]\n"
    "                         [--ss K] [--bg white|black|noise|checker] [--seed S] [--scene]\n"
    "  Renders a mesh (.off .obj .gltf .glb; normalised to the unit box, views on a ring around\n"
    "  its front at 30 degrees elevation, radius 2) or a scene (.json manifest, or a labeled .glb\n"
    "  with --scene; views inside the room looking inwards) and writes DIR/view_NN[_label].png.\n"
    "  --views N   number of views (default 8 for a mesh, 20 for a scene)\n"
    "  --size PX   image side in pixels (default 512)\n"
    "  --look      original: the file's vertex colours (grey where it has none); vertex: the\n"
    "              same, but it is an error when the file has none; segments: one colour per\n"
    "              face group (part) (default original)\n"
    "  --ss K      supersampling factor per axis (default 2)\n"
    "  --bg        background (default white)\n";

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

static void remove_written(char paths[][1100], int n)
{
    for (int i = 0; i < n; i++) unlink(paths[i]);
}

int cmd_render(int argc, char **argv)
{
    const char *out = NULL, *views_s = NULL, *size_s = NULL, *look_s = "original", *ss_s = "2", *bg_s = "white",
               *seed_s = "0";
    int scene_flag = 0;
    app_opt opts[] = {{"out", 1, &out}, {"views", 1, &views_s}, {"size", 1, &size_s}, {"look", 1, &look_s},
                      {"ss", 1, &ss_s}, {"bg", 1, &bg_s}, {"seed", 1, &seed_s}, {"scene", 0, NULL, &scene_flag}};
    const char *pos[1];
    int n_pos = 0;
    int rc = app_parse("render", argc, argv, opts, 8, pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos != 1) return app_usage_error("render", "expected one SCENE or MESH file");
    if (!out) return app_usage_error("render", "--out DIR is required");
    look_kind look;
    if (!strcmp(look_s, "original")) look = LOOK_ORIGINAL;
    else if (!strcmp(look_s, "vertex")) look = LOOK_VERTEX;
    else if (!strcmp(look_s, "segments")) look = LOOK_SEGMENTS;
    else return app_usage_error("render", "--look must be original, vertex or segments, not '%s'", look_s);
    char *end;
    long size = size_s ? strtol(size_s, &end, 10) : 512;
    if (size_s && (*end || size < 16 || size > 4096)) return app_usage_error("render", "--size must be 16..4096");
    long ss = strtol(ss_s, &end, 10);
    if (*end || ss < 1 || ss > 4) return app_usage_error("render", "--ss must be 1..4");
    unsigned long long seed = strtoull(seed_s, &end, 10);
    if (*end) return app_usage_error("render", "--seed must be a number");
    int bg = !strcmp(bg_s, "white") ? 0 : !strcmp(bg_s, "black") ? 1 : !strcmp(bg_s, "noise") ? 2 : !strcmp(bg_s, "checker") ? 3 : -1;
    if (bg < 0) return app_usage_error("render", "--bg must be white, black, noise or checker");

    const char *path = pos[0];
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    int is_scene = scene_flag || !strcmp(ext, "json");
    long n_views = views_s ? strtol(views_s, &end, 10) : (is_scene ? 20 : 8);
    if (views_s && (*end || n_views < 1 || n_views > 1000)) return app_usage_error("render", "--views must be 1..1000");

    /* ---- load into one world-space mesh with linear vertex colours ---- */
    t2s_mesh all;
    memset(&all, 0, sizeof all);
    float *col = NULL;
    t2s_status s = T2S_OK;
    float lo[3], hi[3];
    t2s_camera *cams = calloc((size_t)n_views, sizeof *cams);
    float near = 0.01f;
    if (!cams) return app_fail("render", t2s_fail(T2S_E_RUNTIME, "out of memory"));
    if (is_scene) {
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
            float c[3], sc;
            t2s_mesh_bounds(&all, lo, hi);
            t2s_unit_box_transform(lo, hi, c, &sc);
            for (uint32_t v = 0; v < all.nv; v++)
                for (int a = 0; a < 3; a++) all.pos[3 * (size_t)v + a] = (all.pos[3 * (size_t)v + a] - c[a]) * sc;
            t2s_object_view_opts vo;
            t2s_object_view_opts_default(&vo);
            t2s_cameras_object_ring((uint32_t)n_views, 30.0f * 3.14159265f / 180, &vo, cams);
        }
    }
    if (!s) s = t2s_mkdir_p(out);

    /* ---- render in batches of views (bounded memory), write PNGs ---- */
    gpu_ctx *g = NULL;
    t2s_render_geom geom;
    memset(&geom, 0, sizeof geom);
    if (!s) s = gpu_create(NULL, &g);
    if (!s) s = t2s_render_geom_upload(g, &all, &geom);
    gpu_buf colb = {0}, img = {0}, mask = {0};
    uint32_t W = (uint32_t)size, batch = (uint32_t)(n_views < 4 ? n_views : 4);
    if (!s) s = gpu_alloc(g, (uint64_t)all.nv * 12, &colb);
    if (!s) s = gpu_upload(g, colb, 0, col, (uint64_t)all.nv * 12);
    if (!s) s = gpu_alloc(g, (uint64_t)batch * 3 * W * W * 4, &img);
    if (!s) s = gpu_alloc(g, (uint64_t)batch * W * W * 4, &mask);
    float *host = malloc((size_t)batch * 3 * W * W * 4);
    char (*written)[1100] = calloc((size_t)n_views, sizeof *written);
    int n_written = 0;
    if (!s && (!host || !written)) s = t2s_fail(T2S_E_RUNTIME, "out of memory");
    t2s_render_opts ro;
    t2s_render_opts_default(&ro);
    ro.near = near;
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
        t2s_viewset vs;
        s = t2s_viewset_create(g, nb, W, W, (uint32_t)ss, &vs);
        if (s) break;
        s = t2s_viewset_set_views(&vs, rv);
        if (!s) s = t2s_render_visibility(&vs, &geom, &ro);
        gpu_seq *q = NULL;
        if (!s) s = gpu_seq_create(g, &q);
        if (!s) {
            t2s_render_record_shade(q, &vs, &geom, colb, (gpu_buf){0}, img, mask, &ro);
            s = gpu_seq_run(q);
        }
        gpu_seq_destroy(q);
        t2s_viewset_destroy(&vs);
        if (!s) s = gpu_download(g, img, 0, host, (uint64_t)nb * 3 * W * W * 4);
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
    if (g) {
        gpu_free(g, &colb); gpu_free(g, &img); gpu_free(g, &mask);
        t2s_render_geom_free(g, &geom);
        gpu_destroy(g);
    }
    return s ? app_fail("render", s) : EXIT_OK;
}

#define _POSIX_C_SOURCE 200809L
/* Stage 5, output: scene.glb (stylized objects with COLOR_0, the structure with its chosen
 * textures), objects/<id>.glb, before/after renders of the scene poses, part images, the
 * colour-histogram distance before and after, and report.html. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/clock.h"
#include "core/fs.h"
#include "core/rng.h"
#include "io/export.h"
#include "render/camera.h"
#include "render/render_simple.h"
#include "style/loss/hist.h"
#include "style/services/hue.h"
#include "style/services/room.h"
#include "style/services/stills.h"
#include "style/services/texture.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

/* The object as it is written and rendered: the detail mesh when stage 4 ran, else the mesh
 * split by part with the part colours (grey: every colour 0.5, the "before" look). */
static t2s_status object_final(stz_ctx *c, uint32_t oi, int grey, t2s_mesh *out)
{
    const stz_object *so = &c->objects[oi];
    if (!grey && so->detail_done) return t2s_mesh_copy(&so->detail, out);
    uint32_t *gov;
    T2S_TRY(stz_split_by_group(&c->scene.objects[oi].mesh, so->part_of_face, out, &gov));
    free(out->col);
    out->col = malloc(sizeof(float) * 4 * (out->nv ? out->nv : 1));
    if (!out->col) { free(gov), t2s_mesh_free(out); return T2S_NOMEM("malloc(vertex colours)"); }
    for (uint32_t v = 0; v < out->nv; v++) {
        for (int k = 0; k < 3; k++) out->col[4 * v + k] = grey || !so->part_color ? 0.5f : so->part_color[3 * gov[v] + k];
        out->col[4 * v + 3] = 1.0f;
    }
    free(gov);
    return T2S_OK;
}

static t2s_status append_colored(t2s_mesh *a, float **col, const t2s_mesh *b, const float *bcol3, const float *bcol4)
{
    float *pos = realloc(a->pos, sizeof(float) * 3 * (a->nv + b->nv));
    uint32_t *tri = realloc(a->tri, sizeof(uint32_t) * 3 * (a->nf + b->nf));
    float *cl = realloc(*col, sizeof(float) * 3 * (a->nv + b->nv));
    if (pos) a->pos = pos;
    if (tri) a->tri = tri;
    if (cl) *col = cl;
    if (!pos || !tri || !cl) return T2S_NOMEM("allocation");
    memcpy(pos + 3 * a->nv, b->pos, sizeof(float) * 3 * b->nv);
    for (uint32_t i = 0; i < 3 * b->nf; i++) tri[3 * a->nf + i] = b->tri[i] + a->nv;
    for (uint32_t v = 0; v < b->nv; v++)
        for (int k = 0; k < 3; k++) cl[3 * (a->nv + v) + k] = bcol3 ? bcol3[3 * v + k] : bcol4 ? bcol4[4 * v + k] : 0.5f;
    a->nv += b->nv;
    a->nf += b->nf;
    return T2S_OK;
}

/* The whole scene with vertex colours for still renders. */
static t2s_status scene_for_render(stz_ctx *c, int grey, t2s_mesh *m, float **col)
{
    memset(m, 0, sizeof *m);
    *col = NULL;
    t2s_status s = T2S_OK;
    for (uint32_t oi = 0; s == T2S_OK && oi < c->scene.n_objects; oi++) {
        t2s_mesh om;
        if ((s = object_final(c, oi, grey, &om)) != T2S_OK) break;
        s = append_colored(m, col, &om, NULL, om.col);
        t2s_mesh_free(&om);
    }
    for (uint32_t j = 0; s == T2S_OK && j < c->scene.n_structure; j++) {
        if (grey) { s = append_colored(m, col, &c->scene.structure[j].mesh, NULL, NULL); continue; }
        t2s_mesh bm;
        float *bc;
        if ((s = stz_structure_baked(c, j, &bm, &bc)) != T2S_OK) break;
        s = append_colored(m, col, &bm, bc, NULL);
        free(bc);
        t2s_mesh_free(&bm);
    }
    if (s != T2S_OK) { t2s_mesh_free(m); free(*col); *col = NULL; }
    return s;
}

/* Texels per side of the structure's textures and maps in the PBR stills: a quarter of the
 * export's texels, still more than a still's pixels on a wall (a 512 px still spans a whole room),
 * and small enough that the maps of the demo's three materials fit the 4 MiB binding the forced
 * device limits allow (test_e2e_limits_forced), so those runs render the same bytes. */
#define STILL_TEX 256u

/* Element j's texture and PBR maps at STILL_TEX, and its tile size. */
static t2s_status still_maps(stz_ctx *c, uint32_t j, t2s_image out[3], float *tile)
{
    t2s_image full[3] = {{0}};
    t2s_status s = stz_structure_texture(c, j, &full[0], tile);
    if (s == T2S_OK) s = stz_structure_pbr_maps(c, j, &full[1], &full[2]);
    for (int k = 0; k < 3 && s == T2S_OK; k++) s = t2s_image_resize(&full[k], STILL_TEX, STILL_TEX, &out[k]);
    for (int k = 0; k < 3; k++) t2s_image_free(&full[k]);
    return s;
}

/* The stylized scene as scene.glb shows it (output.pbr): the structure with its textures, normal
 * and roughness maps on the bake meshes' planar UVs, the objects with their vertex colours;
 * n views, *img as stz_render_stills gives it. Elements with one material share its maps. */
static t2s_status render_pbr_stills(stz_ctx *c, const t2s_render_view *views, uint32_t n, uint32_t size, float **img)
{
    const uint32_t n_st = c->scene.n_structure;
    t2s_mesh m = {0};
    float *col = NULL, *uv = NULL, *tile = calloc(n_st ? n_st : 1, sizeof *tile);
    int32_t *face_tex = NULL;
    uint32_t n_tex = 0, *tex_of = calloc(n_st ? n_st : 1, sizeof *tex_of);
    t2s_image (*maps)[3] = calloc(n_st ? n_st : 1, sizeof *maps);
    const t2s_image **tp = calloc(n_st ? n_st : 1, sizeof *tp), **np = calloc(n_st ? n_st : 1, sizeof *np),
                    **mp = calloc(n_st ? n_st : 1, sizeof *mp);
    *img = NULL;
    t2s_status s = tile && tex_of && maps && tp && np && mp ? T2S_OK : T2S_NOMEM("calloc(pbr stills)");
    for (uint32_t j = 0; s == T2S_OK && j < n_st; j++) {
        uint32_t k = 0;
        while (k < j && c->structure[k].material != c->structure[j].material) k++;
        if (k < j) { tex_of[j] = tex_of[k]; continue; }
        tex_of[j] = n_tex;
        if ((s = still_maps(c, j, maps[n_tex], &tile[n_tex])) != T2S_OK) break;
        tp[n_tex] = &maps[n_tex][0], np[n_tex] = &maps[n_tex][1], mp[n_tex] = &maps[n_tex][2];
        n_tex++;
    }
    for (uint32_t oi = 0; s == T2S_OK && oi < c->scene.n_objects; oi++) {
        t2s_mesh om;
        if ((s = object_final(c, oi, 0, &om)) != T2S_OK) break;
        s = append_colored(&m, &col, &om, NULL, om.col);
        t2s_mesh_free(&om);
    }
    const uint32_t obj_nv = m.nv, obj_nf = m.nf;
    for (uint32_t j = 0; s == T2S_OK && j < n_st; j++) {
        t2s_mesh bm;
        float *bc;
        if ((s = stz_structure_baked(c, j, &bm, &bc)) != T2S_OK) break;
        const uint32_t v0 = m.nv, f0 = m.nf;
        s = append_colored(&m, &col, &bm, bc, NULL);
        float *grown_uv = s == T2S_OK ? realloc(uv, sizeof(float) * 2 * (m.nv ? m.nv : 1)) : NULL;
        int32_t *grown_ft = grown_uv ? realloc(face_tex, sizeof(int32_t) * (m.nf ? m.nf : 1)) : NULL;
        if (grown_uv) uv = grown_uv;
        if (grown_ft) face_tex = grown_ft;
        if (s == T2S_OK && (!grown_uv || !grown_ft)) s = T2S_NOMEM("realloc(pbr stills)");
        if (s == T2S_OK && j == 0) { /* the objects: vertex colours */
            memset(uv, 0, sizeof(float) * 2 * obj_nv);
            for (uint32_t f = 0; f < obj_nf; f++) face_tex[f] = -1;
        }
        if (s == T2S_OK) {
            const float t = tile[tex_of[j]];
            for (uint32_t v = 0; v < bm.nv; v++)
                for (int k = 0; k < 2; k++) uv[2 * (v0 + v) + k] = bm.uv[2 * v + k] / t;
            for (uint32_t f = 0; f < bm.nf; f++) face_tex[f0 + f] = (int32_t)tex_of[j];
        }
        free(bc);
        t2s_mesh_free(&bm);
    }
    if (s == T2S_OK && !n_st) s = stz_render_stills(c->gpu, &m, col, views, n, size, 2, img, NULL);
    else if (s == T2S_OK) {
        m.uv = uv, uv = NULL;
        t2s_render_look look = {.col3 = col, .textures = tp, .n_textures = n_tex, .face_texture = face_tex,
                                .normal_maps = np, .mr_maps = mp};
        *img = malloc(sizeof(float) * 3 * n * size * size);
        s = *img ? t2s_render_mesh_images(c->gpu, &m, &look, views, n, size, 2, *img, NULL) : T2S_NOMEM("malloc(stills)");
        if (s != T2S_OK) free(*img), *img = NULL;
    }
    for (uint32_t t = 0; maps && t < n_tex; t++)
        for (int k = 0; k < 3; k++) t2s_image_free(&maps[t][k]);
    free(maps), free(tp), free(np), free(mp), free(uv), free(face_tex), free(col), free(tile), free(tex_of);
    t2s_mesh_free(&m);
    return s;
}

/* An object ready for the textured export: its mesh with uv and its texture, encoded once for
 * scene.glb and objects/<id>.glb. */
typedef struct baked_object {
    t2s_mesh mesh;
    void *png;
    size_t png_size;
    void *normal_png, *mr_png; /* output.pbr: NULL where the object has none */
    size_t normal_png_size, mr_png_size;
    float roughness, metallic;
    char material[160];
} baked_object;

static t2s_status bake_objects(stz_ctx *c, baked_object *b)
{
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        t2s_image tex;
        stz_object_pbr pbr;
        const int want_pbr = c->S->output_pbr;
        T2S_TRY(stz_object_textured(c, oi, &b[oi].mesh, &tex, want_pbr ? &pbr : NULL));
        t2s_status s = t2s_image_encode_png(&tex, 0, &b[oi].png, &b[oi].png_size);
        if (!s && want_pbr && pbr.normal.w) s = t2s_image_encode_png(&pbr.normal, 0, &b[oi].normal_png, &b[oi].normal_png_size);
        if (!s && want_pbr && pbr.mr.w) s = t2s_image_encode_png(&pbr.mr, 0, &b[oi].mr_png, &b[oi].mr_png_size);
        b[oi].roughness = want_pbr ? pbr.roughness : 1.0f, b[oi].metallic = want_pbr ? pbr.metallic : 0.0f;
        t2s_image_free(&tex);
        if (want_pbr) stz_object_pbr_free(&pbr);
        T2S_TRY(s);
        snprintf(b[oi].material, sizeof b[oi].material, "%s (stylized)", c->scene.objects[oi].id);
    }
    return T2S_OK;
}

static void baked_free(baked_object *b, uint32_t n)
{
    for (uint32_t i = 0; b && i < n; i++) t2s_mesh_free(&b[i].mesh), free(b[i].png), free(b[i].normal_png), free(b[i].mr_png);
    free(b);
}

/* The first structure element before j with j's material (-1 for none): the same library index
 * (family, variant, tint, user image) or both the neutral plaster makes the same images. */
static int same_material_before(const stz_ctx *c, uint32_t j)
{
    for (uint32_t i = 0; i < j; i++)
        if (c->structure[i].material == c->structure[j].material) return (int)i;
    return -1;
}

/* Element j's glb material m: its own base colour (tex) and PBR maps (pbr[j]), or, when element
 * `same` has its material, that one's: the export writes an image once per distinct pointer, so
 * walls sharing a material share their images (each element keeps its own named material). */
static t2s_status structure_material(stz_ctx *c, uint32_t j, int same, t2s_image *tex, t2s_image *tex_same,
                                     stz_pbr_pngs *pbr, t2s_export_material *m)
{
    *m = (t2s_export_material){.name = c->structure[j].name, .base_color = {1, 1, 1, 1}, .texture = tex, .double_sided = 1};
    if (same >= 0) t2s_image_free(tex), m->texture = tex_same;
    if (!c->S->output_pbr) return T2S_OK;
    const stz_pbr_pngs *p = &pbr[same >= 0 ? (uint32_t)same : j];
    if (same < 0) T2S_TRY(stz_structure_pbr(c, j, &pbr[j]));
    m->normal_png = p->normal, m->normal_png_size = p->normal_size;
    m->mr_png = p->mr, m->mr_png_size = p->mr_size;
    m->pbr_factors = 1, m->metallic = p->metallic, m->roughness = p->roughness;
    return T2S_OK;
}

/* baked: the objects' textured export (NULL: vertex colours, the detail mesh as trained). */
static t2s_status export_scene(stz_ctx *c, const char *path, int only_object, const baked_object *baked)
{
    const uint32_t n_obj = c->scene.n_objects, n_st = only_object >= 0 ? 0 : c->scene.n_structure;
    const uint32_t n_nodes = 1 + n_st + (only_object >= 0 ? 1 : n_obj);
    const uint32_t n_tex = n_st + (baked ? n_obj : 0);
    t2s_export_node *nodes = calloc(n_nodes, sizeof *nodes);
    t2s_mesh *meshes = calloc(n_nodes, sizeof *meshes);
    t2s_image *tex = calloc(n_tex ? n_tex : 1, sizeof *tex);
    t2s_export_material *mats = calloc(n_tex ? n_tex : 1, sizeof *mats);
    stz_pbr_pngs *pbr = calloc(n_st ? n_st : 1, sizeof *pbr);
    if (!nodes || !meshes || !tex || !mats || !pbr) {
        free(nodes), free(meshes), free(tex), free(mats), free(pbr);
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    }
    t2s_status s = T2S_OK;
    uint32_t n_mat = 0;
    nodes[0] = (t2s_export_node){.name = c->scene.name, .parent = -1, .material = -1};
    uint32_t k = 1;
    for (uint32_t j = 0; j < n_st && s == T2S_OK; j++, k++) {
        const t2s_scene_structure *st = &c->scene.structure[j];
        float tile;
        if ((s = stz_structure_texture(c, j, &tex[n_mat], &tile)) != T2S_OK) break;
        if ((s = stz_planar_uv_mesh(&st->mesh, tile, &meshes[k])) != T2S_OK) break;
        /* structures come first: element j's material is mats[j], its texture tex[j] */
        const int same = same_material_before(c, j);
        s = structure_material(c, j, same, &tex[n_mat], same >= 0 ? &tex[same] : NULL, pbr, &mats[n_mat]);
        if (s != T2S_OK) break;
        nodes[k] = (t2s_export_node){.name = st->name, .parent = 0, .mesh = &meshes[k], .material = (int)n_mat,
                                     .t2s_structure = t2s_structure_class_name(st->cls)};
        n_mat++;
    }
    for (uint32_t oi = 0; oi < n_obj && s == T2S_OK; oi++) {
        if (only_object >= 0 && (uint32_t)only_object != oi) continue;
        const t2s_scene_object *o = &c->scene.objects[oi];
        int mat = -1;
        const t2s_mesh *mesh = &meshes[k];
        if (baked) {
            mesh = &baked[oi].mesh;
            const baked_object *bo = &baked[oi];
            mats[n_mat] = (t2s_export_material){.name = bo->material, .base_color = {1, 1, 1, 1}, .png = bo->png,
                                                .png_size = bo->png_size, .normal_png = bo->normal_png,
                                                .normal_png_size = bo->normal_png_size, .mr_png = bo->mr_png,
                                                .mr_png_size = bo->mr_png_size, .pbr_factors = c->S->output_pbr,
                                                .metallic = bo->metallic, .roughness = bo->roughness};
            mat = (int)n_mat++;
        } else {
            if ((s = object_final(c, oi, 0, &meshes[k])) != T2S_OK) break;
            free(meshes[k].uv), meshes[k].uv = NULL;
        }
        nodes[k] = (t2s_export_node){.name = o->id, .parent = 0, .mesh = mesh, .material = mat,
                                     .t2s_class = o->cls, .t2s_text = o->text};
        k++;
    }
    if (s == T2S_OK) {
        char *provenance = stz_provenance_json(c);
        t2s_export_opts eo = {.color = T2S_EXPORT_COLOR_FLOAT, .asset_extras = provenance};
        s = provenance ? t2s_export_glb(path, nodes, k, mats, n_mat, &eo) : T2S_NOMEM("provenance");
        free(provenance);
    }
    for (uint32_t i = 0; i < n_nodes; i++) t2s_mesh_free(&meshes[i]);
    for (uint32_t j = 0; j < n_tex; j++) t2s_image_free(&tex[j]);
    for (uint32_t j = 0; j < n_st; j++) stz_pbr_pngs_free(&pbr[j]);
    free(nodes), free(meshes), free(tex), free(mats), free(pbr);
    return s;
}

/* renders/scene_poses.json: the scene poses of the renders, for other renderers
 * (tools/blender-render.py): {"size": px, "poses": [{"view": [16], "mvp": [16]}, ...]}, both
 * column-major in the glb's world (y up), OpenGL conventions (the camera looks down -z). */
static t2s_status write_scene_poses(stz_ctx *c, const t2s_render_view *views, uint32_t n, uint32_t size)
{
    cJSON *root = cJSON_CreateObject();
    if (!root) return T2S_NOMEM("cJSON_CreateObject(scene poses)");
    cJSON_AddNumberToObject(root, "size", size);
    cJSON *poses = cJSON_AddArrayToObject(root, "poses");
    for (uint32_t i = 0; i < n; i++) {
        cJSON *p = cJSON_CreateObject();
        cJSON_AddItemToArray(poses, p);
        cJSON_AddItemToObject(p, "view", cJSON_CreateFloatArray(views[i].view, 16));
        cJSON_AddItemToObject(p, "mvp", cJSON_CreateFloatArray(views[i].mvp, 16));
    }
    t2s_status s = stz_output_json(c, "renders/scene_poses.json", root);
    cJSON_Delete(root);
    return s;
}

/* Distinct colours for label images. */
static void label_color(uint32_t l, float out[3])
{
    uint32_t w[4];
    t2s_philox4x32(0x5eed, l, 7, w);
    for (int k = 0; k < 3; k++) out[k] = 0.08f + 0.84f * (float)(w[k] >> 8) / 16777216.0f;
}

/* renders/<id>_before.png / _after.png: the object alone from a front-ish view, grey and stylized. */
static t2s_status write_object_views(stz_ctx *c, uint32_t oi)
{
    const uint32_t size = 256;
    t2s_render_view view;
    T2S_TRY(stz_object_views(&c->scene.objects[oi], t2s_rng_key(c->S->seed, 5, oi), 1, 0, &view, NULL));
    t2s_status s = T2S_OK;
    for (int phase = 0; phase < 2 && s == T2S_OK; phase++) {
        t2s_mesh m;
        if ((s = object_final(c, oi, phase == 0, &m)) != T2S_OK) break;
        float *col = malloc(sizeof(float) * 3 * (m.nv ? m.nv : 1)), *img = NULL;
        if (!col) { t2s_mesh_free(&m); s = T2S_NOMEM("malloc(colours)"); break; }
        for (uint32_t v = 0; v < m.nv; v++)
            for (int k = 0; k < 3; k++) col[3 * v + k] = m.col[4 * v + k];
        float *mask = NULL;
        s = stz_render_stills(c->gpu, &m, col, &view, 1, size, 2, &img, phase ? &mask : NULL);
        if (s == T2S_OK && phase) { /* the stylized object's hues against the target's */
            float oh[STZ_HUE_BINS], th[STZ_HUE_BINS];
            stz_hue_hist_image(&c->target, th);
            c->objects[oi].chromatic = stz_hue_hist_planar(img, mask, size, size, oh);
            c->objects[oi].hue_outside = stz_hue_outside(oh, th);
        }
        free(mask);
        if (s == T2S_OK) {
            char path[1400], tmp[1500];
            snprintf(path, sizeof path, "%s/renders/%s_%s.png", c->out, c->scene.objects[oi].id, phase ? "after" : "before");
            s = stz_output_begin(c, path, tmp, sizeof tmp);
            if (s == T2S_OK) s = stz_write_planar_png(tmp, img, 0, size, size);
        }
        free(col), free(img);
        t2s_mesh_free(&m);
    }
    return s;
}

/* parts/<id>.png: the object's file groups | the discovered parts, front-ish view each. */
static t2s_status write_parts_image(stz_ctx *c, uint32_t oi, const char *path)
{
    const t2s_scene_object *o = &c->scene.objects[oi];
    const stz_object *so = &c->objects[oi];
    const uint32_t size = 256;
    t2s_render_view views[2];
    T2S_TRY(stz_object_views(o, t2s_rng_key(c->S->seed, 5, oi), 1, 0, views, NULL));
    views[1] = views[0];
    const uint32_t *labels[2] = {o->mesh.face_group, so->part_of_face};
    float *img[2] = {0};
    t2s_status s = T2S_OK;
    for (int r = 0; r < 2 && s == T2S_OK; r++) {
        t2s_mesh sm;
        uint32_t *gov;
        if ((s = stz_split_by_group(&o->mesh, labels[r], &sm, &gov)) != T2S_OK) break;
        float *col = malloc(sizeof(float) * 3 * (sm.nv ? sm.nv : 1));
        if (!col) { free(gov), t2s_mesh_free(&sm); s = T2S_NOMEM("malloc(colours)"); break; }
        for (uint32_t v = 0; v < sm.nv; v++) label_color(gov[v], col + 3 * v);
        s = stz_render_stills(c->gpu, &sm, col, views, 1, size, 2, &img[r], NULL);
        free(col), free(gov);
        t2s_mesh_free(&sm);
    }
    if (s == T2S_OK) {
        t2s_image im;
        if ((s = t2s_image_alloc(&im, 2 * size, size, 1)) == T2S_OK) {
            for (int r = 0; r < 2; r++)
                for (uint32_t y = 0; y < size; y++)
                    for (uint32_t x = 0; x < size; x++) {
                        float *px = im.px + 4 * (y * 2 * size + r * size + x);
                        for (int k = 0; k < 3; k++) px[k] = img[r][((size_t)k * size + y) * size + x];
                        px[3] = 1;
                    }
            char tmp[1500];
            s = stz_output_begin(c, path, tmp, sizeof tmp);
            if (s == T2S_OK) s = t2s_image_write_png(tmp, &im, 0);
            t2s_image_free(&im);
        }
    }
    free(img[0]), free(img[1]);
    return s;
}

t2s_status stz_stage_output(stz_ctx *c)
{
    const t2s_settings *S = c->S;
    char path[1400], tmp[1500], dir[1200];
    t2s_status s;
    snprintf(dir, sizeof dir, "%s/objects", c->out);
    T2S_TRY(t2s_mkdir_p(dir));
    snprintf(dir, sizeof dir, "%s/renders", c->out);
    T2S_TRY(t2s_mkdir_p(dir));
    snprintf(dir, sizeof dir, "%s/parts", c->out);
    T2S_TRY(t2s_mkdir_p(dir));

    /* before/after renders of the scene poses, and L_hist of each set against the target */
    const uint32_t n_poses = (uint32_t)S->scene_poses, size = S->base.size * 2 > 512 ? 512 : (uint32_t)S->base.size * 2;
    t2s_render_view *views = calloc(n_poses ? n_poses : 1, sizeof *views);
    if (!views) return T2S_NOMEM("calloc(views)");
    if ((s = stz_scene_views(c, t2s_rng_key(S->seed, 3, 0), n_poses, views)) != T2S_OK ||
        (s = write_scene_poses(c, views, n_poses, size)) != T2S_OK) {
        free(views);
        return s;
    }
    char **before = calloc(n_poses, sizeof *before), **after = calloc(n_poses, sizeof *after);
    float losses[2] = {0, 0};
    if (!before || !after) { s = T2S_NOMEM("calloc(render names)"); goto out; }
    /* renders/overview.png: the first poses side by side, grey before | stylized after */
    const uint32_t n_over = n_poses < 3 ? n_poses : 3;
    t2s_image overview = {0};
    if ((s = t2s_image_alloc(&overview, 2 * size, n_over * size, 1)) != T2S_OK) goto out;
    for (int phase = 0; phase < 2; phase++) {
        t2s_mesh m;
        float *col, *img;
        if ((s = scene_for_render(c, phase == 0, &m, &col)) != T2S_OK) goto out;
        s = stz_render_stills(c->gpu, &m, col, views, n_poses, size, 2, &img, NULL);
        free(col);
        t2s_mesh_free(&m);
        if (s != T2S_OK) goto out;
        t2s_hist_desc hd = {.batch = n_poses, .width = size, .height = size, .pooled = 1};
        float hist[T2S_HIST_SIZE];
        s = t2s_hist_loss(c->gpu, &hd, img, NULL, c->target_hist, hist, &losses[phase]);
        /* L_hist stays the diffuse renders' (what the stages optimised, comparable with output.pbr
         * off); the stills show the glb's maps */
        if (s == T2S_OK && phase && S->output_pbr) {
            float *shown;
            if ((s = render_pbr_stills(c, views, n_poses, size, &shown)) == T2S_OK) free(img), img = shown;
        }
        for (uint32_t i = 0; s == T2S_OK && i < n_poses; i++) {
            char rel[64];
            snprintf(rel, sizeof rel, "renders/scene_%02u_%s.png", i, phase ? "after" : "before");
            snprintf(path, sizeof path, "%s/%s", c->out, rel);
            s = stz_output_begin(c, path, tmp, sizeof tmp);
            if (s == T2S_OK) s = stz_write_planar_png(tmp, img, i, size, size);
            if (s == T2S_OK && !((phase ? after : before)[i] = strdup(rel))) s = T2S_NOMEM("strdup(render name)");
        }
        for (uint32_t i = 0; i < n_over; i++)
            for (uint32_t y = 0; y < size; y++)
                for (uint32_t x = 0; x < size; x++) {
                    float *px = overview.px + 4 * ((size_t)(i * size + y) * 2 * size + (uint32_t)phase * size + x);
                    for (int k = 0; k < 3; k++) px[k] = img[(((size_t)i * 3 + k) * size + y) * size + x];
                    px[3] = 1;
                }
        free(img);
        if (s != T2S_OK) goto out;
    }
    c->result->hist_before = losses[0];
    c->result->hist_after = losses[1];
    snprintf(path, sizeof path, "%s/renders/overview.png", c->out);
    if ((s = stz_output_begin(c, path, tmp, sizeof tmp)) != T2S_OK) goto out;
    if ((s = t2s_image_write_png(tmp, &overview, 0)) != T2S_OK) goto out;
    if ((s = stz_check_stop(c, "output")) != T2S_OK) goto out;

    /* geometry: the scene, each object alone */
    const double t_export = t2s_now_ms();
    const int textured = !strcmp(c->S->export_mode, "texture");
    baked_object *baked = textured ? calloc(c->scene.n_objects, sizeof *baked) : NULL;
    if (textured && !baked) s = T2S_NOMEM("allocation");
    if (s == T2S_OK && baked) s = bake_objects(c, baked);
    snprintf(path, sizeof path, "%s/scene.glb", c->out);
    if (s == T2S_OK) s = stz_output_begin(c, path, tmp, sizeof tmp);
    if (s == T2S_OK) s = export_scene(c, tmp, -1, baked);
    if (s == T2S_OK) {
        struct stat sb;
        c->scene_bytes = stat(tmp, &sb) == 0 ? (uint64_t)sb.st_size : 0;
        c->export_seconds = (t2s_now_ms() - t_export) / 1e3;
    }
    if (s != T2S_OK) { baked_free(baked, c->scene.n_objects); goto out; }
    t2s_report_parts *parts = calloc(c->scene.n_objects, sizeof *parts);
    if (!parts) { baked_free(baked, c->scene.n_objects); s = T2S_NOMEM("calloc(report parts)"); goto out; }
    for (uint32_t oi = 0; oi < c->scene.n_objects && s == T2S_OK; oi++) {
        const t2s_scene_object *o = &c->scene.objects[oi];
        if ((s = stz_check_stop(c, "output")) != T2S_OK) break;
        snprintf(path, sizeof path, "%s/objects/%s.glb", c->out, o->id);
        if ((s = stz_output_begin(c, path, tmp, sizeof tmp)) != T2S_OK) break;
        if ((s = export_scene(c, tmp, (int)oi, baked)) != T2S_OK) break;
        snprintf(parts[oi].object, sizeof parts[oi].object, "%s", o->id);
        snprintf(parts[oi].image, sizeof parts[oi].image, "parts/%s.png", o->id);
        parts[oi].rounds = c->objects[oi].rounds + 1;
        for (int r = 0; r <= c->objects[oi].rounds && r < 8; r++) parts[oi].counts[r] = (int)c->objects[oi].round_counts[r];
        snprintf(path, sizeof path, "%s/%s", c->out, parts[oi].image);
        if ((s = write_parts_image(c, oi, path)) == T2S_OK) s = write_object_views(c, oi);
    }
    /* the target, as the report shows it */
    if (s == T2S_OK) {
        snprintf(path, sizeof path, "%s/renders/target.png", c->out);
        s = stz_output_begin(c, path, tmp, sizeof tmp);
        if (s == T2S_OK) s = t2s_image_write_png(tmp, &c->target, 0);
    }
    t2s_report_material *mats = calloc(c->scene.n_structure ? c->scene.n_structure : 1, sizeof *mats);
    if (!mats) s = T2S_NOMEM("calloc(report materials)");
    for (uint32_t j = 0; j < c->scene.n_structure && s == T2S_OK; j++) {
        t2s_image tex;
        float tile;
        if ((s = stz_structure_texture(c, j, &tex, &tile)) != T2S_OK) break;
        snprintf(mats[j].element, sizeof mats[j].element, "%s", c->scene.structure[j].name);
        snprintf(mats[j].material, sizeof mats[j].material, "%s", c->structure[j].name);
        snprintf(mats[j].image, sizeof mats[j].image, "renders/material_%02u.png", j);
        mats[j].score = c->structure[j].score;
        mats[j].region_loss = c->structure[j].region_loss;
        mats[j].band_scored = c->structure[j].band_scored;
        snprintf(path, sizeof path, "%s/%s", c->out, mats[j].image);
        s = stz_output_begin(c, path, tmp, sizeof tmp);
        if (s == T2S_OK) s = t2s_image_write_png(tmp, &tex, 0);
        t2s_image_free(&tex);
    }
    if (s == T2S_OK) {
        t2s_report_stage stages[T2S_N_STAGES];
        for (int i = 0; i < T2S_N_STAGES; i++) {
            snprintf(stages[i].name, sizeof stages[i].name, "%s", t2s_stage_name(i));
            stages[i].seconds = c->result->stage_seconds[i];
            stages[i].detail[0] = 0;
        }
        t2s_report_stage *mine = &stages[T2S_STAGE_I_OUTPUT];
        snprintf(mine->detail, sizeof mine->detail, "L_hist %.4f -> %.4f", losses[0], losses[1]);
        char *settings = t2s_settings_to_json(S);
        t2s_report r = {.target_image = "renders/target.png", .before = (const char **)before,
                        .after = (const char **)after, .n_renders = (int)n_poses, .materials = mats,
                        .n_materials = (int)c->scene.n_structure, .parts = parts, .n_parts = (int)c->scene.n_objects,
                        /* the stages before this one (its own time is not known yet) */
                        .stages = stages, .n_stages = T2S_STAGE_I_OUTPUT, .settings_json = settings,
                        .clip_enabled = c->clip_model_hash != 0,
                        .note = c->report_note, .log = &c->log,
                        /* read for the 3D view from its temporary: every output is renamed into place at the end */
                        .scene_glb = "scene.glb.tmp"};
        snprintf(r.scene_name, sizeof r.scene_name, "%s", c->scene.name);
        snprintf(r.style, sizeof r.style, "%s", c->job->style);
        snprintf(r.device, sizeof r.device, "%s", gpu_get_profile(c->gpu)->device_name);
        snprintf(path, sizeof path, "%s/report.html", c->out);
        s = stz_output_begin(c, path, tmp, sizeof tmp);
        if (s == T2S_OK) s = t2s_report_write(tmp, &r);
        free(settings);
    }
    free(mats);
    free(parts);
    baked_free(baked, c->scene.n_objects);
out:
    t2s_image_free(&overview);
    for (uint32_t i = 0; i < n_poses; i++) free(before ? before[i] : NULL), free(after ? after[i] : NULL);
    free(before), free(after), free(views);
    return s;
}

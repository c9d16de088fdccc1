#define _XOPEN_SOURCE 700
/* `eval` on one run folder (eval.h): the exported scene.glb rendered from the pinned views with
 * the project's rasterizer (textures included), the metrics of docs/eval.md, and what summary.json
 * recorded, into one eval.json document. */
#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/hash.h"
#include "core/rng.h"
#include "io/glb_asset.h"
#include "io/gltf.h"
#include "render/camera.h"
#include "render/render_simple.h"
#include "style/eval/eval.h"
#include "style/eval/eval_internal.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/services/hue.h"

void t2s_eval_opts_default(t2s_eval_opts *o) { *o = (t2s_eval_opts){.views = 8, .scene_views = 8, .size = 224}; }

void ev_look_free(ev_look *l)
{
    t2s_mesh_free(&l->mesh);
    free(l->col3), free(l->face_tex), free(l->tex), free(l->chart);
    memset(l, 0, sizeof *l);
}

/* Charts of the exported mesh: faces connected through shared vertices (the exporter splits a
 * vertex wherever its uv changes, so a chart border is where faces meet without sharing one). */
static t2s_status find_charts(ev_look *l)
{
    const t2s_mesh *m = &l->mesh;
    uint32_t *parent = malloc(sizeof *parent * (m->nv ? m->nv : 1));
    l->chart = malloc(sizeof *l->chart * (m->nf ? m->nf : 1));
    if (!parent || !l->chart) { free(parent); return T2S_NOMEM("malloc(charts)"); }
    for (uint32_t v = 0; v < m->nv; v++) parent[v] = v;
    for (uint32_t f = 0; f < m->nf; f++)
        for (int k = 1; k < 3; k++) {
            uint32_t a = m->tri[3 * f], b = m->tri[3 * f + k];
            while (parent[a] != a) a = parent[a] = parent[parent[a]];
            while (parent[b] != b) b = parent[b] = parent[parent[b]];
            if (a != b) parent[a < b ? b : a] = a < b ? a : b;
        }
    for (uint32_t f = 0; f < m->nf; f++) {
        uint32_t a = m->tri[3 * f];
        while (parent[a] != a) a = parent[a];
        l->chart[f] = a;
    }
    free(parent);
    return T2S_OK;
}

t2s_status ev_look_of_nodes(const t2s_gltf_scene *gs, const uint32_t *nodes, uint32_t n, int grey, ev_look *out)
{
    memset(out, 0, sizeof *out);
    T2S_TRY(t2s_gltf_merge_nodes(gs, nodes, n, &out->mesh));
    const t2s_mesh *m = &out->mesh;
    uint32_t n_prims = 0;
    for (uint32_t i = 0; i < n; i++) n_prims += gs->nodes[nodes[i]].n_prims;
    const t2s_gltf_prim **prims = malloc(sizeof *prims * (n_prims ? n_prims : 1));
    int32_t *remap = malloc(sizeof *remap * (gs->n_images ? gs->n_images : 1));
    out->col3 = malloc(sizeof(float) * 3 * (m->nv ? m->nv : 1));
    out->face_tex = malloc(sizeof(int32_t) * (m->nf ? m->nf : 1));
    out->tex = malloc(sizeof *out->tex * (gs->n_images ? gs->n_images : 1));
    if (!prims || !remap || !out->col3 || !out->face_tex || !out->tex) {
        free(prims), free(remap), ev_look_free(out);
        return T2S_NOMEM("malloc(render look)");
    }
    uint32_t k = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t p = 0; p < gs->nodes[nodes[i]].n_prims; p++) prims[k++] = &gs->nodes[nodes[i]].prims[p];
    for (uint32_t i = 0; i < gs->n_images; i++) remap[i] = -1;
    for (uint32_t f = 0; f < m->nf; f++) {
        const t2s_gltf_prim *pr = prims[m->face_group[f] < n_prims ? m->face_group[f] : 0];
        int32_t t = -1;
        if (!grey && pr->texture >= 0 && (uint32_t)pr->texture < gs->n_images && gs->images[pr->texture].px && m->uv) {
            if (remap[pr->texture] < 0) {
                remap[pr->texture] = (int32_t)out->n_tex;
                out->tex[out->n_tex++] = &gs->images[pr->texture];
            }
            t = remap[pr->texture];
        }
        out->face_tex[f] = t;
        for (int c = 0; c < 3; c++) {
            const uint32_t v = m->tri[3 * f + c];
            for (int a = 0; a < 3; a++)
                out->col3[3 * v + a] = grey ? 0.5f : (m->col ? m->col[4 * v + a] : 1.0f) * pr->base_color[a];
        }
    }
    free(prims), free(remap);
    return find_charts(out);
}

t2s_status ev_render(gpu_ctx *g, const ev_look *l, const t2s_render_view *views, uint32_t n, uint32_t size, uint32_t ss,
                     float *img, float *mask)
{
    t2s_render_look look = {.col3 = l->col3, .textures = l->n_tex ? (const t2s_image *const *)l->tex : NULL,
                            .n_textures = l->n_tex, .face_texture = l->n_tex ? l->face_tex : NULL};
    return t2s_render_mesh_images(g, &l->mesh, &look, views, n, size, ss, img, mask);
}

/* The pinned object views: the paper's distribution around the object's bounds, front +z (the
 * exporter writes placed geometry under identity nodes), keyed by the object's id. */
void ev_object_views(const t2s_mesh *m, const char *id, uint32_t n, t2s_render_view *views)
{
    float lo[3], hi[3], side = 0;
    t2s_mesh_bounds(m, lo, hi);
    for (int k = 0; k < 3; k++) side = hi[k] - lo[k] > side ? hi[k] - lo[k] : side;
    if (!(side > 0)) side = 1;
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    vo.radius = 2.0f * side;
    for (int k = 0; k < 3; k++) vo.center[k] = 0.5f * (lo[k] + hi[k]);
    t2s_camera cams[64];
    for (uint32_t done = 0; done < n;) {
        const uint32_t b = n - done < 64 ? n - done : 64;
        t2s_cameras_object(t2s_rng_key(T2S_EVAL_VIEW_SEED, t2s_hash64(0, id, strlen(id)), done), b, &vo, cams);
        for (uint32_t i = 0; i < b; i++)
            t2s_render_view_from_camera(&cams[i], 1.0f, 0.05f * side, 10.0f * side, &views[done + i]);
        done += b;
    }
}

/* The target's histogram from the run's renders/target.png (the target as the run saw it). */
static t2s_status target_stats(gpu_ctx *g, const char *run, float *hist, float hue[STZ_HUE_BINS])
{
    enum { N = 256 };
    char path[1300];
    snprintf(path, sizeof path, "%s/renders/target.png", run);
    t2s_image t, small;
    T2S_TRY(t2s_image_load(path, &t));
    stz_hue_hist_image(&t, hue);
    t2s_status s = t2s_image_resize(&t, N, N, &small);
    t2s_image_free(&t);
    T2S_TRY(s);
    float *planar = malloc(sizeof(float) * 3 * N * N);
    if (!planar) { t2s_image_free(&small); return T2S_NOMEM("malloc(target)"); }
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++)
            for (int k = 0; k < 3; k++) planar[(k * N + y) * N + x] = small.px[4 * (y * N + x) + k];
    t2s_hist_desc d = {.batch = 1, .width = N, .height = N, .pooled = 1};
    s = t2s_hist_compute(g, &d, planar, NULL, hist);
    free(planar);
    t2s_image_free(&small);
    return s;
}

static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v)) cJSON_AddNumberToObject(o, k, v);
    else cJSON_AddNullToObject(o, k);
}

static const cJSON *summary_object(const cJSON *sum, const char *id)
{
    const cJSON *objs = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(sum, "losses"), "objects"), *o;
    cJSON_ArrayForEach(o, objs) {
        const cJSON *i = cJSON_GetObjectItemCaseSensitive(o, "id");
        if (cJSON_IsString(i) && !strcmp(i->valuestring, id)) return o;
    }
    return NULL;
}

static double num(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

t2s_status t2s_eval_run(gpu_ctx *g, t2s_clip_guide *clip, const char *run, const t2s_eval_opts *opts, cJSON **out)
{
    *out = NULL;
    t2s_eval_opts o;
    t2s_eval_opts_default(&o);
    if (opts) o = *opts;
    if (!o.views || !o.scene_views || o.size < 16) return t2s_fail(T2S_E_USAGE, "eval: views and scene poses must be >= 1, size >= 16");
    char path[1300];
    snprintf(path, sizeof path, "%s/summary.json", run);
    char *text;
    size_t n_text;
    if (t2s_read_file(path, &text, &n_text) != T2S_OK) {
        t2s_clear_error();
        return t2s_fail(T2S_E_INPUT, "%s: not a finished run (no summary.json)", run);
    }
    cJSON *sum = cJSON_ParseWithLength(text, n_text);
    free(text);
    if (!sum) return t2s_fail(T2S_E_INPUT, "%s: summary.json does not parse", run);
    snprintf(path, sizeof path, "%s/scene.glb", run);
    char *prov = NULL;
    t2s_gltf_scene gs = {0};
    t2s_status s = t2s_glb_asset_extras(path, &prov);
    if (s == T2S_OK) s = t2s_gltf_load(path, &gs);
    if (s != T2S_OK) { cJSON_Delete(sum); free(prov); return s; }

    cJSON *doc = cJSON_CreateObject();
    cJSON_AddNumberToObject(doc, "eval_version", T2S_EVAL_VERSION);
    char abs[PATH_MAX];
    cJSON_AddStringToObject(doc, "run", realpath(run, abs) ? abs : run);
    cJSON *pj = prov ? cJSON_Parse(prov) : NULL;
    cJSON_AddItemToObject(doc, "provenance", pj ? pj : cJSON_CreateNull());
    free(prov);
    const cJSON *edit = cJSON_GetObjectItemCaseSensitive(sum, "edit");
    const cJSON *of = cJSON_GetObjectItemCaseSensitive(edit, "of");
    if (cJSON_IsString(of)) cJSON_AddStringToObject(doc, "edit_of", of->valuestring);
    else cJSON_AddNullToObject(doc, "edit_of");
    const cJSON *style_j = cJSON_GetObjectItemCaseSensitive(sum, "style");
    const char *style = cJSON_IsString(style_j) ? style_j->valuestring : "";
    cJSON_AddStringToObject(doc, "style", style);
    cJSON *vj = cJSON_AddObjectToObject(doc, "views");
    cJSON_AddNumberToObject(vj, "per_object", o.views);
    cJSON_AddNumberToObject(vj, "scene", o.scene_views);
    cJSON_AddNumberToObject(vj, "size", o.size);
    char seed[24];
    snprintf(seed, sizeof seed, "%llx", (unsigned long long)T2S_EVAL_VIEW_SEED);
    cJSON_AddStringToObject(vj, "seed", seed);
    if (clip) {
        char h[17];
        snprintf(h, sizeof h, "%016llx", (unsigned long long)clip_gpu_model_hash(clip->model));
        cJSON_AddStringToObject(doc, "clip_model", h);
    } else {
        cJSON_AddStringToObject(doc, "clip_model", "no weights");
    }

    float *target_hist = malloc(sizeof(float) * T2S_HIST_SIZE), target_hue[STZ_HUE_BINS];
    uint32_t *all = malloc(sizeof(uint32_t) * (gs.n_nodes ? gs.n_nodes : 1)), n_all = 0;
    if (!target_hist || !all) s = T2S_NOMEM("malloc(eval)");
    if (s == T2S_OK) s = target_stats(g, run, target_hist, target_hue);
    for (uint32_t i = 0; i < gs.n_nodes; i++)
        if (gs.nodes[i].n_prims) all[n_all++] = i;

    /* the scene: stylized and grey from the pinned poses inside the room */
    cJSON *scene = cJSON_AddObjectToObject(doc, "scene");
    cJSON *objects = cJSON_AddArrayToObject(doc, "objects");
    if (s == T2S_OK) s = ev_scene_metrics(g, &gs, all, n_all, &o, target_hist, target_hue, scene);

    /* each object alone */
    double parts = 0;
    for (uint32_t i = 0; s == T2S_OK && i < gs.n_nodes; i++) {
        const t2s_gltf_node *nd = &gs.nodes[i];
        if (!nd->n_prims || !nd->t2s_class) continue;
        cJSON *oj = cJSON_CreateObject();
        cJSON_AddItemToArray(objects, oj);
        cJSON_AddStringToObject(oj, "id", nd->name);
        cJSON_AddStringToObject(oj, "class", nd->t2s_class);
        cJSON_AddStringToObject(oj, "text", nd->t2s_text ? nd->t2s_text : "");
        s = ev_object_metrics(g, clip, &gs, i, style, &o, target_hist, target_hue, oj);
        const cJSON *so = summary_object(sum, nd->name);
        const double np = num(so, "parts");
        if (isfinite(np)) parts += np;
        add_num(oj, "parts", np);
        add_num(oj, "train_hist_after", num(so, "hist_after"));
        add_num(oj, "train_detail_loss", num(so, "detail_loss"));
    }
    if (s == T2S_OK) { /* from summary.json */
        const cJSON *losses = cJSON_GetObjectItemCaseSensitive(sum, "losses");
        add_num(scene, "parts", parts);
        add_num(scene, "seconds", num(cJSON_GetObjectItemCaseSensitive(sum, "seconds"), "total"));
        add_num(scene, "peak_device_mib", num(sum, "peak_device_bytes") / (1024.0 * 1024.0));
        add_num(scene, "train_hist_before", num(losses, "hist_before"));
        add_num(scene, "train_hist_after", num(losses, "hist_after"));
        add_num(scene, "train_base_final", num(losses, "base_final"));
        ev_scene_means(doc);
    }
    free(target_hist), free(all);
    t2s_gltf_free(&gs);
    cJSON_Delete(sum);
    if (s != T2S_OK) { cJSON_Delete(doc); return s; }
    *out = doc;
    return T2S_OK;
}

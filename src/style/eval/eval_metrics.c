/* The metric groups of `eval` (eval.h; formulas in docs/eval.md): the scene's L_hist before/after
 * and hue share, each object's masked L_hist, hue share, seam visibility and CLIP rows. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/hash.h"
#include "core/rng.h"
#include "render/camera.h"
#include "style/eval/eval_internal.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"

#define NO_WEIGHTS "no weights"

static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v)) cJSON_AddNumberToObject(o, k, v);
    else cJSON_AddNullToObject(o, k);
}

float ev_hue_outside(const float *img, const float *mask, uint32_t n, uint32_t size, const float *target_hue)
{
    float sum[STZ_HUE_BINS] = {0}, h[STZ_HUE_BINS];
    double chrom = 0;
    const size_t px = (size_t)size * size;
    for (uint32_t i = 0; i < n; i++) {
        const float share = stz_hue_hist_planar(img + 3 * px * i, mask ? mask + px * i : NULL, size, size, h);
        for (int b = 0; b < STZ_HUE_BINS; b++) sum[b] += share * h[b];
        chrom += share;
    }
    if (chrom <= 0) return 0;
    for (int b = 0; b < STZ_HUE_BINS; b++) sum[b] = (float)(sum[b] / chrom);
    return stz_hue_outside(sum, target_hue);
}

/* Mean colour jump (L1 over sRGB channels / 3) between 4-neighbour pixels of different charts
 * minus the same between neighbours of one chart; both pixels fully covered. */
float ev_seam_jump(const float *img, const float *ids, const float *mask, uint32_t n, uint32_t size)
{
    const size_t px = (size_t)size * size;
    double across = 0, within = 0;
    uint64_t n_across = 0, n_within = 0;
    for (uint32_t i = 0; i < n; i++) {
        const float *im = img + 3 * px * i, *id = ids + 3 * px * i, *mk = mask + px * i;
        for (uint32_t y = 0; y < size; y++)
            for (uint32_t x = 0; x < size; x++) {
                const size_t p = (size_t)y * size + x;
                if (mk[p] < 0.999f) continue;
                for (int d = 0; d < 2; d++) {
                    if ((d == 0 && x + 1 >= size) || (d == 1 && y + 1 >= size)) continue;
                    const size_t q = d == 0 ? p + 1 : p + size;
                    if (mk[q] < 0.999f) continue;
                    float jump = 0, idd = 0;
                    for (int k = 0; k < 3; k++) {
                        jump += fabsf(im[k * px + p] - im[k * px + q]);
                        idd += fabsf(id[k * px + p] - id[k * px + q]);
                    }
                    if (idd > 3e-3f) across += jump / 3, n_across++;
                    else within += jump / 3, n_within++;
                }
            }
    }
    if (!n_across || !n_within) return NAN;
    return (float)(across / (double)n_across - within / (double)n_within);
}

static t2s_status hist_loss(gpu_ctx *g, const float *img, const float *mask, uint32_t n, uint32_t size,
                            const float *target, float *loss)
{
    t2s_hist_desc hd = {.batch = n, .width = size, .height = size, .pooled = 1, .has_mask = mask != NULL};
    float *hist = malloc(sizeof(float) * T2S_HIST_SIZE);
    if (!hist) return T2S_NOMEM("malloc(histogram)");
    t2s_status s = t2s_hist_loss(g, &hd, img, mask, target, hist, loss);
    free(hist);
    return s;
}

t2s_status ev_scene_metrics(gpu_ctx *g, const t2s_gltf_scene *gs, const uint32_t *nodes, uint32_t n,
                            const t2s_eval_opts *o, const float *target_hist, const float *target_hue, cJSON *out)
{
    /* poses inside the room: the structure's bounds (the whole scene's without structure) */
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int pass = 0; pass < 2 && !(lo[0] <= hi[0]); pass++)
        for (uint32_t i = 0; i < n; i++) {
            const t2s_gltf_node *nd = &gs->nodes[nodes[i]];
            if (pass == 0 && !nd->t2s_structure) continue;
            for (uint32_t p = 0; p < nd->n_prims; p++) {
                float l[3], h[3];
                t2s_mesh_bounds(&nd->prims[p].mesh, l, h);
                for (int k = 0; k < 3; k++) lo[k] = fminf(lo[k], l[k]), hi[k] = fmaxf(hi[k], h[k]);
            }
        }
    const uint32_t nv = o->scene_views, size = o->size;
    t2s_camera *cams = malloc(sizeof *cams * nv);
    t2s_render_view *views = malloc(sizeof *views * nv);
    const size_t px = (size_t)size * size;
    float *img = malloc(sizeof(float) * 3 * px * nv), *mask = malloc(sizeof(float) * px * nv);
    t2s_status s = cams && views && img && mask ? T2S_OK : T2S_NOMEM("malloc(scene views)");
    if (s == T2S_OK) s = t2s_cameras_scene(t2s_rng_key(T2S_EVAL_VIEW_SEED, 0x5ce9e, 0), lo, hi, nv, 1.0471976f, cams);
    float diag = 0;
    for (int k = 0; k < 3; k++) diag += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    for (uint32_t i = 0; s == T2S_OK && i < nv; i++) {
        t2s_render_view_from_camera(&cams[i], 1.0f, 0.02f, 4.0f * sqrtf(diag) + 1.0f, &views[i]);
        t2s_render_view_bg_solid(&views[i], 1, 1, 1);
    }
    for (int grey = 1; grey >= 0 && s == T2S_OK; grey--) { /* the grey scene is the "before" */
        ev_look look;
        if ((s = ev_look_of_nodes(gs, nodes, n, grey, &look)) != T2S_OK) break;
        s = ev_render(g, &look, views, nv, size, 2, img, mask);
        ev_look_free(&look);
        float loss = NAN;
        if (s == T2S_OK) s = hist_loss(g, img, NULL, nv, size, target_hist, &loss);
        if (s != T2S_OK) break;
        add_num(out, grey ? "l_hist_before" : "l_hist", loss);
        if (!grey) add_num(out, "hue_outside", ev_hue_outside(img, mask, nv, size, target_hue));
    }
    free(cams), free(views), free(img), free(mask);
    return s;
}

static void normalise(float *v, uint32_t d)
{
    double n = 0;
    for (uint32_t k = 0; k < d; k++) n += (double)v[k] * v[k];
    const float inv = n > 0 ? (float)(1.0 / sqrt(n)) : 0;
    for (uint32_t k = 0; k < d; k++) v[k] *= inv;
}

static float dot(const float *a, const float *b, uint32_t d)
{
    double s = 0;
    for (uint32_t k = 0; k < d; k++) s += (double)a[k] * b[k];
    return (float)s;
}

/* CLIP score with the object's text and with its style prompt, and R-precision among the
 * distractors, on the pinned views rendered at CLIP's input size. */
static t2s_status clip_rows(gpu_ctx *g, t2s_clip_guide *clip, const ev_look *look, const t2s_render_view *views,
                            uint32_t nv, const t2s_gltf_node *nd, const char *style, cJSON *out)
{
    const uint32_t S = (uint32_t)clip->image_size, D = (uint32_t)clip->proj_dim;
    char prompts[64][160], text[400];
    const uint32_t np = t2s_eval_prompts(nd->t2s_class, style, prompts, 64);
    if (nd->t2s_text && *nd->t2s_text) snprintf(text, sizeof text, "%s", nd->t2s_text);
    else snprintf(text, sizeof text, "a %s", nd->t2s_class);
    float *img = malloc(sizeof(float) * 3 * S * S * nv), *emb = malloc(sizeof(float) * D * nv);
    float *temb = malloc(sizeof(float) * D * (np + 1));
    t2s_status s = img && emb && temb ? T2S_OK : T2S_NOMEM("malloc(CLIP rows)");
    if (s == T2S_OK) s = ev_render(g, look, views, nv, S, 2, img, NULL);
    if (s == T2S_OK) s = clip_gpu_encode_images(clip->model, img, nv, emb);
    if (s == T2S_OK) s = t2s_clip_guide_text(clip, text, temb + (size_t)D * np);
    for (uint32_t i = 0; s == T2S_OK && i < np; i++) s = t2s_clip_guide_text(clip, prompts[i], temb + (size_t)D * i);
    if (s == T2S_OK) {
        double ct = 0, cs = 0;
        for (uint32_t v = 0; v < nv; v++) {
            normalise(emb + (size_t)D * v, D);
            ct += dot(emb + (size_t)D * v, temb + (size_t)D * np, D);
            cs += dot(emb + (size_t)D * v, temb, D);
        }
        add_num(out, "clip_text", 100.0 * ct / nv);
        add_num(out, "clip_style", 100.0 * cs / nv);
        add_num(out, "r_precision", t2s_eval_r_precision(emb, nv, temb, np, D, 0));
        cJSON_AddNumberToObject(out, "r_precision_prompts", np);
    }
    free(img), free(emb), free(temb);
    return s;
}

t2s_status ev_object_metrics(gpu_ctx *g, t2s_clip_guide *clip, const t2s_gltf_scene *gs, uint32_t node, const char *style,
                             const t2s_eval_opts *o, const float *target_hist, const float *target_hue, cJSON *out)
{
    const t2s_gltf_node *nd = &gs->nodes[node];
    const uint32_t nv = o->views, size = o->size;
    const size_t px = (size_t)size * size;
    ev_look look, ids = {0};
    T2S_TRY(ev_look_of_nodes(gs, &node, 1, 0, &look));
    t2s_render_view *views = malloc(sizeof *views * nv);
    float *img = malloc(sizeof(float) * 3 * px * nv), *mask = malloc(sizeof(float) * px * nv);
    float *idimg = malloc(sizeof(float) * 3 * px * nv), *idmask = malloc(sizeof(float) * px * nv);
    t2s_status s = views && img && mask && idimg && idmask ? T2S_OK : T2S_NOMEM("malloc(object views)");
    if (s == T2S_OK) {
        ev_object_views(&look.mesh, nd->name, nv, views);
        s = ev_render(g, &look, views, nv, size, 2, img, mask);
    }
    float loss = NAN;
    if (s == T2S_OK) s = hist_loss(g, img, mask, nv, size, target_hist, &loss);
    if (s == T2S_OK) {
        add_num(out, "l_hist", loss);
        add_num(out, "hue_outside", ev_hue_outside(img, mask, nv, size, target_hue));
    }
    /* seams: the same views with one flat colour per chart, no supersampling, so the chart of
     * every pixel is known exactly; only textured objects have charts to show */
    if (s == T2S_OK && look.n_tex) {
        ids = look;
        ids.n_tex = 0;
        ids.col3 = malloc(sizeof(float) * 3 * (look.mesh.nv ? look.mesh.nv : 1));
        if (!ids.col3) s = T2S_NOMEM("malloc(chart colours)");
        for (uint32_t f = 0; s == T2S_OK && f < look.mesh.nf; f++) {
            uint32_t w[4];
            t2s_philox4x32(0xc4a27, look.chart[f], 3, w);
            for (int c = 0; c < 3; c++)
                for (int k = 0; k < 3; k++) ids.col3[3 * look.mesh.tri[3 * f + c] + k] = (float)(w[k] >> 8) / 16777216.0f;
        }
        if (s == T2S_OK) s = ev_render(g, &ids, views, nv, size, 1, idimg, idmask);
        if (s == T2S_OK) add_num(out, "seam_jump", ev_seam_jump(img, idimg, mask, nv, size));
        free(ids.col3);
    } else if (s == T2S_OK) {
        cJSON_AddNullToObject(out, "seam_jump"); /* vertex colours: no texture, no seams */
    }
    if (s == T2S_OK && clip) s = clip_rows(g, clip, &look, views, nv, nd, style, out);
    else if (s == T2S_OK) {
        cJSON_AddStringToObject(out, "clip_text", NO_WEIGHTS);
        cJSON_AddStringToObject(out, "clip_style", NO_WEIGHTS);
        cJSON_AddStringToObject(out, "r_precision", NO_WEIGHTS);
    }
    ev_look_free(&look);
    free(views), free(img), free(mask), free(idimg), free(idmask);
    return s;
}

/* The per-object metrics that the scene row reports as their mean over the objects. */
static const char *const object_means[] = {"seam_jump", "clip_text", "clip_style", "r_precision"};

void ev_scene_means(cJSON *doc)
{
    cJSON *scene = cJSON_GetObjectItemCaseSensitive(doc, "scene");
    const cJSON *objs = cJSON_GetObjectItemCaseSensitive(doc, "objects"), *o;
    for (size_t m = 0; m < sizeof object_means / sizeof object_means[0]; m++) {
        double sum = 0;
        int n = 0, words = 0;
        cJSON_ArrayForEach(o, objs) {
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, object_means[m]);
            if (cJSON_IsNumber(v)) sum += v->valuedouble, n++;
            else if (cJSON_IsString(v)) words = 1;
        }
        if (n) cJSON_AddNumberToObject(scene, object_means[m], sum / n);
        else if (words) cJSON_AddStringToObject(scene, object_means[m], NO_WEIGHTS);
        else cJSON_AddNullToObject(scene, object_means[m]);
    }
}

float t2s_eval_r_precision(const float *img, uint32_t n_img, const float *text, uint32_t n_text, uint32_t dim, uint32_t own)
{
    if (!n_img || own >= n_text) return NAN;
    uint32_t hits = 0;
    for (uint32_t i = 0; i < n_img; i++) {
        const float *e = img + (size_t)dim * i;
        double ni = 0;
        for (uint32_t k = 0; k < dim; k++) ni += (double)e[k] * e[k];
        double best_other = -INFINITY, mine = 0;
        for (uint32_t t = 0; t < n_text; t++) {
            const float *p = text + (size_t)dim * t;
            double nt = 0, d = 0;
            for (uint32_t k = 0; k < dim; k++) nt += (double)p[k] * p[k], d += (double)e[k] * p[k];
            const double c = ni > 0 && nt > 0 ? d / sqrt(ni * nt) : 0;
            if (t == own) mine = c;
            else if (c > best_other) best_other = c;
        }
        hits += mine > best_other; /* a tie is a miss */
    }
    return (float)hits / (float)n_img;
}

/* The fixed distractor lists (docs/eval.md): styles and classes common in the paper's scenes. */
static const char *const eval_styles[] = {"mid-century", "industrial", "scandinavian", "art deco", "rustic",
                                          "minimalist", "baroque", "bohemian"};
static const char *const eval_classes[] = {"bed", "chair", "table", "sofa", "lamp", "cabinet", "desk", "shelf",
                                           "armchair", "nightstand"};

uint32_t t2s_eval_prompts(const char *cls, const char *style, char (*prompts)[160], uint32_t cap)
{
    uint32_t n = 0;
    if (n < cap) snprintf(prompts[n++], 160, "a %s, %s style", cls, style);
    for (size_t i = 0; n < cap && i < sizeof eval_styles / sizeof eval_styles[0]; i++)
        if (strcmp(eval_styles[i], style)) snprintf(prompts[n++], 160, "a %s, %s style", cls, eval_styles[i]);
    for (size_t i = 0; n < cap && i < sizeof eval_classes / sizeof eval_classes[0]; i++)
        if (strcmp(eval_classes[i], cls)) snprintf(prompts[n++], 160, "a %s, %s style", eval_classes[i], style);
    return n;
}

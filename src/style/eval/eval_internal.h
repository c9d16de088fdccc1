/* The pieces of `eval` (eval.h) shared between its files: a render look of glTF nodes, the pinned
 * views, and the metric groups. */
#ifndef T2S_STYLE_EVAL_EVAL_INTERNAL_H
#define T2S_STYLE_EVAL_EVAL_INTERNAL_H

#include "io/gltf.h"
#include "render/render.h"
#include "style/eval/eval.h"
#include "style/services/hue.h"

/* Nodes of a loaded glb as one mesh with its look: linear vertex colours (COLOR_0 × base colour,
 * or 0.5 grey), per-face texture (-1: the colours), and the uv chart of every face. */
typedef struct ev_look {
    t2s_mesh mesh;
    float *col3;
    int32_t *face_tex;
    const t2s_image **tex;
    uint32_t n_tex;
    uint32_t *chart;      /* per face: faces sharing a vertex share a chart */
} ev_look;

t2s_status ev_look_of_nodes(const t2s_gltf_scene *gs, const uint32_t *nodes, uint32_t n, int grey, ev_look *out);
void ev_look_free(ev_look *l);
t2s_status ev_render(gpu_ctx *g, const ev_look *l, const t2s_render_view *views, uint32_t n, uint32_t size, uint32_t ss,
                     float *img, float *mask);
void ev_object_views(const t2s_mesh *m, const char *id, uint32_t n, t2s_render_view *views);

/* eval_metrics.c */
t2s_status ev_scene_metrics(gpu_ctx *g, const t2s_gltf_scene *gs, const uint32_t *nodes, uint32_t n,
                            const t2s_eval_opts *o, const float *target_hist, const float *target_hue, struct cJSON *out);
t2s_status ev_object_metrics(gpu_ctx *g, struct t2s_clip_guide *clip, const t2s_gltf_scene *gs, uint32_t node,
                             const char *style, const t2s_eval_opts *o, const float *target_hist,
                             const float *target_hue, struct cJSON *out);
/* scene.<m> for the per-object metrics: their mean over the objects */
void ev_scene_means(struct cJSON *doc);
/* seam visibility of renders img (n x 3 x size x size) given chart-id renders ids (same layout) */
float ev_seam_jump(const float *img, const float *ids, const float *mask, uint32_t n, uint32_t size);
float ev_hue_outside(const float *img, const float *mask, uint32_t n, uint32_t size, const float *target_hue);

#endif

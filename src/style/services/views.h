/* The views service: the cameras, backgrounds and prompts of the renders the stages train and
 * score with.
 *
 * Object views, of the per-object terms (stage 2's parts, stage 3's object terms, stage 4's detail),
 * after Text2Scene §3.5 and Text2Mesh: a camera on the hemisphere of radius 2 around the
 * object's unit box (elevation U(10°, 80°), azimuth N(front, (π/4)²)), a random background
 * (white, black, noise, checkerboard) and the prompt of its azimuth (front / side / back).
 * Every training step draws new views from (seed, stage, object, step), so a resumed run draws
 * the same ones; held-out views come from a stream that training never draws from. The fixed
 * mode (two sets drawn once and alternated) exists only to compare against. */
#ifndef T2S_STYLE_SERVICES_VIEWS_H
#define T2S_STYLE_SERVICES_VIEWS_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "io/scene.h"
#include "render/render.h"

struct stz_ctx;

enum { STZ_FIXED_SETS = 2 };

/* n object views from key (random backgrounds when random_bg); labels (t2s_view_label: the
 * prompt of each view) may be NULL. View i's camera does not depend on n. */
t2s_status stz_object_views(const t2s_scene_object *o, uint64_t key, uint32_t n, int random_bg,
                            t2s_render_view *views, int *labels);

typedef struct stz_view_stream {
    const t2s_scene_object *o;
    uint64_t key;     /* t2s_rng_key(seed, stage, object and round) */
    uint32_t per;     /* views per step */
    int fresh;        /* 1: new views every step; 0: STZ_FIXED_SETS sets drawn once */
} stz_view_stream;

/* View sets a fit needs for this stream: 1 (fresh) or STZ_FIXED_SETS. */
uint32_t stz_stream_sets(const stz_view_stream *vs);
/* The views of every set as the fit is created (n_sets * per views). */
t2s_status stz_stream_initial(const stz_view_stream *vs, t2s_render_view *views, int *labels);
/* The views and prompt labels of training step `step` (per of each), the set they belong to,
 * and the key of that step's crops and warps. */
t2s_status stz_stream_step(const stz_view_stream *vs, uint64_t step, t2s_render_view *views, int *labels,
                           uint32_t *set, uint64_t *aug_key);
/* Held-out views first .. first+per-1 (the same whatever the mode) and their augmentation key. */
t2s_status stz_stream_heldout(const stz_view_stream *vs, uint32_t first, t2s_render_view *views, int *labels,
                              uint64_t *aug_key);

/* Scene poses inside the room (the structure's bounds; the scene's without structure), white
 * background, drawn from key (services/scene_views.c). */
t2s_status stz_scene_views(struct stz_ctx *c, uint64_t key, uint32_t n, t2s_render_view *views);
/* The scene as one mesh to render from them: the objects split by part (gather rows = global
 * part index, object after object), then (when with_structure) every structure element baked
 * with its chosen material (services/room.h; fixed colours, rows after the parts). */
t2s_status stz_build_scene_mesh(struct stz_ctx *c, int with_structure, t2s_mesh *scene, uint32_t **idx,
                                uint32_t *n_parts, float **fixed, uint32_t *n_fixed);

/* The prompts of an object's terms; T is its text, or "a <class>" when it has none.
 * "a <class>" (part discovery judges the shape of the parts, not the styled text): */
void stz_prompt_class(const t2s_scene_object *o, char *buf, size_t size);
/* "T, <style> style" (the object as a whole): */
void stz_prompt_styled(const t2s_scene_object *o, const char *style, char *buf, size_t size);
/* "<front|side|back> view of T, <style> style" for view label `view` (t2s_view_label): */
void stz_prompt_view(const t2s_scene_object *o, const char *style, int view, char *buf, size_t size);

#endif

/* The views service's object views, view streams and prompts (services/views.h). */
#include "style/services/views.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "render/camera.h"
#include "style/services/util.h"

enum { STREAM_STEP = 0x53544550, STREAM_HELDOUT = 0x484f4c44, STREAM_AUG = 0x41554721 };

/* Random backgrounds per view (white, black, noise, checkerboard) for object renders. */
static void random_background(t2s_rng *r, t2s_render_view *v)
{
    switch (t2s_rng_below(r, 4)) {
    case 0: t2s_render_view_bg_solid(v, 1, 1, 1); break;
    case 1: t2s_render_view_bg_solid(v, 0, 0, 0); break;
    case 2: t2s_render_view_bg_noise(v, 0.5f, 0.25f, t2s_rng_u32(r)); break;
    default: {
        float a[3] = {0.9f, 0.9f, 0.9f}, b[3] = {0.1f, 0.1f, 0.1f};
        t2s_render_view_bg_checker(v, a, b, 8 + t2s_rng_below(r, 16));
    }
    }
}

t2s_status stz_object_views(const t2s_scene_object *o, uint64_t key, uint32_t n, int random_bg,
                            t2s_render_view *views, int *labels)
{
    float center[3], radius;
    stz_mesh_frame(&o->mesh, center, &radius);
    float lo[3], hi[3];
    t2s_mesh_bounds(&o->mesh, lo, hi);
    float side = 0;
    for (int k = 0; k < 3; k++) side = hi[k] - lo[k] > side ? hi[k] - lo[k] : side;
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    vo.radius = 2.0f * side; /* radius 2 for the object in its unit box */
    memcpy(vo.center, center, sizeof center);
    memcpy(vo.front, o->front, sizeof vo.front);
    t2s_camera *cams = malloc(n * sizeof *cams);
    if (!cams) return T2S_NOMEM("allocation");
    t2s_cameras_object(key, n, &vo, cams);
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(key, 0xb9, 0));
    for (uint32_t i = 0; i < n; i++) {
        t2s_render_view_from_camera(&cams[i], 1.0f, 0.05f * side, 10.0f * side, &views[i]);
        if (random_bg) random_background(&r, &views[i]);
        if (labels) labels[i] = (int)cams[i].label;
    }
    free(cams);
    return T2S_OK;
}

uint32_t stz_stream_sets(const stz_view_stream *vs) { return vs->fresh ? 1 : STZ_FIXED_SETS; }

t2s_status stz_stream_initial(const stz_view_stream *vs, t2s_render_view *views, int *labels)
{
    if (vs->fresh) {
        uint32_t set;
        uint64_t aug;
        return stz_stream_step(vs, 0, views, labels, &set, &aug);
    }
    return stz_object_views(vs->o, vs->key, STZ_FIXED_SETS * vs->per, 1, views, labels);
}

t2s_status stz_stream_step(const stz_view_stream *vs, uint64_t step, t2s_render_view *views, int *labels,
                           uint32_t *set, uint64_t *aug_key)
{
    *aug_key = t2s_rng_key(vs->key, STREAM_AUG, step);
    if (vs->fresh) {
        *set = 0;
        return stz_object_views(vs->o, t2s_rng_key(vs->key, STREAM_STEP, step), vs->per, 1, views, labels);
    }
    /* fixed: the same two sets, alternating */
    *set = (uint32_t)(step % STZ_FIXED_SETS);
    const uint32_t n = STZ_FIXED_SETS * vs->per;
    t2s_render_view *all = malloc(n * sizeof *all);
    int *lab = malloc(n * sizeof *lab);
    t2s_status s = all && lab ? stz_object_views(vs->o, vs->key, n, 1, all, lab) : T2S_NOMEM("allocation");
    if (s == T2S_OK) {
        memcpy(views, all + *set * vs->per, vs->per * sizeof *views);
        if (labels) memcpy(labels, lab + *set * vs->per, vs->per * sizeof *labels);
    }
    free(all), free(lab);
    return s;
}

t2s_status stz_stream_heldout(const stz_view_stream *vs, uint32_t first, t2s_render_view *views, int *labels,
                              uint64_t *aug_key)
{
    *aug_key = t2s_rng_key(vs->key, STREAM_HELDOUT + 1, first);
    /* one key per held-out view, so the set does not depend on how it is batched */
    for (uint32_t i = 0; i < vs->per; i++)
        T2S_TRY(stz_object_views(vs->o, t2s_rng_key(vs->key, STREAM_HELDOUT, first + i), 1, 1, &views[i],
                                 labels ? &labels[i] : NULL));
    return T2S_OK;
}

void stz_prompt_class(const t2s_scene_object *o, char *buf, size_t size) { snprintf(buf, size, "a %s", o->cls); }

void stz_prompt_styled(const t2s_scene_object *o, const char *style, char *buf, size_t size)
{
    if (o->text && *o->text) snprintf(buf, size, "%s, %s style", o->text, style);
    else snprintf(buf, size, "a %s, %s style", o->cls, style);
}

void stz_prompt_view(const t2s_scene_object *o, const char *style, int view, char *buf, size_t size)
{
    const char *name = t2s_view_label_name((t2s_view_label)view);
    if (o->text && *o->text) snprintf(buf, size, "%s view of %s, %s style", name, o->text, style);
    else snprintf(buf, size, "%s view of a %s, %s style", name, o->cls, style);
}

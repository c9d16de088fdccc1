/* The job service's context lifetime (job.h): the inputs of a job into its context, the key
 * that tells whether two runs are the same job, and the context's end. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/hash.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/services/room.h"
#include "style/stylize_internal.h"

uint64_t stz_hash_file(uint64_t h, const char *path)
{
    char *data;
    size_t n;
    if (t2s_read_file(path, &data, &n) != T2S_OK) { t2s_clear_error(); return t2s_hash64(h, path, strlen(path)); }
    h = t2s_hash64(h, data, n);
    free(data);
    return h;
}

uint64_t stz_clip_model_hash(struct t2s_clip_guide *clip) { return clip ? clip_gpu_model_hash(clip->model) : 0; }

uint64_t stz_inputs_hash(const stz_ctx *c, uint64_t clip_model_hash, const char *edits_json)
{
    uint64_t h = stz_hash_file(0, c->job->scene);
    for (uint32_t i = 0; i < c->scene.n_structure; i++) h = stz_hash_file(h, c->scene.structure[i].source);
    for (uint32_t i = 0; i < c->scene.n_objects; i++) h = stz_hash_file(h, c->scene.objects[i].source);
    h = stz_hash_file(h, c->job->target);
    h = t2s_hash64(h, c->job->style, strlen(c->job->style));
    /* the stage selection is no setting of the JSON (running more stages later is a continuation,
     * not a different job), and the output-only settings are zeroed (settings.def's RESUME column:
     * the output stage runs again on every resume) */
    char *json = t2s_settings_resume_json(c->S);
    h = t2s_hash64(h, json, strlen(json));
    free(json);
    h = t2s_hash64(h, clip_model_hash ? "clip" : "noclip", clip_model_hash ? 4 : 6);
    /* another model, or the same one with fp16 weights, gives other numbers */
    if (clip_model_hash) h = t2s_hash64(h, &clip_model_hash, sizeof clip_model_hash);
    if (c->job->materials_dir && t2s_mat_user_hash(c->job->materials_dir, &h) != T2S_OK) /* the library reports why */
        t2s_clear_error(), h = t2s_hash64(h, c->job->materials_dir, strlen(c->job->materials_dir));
    if (edits_json) h = t2s_hash64(h, edits_json, strlen(edits_json)); /* an edited scene is another job */
    return h;
}

void stz_device_identity(const stz_ctx *c, char *buf, size_t size)
{
    const gpu_profile *p = gpu_get_profile(c->gpu);
    snprintf(buf, size, "%s, %u-lane subgroups", p->device_name, p->subgroup_size);
}

int stz_ckpt_other_device(const stz_ctx *c, char *made_on, size_t made_on_size, char *here, size_t here_size)
{
    stz_device_identity(c, here, here_size);
    const t2s_ckpt_entry *e = t2s_ckpt_get(&c->ckpt, "inputs.device");
    made_on[0] = 0;
    if (!e || (e->size == strlen(here) && !memcmp(e->data, here, e->size))) return 0;
    snprintf(made_on, made_on_size, "%.*s", (int)(e->size < made_on_size ? e->size : made_on_size - 1),
             (const char *)e->data);
    return 1;
}

t2s_status stz_validate_scene(const stz_ctx *c)
{
    const t2s_scene *s = &c->scene;
    if (s->n_objects == 0) return t2s_fail(T2S_E_INPUT, "%s: the scene has no objects to stylize", c->job->scene);
    for (uint32_t i = 0; i < s->n_objects; i++) {
        const t2s_scene_object *o = &s->objects[i];
        if (!o->cls || !*o->cls)
            return t2s_fail(T2S_E_INPUT, "%s: object '%s' has no class label", c->job->scene, o->id);
        T2S_TRY(t2s_mesh_validate(&o->mesh, o->source));
    }
    for (uint32_t i = 0; i < s->n_structure; i++) T2S_TRY(t2s_mesh_validate(&s->structure[i].mesh, s->structure[i].source));
    return T2S_OK;
}

t2s_status stz_alloc_state(stz_ctx *c)
{
    c->objects = calloc(c->scene.n_objects ? c->scene.n_objects : 1, sizeof *c->objects);
    c->structure = calloc(c->scene.n_structure ? c->scene.n_structure : 1, sizeof *c->structure);
    if (!c->objects || !c->structure) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < c->scene.n_objects; i++)
        c->objects[i].hist_before = c->objects[i].hist_after = c->objects[i].hue_outside = c->objects[i].chromatic = -1;
    return T2S_OK;
}

/* The target's colour histogram, once per job (256² is plenty for a colour distribution). */
t2s_status stz_target_histogram(stz_ctx *c)
{
    enum { N = 256 };
    t2s_image small;
    T2S_TRY(t2s_image_resize(&c->target, N, N, &small));
    float *planar = malloc(sizeof(float) * 3 * N * N);
    c->target_hist = malloc(sizeof(float) * T2S_HIST_SIZE);
    if (!planar || !c->target_hist) { free(planar); t2s_image_free(&small); return T2S_NOMEM("allocation"); }
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++)
            for (int k = 0; k < 3; k++) planar[(k * N + y) * N + x] = small.px[4 * (y * N + x) + k];
    t2s_hist_desc d = {.batch = 1, .width = N, .height = N, .pooled = 1};
    t2s_status s = t2s_hist_compute(c->gpu, &d, planar, NULL, c->target_hist);
    free(planar);
    t2s_image_free(&small);
    return s;
}

void stz_ctx_free(stz_ctx *c)
{
    free(c->target_hist);
    for (uint32_t i = 0; c->objects && i < c->scene.n_objects; i++) {
        free(c->objects[i].part_of_face);
        free(c->objects[i].part_color);
        t2s_mesh_free(&c->objects[i].detail);
        t2s_mesh_free(&c->objects[i].rest);
        free(c->objects[i].placements);
    }
    free(c->objects);
    stz_room_free(c);
    free(c->structure);
    t2s_scene_free(&c->scene);
    t2s_image_free(&c->target);
    t2s_ckpt_free(&c->ckpt);
    t2s_runlog_close(&c->log);
    stz_outputs_discard(c); /* a job that did not finish leaves no finished-looking file */
    stz_job_detach(c);
}

t2s_status stz_ctx_inputs(stz_ctx *c)
{
    T2S_TRY(stz_validate_scene(c));
    T2S_TRY(t2s_image_load(c->job->target, &c->target));
    t2s_image_to_srgb(&c->target);
    T2S_TRY(stz_target_histogram(c));
    return stz_alloc_state(c);
}

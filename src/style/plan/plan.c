/* The plan: each stage's work counts, from what the stage allocates and dispatches, times the
 * fitted coefficients of plan_model.def (plan.h). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/materials/materials.h"
#include "style/plan/plan.h"
#include "style/services/room.h"
#include "style/stages/stage_base.h"

typedef struct mem_row { double c[T2S_PLAN_MEM_TERMS]; } mem_row;
typedef struct time_row { double d[T2S_PLAN_DEV_TERMS], h; } time_row;

static const mem_row mem_model[T2S_N_STAGES] = {
#define T2S_PLAN_MEM(id, c0, c1, c2, c3, c4) [T2S_STAGE_I_##id] = {{c0, c1, c2, c3, c4}},
#include "style/plan/plan_model.def"
#undef T2S_PLAN_MEM
};
static const time_row time_model[T2S_N_STAGES] = {
#define T2S_PLAN_TIME(id, d0, d1, d2, d3, d4, h) [T2S_STAGE_I_##id] = {{d0, d1, d2, d3, d4}, h},
#include "style/plan/plan_model.def"
#undef T2S_PLAN_TIME
};

/* The structure groups stage 1 gives one material each (stage_structure_setup.c's grouping:
 * the manifest group, else the class; every element alone under structure.per_element). */
static uint32_t structure_groups(const t2s_scene *sc, const t2s_settings *S)
{
    if (S->structure_per_element) return sc->n_structure;
    uint32_t n = 0;
    for (uint32_t i = 0; i < sc->n_structure; i++) {
        const char *gi = sc->structure[i].group ? sc->structure[i].group : t2s_structure_class_name(sc->structure[i].cls);
        int seen = 0;
        for (uint32_t j = 0; j < i && !seen; j++) {
            const char *gj = sc->structure[j].group ? sc->structure[j].group : t2s_structure_class_name(sc->structure[j].cls);
            seen = !strcmp(gi, gj);
        }
        n += !seen;
    }
    return n;
}

/* The candidates a group scores where structure.candidates is 0 (the whole built-in library, as
 * t2s_matlib_create enumerates it: every family × variant × tint; a class scores the families that
 * suit it, about half of them: the plan does not tell the classes apart) */
#define PLAN_LIBRARY_CANDIDATES (0.5 * T2S_MAT_FAMILIES * T2S_MAT_VARIANTS * T2S_MAT_TINTS)

void t2s_plan_make(gpu_ctx *g, const t2s_scene *sc, const t2s_settings *S, uint32_t clip_image_size, t2s_plan *p)
{
    memset(p, 0, sizeof *p);
    const gpu_profile *prof = gpu_get_profile(g);
    snprintf(p->device, sizeof p->device, "%s", prof->device_name);
    p->resident_bytes = (double)gpu_bytes_in_use(g);
    p->n_objects = sc->n_objects, p->n_structure = sc->n_structure;
    double f_struct = 0, f_obj = 0, f_max = 0;
    /* the room is rendered as its bake meshes (services/room.c), whose faces grow with its area */
    for (uint32_t i = 0; i < sc->n_structure; i++) f_struct += stz_structure_bake_faces(&sc->structure[i].mesh, S->structure_size);
    for (uint32_t i = 0; i < sc->n_objects; i++) {
        double f = sc->objects[i].mesh.nf;
        f_obj += f;
        if (f > f_max) f_max = f;
    }
    p->faces_objects = (uint64_t)f_obj, p->faces_max_object = (uint64_t)f_max;
    p->faces_scene = (uint64_t)(f_obj + f_struct);
    const double N = sc->n_objects, F = f_obj + f_struct;
    const int clip = clip_image_size > 0;
#define SIZE2(v) (clip ? (double)clip_image_size * clip_image_size : (double)(v) * (v))

    /* stage 1: the bare room rendered from structure.poses poses for every candidate of every
     * group (render buffers of poses·size² pixels; the scene's faces uploaded once) */
    t2s_plan_stage *st = &p->stage[T2S_STAGE_I_STRUCTURE];
    st->runs = !!(S->stages_mask & T2S_STAGE_STRUCTURE);
    {
        const double cand = S->structure_candidates ? S->structure_candidates : PLAN_LIBRARY_CANDIDATES;
        const double px = (double)S->structure_poses * SIZE2(S->structure_size); /* CLIP's size with CLIP */
        const double groups = structure_groups(sc, S);
        st->m[1] = f_struct, st->m[2] = px;
        st->t[1] = groups * cand * px, st->t[2] = groups * cand * S->structure_poses * f_struct;
        st->t[4] = clip && S->structure_clip_weight > 0 ? groups * cand * px : 0; /* every score encodes its renders */
    }
    /* stage 2: each object's over-segmentation on the host; with CLIP then, per object and round,
     * parts.iterations steps of parts.views renders (one object's geometry and one fit's buffers
     * at a time); without CLIP the segments merge by geometry, on the host too (stage_parts.c) */
    st = &p->stage[T2S_STAGE_I_PARTS];
    st->runs = !!(S->stages_mask & T2S_STAGE_PARTS);
    if (clip) {
        const double px = (double)S->parts.views * SIZE2(S->parts.size), steps = (double)S->parts_max_rounds * S->parts.iterations;
        st->m[1] = f_max, st->m[2] = px;
        st->t[1] = N * steps * px, st->t[2] = steps * f_obj;
        st->t[3] = N * steps; /* each object's step is its own submit and wait */
    }
    st->h = f_obj * (S->segment_levels > 0 ? S->segment_levels : 1);
    /* stage 3: the scene mesh and every object alone resident at once, each with its own fit
     * (base.object_views renders and the buffers every fit has), plus the scene's
     * ceil(base.scene_poses / base.views) view sets. Every step also draws, uploads and dispatches
     * each object's views on its own (t3: object-steps), and each object is evaluated alone with its
     * own submit and wait before and after the steps (its held-out L_hist) and, without CLIP, for
     * each of the palette's starting deals (stage_base.c: object_hists, palette_start): object-steps
     * too, whose pixels and faces are in t1 and t2 */
    st = &p->stage[T2S_STAGE_I_BASE];
    st->runs = !!(S->stages_mask & T2S_STAGE_BASE);
    {
        const int object_terms = (clip && S->base_object_clip_weight > 0) || S->base_object_hist_weight > 0;
        const double s2 = SIZE2(S->base.size), per = S->base.views;
        const double sets = ceil((double)S->scene_poses / per), oviews = object_terms ? S->base_object_views : 0;
        const double heldout = stz_base_heldout_views(S->heldout_views);
        const double evals = !object_terms ? 0 : 2 * ceil(heldout / oviews) +
                             (clip ? 0 : STZ_BASE_PALETTE_DRAWS * ceil((double)STZ_BASE_PALETTE_SEARCH_VIEWS / oviews));
        st->m[1] = F + (object_terms ? f_obj : 0), st->m[2] = N * oviews * s2, st->m[3] = sets * per * s2;
        st->m[4] = object_terms ? N : 0; /* each object's fit: its histogram plan and loss buffers, whatever the size */
        st->t[1] = (S->base.iterations * (per + N * oviews) + N * evals * oviews) * s2;
        st->t[2] = S->base.iterations * (per * F + oviews * f_obj) + evals * oviews * f_obj;
        st->t[3] = object_terms ? N * (S->base.iterations + evals) : 0;
        /* CLIP encodes the scene's views (λ3) and each object's (λ2) every step */
        st->t[4] = clip ? S->base.iterations * ((S->base_scene_clip_weight > 0 ? per : 0) +
                                                (S->base_object_clip_weight > 0 ? N * oviews : 0)) * s2
                        : 0;
    }
    /* stage 4: per object, the LNSF on its subdivided mesh (detail.subdivide_faces) trained on
     * detail.views renders (CLIP's size when CLIP has no crops, stage_detail.c); with CLIP each render
     * and its detail.crops crops are CLIP's images (m4: CLIP's activations, t4: its passes, both in
     * CLIP-image pixels); t3: what each object costs whatever its steps (its fit, its held-out
     * evaluations before and after); its subdivision and eigenfunctions on the host */
    st = &p->stage[T2S_STAGE_I_DETAIL];
    st->runs = (S->stages_mask & T2S_STAGE_DETAIL) && (clip || S->detail_without_clip);
    {
        const double crops = clip ? S->detail_crops : 0, size = clip && !crops ? (double)clip_image_size : (double)S->detail.size;
        const double px = S->detail.views * size * size;
        const double clip_px = clip ? S->detail.views * (1 + crops) * (double)clip_image_size * clip_image_size : 0;
        /* an object with detail.subdivide_faces faces or more keeps its own (geom/subdivide.h) */
        double sub_max = 0, sub_sum = 0;
        for (uint32_t i = 0; i < sc->n_objects; i++) {
            const double f = sc->objects[i].mesh.nf, sub = f > S->subdivide_faces ? f : S->subdivide_faces;
            sub_sum += sub;
            if (sub > sub_max) sub_max = sub;
        }
        st->m[1] = sub_max, st->m[2] = px, st->m[3] = sub_max * S->eigen_count, st->m[4] = clip_px;
        st->t[1] = N * S->detail.iterations * px, st->t[2] = S->detail.iterations * sub_sum;
        st->t[3] = N, st->t[4] = N * S->detail.iterations * clip_px;
        st->h = sub_sum * S->eigen_count;
    }
    /* stage 5: each object's texture baked at output.texture_size² (one at a time), the scene's
     * stills before and after; the uv atlas of every object on the host */
    st = &p->stage[T2S_STAGE_I_OUTPUT];
    st->runs = 1;
    {
        const int texture = !strcmp(S->export_mode, "texture");
        const double tex = texture ? (double)S->texture_size * S->texture_size : 0;
        st->m[1] = F, st->m[2] = tex, st->m[3] = f_max;
        st->t[1] = N * tex, st->t[2] = F;
        st->h = texture ? f_obj : 0;
    }
#undef SIZE2
    p->peak_bytes = p->resident_bytes;
    for (int i = 0; i < T2S_N_STAGES; i++) {
        st = &p->stage[i];
        st->m[0] = 1, st->t[0] = 1;
        st->seconds = -1;
        for (int k = 0; k < T2S_PLAN_MEM_TERMS; k++) st->fitted |= mem_model[i].c[k] != 0;
        if (!st->runs) continue;
        double b = 0;
        for (int k = 0; k < T2S_PLAN_MEM_TERMS; k++) b += mem_model[i].c[k] * st->m[k];
        st->bytes = p->resident_bytes + (b > 0 ? b : 0);
        if (st->bytes > p->peak_bytes) p->peak_bytes = st->bytes;
    }
    p->seconds = -1;
    p->max_binding_bytes = (double)prof->max_storage_range;
    if (S->plan_heap_mib > 0) {
        p->heap_bytes = S->plan_heap_mib * 1048576.0;
        p->heap_from_setting = 1;
    } else {
        for (uint32_t h = 0; h < prof->heap_count && h < 16; h++)
            if (prof->heap_device_local[h]) p->heap_bytes += (double)prof->heap_bytes[h];
    }
}

void t2s_plan_add_times(t2s_plan *p, const t2s_plan_calib *cal)
{
    p->calib = *cal;
    p->calibrated = 1;
    p->seconds = p->idle_seconds = 0;
    for (int i = 0; i < T2S_N_STAGES; i++) {
        t2s_plan_stage *st = &p->stage[i];
        if (!st->runs) { st->seconds = st->idle_seconds = 0; continue; }
        double d = 0;
        for (int k = 0; k < T2S_PLAN_DEV_TERMS; k++) d += time_model[i].d[k] * st->t[k];
        const double device = cal->device_ratio * d, host = cal->host_ratio * time_model[i].h * st->h;
        st->seconds = cal->device_load * device + cal->host_load * host;
        st->idle_seconds = device + host;
        if (st->seconds < 0) st->seconds = 0;
        if (st->idle_seconds < 0) st->idle_seconds = 0;
        p->seconds += st->seconds;
        p->idle_seconds += st->idle_seconds;
    }
}

int t2s_plan_over_heap(const t2s_plan *p, char *msg, size_t n)
{
    if (p->heap_bytes <= 0 || p->peak_bytes <= p->heap_bytes) return 0;
    int worst = 0;
    for (int i = 1; i < T2S_N_STAGES; i++)
        if (p->stage[i].bytes > p->stage[worst].bytes) worst = i;
    snprintf(msg, n,
             "the run would need about %.0f MiB of device memory (the %s stage), more than the %.0f MiB %s; "
             "lower the sizes, views or object count, or set plan.refuse false to try anyway (docs/plan.md)",
             p->peak_bytes / 1048576.0, t2s_stage_name(worst), p->heap_bytes / 1048576.0,
             p->heap_from_setting ? "plan.heap_mib allows" : "the device has");
    return 1;
}

char *t2s_plan_table(const t2s_plan *p, const char *title)
{
    size_t cap = 4096, n = 0;
    char *out = malloc(cap);
    if (!out) return NULL;
#define PUT(...) (n += (size_t)snprintf(out + n, n < cap ? cap - n : 0, __VA_ARGS__))
    PUT("plan for %s on %s: %u objects, %llu faces (objects %llu, largest %llu)\n", title, p->device, p->n_objects,
        (unsigned long long)p->faces_scene, (unsigned long long)p->faces_objects, (unsigned long long)p->faces_max_object);
    PUT("  %-10s %14s %12s\n", "stage", "peak MiB", "seconds");
    for (int i = 0; i < T2S_N_STAGES; i++) {
        const t2s_plan_stage *st = &p->stage[i];
        if (!st->runs) { PUT("  %-10s %14s %12s\n", t2s_stage_name(i), "-", "not run"); continue; }
        if (!st->fitted) { PUT("  %-10s %14s %12s  (no measured runs to fit: unknown)\n", t2s_stage_name(i), "?", "?"); continue; }
        char sec[32];
        if (p->calibrated) snprintf(sec, sizeof sec, "%.1f", st->seconds);
        else snprintf(sec, sizeof sec, "?");
        PUT("  %-10s %14.1f %12s\n", t2s_stage_name(i), st->bytes / 1048576.0, sec);
    }
    char sec[32];
    if (p->calibrated) snprintf(sec, sizeof sec, "%.1f", p->seconds);
    else snprintf(sec, sizeof sec, "?");
    PUT("  %-10s %14.1f %12s\n", "run", p->peak_bytes / 1048576.0, sec);
    for (int i = 0; i < T2S_N_STAGES; i++)
        if (p->stage[i].runs && !p->stage[i].fitted) {
            PUT("  (the run's figures leave out the stages marked unknown)\n");
            break;
        }
    PUT("device memory: %.0f MiB %s (largest binding %.0f MiB); %s\n", p->heap_bytes / 1048576.0,
        p->heap_from_setting ? "(plan.heap_mib)" : "device-local", p->max_binding_bytes / 1048576.0,
        p->heap_bytes > 0 && p->peak_bytes > p->heap_bytes ? "the run does NOT fit" : "the run fits");
    if (p->calibrated)
    {
        PUT("calibration: device %.3f s, host %.3f s (%.2fx, %.2fx the fitted machine, idle)%s\n", p->calib.device_s,
            p->calib.host_s, p->calib.device_ratio, p->calib.host_ratio, p->calib.from_cache ? ", cached" : ", measured now");
        if (p->calib.cpu_share < 0.9)
            PUT("load: a run gets about %.0f %% of the CPUs now, and the times assume it stays so (x%.1f)\n",
                100 * p->calib.cpu_share, p->calib.host_load);
    }
#undef PUT
    if (n >= cap) { /* the table is a few lines: a larger buffer always holds it */
        free(out);
        return NULL;
    }
    return out;
}

/* seconds and idle_seconds, null where the plan has no calibration */
static void add_seconds(cJSON *o, int calibrated, double seconds, double idle_seconds)
{
    if (calibrated) {
        cJSON_AddNumberToObject(o, "seconds", seconds);
        cJSON_AddNumberToObject(o, "idle_seconds", idle_seconds);
    } else {
        cJSON_AddNullToObject(o, "seconds");
        cJSON_AddNullToObject(o, "idle_seconds");
    }
}

char *t2s_plan_json(const t2s_plan *p)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "device", p->device);
    cJSON_AddNumberToObject(root, "objects", p->n_objects);
    cJSON_AddNumberToObject(root, "faces", (double)p->faces_scene);
    cJSON_AddNumberToObject(root, "faces_objects", (double)p->faces_objects);
    cJSON_AddNumberToObject(root, "faces_largest_object", (double)p->faces_max_object);
    cJSON_AddNumberToObject(root, "resident_bytes", p->resident_bytes);
    cJSON *stages = cJSON_AddArrayToObject(root, "stages");
    for (int i = 0; i < T2S_N_STAGES; i++) {
        const t2s_plan_stage *st = &p->stage[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "stage", t2s_stage_name(i));
        cJSON_AddBoolToObject(o, "runs", st->runs);
        cJSON_AddBoolToObject(o, "fitted", st->fitted);
        cJSON_AddNumberToObject(o, "peak_bytes", st->runs ? st->bytes : 0);
        add_seconds(o, p->calibrated, st->seconds, st->idle_seconds);
        /* the work counts, for tools/plan_fit.py */
        cJSON_AddItemToObject(o, "mem_terms", cJSON_CreateDoubleArray(st->m, T2S_PLAN_MEM_TERMS));
        cJSON_AddItemToObject(o, "device_terms", cJSON_CreateDoubleArray(st->t, T2S_PLAN_DEV_TERMS));
        cJSON_AddNumberToObject(o, "host_term", st->h);
        cJSON_AddItemToArray(stages, o);
    }
    cJSON_AddNumberToObject(root, "peak_bytes", p->peak_bytes);
    add_seconds(root, p->calibrated, p->seconds, p->idle_seconds);
    cJSON_AddNumberToObject(root, "heap_bytes", p->heap_bytes);
    cJSON_AddBoolToObject(root, "heap_from_setting", p->heap_from_setting);
    cJSON_AddNumberToObject(root, "max_binding_bytes", p->max_binding_bytes);
    cJSON_AddBoolToObject(root, "fits", !(p->heap_bytes > 0 && p->peak_bytes > p->heap_bytes));
    if (p->calibrated) {
        cJSON *c = cJSON_AddObjectToObject(root, "calibration");
        cJSON_AddNumberToObject(c, "device_seconds", p->calib.device_s);
        cJSON_AddNumberToObject(c, "host_seconds", p->calib.host_s);
        cJSON_AddNumberToObject(c, "device_ratio", p->calib.device_ratio);
        cJSON_AddNumberToObject(c, "host_ratio", p->calib.host_ratio);
        cJSON_AddNumberToObject(c, "cpu_share", p->calib.cpu_share);
        cJSON_AddNumberToObject(c, "calibration_cpu_share", p->calib.calib_cpu_share);
        cJSON_AddNumberToObject(c, "device_load", p->calib.device_load);
        cJSON_AddNumberToObject(c, "host_load", p->calib.host_load);
        cJSON_AddBoolToObject(c, "cached", p->calib.from_cache);
        cJSON_AddStringToObject(c, "file", p->calib.path);
    }
    char *s = cJSON_Print(root);
    cJSON_Delete(root);
    return s;
}

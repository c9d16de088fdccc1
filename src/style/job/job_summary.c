/* The job service's summary.json (job.h): what a finished run reports, written last. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/build_info.h"

#include "core/fs.h"
#include "style/loss/clip_guide.h"
#include "style/services/room.h"
#include "style/stylize_internal.h"

t2s_status stz_write_summary(stz_ctx *c, cJSON *extra)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "scene", c->scene.name);
    cJSON_AddStringToObject(root, "style", c->job->style);
    cJSON_AddStringToObject(root, "device", gpu_get_profile(c->gpu)->device_name);
    /* the model the results were made with (an edit restores them without loading it) */
    cJSON_AddBoolToObject(root, "clip", c->clip_model_hash != 0);
    cJSON_AddBoolToObject(root, "detail_ran", (c->S->stages_mask & T2S_STAGE_DETAIL) && (c->clip_model_hash || c->S->detail_without_clip));
    cJSON_AddBoolToObject(root, "clip_fp16", c->clip && clip_gpu_fp16(c->clip->model));
    cJSON_AddNumberToObject(root, "seed", (double)c->S->seed);
    char key[17];
    snprintf(key, sizeof key, "%016llx", (unsigned long long)c->inputs_hash);
    cJSON_AddStringToObject(root, "resume_key", key); /* batch skips a finished job only when it matches */
    cJSON *st = cJSON_AddObjectToObject(root, "seconds");
    for (int i = 0; i < T2S_N_STAGES; i++) cJSON_AddNumberToObject(st, t2s_stage_name(i), c->result->stage_seconds[i]);
    cJSON_AddNumberToObject(st, "total", c->result->seconds);
    cJSON *losses = cJSON_AddObjectToObject(root, "losses");
    cJSON_AddNumberToObject(losses, "hist_before", c->result->hist_before);
    cJSON_AddNumberToObject(losses, "hist_after", c->result->hist_after);
    if (c->result->base_loss >= 0) cJSON_AddNumberToObject(losses, "base_final", c->result->base_loss);
    cJSON *parts = cJSON_AddArrayToObject(losses, "parts_rounds");
    for (uint32_t i = 0; i < c->scene.n_objects; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", c->scene.objects[i].id);
        cJSON *counts = cJSON_AddArrayToObject(o, "segments");
        for (int r = 0; r <= c->objects[i].rounds && r < STZ_MAX_ROUNDS; r++)
            cJSON_AddItemToArray(counts, cJSON_CreateNumber(c->objects[i].round_counts[r]));
        cJSON_AddItemToArray(parts, o);
    }
    cJSON *objs = cJSON_AddArrayToObject(losses, "objects");
    for (uint32_t i = 0; i < c->scene.n_objects; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", c->scene.objects[i].id);
        cJSON_AddNumberToObject(o, "parts", c->objects[i].n_parts);
        const stz_object *so = &c->objects[i];
        if (so->detail_done) cJSON_AddNumberToObject(o, "detail_loss", so->detail_loss);
        if (so->hist_before >= 0) { /* the object alone against the target: its pull toward the palette */
            cJSON_AddNumberToObject(o, "hist_before", so->hist_before);
            cJSON_AddNumberToObject(o, "hist_after", so->hist_after);
        }
        if (so->hue_outside >= 0) {
            cJSON_AddNumberToObject(o, "hue_outside_target", so->hue_outside);
            cJSON_AddNumberToObject(o, "chromatic_share", so->chromatic);
        }
        const stz_generalisation *gens[2] = {&so->parts_gen, &so->detail_gen};
        static const char *gen_names[2] = {"parts_views", "detail_views"};
        for (int g = 0; g < 2; g++) {
            if (!gens[g]->done) continue;
            cJSON *v = cJSON_AddObjectToObject(o, gen_names[g]);
            cJSON_AddNumberToObject(v, "train_before", gens[g]->train_before);
            cJSON_AddNumberToObject(v, "train_after", gens[g]->train_after);
            cJSON_AddNumberToObject(v, "heldout_before", gens[g]->heldout_before);
            cJSON_AddNumberToObject(v, "heldout_after", gens[g]->heldout_after);
        }
        if (so->tex.done) { /* how the textured export wrote it (services/texture.h) */
            cJSON *x = cJSON_AddObjectToObject(o, "export");
            cJSON_AddStringToObject(x, "topology", "original");
            if (so->tex.materials[0]) { /* output.pbr */
                cJSON_AddBoolToObject(x, "normal_map", so->tex.normal_map);
                if (so->tex.mr_map) cJSON_AddStringToObject(x, "roughness", "map");
                else cJSON_AddNumberToObject(x, "roughness", so->tex.roughness);
                if (!so->tex.mr_map) cJSON_AddNumberToObject(x, "metallic", so->tex.metallic);
                cJSON_AddStringToObject(x, "materials", so->tex.materials);
            }
            cJSON_AddNumberToObject(x, "faces", so->tex.faces);
            cJSON_AddStringToObject(x, "uv", so->tex.from_file ? "file" : "atlas");
            cJSON_AddNumberToObject(x, "charts", so->tex.charts);
            cJSON_AddNumberToObject(x, "texel_density_spread", so->tex.density_spread);
            cJSON_AddNumberToObject(x, "wasted_texture_share", so->tex.wasted_share);
            cJSON_AddNumberToObject(x, "seconds", so->tex.seconds);
        }
        cJSON_AddItemToArray(objs, o);
    }
    {
        cJSON *x = cJSON_AddObjectToObject(root, "export");
        cJSON_AddStringToObject(x, "mode", c->S->export_mode);
        if (!strcmp(c->S->export_mode, "texture")) cJSON_AddNumberToObject(x, "texture_size", c->S->texture_size);
        cJSON_AddNumberToObject(x, "scene_mb", (double)c->scene_bytes / 1e6);
        cJSON_AddNumberToObject(x, "seconds", c->export_seconds);
    }
    cJSON *structure = cJSON_AddArrayToObject(root, "structure");
    for (uint32_t i = 0; c->structure && i < c->scene.n_structure; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "element", c->scene.structure[i].name);
        cJSON_AddStringToObject(o, "class", t2s_structure_class_name(c->scene.structure[i].cls));
        cJSON_AddStringToObject(o, "group", stz_structure_group(c, i));
        cJSON_AddStringToObject(o, "material", c->structure[i].name);
        cJSON_AddStringToObject(o, "family", stz_material_family(c, c->structure[i].material));
        cJSON_AddNumberToObject(o, "score", c->structure[i].score);
        /* the region term of the pick; null when not measured (structure.region_weight 0, or no
         * scoring pose saw the group, or stage 1 did not run) */
        if (isfinite(c->structure[i].region_loss)) cJSON_AddNumberToObject(o, "region_loss", c->structure[i].region_loss);
        else cJSON_AddNullToObject(o, "region_loss");
        cJSON_AddStringToObject(o, "scored_by", c->structure[i].band_scored ? "band" : "renders");
        cJSON_AddItemToArray(structure, o);
    }
    cJSON_AddNumberToObject(root, "peak_device_bytes", (double)c->result->peak_device_bytes);
    cJSON *stage_peaks = cJSON_AddObjectToObject(root, "peak_device_bytes_by_stage");
    for (int i = 0; i < T2S_N_STAGES; i++)
        cJSON_AddNumberToObject(stage_peaks, t2s_stage_name(i), (double)c->result->stage_peak_bytes[i]);
    char *settings = t2s_settings_to_json(c->S);
    cJSON_AddItemToObject(root, "settings", cJSON_Parse(settings));
    free(settings);
    if (extra) cJSON_AddItemToObject(root, "edit", extra);
    /* what the glb carries (asset.extras), and what changes from run to run and so stays out of it */
    char *prov = stz_provenance_json(c);
    cJSON_AddItemToObject(root, "provenance", prov ? cJSON_Parse(prov) : cJSON_CreateNull());
    free(prov);
    cJSON *build = cJSON_AddObjectToObject(root, "build");
    cJSON_AddStringToObject(build, "git", T2S_GIT_REVISION);
    char date[32] = "unknown", host[256] = "unknown";
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm)) strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &tm);
    if (gethostname(host, sizeof host - 1) != 0) snprintf(host, sizeof host, "unknown");
    host[sizeof host - 1] = 0;
    cJSON_AddStringToObject(build, "date", date);
    cJSON_AddStringToObject(build, "host", host);
    t2s_status s = stz_output_json(c, "summary.json", root);
    cJSON_Delete(root);
    if (s == T2S_OK) s = stz_outputs_publish(c); /* the outputs in the order they were made, this one last */
    return s;
}

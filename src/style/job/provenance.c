/* The job service's provenance record (job.h): how a run's outputs were made, written into the
 * asset.extras of every exported glb. Only what the same inputs reproduce goes in (no date, no
 * host, no build revision: summary.json has those), so a rerun or a resumed run still writes the
 * same bytes. Hashes are t2s_hash64 (xxHash3) of the file contents, 16 hex digits.
 * An edit run writes the record of the run it edits (the same inputs): an edit that changes nothing
 * of an object writes that object's glb to the byte, and its edits are in summary.json's "edit". */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/hash.h"
#include "style/materials/materials.h"
#include "style/stylize_internal.h"

uint64_t stz_scene_files_hash(const stz_ctx *c)
{
    uint64_t h = stz_hash_file(0, c->job->scene);
    for (uint32_t i = 0; i < c->scene.n_structure; i++) h = stz_hash_file(h, c->scene.structure[i].source);
    for (uint32_t i = 0; i < c->scene.n_objects; i++) h = stz_hash_file(h, c->scene.objects[i].source);
    return h;
}

static void add_hex(cJSON *o, const char *key, uint64_t h)
{
    char hex[17];
    snprintf(hex, sizeof hex, "%016llx", (unsigned long long)h);
    cJSON_AddStringToObject(o, key, hex);
}

char *stz_provenance_json(const stz_ctx *c)
{
    cJSON *p = cJSON_CreateObject();
    if (!p) return NULL;
    cJSON_AddNumberToObject(p, "t2s_provenance", 1); /* the record's schema version */
    cJSON_AddStringToObject(p, "tool", "text2scene");
    cJSON_AddStringToObject(p, "version", T2S_VERSION);
    cJSON_AddStringToObject(p, "preset", c->S->preset);
    char *settings = t2s_settings_to_json(c->S);
    if (settings) add_hex(p, "settings_hash", t2s_hash64(0, settings, strlen(settings)));
    free(settings);
    char seed[24];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)c->S->seed); /* a string: seeds may pass 2^53 */
    cJSON_AddStringToObject(p, "seed", seed);
    cJSON_AddStringToObject(p, "scene", c->scene.name);
    add_hex(p, "scene_hash", c->scene_files_hash); /* two runs of the same scene agree here */
    add_hex(p, "target_hash", stz_hash_file(0, c->job->target));
    cJSON_AddStringToObject(p, "style", c->job->style);
    uint64_t mh = 0;
    if (!c->job->materials_dir) cJSON_AddStringToObject(p, "materials_hash", "none");
    else if (t2s_mat_user_hash(c->job->materials_dir, &mh) == T2S_OK) add_hex(p, "materials_hash", mh);
    else t2s_clear_error(), cJSON_AddStringToObject(p, "materials_hash", "unreadable");
    if (c->clip_model_hash) add_hex(p, "clip_model", c->clip_model_hash);
    else cJSON_AddStringToObject(p, "clip_model", "none");
    cJSON_AddStringToObject(p, "device", gpu_get_profile(c->gpu)->device_name);
    char *text = cJSON_PrintUnformatted(p);
    cJSON_Delete(p);
    return text;
}

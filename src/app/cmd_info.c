/* text2scene info: one line per Vulkan device, one capability line for the chosen one. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/info_file.h"
#include "core/json_alloc.h"
#include "gpu/gpu.h"
#include "nn/ops.h"

static const char *usage_text =
    "usage: text2scene info [FILE.glb] [--clip DIR] [--json]\n"
    "  With a FILE: the provenance text2scene wrote into it (tool, preset, settings and input hashes,\n"
    "  seed, device) and, next to a run's scene.glb, the build, date and host of its summary.json.\n"
    "  Lists the Vulkan devices and the capabilities of the one text2scene would use\n"
    "  (choose with T2S_DEVICE=<index|name substring>), and which CLIP weights stylize would\n"
    "  load: --clip DIR, else T2S_CLIP, else ${XDG_DATA_HOME:-~/.local/share}/text2scene/\n"
    "  clip-vit-base-patch32 (tools/get-clip.sh downloads there), and whether they are usable.\n";

static cJSON *info_json(const gpu_device_desc *devs, uint32_t n, gpu_ctx *ctx, const app_clip_location *loc,
                        int clip_usable, const char *clip_why)
{
    const gpu_profile *p = gpu_get_profile(ctx);
    cJSON *root = cJSON_CreateObject(), *list = cJSON_AddArrayToObject(root, "devices");
    char api[32];
    for (uint32_t i = 0; i < n; i++) {
        cJSON *d = t2s_json_append(list, cJSON_CreateObject());
        cJSON_AddNumberToObject(d, "index", i);
        cJSON_AddStringToObject(d, "name", devs[i].name);
        cJSON_AddStringToObject(d, "type", devs[i].type_name);
        snprintf(api, sizeof api, "%u.%u.%u", devs[i].api_version >> 22, (devs[i].api_version >> 12) & 0x3ff,
                 devs[i].api_version & 0xfff);
        cJSON_AddStringToObject(d, "api", api);
        cJSON_AddStringToObject(d, "driver", devs[i].driver);
    }
    cJSON *c = cJSON_AddObjectToObject(root, "chosen");
    cJSON_AddNumberToObject(c, "index", gpu_device_index(ctx));
    cJSON_AddStringToObject(c, "name", p->device_name);
    cJSON_AddStringToObject(c, "type", p->device_type_name);
    cJSON_AddStringToObject(c, "driver", p->driver_name);
    cJSON_AddStringToObject(c, "driver_info", p->driver_info);
    cJSON_AddBoolToObject(c, "is_cpu", p->is_cpu);
    cJSON_AddStringToObject(c, "profile_kind", p->is_cpu ? "cpu" : "gpu");
    cJSON_AddStringToObject(c, "profile_kind_source", p->profile_forced ? "forced" : "detected");
    cJSON_AddStringToObject(c, "descriptors", p->push_descriptors ? "push" : "sets");
    cJSON_AddBoolToObject(c, "fp16_forced_off", p->fp16_forced_off);
    cJSON_AddNumberToObject(c, "subgroup_size", p->subgroup_size);
    cJSON_AddNumberToObject(c, "shared_memory_bytes", p->max_shared_bytes);
    cJSON_AddNumberToObject(c, "max_workgroup_invocations", p->max_workgroup_invocations);
    cJSON_AddBoolToObject(c, "fp16", p->fp16_arith);
    cJSON_AddBoolToObject(c, "int8", p->int8_arith);
    cJSON_AddBoolToObject(c, "storage16", p->storage16);
    cJSON_AddBoolToObject(c, "fp16_texels", p->texel_f16);
    cJSON_AddBoolToObject(c, "subgroup_shuffle", p->subgroup_shuffle);
    cJSON_AddBoolToObject(c, "fp16_weights", nn_gemm_f16_supported(p));
    cJSON_AddBoolToObject(c, "int64_atomics", p->atomic_int64);
    cJSON_AddNumberToObject(c, "max_storage_buffer_range", (double)p->max_storage_range);
    cJSON_AddNumberToObject(c, "storage_offset_alignment", (double)p->storage_align);
    cJSON_AddBoolToObject(c, "unified_memory", p->unified_memory);
    cJSON_AddBoolToObject(c, "timestamps", p->timestamps);
    cJSON_AddStringToObject(c, "kernels", p->prefer_shared_tiles ? "shared-memory tiles" : "register tiles");
    cJSON *heaps = cJSON_AddArrayToObject(c, "heaps");
    for (uint32_t i = 0; i < p->heap_count; i++) {
        cJSON *h = t2s_json_append(heaps, cJSON_CreateObject());
        cJSON_AddNumberToObject(h, "bytes", (double)p->heap_bytes[i]);
        cJSON_AddBoolToObject(h, "device_local", p->heap_device_local[i]);
    }
    cJSON *w = cJSON_AddObjectToObject(root, "clip");
    cJSON_AddBoolToObject(w, "found", loc->source != APP_CLIP_NONE);
    cJSON_AddBoolToObject(w, "usable", clip_usable);
    cJSON_AddStringToObject(w, "source", app_clip_source_name(loc->source));
    if (loc->source != APP_CLIP_NONE) cJSON_AddStringToObject(w, "dir", loc->dir);
    else cJSON_AddNullToObject(w, "dir");
    if (clip_why[0]) cJSON_AddStringToObject(w, "problem", clip_why);
    else cJSON_AddNullToObject(w, "problem");
    cJSON_AddStringToObject(w, "default_dir", loc->default_dir);
    return root;
}

int cmd_info(int argc, char **argv)
{
    int json = 0;
    const char *clip = NULL;
    app_opt opts[] = {{"json", 0, NULL, &json}, {"clip", 1, &clip}};
    const char *pos[1];
    int n_pos;
    int rc = app_parse("info", argc, argv, opts, 2, pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos == 1) return app_info_file(pos[0], json);
    app_clip_location loc;
    app_clip_locate(clip, &loc);
    char clip_why[600] = "";
    int clip_usable = loc.source != APP_CLIP_NONE && app_clip_usable(loc.dir, clip_why, sizeof clip_why);

    gpu_device_desc devs[16];
    uint32_t n = 0;
    t2s_status s = gpu_list_devices(devs, 16, &n);
    if (s != T2S_OK) return app_fail("info", s);
    gpu_ctx *ctx;
    s = gpu_create(NULL, &ctx);
    if (s != T2S_OK) return app_fail("info", s);
    const gpu_profile *p = gpu_get_profile(ctx);
    uint64_t local = 0;
    for (uint32_t i = 0; i < p->heap_count; i++)
        if (p->heap_device_local[i]) local += p->heap_bytes[i];
    if (json) {
        s = app_json_print(info_json(devs, n, ctx, &loc, clip_usable, clip_why));
        gpu_destroy(ctx);
        return s == T2S_OK ? EXIT_OK : app_fail("info", s);
    } else {
        for (uint32_t i = 0; i < n; i++)
            printf("%s device %u: %s (%s, Vulkan %u.%u.%u, %s)\n", i == gpu_device_index(ctx) ? "*" : " ", i,
                   devs[i].name, devs[i].type_name, devs[i].api_version >> 22, (devs[i].api_version >> 12) & 0x3ff,
                   devs[i].api_version & 0xfff, devs[i].driver);
        printf("capabilities: %s | %s | subgroup %u%s | shared %u KiB | fp16 %s | int8 %s | storage16 %s | fp16 weights %s "
               "| int64 atomics %s | maxStorageBufferRange %llu MiB | device-local %.1f GiB%s | kernels: %s\n",
               p->device_type_name, p->driver_name, p->subgroup_size, p->subgroup_shuffle ? " (shuffle)" : "",
               p->max_shared_bytes / 1024, p->fp16_arith ? "yes" : "no", p->int8_arith ? "yes" : "no",
               p->storage16 ? "yes" : "no", nn_gemm_f16_supported(p) ? "yes" : "no",
               p->atomic_int64 ? "yes" : "no", (unsigned long long)(p->max_storage_range >> 20), local / 1073741824.0,
               p->unified_memory ? " (host-visible)" : "", p->prefer_shared_tiles ? "shared-memory tiles" : "register tiles");
        printf("profile: %s (%s) | descriptors: %s\n", p->is_cpu ? "cpu" : "gpu",
               p->profile_forced ? "forced by T2S_PROFILE_KIND"
               : p->is_cpu       ? "detected: the device type is cpu"
                                 : "detected: the device type is not cpu",
               p->push_descriptors ? "push (VK_KHR_push_descriptor)" : "descriptor sets (pools per sequence)");
        if (p->fp16_forced_off) printf("fp16: off (T2S_NO_FP16)\n");
        if (loc.source == APP_CLIP_NONE)
            printf("CLIP weights: none (no --clip, %s, %s absent): text guidance off; tools/get-clip.sh downloads them "
                   "there\n", getenv("T2S_CLIP") ? "T2S_CLIP set and empty" : "T2S_CLIP unset",
                   loc.default_dir[0] ? loc.default_dir : "no HOME, so no default folder,");
        else if (clip_usable)
            printf("CLIP weights: %s (from %s)\n", loc.dir, app_clip_source_text(loc.source));
        else
            printf("CLIP weights: %s (from %s) is unusable: %s\n", loc.dir, app_clip_source_text(loc.source), clip_why);
    }
    gpu_destroy(ctx);
    return EXIT_OK;
}

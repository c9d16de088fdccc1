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
    "usage: text2scene info [FILE.glb] [--clip DIR] [--json] [--requirements]\n"
    "  With a FILE: the provenance text2scene wrote into it (tool, preset, settings and input hashes,\n"
    "  seed, device) and, next to a run's scene.glb, the build, date and host of its summary.json.\n"
    "  Lists the Vulkan devices (each usable, or the first requirement it lacks), what text2scene\n"
    "  needs from a device and which needs have fallbacks, the capabilities of the device it would\n"
    "  use (choose with T2S_DEVICE=<index|name substring>), and which CLIP weights stylize would\n"
    "  load: --clip DIR, else T2S_CLIP, else ${XDG_DATA_HOME:-~/.local/share}/text2scene/\n"
    "  clip-vit-base-patch32 (tools/get-clip.sh downloads there), and whether they are usable.\n"
    "  --requirements prints only the requirement table, as Markdown (docs/requirements.md has it).\n"
    "  Exits 1 when no device is usable (after listing them).\n";

static const char *api_text(uint32_t v, char *buf, size_t n)
{
    snprintf(buf, n, "%u.%u.%u", v >> 22, (v >> 12) & 0x3ff, v & 0xfff);
    return buf;
}

/* The requirement table as Markdown: docs/requirements.md embeds this output verbatim (a test
 * compares them), so the docs cannot drift from the check. */
static void print_requirements_markdown(void)
{
    uint32_t n;
    const gpu_requirement *r = gpu_requirements(&n);
    printf("| Requirement | Kind | Used for | Without it |\n|---|---|---|---|\n");
    for (uint32_t i = 0; i < n; i++)
        printf("| %s | %s | %s | %s |\n", r[i].vulkan_name, r[i].kind, r[i].needed_for,
               r[i].fallback ? r[i].fallback : "**required**: the device is refused");
}

static cJSON *requirements_json(void)
{
    uint32_t n;
    const gpu_requirement *r = gpu_requirements(&n);
    cJSON *list = cJSON_CreateArray();
    for (uint32_t i = 0; i < n; i++) {
        cJSON *o = t2s_json_append(list, cJSON_CreateObject());
        cJSON_AddStringToObject(o, "id", r[i].id);
        cJSON_AddStringToObject(o, "kind", r[i].kind);
        cJSON_AddStringToObject(o, "vulkan_name", r[i].vulkan_name);
        cJSON_AddStringToObject(o, "needed_for", r[i].needed_for);
        cJSON_AddBoolToObject(o, "required", !r[i].fallback);
        if (r[i].fallback) cJSON_AddStringToObject(o, "fallback", r[i].fallback);
        else cJSON_AddNullToObject(o, "fallback");
    }
    return list;
}

static cJSON *info_json(const gpu_device_desc *devs, uint32_t n, gpu_ctx *ctx, const char *device_error,
                        const app_clip_location *loc, int clip_usable, const char *clip_why)
{
    cJSON *root = cJSON_CreateObject(), *list = cJSON_AddArrayToObject(root, "devices");
    char api[32];
    uint32_t nr;
    const gpu_requirement *req = gpu_requirements(&nr);
    for (uint32_t i = 0; i < n; i++) {
        cJSON *d = t2s_json_append(list, cJSON_CreateObject());
        cJSON_AddNumberToObject(d, "index", i);
        cJSON_AddStringToObject(d, "name", devs[i].name);
        cJSON_AddStringToObject(d, "type", devs[i].type_name);
        cJSON_AddStringToObject(d, "api", api_text(devs[i].api_version, api, sizeof api));
        cJSON_AddStringToObject(d, "driver", devs[i].driver);
        cJSON_AddBoolToObject(d, "usable", devs[i].missing < 0);
        if (devs[i].missing >= 0) cJSON_AddStringToObject(d, "missing", req[devs[i].missing].vulkan_name);
        else cJSON_AddNullToObject(d, "missing");
        cJSON *has = cJSON_AddObjectToObject(d, "has");
        for (uint32_t k = 0; k < nr; k++) cJSON_AddBoolToObject(has, req[k].id, (int)(devs[i].present >> k & 1));
    }
    cJSON_AddItemToObject(root, "requirements", requirements_json());
    if (!ctx) {
        cJSON_AddNullToObject(root, "chosen");
        cJSON_AddStringToObject(root, "error", device_error);
    } else {
        const gpu_profile *p = gpu_get_profile(ctx);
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
        cJSON_AddBoolToObject(c, "int64", p->int64);
        cJSON_AddBoolToObject(c, "fixed_words", p->fixed_words);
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
    int json = 0, requirements = 0;
    const char *clip = NULL;
    app_opt opts[] = {{"json", 0, NULL, &json}, {"clip", 1, &clip}, {"requirements", 0, NULL, &requirements}};
    const char *pos[1];
    int n_pos;
    int rc = app_parse("info", argc, argv, opts, 3, pos, &n_pos, 1, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos == 1) return app_info_file(pos[0], json);
    app_clip_location loc;
    app_clip_locate(clip, &loc);
    char clip_why[600] = "";
    int clip_usable = loc.source != APP_CLIP_NONE && app_clip_usable(loc.dir, clip_why, sizeof clip_why);

    if (requirements) {
        print_requirements_markdown();
        return EXIT_OK;
    }
    gpu_device_desc devs[16];
    uint32_t n = 0;
    t2s_status s = gpu_list_devices(devs, 16, &n);
    if (s != T2S_OK) return app_fail("info", s);
    gpu_ctx *ctx = NULL;
    t2s_status ds = gpu_create(NULL, &ctx);
    char device_error[1024] = "";
    if (ds != T2S_OK) snprintf(device_error, sizeof device_error, "%s", t2s_last_error());
    uint32_t nr;
    const gpu_requirement *req = gpu_requirements(&nr);
    if (json) {
        s = app_json_print(info_json(devs, n, ctx, device_error, &loc, clip_usable, clip_why));
        gpu_destroy(ctx);
        if (s != T2S_OK) return app_fail("info", s);
        if (ds != T2S_OK) { t2s_fail(ds, "%s", device_error); return app_fail("info", ds); }
        return EXIT_OK;
    }
    char api[32];
    for (uint32_t i = 0; i < n; i++) {
        printf("%s device %u: %s (%s, Vulkan %s, %s): ", ctx && i == gpu_device_index(ctx) ? "*" : " ", i, devs[i].name,
               devs[i].type_name, api_text(devs[i].api_version, api, sizeof api), devs[i].driver);
        if (devs[i].missing < 0) printf("usable");
        else printf("lacks %s, which text2scene needs", req[devs[i].missing].vulkan_name);
        const char *sep = "; without ";
        for (uint32_t k = 0; k < nr; k++)
            if (!(devs[i].present >> k & 1) && (int)k != devs[i].missing) {
                printf("%s%s%s", sep, req[k].vulkan_name, req[k].fallback ? "" : " (required)");
                sep = ", ";
            }
        printf("\n");
    }
    const gpu_profile *p = ctx ? gpu_get_profile(ctx) : NULL;
    printf("requirements (docs/requirements.md)%s:\n", p ? "; yes/no: the chosen device" : "");
    uint64_t present = ctx ? devs[gpu_device_index(ctx)].present : 0;
    for (uint32_t k = 0; k < nr; k++)
        printf("  %s%-9s %-9s %s%s%s\n", p ? (present >> k & 1 ? "yes " : "no  ") : "", req[k].kind,
               req[k].fallback ? "fallback" : "required", req[k].vulkan_name, req[k].fallback ? " -> " : "",
               req[k].fallback ? req[k].fallback : "");
    if (p) {
        uint64_t local = 0;
        for (uint32_t i = 0; i < p->heap_count; i++)
            if (p->heap_device_local[i]) local += p->heap_bytes[i];
        printf("capabilities: %s | %s | subgroup %u%s | shared %u KiB | fp16 %s | int8 %s | storage16 %s | fp16 weights %s "
               "| int64 atomics %s | maxStorageBufferRange %llu MiB | device-local %.1f GiB%s | kernels: %s\n",
               p->device_type_name, p->driver_name, p->subgroup_size, p->subgroup_shuffle ? " (shuffle)" : "",
               p->max_shared_bytes / 1024, p->fp16_arith ? "yes" : "no", p->int8_arith ? "yes" : "no",
               p->storage16 ? "yes" : "no", nn_gemm_f16_supported(p) ? "yes" : "no",
               p->atomic_int64 ? "yes" : "no", (unsigned long long)(p->max_storage_range >> 20), local / 1073741824.0,
               p->unified_memory ? " (host-visible)" : "", p->prefer_shared_tiles ? "shared-memory tiles" : "register tiles");
        printf("profile: %s (%s) | descriptors: %s | 64-bit sums: %s\n", p->is_cpu ? "cpu" : "gpu",
               p->profile_forced ? "forced by T2S_PROFILE_KIND"
               : p->is_cpu       ? "detected: the device type is cpu"
                                 : "detected: the device type is not cpu",
               p->push_descriptors ? "push (VK_KHR_push_descriptor)" : "descriptor sets (pools per sequence)",
               p->fixed_words ? "32-bit word pairs" : "int64 atomics");
        if (p->fp16_forced_off) printf("fp16: off (T2S_NO_FP16)\n");
        /* a CPU device compiles its kernels for this CPU at this width (gpu/vector_width.c) */
        if (!strcmp(p->device_type_name, "cpu")) printf("vector width: %s\n", gpu_choose_vector_width());
    }
    if (loc.source == APP_CLIP_NONE)
        printf("CLIP weights: none (no --clip, %s, %s absent): text guidance off; tools/get-clip.sh downloads them "
               "there\n", getenv("T2S_CLIP") ? "T2S_CLIP set and empty" : "T2S_CLIP unset",
               loc.default_dir[0] ? loc.default_dir : "no HOME, so no default folder,");
    else if (clip_usable)
        printf("CLIP weights: %s (from %s)\n", loc.dir, app_clip_source_text(loc.source));
    else
        printf("CLIP weights: %s (from %s) is unusable: %s\n", loc.dir, app_clip_source_text(loc.source), clip_why);
    fflush(stdout);
    gpu_destroy(ctx);
    if (ds != T2S_OK) { t2s_fail(ds, "%s", device_error); return app_fail("info", ds); }
    return EXIT_OK;
}

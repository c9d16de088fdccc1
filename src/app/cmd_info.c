/* text2scene info: one line per Vulkan device, one capability line for the chosen one. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "gpu/gpu.h"
#include "nn/ops.h"

static const char *usage_text =
    "usage: text2scene info [--clip DIR] [--json]\n"
    "  Lists the Vulkan devices and the capabilities of the one text2scene would use\n"
    "  (choose with T2S_DEVICE=<index|name substring>), and which CLIP weights stylize would\n"
    "  load: --clip DIR, else T2S_CLIP, else ${XDG_DATA_HOME:-~/.local/share}/text2scene/\n"
    "  clip-vit-base-patch32 (tools/get-clip.sh downloads there), and whether they are usable.\n";

int cmd_info(int argc, char **argv)
{
    int json = 0;
    const char *clip = NULL;
    app_opt opts[] = {{"json", 0, NULL, &json}, {"clip", 1, &clip}};
    const char *pos[1];
    int n_pos;
    int rc = app_parse("info", argc, argv, opts, 2, pos, &n_pos, 0, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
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
        printf("{\"devices\": [");
        for (uint32_t i = 0; i < n; i++) {
            printf("%s{\"index\": %u, \"name\": ", i ? ", " : "", i);
            app_json_str(devs[i].name);
            printf(", \"type\": \"%s\", \"api\": \"%u.%u.%u\", \"driver\": ", devs[i].type_name,
                   devs[i].api_version >> 22, (devs[i].api_version >> 12) & 0x3ff, devs[i].api_version & 0xfff);
            app_json_str(devs[i].driver);
            printf("}");
        }
        printf("],\n \"chosen\": {\"index\": %u, \"name\": ", gpu_device_index(ctx));
        app_json_str(p->device_name);
        printf(", \"type\": \"%s\", \"driver\": ", p->device_type_name);
        app_json_str(p->driver_name);
        printf(", \"driver_info\": ");
        app_json_str(p->driver_info);
        printf(", \"is_cpu\": %s, \"subgroup_size\": %u, \"shared_memory_bytes\": %u, \"max_workgroup_invocations\": %u, "
               "\"fp16\": %s, \"int8\": %s, \"storage16\": %s, \"fp16_texels\": %s, \"subgroup_shuffle\": %s, "
               "\"fp16_weights\": %s, \"int64_atomics\": %s, \"max_storage_buffer_range\": %llu, "
               "\"storage_offset_alignment\": %llu, \"unified_memory\": %s, \"timestamps\": %s, \"kernels\": \"%s\", "
               "\"heaps\": [",
               p->is_cpu ? "true" : "false", p->subgroup_size, p->max_shared_bytes, p->max_workgroup_invocations,
               p->fp16_arith ? "true" : "false", p->int8_arith ? "true" : "false", p->storage16 ? "true" : "false",
               p->texel_f16 ? "true" : "false", p->subgroup_shuffle ? "true" : "false",
               nn_gemm_f16_supported(p) ? "true" : "false", p->atomic_int64 ? "true" : "false",
               (unsigned long long)p->max_storage_range,
               (unsigned long long)p->storage_align, p->unified_memory ? "true" : "false",
               p->timestamps ? "true" : "false", p->prefer_shared_tiles ? "shared-memory tiles" : "register tiles");
        for (uint32_t i = 0; i < p->heap_count; i++)
            printf("%s{\"bytes\": %llu, \"device_local\": %s}", i ? ", " : "", (unsigned long long)p->heap_bytes[i],
                   p->heap_device_local[i] ? "true" : "false");
        printf("]},\n \"clip\": {\"found\": %s, \"usable\": %s, \"source\": \"%s\", \"dir\": ",
               loc.source != APP_CLIP_NONE ? "true" : "false", clip_usable ? "true" : "false",
               app_clip_source_name(loc.source));
        if (loc.source != APP_CLIP_NONE) app_json_str(loc.dir);
        else printf("null");
        printf(", \"problem\": ");
        if (clip_why[0]) app_json_str(clip_why);
        else printf("null");
        printf(", \"default_dir\": ");
        app_json_str(loc.default_dir);
        printf("}}\n");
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

/* Instance, validation messenger, physical-device choice, the device profile, logical device. */
#define _GNU_SOURCE /* strcasestr */
#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/log.h"
#include "gpu/gpu_internal.h"

static const char *type_name(VkPhysicalDeviceType t)
{
    switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
    }
}

static int type_rank(VkPhysicalDeviceType t)
{
    switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
    }
}

static VKAPI_ATTR VkBool32 VKAPI_CALL on_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                             VkDebugUtilsMessageTypeFlagsEXT types,
                                                             const VkDebugUtilsMessengerCallbackDataEXT *data,
                                                             void *user)
{
    gpu_ctx *ctx = user;
    atomic_fetch_add(&ctx->n_messages, 1);
    fprintf(stderr, "text2scene: vulkan validation %s: %s\n",
            severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning",
            data && data->pMessage ? data->pMessage : "(no message)");
    return VK_FALSE;
}

static int env_flag(const char *name)
{
    const char *v = getenv(name);
    return v && *v && strcmp(v, "0") != 0;
}

/* 1 when the instance layer is installed, 0 when not, -1 out of memory */
static int has_layer(const char *name)
{
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, NULL);
    VkLayerProperties *props = calloc(n ? n : 1, sizeof *props);
    if (!props) return -1;
    vkEnumerateInstanceLayerProperties(&n, props);
    int found = 0;
    for (uint32_t i = 0; i < n; i++) found |= !strcmp(props[i].layerName, name);
    free(props);
    return found;
}

static t2s_status create_instance(gpu_ctx *ctx)
{
    gpu_choose_vector_width();
    VkApplicationInfo app = {.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO,
                             .pApplicationName = "text2scene",
                             .applicationVersion = 1,
                             .pEngineName = "text2scene",
                             .apiVersion = VK_API_VERSION_1_2};
    const char *layers[1] = {"VK_LAYER_KHRONOS_validation"};
    const char *exts[1] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
    VkInstanceCreateInfo ci = {.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO, .pApplicationInfo = &app};
    VkDebugUtilsMessengerCreateInfoEXT mci = {
        .sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT,
        .messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
        .messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT,
        .pfnUserCallback = on_validation_message,
        .pUserData = ctx};
    if (ctx->validate) {
        const int have = has_layer(layers[0]);
        if (have < 0) return T2S_NOMEM("calloc(VkLayerProperties)");
        if (!have)
            return t2s_fail(T2S_E_RUNTIME, "validation requested (T2S_VALIDATE) but %s is not installed "
                            "(Debian package vulkan-validationlayers)", layers[0]);
        ci.enabledLayerCount = 1;
        ci.ppEnabledLayerNames = layers;
        ci.enabledExtensionCount = 1;
        ci.ppEnabledExtensionNames = exts;
        ci.pNext = &mci; /* also report problems in vkCreateInstance itself */
    }
    VkResult r = vkCreateInstance(&ci, NULL, &ctx->instance);
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER || r == VK_ERROR_INITIALIZATION_FAILED)
        return t2s_fail(T2S_E_RUNTIME, "no Vulkan driver found (%s); install mesa-vulkan-drivers for the "
                        "lavapipe CPU device", gpu_vk_result_name(r));
    VK_CHECK(r);
    if (ctx->validate) {
        PFN_vkCreateDebugUtilsMessengerEXT create =
            (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(ctx->instance, "vkCreateDebugUtilsMessengerEXT");
        if (!create) return t2s_fail(T2S_E_RUNTIME, "VK_EXT_debug_utils is not available");
        VK_CHECK(create(ctx->instance, &mci, NULL, &ctx->messenger));
    }
    return T2S_OK;
}

/* Pick by T2S_DEVICE (index or case-insensitive name substring), else the best type. */
static t2s_status choose_device(gpu_ctx *ctx, const char *want)
{
    uint32_t n = 0;
    VK_CHECK(vkEnumeratePhysicalDevices(ctx->instance, &n, NULL));
    if (n == 0) return t2s_fail(T2S_E_RUNTIME, "no Vulkan devices (install mesa-vulkan-drivers for lavapipe)");
    VkPhysicalDevice *devs;
    T2S_ALLOC_OR_FAIL(devs, calloc(n, sizeof *devs));
    VK_CHECK(vkEnumeratePhysicalDevices(ctx->instance, &n, devs));
    int best = -1, best_rank = -1;
    for (uint32_t i = 0; i < n; i++) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(devs[i], &p);
        if (p.apiVersion < VK_API_VERSION_1_2) continue;
        if (want && *want) {
            int is_index = 1;
            for (const char *c = want; *c; c++) is_index &= isdigit((unsigned char)*c) != 0;
            if ((is_index && (uint32_t)atoi(want) == i) || (!is_index && strcasestr(p.deviceName, want))) {
                best = (int)i;
                break;
            }
            continue;
        }
        uint64_t present = 0;
        t2s_status qs = gpu_query_requirements(devs[i], &present);
        if (qs != T2S_OK) { free(devs); return qs; }
        /* a device that lacks a requirement is taken only when no device has them all: then
         * create_device names what it lacks */
        int rank = type_rank(p.deviceType) + (gpu_first_missing_requirement(present) < 0 ? 100 : 0);
        if (rank > best_rank) { best_rank = rank; best = (int)i; }
    }
    if (best < 0) {
        free(devs);
        if (want && *want) return t2s_fail(T2S_E_USAGE, "T2S_DEVICE=%s matches no Vulkan 1.2 device (see text2scene info)", want);
        return t2s_fail(T2S_E_RUNTIME, "no Vulkan 1.2 device found");
    }
    ctx->phys = devs[best];
    ctx->device_index = (uint32_t)best;
    free(devs);
    return T2S_OK;
}

/* A size from the environment: bytes, or with a K/M/G suffix (binary). 0 when unset or malformed. */
static uint64_t env_size(const char *name)
{
    const char *v = getenv(name);
    if (!v || !*v) return 0;
    char *end;
    unsigned long long n = strtoull(v, &end, 10);
    int shift = *end == 'K' || *end == 'k' ? 10 : *end == 'M' || *end == 'm' ? 20 : *end == 'G' || *end == 'g' ? 30 : 0;
    if (shift) end++;
    if (*end || n == 0) {
        T2S_WARN("%s=%s is not a size (bytes, or with K/M/G): ignored", name, v);
        return 0;
    }
    return (uint64_t)n << shift;
}

/* T2S_MAX_STORAGE_RANGE and T2S_MAX_WORKGROUP_COUNT lower the device's limits, so that CI can run
 * every plan that splits work at a device limit (batch chunks, windows, view groups) on lavapipe
 * with the limits of a smaller device. Never raises a limit. */
static void cap_limits_from_env(gpu_profile *p)
{
    uint64_t range = env_size("T2S_MAX_STORAGE_RANGE"), count = env_size("T2S_MAX_WORKGROUP_COUNT");
    if (range && range < p->max_storage_range) p->max_storage_range = range;
    for (int i = 0; i < 3; i++)
        if (count && count < p->max_workgroup_count[i]) p->max_workgroup_count[i] = (uint32_t)count;
}

static void fill_profile(gpu_ctx *ctx, const VkPhysicalDeviceVulkan11Features *f11,
                         const VkPhysicalDeviceVulkan12Features *f12, const VkPhysicalDeviceFeatures2 *f)
{
    gpu_profile *p = &ctx->prof;
    VkPhysicalDeviceVulkan11Properties p11 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_PROPERTIES};
    VkPhysicalDeviceVulkan12Properties p12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_PROPERTIES, .pNext = &p11};
    VkPhysicalDeviceProperties2 props = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, .pNext = &p12};
    vkGetPhysicalDeviceProperties2(ctx->phys, &props);
    const VkPhysicalDeviceLimits *l = &props.properties.limits;
    snprintf(p->device_name, sizeof p->device_name, "%s", props.properties.deviceName);
    snprintf(p->driver_name, sizeof p->driver_name, "%s", p12.driverName);
    snprintf(p->driver_info, sizeof p->driver_info, "%s", p12.driverInfo);
    p->vendor_id = props.properties.vendorID;
    p->device_id = props.properties.deviceID;
    p->api_version = props.properties.apiVersion;
    p->driver_version = props.properties.driverVersion;
    p->device_type = props.properties.deviceType;
    p->device_type_name = type_name(props.properties.deviceType);
    /* the profile kind: by the type the driver reports (lavapipe and SwiftShader say CPU), or forced */
    p->profile_forced = ctx->want_kind != 0;
    p->is_cpu = ctx->want_kind ? ctx->want_kind == 1 : props.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    p->subgroup_size = p11.subgroupSize;
    p->texel_f16 = 1;
    VkFormat hf[2] = {VK_FORMAT_R16_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT};
    for (int i = 0; i < 2; i++) {
        VkFormatProperties fp;
        vkGetPhysicalDeviceFormatProperties(ctx->phys, hf[i], &fp);
        if (!(fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT)) p->texel_f16 = 0;
    }
    /* storage texel buffers: both formats are mandatory in Vulkan 1.0, asked all the same */
    VkFormat img[2] = {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT};
    int *img_has[2] = {&p->image_texels, &p->image_texel_f16};
    for (int i = 0; i < 2; i++) {
        VkFormatProperties fp;
        vkGetPhysicalDeviceFormatProperties(ctx->phys, img[i], &fp);
        *img_has[i] = (fp.bufferFeatures & VK_FORMAT_FEATURE_STORAGE_TEXEL_BUFFER_BIT) != 0;
    }
    p->fp16_forced_off = ctx->no_fp16;
    if (ctx->no_fp16) p->texel_f16 = p->image_texel_f16 = 0;
    p->subgroup_shuffle = (p11.subgroupSupportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                          (p11.subgroupSupportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT);
    p->max_shared_bytes = l->maxComputeSharedMemorySize;
    p->max_workgroup_invocations = l->maxComputeWorkGroupInvocations;
    for (int i = 0; i < 3; i++) {
        p->max_workgroup_size[i] = l->maxComputeWorkGroupSize[i];
        p->max_workgroup_count[i] = l->maxComputeWorkGroupCount[i];
    }
    p->max_storage_range = l->maxStorageBufferRange;
    p->storage_align = l->minStorageBufferOffsetAlignment;
    p->texel_align = l->minTexelBufferOffsetAlignment;
    p->max_texel_elements = l->maxTexelBufferElements;
    p->max_push_bytes = l->maxPushConstantsSize;
    p->fp16_arith = f12->shaderFloat16 && !ctx->no_fp16;
    p->int8_arith = f12->shaderInt8;
    p->storage16 = f11->storageBuffer16BitAccess && !ctx->no_fp16;
    /* T2S_NO_INT64: as a device without 64-bit integers (SwiftShader), so CI runs the *_w32
     * kernels on lavapipe; shaderInt64 then stays disabled, so validation flags any kernel
     * that still uses it */
    const int no_int64 = env_flag("T2S_NO_INT64");
    p->int64 = f->features.shaderInt64 && !no_int64;
    p->atomic_int64 = p->int64 && f12->shaderBufferInt64Atomics;
    p->fixed_words = !p->atomic_int64;
    p->float_atomic_add = 0; /* not used: gradient scatters are fixed-point for determinism */
    p->timestamp_period_ns = l->timestampPeriod;
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(ctx->phys, &mp);
    p->heap_count = mp.memoryHeapCount < 16 ? mp.memoryHeapCount : 16;
    for (uint32_t i = 0; i < p->heap_count; i++) {
        p->heap_bytes[i] = mp.memoryHeaps[i].size;
        p->heap_device_local[i] = (mp.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) != 0;
    }
    p->prefer_shared_tiles = !p->is_cpu;
    cap_limits_from_env(p);
}

static t2s_status create_device(gpu_ctx *ctx)
{
    /* the profile first: every refusal below names the device */
    VkPhysicalDeviceVulkan12Features f12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceVulkan11Features f11 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES, .pNext = &f12};
    VkPhysicalDeviceFeatures2 f = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, .pNext = &f11};
    vkGetPhysicalDeviceFeatures2(ctx->phys, &f);
    fill_profile(ctx, &f11, &f12, &f);
    uint64_t present;
    T2S_TRY(gpu_query_requirements(ctx->phys, &present));
    int missing = gpu_first_missing_requirement(present);
    if (missing >= 0) {
        uint32_t n;
        const gpu_requirement *r = &gpu_requirements(&n)[missing];
        return t2s_fail(T2S_E_RUNTIME, "device '%s' lacks %s, which text2scene needs for %s (see docs/requirements.md)",
                        ctx->prof.device_name, r->vulkan_name, r->needed_for);
    }

    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(ctx->phys, &nq, NULL);
    VkQueueFamilyProperties *qf = calloc(nq ? nq : 1, sizeof *qf);
    if (!qf) return T2S_NOMEM("calloc(VkQueueFamilyProperties)");
    vkGetPhysicalDeviceQueueFamilyProperties(ctx->phys, &nq, qf);
    int fam = -1;
    /* prefer a compute queue family; any family with compute works */
    for (uint32_t i = 0; i < nq; i++)
        if ((qf[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (fam < 0 || !(qf[i].queueFlags & VK_QUEUE_GRAPHICS_BIT))) {
            if (fam < 0 || qf[i].timestampValidBits) fam = (int)i;
        }
    if (fam < 0) { free(qf); return t2s_fail(T2S_E_RUNTIME, "device '%s' has no compute queue", ctx->prof.device_name); }
    ctx->queue_family = (uint32_t)fam;
    ctx->prof.timestamps = qf[fam].timestampValidBits > 0;
    free(qf);

    /* push descriptors where the device has them (an extension before Vulkan 1.4), else
     * descriptor sets; T2S_DESCRIPTORS forces either */
    const int have_push = (int)(present >> GPU_REQ_push_descriptor & 1);
    if (ctx->want_descriptors == 1 && !have_push)
        return t2s_fail(T2S_E_RUNTIME, "T2S_DESCRIPTORS=push, but device '%s' lacks %s", ctx->prof.device_name,
                        VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
    ctx->prof.push_descriptors = have_push && ctx->want_descriptors != 2;

    /* enable what the kernels use, each only where the device has it (and the profile keeps it:
     * T2S_NO_FP16 leaves the 16-bit features off, so a shader needing them fails validation) */
    VkPhysicalDeviceVulkan12Features e12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES,
                                            .shaderBufferInt64Atomics = (VkBool32)ctx->prof.atomic_int64,
                                            .shaderFloat16 = (VkBool32)ctx->prof.fp16_arith,
                                            .shaderInt8 = f12.shaderInt8,
                                            .storageBuffer8BitAccess = f12.storageBuffer8BitAccess};
    VkPhysicalDeviceVulkan11Features e11 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES,
                                            .pNext = &e12,
                                            .storageBuffer16BitAccess = (VkBool32)ctx->prof.storage16};
    VkPhysicalDeviceFeatures2 ef = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, .pNext = &e11};
    ef.features.shaderInt64 = (VkBool32)ctx->prof.int64;
    float prio = 1.0f;
    VkDeviceQueueCreateInfo qci = {.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO,
                                   .queueFamilyIndex = ctx->queue_family,
                                   .queueCount = 1,
                                   .pQueuePriorities = &prio};
    const char *exts[] = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
    VkDeviceCreateInfo dci = {.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO,
                              .pNext = &ef,
                              .queueCreateInfoCount = 1,
                              .pQueueCreateInfos = &qci,
                              .enabledExtensionCount = ctx->prof.push_descriptors ? 1 : 0,
                              .ppEnabledExtensionNames = exts};
    VK_CHECK(vkCreateDevice(ctx->phys, &dci, NULL, &ctx->device));
    vkGetDeviceQueue(ctx->device, ctx->queue_family, 0, &ctx->queue);
    if (ctx->prof.push_descriptors) {
        ctx->cmd_push_descriptor =
            (PFN_vkCmdPushDescriptorSetKHR)vkGetDeviceProcAddr(ctx->device, "vkCmdPushDescriptorSetKHR");
        if (!ctx->cmd_push_descriptor) return t2s_fail(T2S_E_RUNTIME, "vkCmdPushDescriptorSetKHR not found");
    }
    VkCommandPoolCreateInfo pci = {.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO,
                                   .flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
                                   .queueFamilyIndex = ctx->queue_family};
    VK_CHECK(vkCreateCommandPool(ctx->device, &pci, NULL, &ctx->pool));
    return T2S_OK;
}

t2s_status gpu_create(const gpu_options *opt, gpu_ctx **out)
{
    *out = NULL;
    gpu_ctx *ctx = calloc(1, sizeof *ctx);
    if (!ctx) return T2S_NOMEM("allocation");
    ctx->validate = opt && opt->validate >= 0 ? opt->validate : env_flag("T2S_VALIDATE");
    ctx->profile = opt && opt->profile >= 0 ? opt->profile : env_flag("T2S_PROFILE");
    atomic_init(&ctx->n_messages, 0);
    const char *want = opt && opt->device ? opt->device : getenv("T2S_DEVICE");
    const char *kind = opt && opt->profile_kind ? opt->profile_kind : getenv("T2S_PROFILE_KIND");
    const char *desc = opt && opt->descriptors ? opt->descriptors : getenv("T2S_DESCRIPTORS");
    ctx->no_fp16 = env_flag("T2S_NO_FP16");
    t2s_status s = T2S_OK;
    if (kind && *kind) {
        ctx->want_kind = !strcmp(kind, "cpu") ? 1 : !strcmp(kind, "gpu") ? 2 : -1;
        if (ctx->want_kind < 0) s = t2s_fail(T2S_E_USAGE, "T2S_PROFILE_KIND=%s: use cpu or gpu", kind);
    }
    if (s == T2S_OK && desc && *desc) {
        ctx->want_descriptors = !strcmp(desc, "push") ? 1 : !strcmp(desc, "sets") ? 2 : -1;
        if (ctx->want_descriptors < 0) s = t2s_fail(T2S_E_USAGE, "T2S_DESCRIPTORS=%s: use push or sets", desc);
    }
    if (s == T2S_OK) s = create_instance(ctx);
    if (s == T2S_OK) s = choose_device(ctx, want);
    if (s == T2S_OK) s = create_device(ctx);
    if (s == T2S_OK) s = gpu_memory_init(ctx);
    if (s == T2S_OK) s = gpu_pipelines_init(ctx);
    if (s != T2S_OK) {
        char msg[1024];
        snprintf(msg, sizeof msg, "%s", t2s_last_error());
        gpu_destroy(ctx);
        return t2s_fail(s, "%s", msg);
    }
    if (ctx->profile && !ctx->prof.timestamps) {
        T2S_WARN("T2S_PROFILE: the compute queue has no timestamps; profiling is off");
        ctx->profile = 0;
    }
    *out = ctx;
    return T2S_OK;
}

void gpu_destroy(gpu_ctx *ctx)
{
    if (!ctx) return;
    if (ctx->device) vkDeviceWaitIdle(ctx->device);
    if (ctx->profile) gpu_print_profile(ctx);
    gpu_pipelines_destroy(ctx);
    gpu_memory_destroy(ctx);
    if (ctx->pool) vkDestroyCommandPool(ctx->device, ctx->pool, NULL);
    if (ctx->device) vkDestroyDevice(ctx->device, NULL);
    if (ctx->messenger) {
        PFN_vkDestroyDebugUtilsMessengerEXT destroy =
            (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(ctx->instance, "vkDestroyDebugUtilsMessengerEXT");
        if (destroy) destroy(ctx->instance, ctx->messenger, NULL);
    }
    if (ctx->instance) vkDestroyInstance(ctx->instance, NULL);
    free(ctx);
}

const gpu_profile *gpu_get_profile(const gpu_ctx *ctx) { return &ctx->prof; }
uint32_t gpu_device_index(const gpu_ctx *ctx) { return ctx->device_index; }
int gpu_validation_enabled(const gpu_ctx *ctx) { return ctx->validate && ctx->messenger != VK_NULL_HANDLE; }
uint32_t gpu_validation_messages(const gpu_ctx *ctx) { return atomic_load(&((gpu_ctx *)ctx)->n_messages); }

t2s_status gpu_list_devices(gpu_device_desc *out, uint32_t max, uint32_t *count)
{
    *count = 0;
    gpu_choose_vector_width();
    VkApplicationInfo app = {.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO, .apiVersion = VK_API_VERSION_1_2};
    VkInstanceCreateInfo ci = {.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO, .pApplicationInfo = &app};
    VkInstance inst;
    VkResult r = vkCreateInstance(&ci, NULL, &inst);
    if (r != VK_SUCCESS)
        return t2s_fail(T2S_E_RUNTIME, "no Vulkan driver found (%s); install mesa-vulkan-drivers", gpu_vk_result_name(r));
    uint32_t n = 0;
    vkEnumeratePhysicalDevices(inst, &n, NULL);
    VkPhysicalDevice *devs = calloc(n ? n : 1, sizeof *devs);
    if (!devs) {
        vkDestroyInstance(inst, NULL);
        return T2S_NOMEM("calloc(VkPhysicalDevice)");
    }
    vkEnumeratePhysicalDevices(inst, &n, devs);
    for (uint32_t i = 0; i < n && i < max; i++) {
        VkPhysicalDeviceVulkan12Properties p12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_PROPERTIES};
        VkPhysicalDeviceProperties2 p = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, .pNext = &p12};
        vkGetPhysicalDeviceProperties2(devs[i], &p);
        snprintf(out[i].name, sizeof out[i].name, "%s", p.properties.deviceName);
        out[i].type_name = type_name(p.properties.deviceType);
        out[i].api_version = p.properties.apiVersion;
        snprintf(out[i].driver, sizeof out[i].driver, "%.120s %.120s", p12.driverName, p12.driverInfo);
        t2s_status qs = gpu_query_requirements(devs[i], &out[i].present);
        if (qs != T2S_OK) {
            free(devs);
            vkDestroyInstance(inst, NULL);
            return qs;
        }
        out[i].missing = gpu_first_missing_requirement(out[i].present);
        (*count)++;
    }
    free(devs);
    vkDestroyInstance(inst, NULL);
    return T2S_OK;
}

_Noreturn void gpu_assert_fail(const char *file, int line, const char *cond, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "text2scene: internal error at %s:%d: %s (%s)\n", file, line, msg, cond);
    abort();
}

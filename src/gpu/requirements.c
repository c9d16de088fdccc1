/* The device requirements of src/gpu/requirements.def, checked on a physical device. */
#include <stdlib.h>
#include <string.h>

#include "gpu/gpu_internal.h"

static const gpu_requirement table[GPU_REQ_COUNT] = {
#define GPU_REQ(id, kind, vulkan_name, needed_for, fallback) {#id, kind, vulkan_name, needed_for, fallback},
#include "gpu/requirements.def"
#undef GPU_REQ
};

const gpu_requirement *gpu_requirements(uint32_t *count)
{
    *count = GPU_REQ_COUNT;
    return table;
}

static int has_extension(VkPhysicalDevice phys, const char *name)
{
    uint32_t n = 0;
    vkEnumerateDeviceExtensionProperties(phys, NULL, &n, NULL);
    VkExtensionProperties *e = calloc(n ? n : 1, sizeof *e);
    if (!e) return -1;
    vkEnumerateDeviceExtensionProperties(phys, NULL, &n, e);
    int found = 0;
    for (uint32_t i = 0; i < n; i++) found |= !strcmp(e[i].extensionName, name);
    free(e);
    return found;
}

t2s_status gpu_query_requirements(VkPhysicalDevice phys, uint64_t *present)
{
    uint64_t m = 0;
#define HAVE(id, cond) do { if (cond) m |= 1ull << GPU_REQ_##id; } while (0)
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(phys, &props);
    HAVE(vulkan_1_2, props.apiVersion >= VK_API_VERSION_1_2);
    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(phys, &nq, NULL);
    VkQueueFamilyProperties *qf = calloc(nq ? nq : 1, sizeof *qf);
    if (!qf) return T2S_NOMEM("calloc(VkQueueFamilyProperties)");
    vkGetPhysicalDeviceQueueFamilyProperties(phys, &nq, qf);
    for (uint32_t i = 0; i < nq; i++)
        if (qf[i].queueFlags & VK_QUEUE_COMPUTE_BIT) {
            HAVE(compute_queue, 1);
            HAVE(timestamps, qf[i].timestampValidBits > 0);
        }
    free(qf);
    int push = has_extension(phys, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
    if (push < 0) return T2S_NOMEM("calloc(VkExtensionProperties)");
    HAVE(push_descriptor, push);
    if (props.apiVersion >= VK_API_VERSION_1_2) { /* the 1.1/1.2 feature structs are only defined there */
        VkPhysicalDeviceVulkan12Features f12 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
        VkPhysicalDeviceVulkan11Features f11 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES, .pNext = &f12};
        VkPhysicalDeviceFeatures2 f = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, .pNext = &f11};
        vkGetPhysicalDeviceFeatures2(phys, &f);
        HAVE(shader_int64, f.features.shaderInt64);
        HAVE(buffer_int64_atomics, f12.shaderBufferInt64Atomics);
        HAVE(storage_16bit, f11.storageBuffer16BitAccess);
        HAVE(shader_float16, f12.shaderFloat16);
        VkPhysicalDeviceVulkan11Properties p11 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_PROPERTIES};
        VkPhysicalDeviceProperties2 p2 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, .pNext = &p11};
        vkGetPhysicalDeviceProperties2(phys, &p2);
        HAVE(subgroup_shuffle, (p11.subgroupSupportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                                   (p11.subgroupSupportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT));
    }
    int f16 = 1;
    VkFormat hf[2] = {VK_FORMAT_R16_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT};
    for (int i = 0; i < 2; i++) {
        VkFormatProperties fp;
        vkGetPhysicalDeviceFormatProperties(phys, hf[i], &fp);
        f16 &= (fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT) != 0;
    }
    HAVE(f16_texels, f16);
#undef HAVE
    *present = m;
    return T2S_OK;
}

int gpu_first_missing_requirement(uint64_t present)
{
    for (int i = 0; i < GPU_REQ_COUNT; i++)
        if (!table[i].fallback && !(present >> i & 1)) return i;
    return -1;
}

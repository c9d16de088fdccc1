/* Private state of the Vulkan runtime, shared by device.c, memory.c, pipeline.c and seq.c. */
#ifndef T2S_GPU_INTERNAL_H
#define T2S_GPU_INTERNAL_H

#include <stdatomic.h>
#include <vulkan/vulkan.h>

#include "gpu/gpu.h"

/* Log the failing call, its VkResult and file:line as the last error, and return from the
 * enclosing function with T2S_E_RUNTIME. */
#define VK_CHECK(call)                                                                      \
    do {                                                                                    \
        VkResult vk_check_r_ = (call);                                                      \
        if (vk_check_r_ < 0)                                                                \
            return t2s_fail(T2S_E_RUNTIME, "%s failed: %s (%s:%d)", #call,                  \
                            gpu_vk_result_name(vk_check_r_), __FILE__, __LINE__);           \
    } while (0)

const char *gpu_vk_result_name(VkResult r);

/* Which rows of src/gpu/requirements.def the device has (bit GPU_REQ_x). */
t2s_status gpu_query_requirements(VkPhysicalDevice phys, uint64_t *present);

/* Chunks can also be read through texel buffer views: uniform (samplerBuffer) or storage (readonly imageBuffer). */
#define GPU_TEXEL_USAGE (VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT)

typedef struct gpu_block { uint64_t offset, size; } gpu_block;

typedef struct gpu_chunk {
    VkBuffer buffer;
    VkDeviceMemory memory;
    uint64_t size;
    unsigned char *mapped;  /* non-NULL when host-visible */
    gpu_block *free_list;   /* sorted by offset, coalesced */
    uint32_t n_free, cap_free;
    uint32_t n_live;        /* blocks handed out: the free list never needs more than n_live + 1 */
} gpu_chunk;

typedef struct gpu_pipeline_variant {
    uint32_t spec[12];
    uint32_t n_spec;
    VkPipeline pipeline;
} gpu_pipeline_variant;

typedef struct gpu_op_state {
    VkDescriptorSetLayout set_layout;
    VkDescriptorUpdateTemplate update_template; /* descriptor-set binding only */
    VkPipelineLayout layout;
    VkShaderModule module;
    gpu_pipeline_variant *variants;
    uint32_t n_variants;
    /* T2S_PROFILE totals */
    double total_ns;
    uint64_t calls;
} gpu_op_state;

struct gpu_ctx {
    VkInstance instance;
    VkDebugUtilsMessengerEXT messenger;
    VkPhysicalDevice phys;
    VkDevice device;
    VkQueue queue;
    uint32_t queue_family;
    uint32_t device_index;
    gpu_profile prof;
    int validate, profile;
    atomic_uint n_messages;
    int want_kind;        /* T2S_PROFILE_KIND: 0 from the device type, 1 cpu, 2 gpu */
    int want_descriptors; /* T2S_DESCRIPTORS: 0 push where available, 1 push, 2 sets */
    int no_fp16;          /* T2S_NO_FP16 */
    PFN_vkCmdPushDescriptorSetKHR cmd_push_descriptor; /* NULL: descriptor sets (prof.push_descriptors 0) */
    /* descriptor-set binding: the most storage / texel descriptors one op's set holds (from the
     * reflected op table), which sizes the per-sequence pools */
    uint32_t set_storage_max, set_texel_max, set_image_max; /* texel: uniform; image: storage texel */

    uint32_t mem_type_device;  /* for chunks */
    uint32_t mem_type_staging; /* host-visible coherent */
    int map_chunks;            /* map host-visible chunks (not under a forced GPU profile) */
    uint64_t align;
    gpu_chunk *chunks;
    uint32_t n_chunks;
    uint64_t bytes_in_use, bytes_peak, bytes_reserved;
    uint64_t bytes_window_peak; /* high-water mark since the last gpu_bytes_peak_window */

    /* staging for discrete GPUs */
    VkBuffer staging;
    VkDeviceMemory staging_memory;
    void *staging_mapped;
    uint64_t staging_size;

    VkCommandPool pool;
    VkFence transfer_fence;
    VkCommandBuffer transfer_cmd;

    VkPipelineCache pipeline_cache;
    char pipeline_cache_path[1024];
    gpu_op_state ops[GPU_OP_COUNT];
};

typedef struct gpu_range { uint32_t chunk; uint64_t begin, end; } gpu_range;

/* One binding's descriptor in the data an update template reads */
typedef union gpu_desc_entry {
    VkDescriptorBufferInfo buffer;
    VkBufferView texel_view;
} gpu_desc_entry;

typedef struct gpu_desc_pool {
    VkDescriptorPool pool;
    uint32_t sets, storage, texel, image;                     /* capacity */
    uint32_t sets_used, storage_used, texel_used, image_used; /* since the last reset */
} gpu_desc_pool;

struct gpu_seq {
    gpu_ctx *ctx;
    VkCommandBuffer cmd;
    VkFence fence;
    int recording, submitted;
    t2s_status error;
    /* hazard tracking since the last barrier */
    gpu_range *reads, *writes;
    uint32_t n_reads, n_writes, cap_reads, cap_writes;
    uint32_t n_dispatches, n_barriers;
    /* texel-buffer views the recorded dispatches use; destroyed when re-recording or destroying */
    VkBufferView *views;
    uint32_t n_views, cap_views;
    /* descriptor-set binding: one set per recorded dispatch, from pools the sequence owns (reset
     * when re-recording, destroyed with it), so a set lives as long as the commands that bind it */
    gpu_desc_pool *pools;
    uint32_t n_pools, cur_pool;
    /* T2S_PROFILE */
    VkQueryPool queries;
    uint32_t query_cap, n_queries;
    gpu_op *query_ops;
};

gpu_chunk *gpu_chunk_of(gpu_ctx *ctx, gpu_buf b);
t2s_status gpu_memory_init(gpu_ctx *ctx);
void gpu_memory_destroy(gpu_ctx *ctx);
t2s_status gpu_pipelines_init(gpu_ctx *ctx);
void gpu_pipelines_destroy(gpu_ctx *ctx);
/* Pipeline for (op, spec), created on first use. */
t2s_status gpu_pipeline_get(gpu_ctx *ctx, gpu_op op, const uint32_t *spec, uint32_t n_spec, VkPipeline *out);
/* One-shot command buffer for transfers; runs synchronously. */
t2s_status gpu_transfer_begin(gpu_ctx *ctx, VkCommandBuffer *cmd);
t2s_status gpu_transfer_end(gpu_ctx *ctx);
void gpu_print_profile(gpu_ctx *ctx);
/* The descriptor type of binding i of an op: storage buffer, uniform or storage texel buffer. */
static inline VkDescriptorType gpu_binding_type(const gpu_op_info *info, uint32_t i)
{
    if ((info->image_mask >> i) & 1) return VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
    return (info->texel_mask >> i) & 1 ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

#endif

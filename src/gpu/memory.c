/* Device memory: a few large chunks (VkBuffer + VkDeviceMemory each), sub-allocated with a
 * first-fit free list. Unified-memory devices (lavapipe, integrated GPUs) map chunks directly;
 * discrete GPUs, and any device under T2S_PROFILE_KIND=gpu, go through one staging buffer. */
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "gpu/gpu_internal.h"

#define CHUNK_BYTES (256ull << 20)
#define STAGING_BYTES (64ull << 20)
#define ALLOC_ALIGN 256ull /* >= every device's minStorageBufferOffsetAlignment we know of */

static int find_memory_type(gpu_ctx *ctx, uint32_t type_bits, VkMemoryPropertyFlags want)
{
    VkPhysicalDeviceMemoryProperties mp;
    vkGetPhysicalDeviceMemoryProperties(ctx->phys, &mp);
    for (uint32_t i = 0; i < mp.memoryTypeCount; i++)
        if ((type_bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want) return (int)i;
    return -1;
}

/* map: map the memory where it is host-visible (*mapped stays NULL otherwise) */
static t2s_status create_buffer(gpu_ctx *ctx, uint64_t size, VkBufferUsageFlags usage, int mem_type, int map,
                                VkBuffer *buf, VkDeviceMemory *mem, void **mapped)
{
    VkBufferCreateInfo bci = {.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO,
                              .size = size,
                              .usage = usage,
                              .sharingMode = VK_SHARING_MODE_EXCLUSIVE};
    VK_CHECK(vkCreateBuffer(ctx->device, &bci, NULL, buf));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(ctx->device, *buf, &req);
    if (!(req.memoryTypeBits & (1u << mem_type))) {
        vkDestroyBuffer(ctx->device, *buf, NULL);
        return t2s_fail(T2S_E_RUNTIME, "buffer cannot use the chosen memory type %d", mem_type);
    }
    VkMemoryAllocateInfo mai = {.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO,
                                .allocationSize = req.size,
                                .memoryTypeIndex = (uint32_t)mem_type};
    VkResult r = vkAllocateMemory(ctx->device, &mai, NULL, mem);
    if (r != VK_SUCCESS) {
        vkDestroyBuffer(ctx->device, *buf, NULL);
        return t2s_fail(T2S_E_RUNTIME, "out of device memory allocating %.1f MiB (%s; %.1f MiB already reserved)",
                        size / 1048576.0, gpu_vk_result_name(r), ctx->bytes_reserved / 1048576.0);
    }
    VK_CHECK(vkBindBufferMemory(ctx->device, *buf, *mem, 0));
    *mapped = NULL;
    if (map) {
        VkPhysicalDeviceMemoryProperties mp;
        vkGetPhysicalDeviceMemoryProperties(ctx->phys, &mp);
        if (mp.memoryTypes[mem_type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)
            VK_CHECK(vkMapMemory(ctx->device, *mem, 0, VK_WHOLE_SIZE, 0, mapped));
    }
    return T2S_OK;
}

t2s_status gpu_memory_init(gpu_ctx *ctx)
{
    const VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | GPU_TEXEL_USAGE | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                     VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    /* probe memory type bits with a small buffer */
    VkBufferCreateInfo bci = {.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO, .size = 4096, .usage = usage};
    VkBuffer probe;
    VK_CHECK(vkCreateBuffer(ctx->device, &bci, NULL, &probe));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(ctx->device, probe, &req);
    vkDestroyBuffer(ctx->device, probe, NULL);
    const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    int t = -1;
    /* a forced GPU profile uses memory as on a discrete GPU: device-local, not mapped (unless only
     * host memory exists), so the staging copies a discrete GPU needs run on any device */
    const int forced_gpu = ctx->prof.profile_forced && !ctx->prof.is_cpu;
    if (ctx->prof.device_type != VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU && !forced_gpu)
        t = find_memory_type(ctx, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | host);
    if (t >= 0) {
        ctx->prof.unified_memory = 1;
    } else {
        t = find_memory_type(ctx, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        if (t < 0) t = find_memory_type(ctx, req.memoryTypeBits, host), ctx->prof.unified_memory = t >= 0;
    }
    ctx->map_chunks = ctx->prof.unified_memory || !forced_gpu;
    if (t < 0) return t2s_fail(T2S_E_RUNTIME, "no usable memory type for storage buffers");
    ctx->mem_type_device = (uint32_t)t;
    int s = find_memory_type(ctx, req.memoryTypeBits, host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    if (s < 0) s = find_memory_type(ctx, req.memoryTypeBits, host);
    if (s < 0) return t2s_fail(T2S_E_RUNTIME, "no host-visible memory type for staging");
    ctx->mem_type_staging = (uint32_t)s;
    ctx->align = ALLOC_ALIGN;
    if (ctx->prof.storage_align > ctx->align) ctx->align = ctx->prof.storage_align;

    VkFenceCreateInfo fci = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VK_CHECK(vkCreateFence(ctx->device, &fci, NULL, &ctx->transfer_fence));
    VkCommandBufferAllocateInfo cai = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
                                       .commandPool = ctx->pool,
                                       .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
                                       .commandBufferCount = 1};
    VK_CHECK(vkAllocateCommandBuffers(ctx->device, &cai, &ctx->transfer_cmd));
    return T2S_OK;
}

void gpu_memory_destroy(gpu_ctx *ctx)
{
    if (!ctx->device) return;
    for (uint32_t i = 0; i < ctx->n_chunks; i++) {
        gpu_chunk *c = &ctx->chunks[i];
        if (c->buffer) vkDestroyBuffer(ctx->device, c->buffer, NULL);
        if (c->memory) vkFreeMemory(ctx->device, c->memory, NULL);
        free(c->free_list);
    }
    free(ctx->chunks);
    if (ctx->staging) vkDestroyBuffer(ctx->device, ctx->staging, NULL);
    if (ctx->staging_memory) vkFreeMemory(ctx->device, ctx->staging_memory, NULL);
    if (ctx->transfer_fence) vkDestroyFence(ctx->device, ctx->transfer_fence, NULL);
}

gpu_chunk *gpu_chunk_of(gpu_ctx *ctx, gpu_buf b)
{
    GPU_ASSERT(b.chunk >= 1 && b.chunk <= ctx->n_chunks, "invalid gpu_buf (chunk %u)", b.chunk);
    return &ctx->chunks[b.chunk - 1];
}

/* Room for n free blocks; gpu_alloc reserves it so that gpu_free (which cannot fail) never
 * allocates. 0 when out of memory. */
static int chunk_reserve(gpu_chunk *c, uint32_t n)
{
    if (c->cap_free >= n) return 1;
    uint32_t cap = c->cap_free ? 2 * c->cap_free : 16;
    if (cap < n) cap = n;
    gpu_block *grown = realloc(c->free_list, cap * sizeof *grown);
    if (!grown) return 0;
    c->free_list = grown;
    c->cap_free = cap;
    return 1;
}

static int chunk_take(gpu_chunk *c, uint64_t size, uint64_t *offset)
{
    if (!chunk_reserve(c, c->n_live + 2)) return 0;
    for (uint32_t i = 0; i < c->n_free; i++) {
        gpu_block *f = &c->free_list[i];
        if (f->size >= size) {
            *offset = f->offset;
            f->offset += size;
            f->size -= size;
            if (f->size == 0) {
                memmove(f, f + 1, (c->n_free - i - 1) * sizeof *f);
                c->n_free--;
            }
            c->n_live++;
            return 1;
        }
    }
    return 0;
}

static void chunk_give(gpu_chunk *c, uint64_t offset, uint64_t size)
{
    uint32_t i = 0;
    while (i < c->n_free && c->free_list[i].offset < offset) i++;
    GPU_ASSERT(c->n_free < c->cap_free, "gpu memory: free list not reserved (%u blocks)", c->n_free);
    memmove(c->free_list + i + 1, c->free_list + i, (c->n_free - i) * sizeof *c->free_list);
    c->free_list[i] = (gpu_block){offset, size};
    c->n_free++;
    /* coalesce with the next, then the previous block */
    if (i + 1 < c->n_free && c->free_list[i].offset + c->free_list[i].size == c->free_list[i + 1].offset) {
        c->free_list[i].size += c->free_list[i + 1].size;
        memmove(c->free_list + i + 1, c->free_list + i + 2, (c->n_free - i - 2) * sizeof *c->free_list);
        c->n_free--;
    }
    if (i > 0 && c->free_list[i - 1].offset + c->free_list[i - 1].size == c->free_list[i].offset) {
        c->free_list[i - 1].size += c->free_list[i].size;
        memmove(c->free_list + i, c->free_list + i + 1, (c->n_free - i - 1) * sizeof *c->free_list);
        c->n_free--;
    }
}

t2s_status gpu_alloc(gpu_ctx *ctx, uint64_t bytes, gpu_buf *out)
{
    *out = (gpu_buf){0};
    if (bytes == 0) bytes = 4;
    uint64_t size = (bytes + ctx->align - 1) / ctx->align * ctx->align;
    uint64_t offset;
    for (uint32_t i = 0; i < ctx->n_chunks; i++) {
        if (chunk_take(&ctx->chunks[i], size, &offset)) {
            *out = (gpu_buf){i + 1, offset, bytes};
            goto done;
        }
    }
    {
        uint64_t csize = size > CHUNK_BYTES ? size : CHUNK_BYTES;
        gpu_chunk c = {0};
        c.size = csize;
        void *mapped = NULL;
        T2S_TRY(create_buffer(ctx, csize,
                              VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | GPU_TEXEL_USAGE |
                                  VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                              (int)ctx->mem_type_device, ctx->map_chunks, &c.buffer, &c.memory, &mapped));
        c.mapped = mapped;
        gpu_chunk *grown = chunk_reserve(&c, 2) ? realloc(ctx->chunks, (ctx->n_chunks + 1) * sizeof *grown) : NULL;
        if (!grown) {
            vkDestroyBuffer(ctx->device, c.buffer, NULL);
            vkFreeMemory(ctx->device, c.memory, NULL);
            free(c.free_list);
            return T2S_NOMEM("realloc(gpu chunks)");
        }
        ctx->chunks = grown;
        ctx->chunks[ctx->n_chunks++] = c;
        ctx->bytes_reserved += csize;
        gpu_chunk *nc = &ctx->chunks[ctx->n_chunks - 1];
        chunk_give(nc, 0, csize);
        if (!chunk_take(nc, size, &offset)) return T2S_NOMEM("realloc(gpu free list)");
        *out = (gpu_buf){ctx->n_chunks, offset, bytes};
        T2S_DEBUG("gpu: new memory chunk of %.0f MiB (%.0f MiB reserved)", csize / 1048576.0,
                  ctx->bytes_reserved / 1048576.0);
    }
done:
    ctx->bytes_in_use += size;
    if (ctx->bytes_in_use > ctx->bytes_peak) ctx->bytes_peak = ctx->bytes_in_use;
    if (ctx->bytes_in_use > ctx->bytes_window_peak) ctx->bytes_window_peak = ctx->bytes_in_use;
    return T2S_OK;
}

void gpu_free(gpu_ctx *ctx, gpu_buf *b)
{
    if (!b || b->chunk == 0) return;
    uint64_t size = (b->size + ctx->align - 1) / ctx->align * ctx->align;
    gpu_chunk *c = gpu_chunk_of(ctx, *b);
    c->n_live--;
    chunk_give(c, b->offset, size);
    ctx->bytes_in_use -= size;
    *b = (gpu_buf){0};
}

gpu_buf gpu_view(gpu_buf b, uint64_t offset, uint64_t size)
{
    GPU_ASSERT(offset + size <= b.size, "view [%llu, +%llu) outside a buffer of %llu bytes",
               (unsigned long long)offset, (unsigned long long)size, (unsigned long long)b.size);
    return (gpu_buf){b.chunk, b.offset + offset, size, b.elem};
}

uint64_t gpu_bytes_in_use(const gpu_ctx *ctx) { return ctx->bytes_in_use; }
uint64_t gpu_bytes_peak(const gpu_ctx *ctx) { return ctx->bytes_peak; }
uint64_t gpu_bytes_reserved(const gpu_ctx *ctx) { return ctx->bytes_reserved; }

uint64_t gpu_bytes_peak_window(gpu_ctx *ctx)
{
    uint64_t peak = ctx->bytes_window_peak > ctx->bytes_in_use ? ctx->bytes_window_peak : ctx->bytes_in_use;
    ctx->bytes_window_peak = ctx->bytes_in_use;
    return peak;
}

t2s_status gpu_transfer_begin(gpu_ctx *ctx, VkCommandBuffer *cmd)
{
    VK_CHECK(vkResetCommandBuffer(ctx->transfer_cmd, 0));
    VkCommandBufferBeginInfo bi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO,
                                   .flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT};
    VK_CHECK(vkBeginCommandBuffer(ctx->transfer_cmd, &bi));
    /* order after everything submitted before (sequences may have written what we copy) */
    VkMemoryBarrier mb = {.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER,
                          .srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_HOST_WRITE_BIT,
                          .dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT};
    vkCmdPipelineBarrier(ctx->transfer_cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                         VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, NULL, 0, NULL);
    *cmd = ctx->transfer_cmd;
    return T2S_OK;
}

t2s_status gpu_transfer_end(gpu_ctx *ctx)
{
    VkMemoryBarrier mb = {.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER,
                          .srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT,
                          .dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT};
    vkCmdPipelineBarrier(ctx->transfer_cmd, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, NULL, 0, NULL);
    VK_CHECK(vkEndCommandBuffer(ctx->transfer_cmd));
    VkSubmitInfo si = {.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO, .commandBufferCount = 1, .pCommandBuffers = &ctx->transfer_cmd};
    VK_CHECK(vkResetFences(ctx->device, 1, &ctx->transfer_fence));
    VK_CHECK(vkQueueSubmit(ctx->queue, 1, &si, ctx->transfer_fence));
    VK_CHECK(vkWaitForFences(ctx->device, 1, &ctx->transfer_fence, VK_TRUE, UINT64_MAX));
    return T2S_OK;
}

static t2s_status ensure_staging(gpu_ctx *ctx)
{
    if (ctx->staging) return T2S_OK;
    T2S_TRY(create_buffer(ctx, STAGING_BYTES, VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                          (int)ctx->mem_type_staging, 1, &ctx->staging, &ctx->staging_memory, &ctx->staging_mapped));
    ctx->staging_size = STAGING_BYTES;
    return T2S_OK;
}

static void check_range(gpu_buf b, uint64_t offset, uint64_t bytes)
{
    GPU_ASSERT(offset + bytes <= b.size, "transfer [%llu, +%llu) outside a buffer of %llu bytes",
               (unsigned long long)offset, (unsigned long long)bytes, (unsigned long long)b.size);
}

t2s_status gpu_upload(gpu_ctx *ctx, gpu_buf dst, uint64_t offset, const void *src, uint64_t bytes)
{
    check_range(dst, offset, bytes);
    gpu_chunk *c = gpu_chunk_of(ctx, dst);
    if (c->mapped) {
        memcpy(c->mapped + dst.offset + offset, src, bytes);
        return T2S_OK;
    }
    T2S_TRY(ensure_staging(ctx));
    for (uint64_t done = 0; done < bytes; done += ctx->staging_size) {
        uint64_t n = bytes - done < ctx->staging_size ? bytes - done : ctx->staging_size;
        memcpy(ctx->staging_mapped, (const char *)src + done, n);
        VkCommandBuffer cmd;
        T2S_TRY(gpu_transfer_begin(ctx, &cmd));
        VkBufferCopy region = {.srcOffset = 0, .dstOffset = dst.offset + offset + done, .size = n};
        vkCmdCopyBuffer(cmd, ctx->staging, c->buffer, 1, &region);
        T2S_TRY(gpu_transfer_end(ctx));
    }
    return T2S_OK;
}

t2s_status gpu_download(gpu_ctx *ctx, gpu_buf src, uint64_t offset, void *dst, uint64_t bytes)
{
    check_range(src, offset, bytes);
    gpu_chunk *c = gpu_chunk_of(ctx, src);
    if (c->mapped) {
        memcpy(dst, c->mapped + src.offset + offset, bytes);
        return T2S_OK;
    }
    T2S_TRY(ensure_staging(ctx));
    for (uint64_t done = 0; done < bytes; done += ctx->staging_size) {
        uint64_t n = bytes - done < ctx->staging_size ? bytes - done : ctx->staging_size;
        VkCommandBuffer cmd;
        T2S_TRY(gpu_transfer_begin(ctx, &cmd));
        VkBufferCopy region = {.srcOffset = src.offset + offset + done, .dstOffset = 0, .size = n};
        vkCmdCopyBuffer(cmd, c->buffer, ctx->staging, 1, &region);
        T2S_TRY(gpu_transfer_end(ctx));
        memcpy((char *)dst + done, ctx->staging_mapped, n);
    }
    return T2S_OK;
}

t2s_status gpu_fill(gpu_ctx *ctx, gpu_buf dst, uint32_t word)
{
    GPU_ASSERT(dst.size % 4 == 0 && dst.offset % 4 == 0, "gpu_fill needs 4-byte multiples");
    gpu_chunk *c = gpu_chunk_of(ctx, dst);
    if (c->mapped) {
        uint32_t *p = (uint32_t *)(c->mapped + dst.offset);
        for (uint64_t i = 0; i < dst.size / 4; i++) p[i] = word;
        return T2S_OK;
    }
    VkCommandBuffer cmd;
    T2S_TRY(gpu_transfer_begin(ctx, &cmd));
    vkCmdFillBuffer(cmd, c->buffer, dst.offset, dst.size, word);
    return gpu_transfer_end(ctx);
}

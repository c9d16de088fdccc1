/* Recorded command sequences. A sequence is recorded once and can be submitted many times;
 * barriers are placed automatically: a dispatch that reads a range written since the last
 * barrier, or writes a range read or written since then, gets one global memory barrier first. */
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "gpu/gpu_internal.h"

#define PROFILE_QUERY_CAP 8192

static const VkPipelineStageFlags ALL_WORK = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
static const VkAccessFlags ALL_ACCESS = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                                        VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;

static void record_error(gpu_seq *s, t2s_status st)
{
    if (s->error == T2S_OK) s->error = st;
}

static void barrier(gpu_seq *s, VkPipelineStageFlags src, VkAccessFlags src_access, VkPipelineStageFlags dst,
                    VkAccessFlags dst_access)
{
    VkMemoryBarrier mb = {.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER, .srcAccessMask = src_access, .dstAccessMask = dst_access};
    vkCmdPipelineBarrier(s->cmd, src, dst, 0, 1, &mb, 0, NULL, 0, NULL);
}

static t2s_status begin(gpu_seq *s)
{
    VK_CHECK(vkResetCommandBuffer(s->cmd, 0));
    VkCommandBufferBeginInfo bi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    VK_CHECK(vkBeginCommandBuffer(s->cmd, &bi));
    /* Order after host writes and after whatever was submitted earlier: each submission of a
     * sequence may consume what an earlier one (or an upload) produced. */
    barrier(s, VK_PIPELINE_STAGE_HOST_BIT | ALL_WORK, VK_ACCESS_HOST_WRITE_BIT | ALL_ACCESS, ALL_WORK, ALL_ACCESS);
    s->recording = 1;
    s->error = T2S_OK;
    s->n_reads = s->n_writes = 0;
    s->n_dispatches = s->n_barriers = 0;
    s->n_queries = 0;
    for (uint32_t i = 0; i < s->n_views; i++) vkDestroyBufferView(s->ctx->device, s->views[i], NULL);
    s->n_views = 0;
    /* the sets of the last recording go with it (the sequence is not pending here) */
    for (uint32_t i = 0; i < s->n_pools; i++) {
        gpu_desc_pool *p = &s->pools[i];
        if (p->sets_used) VK_CHECK(vkResetDescriptorPool(s->ctx->device, p->pool, 0));
        p->sets_used = p->storage_used = p->texel_used = p->image_used = 0;
    }
    s->cur_pool = 0;
    if (s->queries) vkCmdResetQueryPool(s->cmd, s->queries, 0, s->query_cap);
    return T2S_OK;
}

t2s_status gpu_seq_create(gpu_ctx *ctx, gpu_seq **out)
{
    *out = NULL;
    gpu_seq *s = calloc(1, sizeof *s);
    if (!s) return T2S_NOMEM("allocation");
    s->ctx = ctx;
    VkCommandBufferAllocateInfo cai = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
                                       .commandPool = ctx->pool,
                                       .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
                                       .commandBufferCount = 1};
    VkFenceCreateInfo fci = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (vkAllocateCommandBuffers(ctx->device, &cai, &s->cmd) != VK_SUCCESS ||
        vkCreateFence(ctx->device, &fci, NULL, &s->fence) != VK_SUCCESS) {
        gpu_seq_destroy(s);
        return t2s_fail(T2S_E_RUNTIME, "cannot create a command buffer");
    }
    if (ctx->profile) {
        VkQueryPoolCreateInfo qci = {.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO,
                                     .queryType = VK_QUERY_TYPE_TIMESTAMP,
                                     .queryCount = PROFILE_QUERY_CAP};
        if (vkCreateQueryPool(ctx->device, &qci, NULL, &s->queries) == VK_SUCCESS) {
            s->query_cap = PROFILE_QUERY_CAP;
            s->query_ops = calloc(PROFILE_QUERY_CAP / 2, sizeof *s->query_ops);
            if (!s->query_ops) {
                gpu_seq_destroy(s);
                return T2S_NOMEM("calloc(profile query ops)");
            }
        }
    }
    t2s_status st = begin(s);
    if (st != T2S_OK) { gpu_seq_destroy(s); return st; }
    *out = s;
    return T2S_OK;
}

void gpu_seq_destroy(gpu_seq *s)
{
    if (!s) return;
    gpu_ctx *ctx = s->ctx;
    if (s->submitted) vkWaitForFences(ctx->device, 1, &s->fence, VK_TRUE, UINT64_MAX);
    if (s->recording) vkEndCommandBuffer(s->cmd);
    if (s->queries) vkDestroyQueryPool(ctx->device, s->queries, NULL);
    if (s->fence) vkDestroyFence(ctx->device, s->fence, NULL);
    if (s->cmd) vkFreeCommandBuffers(ctx->device, ctx->pool, 1, &s->cmd);
    for (uint32_t i = 0; i < s->n_views; i++) vkDestroyBufferView(ctx->device, s->views[i], NULL);
    free(s->views);
    for (uint32_t i = 0; i < s->n_pools; i++) vkDestroyDescriptorPool(ctx->device, s->pools[i].pool, NULL);
    free(s->pools);
    free(s->reads);
    free(s->writes);
    free(s->query_ops);
    free(s);
}

t2s_status gpu_seq_reset(gpu_seq *s)
{
    if (s->submitted) T2S_TRY(gpu_seq_wait(s));
    if (s->recording) vkEndCommandBuffer(s->cmd);
    s->recording = 0;
    return begin(s);
}

static int overlaps(const gpu_range *list, uint32_t n, gpu_range r)
{
    for (uint32_t i = 0; i < n; i++)
        if (list[i].chunk == r.chunk && list[i].begin < r.end && r.begin < list[i].end) return 1;
    return 0;
}

static void push_range(gpu_range **list, uint32_t *n, uint32_t *cap, gpu_range r)
{
    for (uint32_t i = 0; i < *n; i++) /* extend an identical or touching range instead of growing */
        if ((*list)[i].chunk == r.chunk && (*list)[i].begin <= r.end && r.begin <= (*list)[i].end) {
            if (r.begin < (*list)[i].begin) (*list)[i].begin = r.begin;
            if (r.end > (*list)[i].end) (*list)[i].end = r.end;
            return;
        }
    if (*n == *cap) {
        *cap = *cap ? 2 * *cap : 32;
        *list = realloc(*list, *cap * sizeof **list);
    }
    (*list)[(*n)++] = r;
}

/* Insert a barrier when this access set conflicts with what is pending, then record it. */
static void track(gpu_seq *s, const gpu_range *r, const int *written, uint32_t n)
{
    int conflict = 0;
    for (uint32_t i = 0; i < n && !conflict; i++)
        conflict = overlaps(s->writes, s->n_writes, r[i]) || (written[i] && overlaps(s->reads, s->n_reads, r[i]));
    if (conflict) {
        barrier(s, ALL_WORK, ALL_ACCESS, ALL_WORK, ALL_ACCESS);
        s->n_barriers++;
        s->n_reads = s->n_writes = 0;
    }
    for (uint32_t i = 0; i < n; i++) {
        if (written[i]) push_range(&s->writes, &s->n_writes, &s->cap_writes, r[i]);
        else push_range(&s->reads, &s->n_reads, &s->cap_reads, r[i]);
    }
}

/* The format of a uniform texel buffer view: 1 or 4 components (the op's texel_floats) of float
 * or half (the bound range's elem). */
static VkFormat texel_format(uint32_t floats, int half)
{
    if (half) return floats == 4 ? VK_FORMAT_R16G16B16A16_SFLOAT : VK_FORMAT_R16_SFLOAT;
    return floats == 4 ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT;
}

/* A view of b for a uniform texel buffer binding, owned by the sequence (it must live as long
 * as the recorded commands). VK_NULL_HANDLE after recording the error. */
static VkBufferView texel_view(gpu_seq *s, VkBuffer buffer, gpu_buf b, VkFormat format)
{
    if (s->n_views == s->cap_views) {
        uint32_t cap = s->cap_views ? 2 * s->cap_views : 16;
        VkBufferView *v = realloc(s->views, cap * sizeof *v);
        if (!v) { record_error(s, T2S_NOMEM("allocation")); return VK_NULL_HANDLE; }
        s->views = v;
        s->cap_views = cap;
    }
    VkBufferViewCreateInfo ci = {.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO,
                                 .buffer = buffer,
                                 .format = format,
                                 .offset = b.offset,
                                 .range = b.size};
    VkBufferView view;
    VkResult r = vkCreateBufferView(s->ctx->device, &ci, NULL, &view);
    if (r != VK_SUCCESS) {
        record_error(s, t2s_fail(T2S_E_RUNTIME, "vkCreateBufferView failed: %s", gpu_vk_result_name(r)));
        return VK_NULL_HANDLE;
    }
    s->views[s->n_views++] = view;
    return view;
}

/* A descriptor set for one dispatch of op, from the sequence's pools: the current pool while it
 * has room for the op's descriptors, else the next one (kept from an earlier recording, or new,
 * twice the sets of all before it, each set sized for the largest op). VK_NULL_HANDLE after
 * recording the error. */
static VkDescriptorSet alloc_set(gpu_seq *s, gpu_op op)
{
    gpu_ctx *ctx = s->ctx;
    const gpu_op_info *info = gpu_op_get(op);
    uint32_t texel = (uint32_t)__builtin_popcount(info->texel_mask), storage = info->n_bindings - texel;
    uint32_t image = (uint32_t)__builtin_popcount(info->image_mask);
    texel -= image;
    for (;; s->cur_pool++) {
        if (s->cur_pool == s->n_pools) {
            uint32_t sets = 64;
            for (uint32_t i = 0; i < s->n_pools; i++) sets += 2 * s->pools[i].sets;
            gpu_desc_pool *grown = realloc(s->pools, (s->n_pools + 1) * sizeof *grown);
            if (!grown) { record_error(s, T2S_NOMEM("realloc(descriptor pools)")); return VK_NULL_HANDLE; }
            s->pools = grown;
            gpu_desc_pool np = {.sets = sets, .storage = sets * ctx->set_storage_max, .texel = sets * ctx->set_texel_max,
                                .image = sets * ctx->set_image_max};
            VkDescriptorPoolSize sizes[3];
            uint32_t n_sizes = 0;
            if (np.storage) sizes[n_sizes++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, np.storage};
            if (np.texel) sizes[n_sizes++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, np.texel};
            if (np.image) sizes[n_sizes++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, np.image};
            VkDescriptorPoolCreateInfo pci = {.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO,
                                              .maxSets = sets,
                                              .poolSizeCount = n_sizes,
                                              .pPoolSizes = sizes};
            VkResult r = vkCreateDescriptorPool(ctx->device, &pci, NULL, &np.pool);
            if (r != VK_SUCCESS) {
                record_error(s, t2s_fail(T2S_E_RUNTIME, "vkCreateDescriptorPool failed: %s", gpu_vk_result_name(r)));
                return VK_NULL_HANDLE;
            }
            s->pools[s->n_pools++] = np;
        }
        gpu_desc_pool *p = &s->pools[s->cur_pool];
        if (p->sets_used < p->sets && p->storage_used + storage <= p->storage && p->texel_used + texel <= p->texel &&
            p->image_used + image <= p->image) {
            VkDescriptorSetAllocateInfo ai = {.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO,
                                              .descriptorPool = p->pool,
                                              .descriptorSetCount = 1,
                                              .pSetLayouts = &ctx->ops[op].set_layout};
            VkDescriptorSet set;
            VkResult r = vkAllocateDescriptorSets(ctx->device, &ai, &set);
            if (r != VK_SUCCESS) {
                record_error(s, t2s_fail(T2S_E_RUNTIME, "vkAllocateDescriptorSets failed: %s", gpu_vk_result_name(r)));
                return VK_NULL_HANDLE;
            }
            p->sets_used++;
            p->storage_used += storage;
            p->texel_used += texel;
            p->image_used += image;
            return set;
        }
    }
}

static gpu_range range_of(gpu_buf b) { return (gpu_range){b.chunk, b.offset, b.offset + b.size}; }

void gpu_cmd_dispatch(gpu_seq *s, gpu_op op, const gpu_buf *bindings, uint32_t n_bindings, const void *push,
                      uint32_t push_bytes, uint32_t nx, uint32_t ny, uint32_t nz)
{
    gpu_cmd_dispatch_spec(s, op, NULL, 0, bindings, n_bindings, push, push_bytes, nx, ny, nz);
}

void gpu_cmd_dispatch_spec(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec, const gpu_buf *bindings,
                           uint32_t n_bindings, const void *push, uint32_t push_bytes, uint32_t nx, uint32_t ny,
                           uint32_t nz)
{
    gpu_ctx *ctx = s->ctx;
    const gpu_op_info *info = gpu_op_get(op);
    GPU_ASSERT(s->recording, "%s: sequence is not recording", info->name);
    GPU_ASSERT(n_bindings == info->n_bindings, "%s: %u bindings given, its shader declares %u", info->name, n_bindings,
               info->n_bindings);
    GPU_ASSERT(push_bytes == info->push_bytes, "%s: %u push-constant bytes given, its shader declares %u", info->name,
               push_bytes, info->push_bytes);
    if (nx == 0 || ny == 0 || nz == 0) return; /* empty problem: nothing to do */
    uint32_t groups[3] = {(nx + info->den[0] - 1) / info->den[0], (ny + info->den[1] - 1) / info->den[1],
                          (nz + info->den[2] - 1) / info->den[2]};
    static const char axis[3] = {'x', 'y', 'z'};
    for (int i = 0; i < 3; i++)
        if (groups[i] > ctx->prof.max_workgroup_count[i]) {
            record_error(s, t2s_fail(T2S_E_RUNTIME, "%s: %u workgroups in %c exceed the device's maxComputeWorkGroupCount "
                                     "%u: a smaller image size, batch or mesh fits", info->name, groups[i], axis[i],
                                     ctx->prof.max_workgroup_count[i]));
            return;
        }
    VkDescriptorBufferInfo bi[16];
    VkBufferView tv[16];
    VkWriteDescriptorSet w[16];
    gpu_range ranges[16];
    int written[16];
    for (uint32_t i = 0; i < n_bindings; i++) {
        gpu_chunk *c = gpu_chunk_of(ctx, bindings[i]);
        GPU_ASSERT(bindings[i].offset % ctx->prof.storage_align == 0, "%s: binding %u offset %llu not aligned to %llu",
                   info->name, i, (unsigned long long)bindings[i].offset, (unsigned long long)ctx->prof.storage_align);
        if (bindings[i].size > ctx->prof.max_storage_range) {
            record_error(s, t2s_fail(T2S_E_RUNTIME, "%s: binding %u is %llu MiB, more than the device's "
                                     "maxStorageBufferRange %llu MiB: a smaller image size, batch or mesh fits",
                                     info->name, i, (unsigned long long)(bindings[i].size >> 20),
                                     (unsigned long long)(ctx->prof.max_storage_range >> 20)));
            return;
        }
        GPU_ASSERT(bindings[i].offset + bindings[i].size <= c->size, "%s: binding %u outside its chunk", info->name, i);
        bi[i] = (VkDescriptorBufferInfo){c->buffer, bindings[i].offset, bindings[i].size};
        w[i] = (VkWriteDescriptorSet){.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                                      .dstBinding = i,
                                      .descriptorCount = 1,
                                      .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                      .pBufferInfo = &bi[i]};
        if ((info->texel_mask >> i) & 1) {
            /* the range's own element format picks the view: fp16 weights read as R16 texels */
            int half = bindings[i].elem == GPU_ELEM_F16;
            uint64_t texel_bytes = (half ? 2u : 4u) * info->texel_floats;
            GPU_ASSERT(bindings[i].offset % ctx->prof.texel_align == 0 && bindings[i].size % texel_bytes == 0,
                       "%s: binding %u (%llu bytes at %llu) cannot be a texel buffer", info->name, i,
                       (unsigned long long)bindings[i].size, (unsigned long long)bindings[i].offset);
            if (bindings[i].size / texel_bytes > ctx->prof.max_texel_elements) {
                record_error(s, t2s_fail(T2S_E_RUNTIME, "%s: binding %u is %llu texels, more than the device's "
                                         "maxTexelBufferElements %llu: a smaller image size, batch or mesh fits",
                                         info->name, i, (unsigned long long)(bindings[i].size / texel_bytes),
                                         (unsigned long long)ctx->prof.max_texel_elements));
                return;
            }
            GPU_ASSERT(!half || ctx->prof.texel_f16, "%s: binding %u: the device cannot read fp16 texel buffers",
                       info->name, i);
            tv[i] = texel_view(s, c->buffer, bindings[i], texel_format(info->texel_floats, half));
            if (tv[i] == VK_NULL_HANDLE) return;
            w[i].descriptorType = gpu_binding_type(info, i);
            w[i].pBufferInfo = NULL;
            w[i].pTexelBufferView = &tv[i];
        }
        ranges[i] = range_of(bindings[i]);
        written[i] = (info->write_mask >> i) & 1;
    }
    VkPipeline pipeline;
    t2s_status st = gpu_pipeline_get(ctx, op, spec, n_spec, &pipeline);
    if (st != T2S_OK) { record_error(s, st); return; }
    VkDescriptorSet set = VK_NULL_HANDLE;
    if (!ctx->cmd_push_descriptor && (set = alloc_set(s, op)) == VK_NULL_HANDLE) return;
    track(s, ranges, written, n_bindings);
    int timed = s->queries && s->n_queries + 2 <= s->query_cap;
    if (timed) vkCmdWriteTimestamp(s->cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, s->queries, s->n_queries);
    vkCmdBindPipeline(s->cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
    if (ctx->cmd_push_descriptor) {
        ctx->cmd_push_descriptor(s->cmd, VK_PIPELINE_BIND_POINT_COMPUTE, ctx->ops[op].layout, 0, n_bindings, w);
    } else {
        gpu_desc_entry e[16];
        for (uint32_t i = 0; i < n_bindings; i++) {
            if (w[i].descriptorType != VK_DESCRIPTOR_TYPE_STORAGE_BUFFER) e[i].texel_view = tv[i];
            else e[i].buffer = bi[i];
        }
        vkUpdateDescriptorSetWithTemplate(ctx->device, set, ctx->ops[op].update_template, e);
        vkCmdBindDescriptorSets(s->cmd, VK_PIPELINE_BIND_POINT_COMPUTE, ctx->ops[op].layout, 0, 1, &set, 0, NULL);
    }
    if (push_bytes) vkCmdPushConstants(s->cmd, ctx->ops[op].layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
    vkCmdDispatch(s->cmd, groups[0], groups[1], groups[2]);
    if (timed) {
        vkCmdWriteTimestamp(s->cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, s->queries, s->n_queries + 1);
        s->query_ops[s->n_queries / 2] = op;
        s->n_queries += 2;
    }
    s->n_dispatches++;
}

void gpu_cmd_dispatch_wide(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec, const gpu_buf *bindings,
                           uint32_t n_bindings, const void *push, uint32_t push_bytes, uint64_t nx, uint32_t ny,
                           int spill)
{
    const gpu_op_info *info = gpu_op_get(op);
    GPU_ASSERT((spill == 1 && ny == 1) || spill == 2, "%s: spill into y needs ny == 1, or spill into z", info->name);
    GPU_ASSERT(info->den[spill] == 1, "%s: the spill dimension must cover one element per workgroup", info->name);
    uint64_t max_x = s->ctx->prof.max_workgroup_count[0], groups = (nx + info->den[0] - 1) / info->den[0];
    uint64_t rows = groups <= max_x ? 1 : (groups + max_x - 1) / max_x;
    /* the fewest workgroups per row that still cover nx in `rows` rows: tails stay short */
    uint64_t per_row = (groups + rows - 1) / rows;
    GPU_ASSERT(per_row * info->den[0] * rows <= 0x100000000ull, "%s: %llu elements overflow a 32-bit index", info->name,
               (unsigned long long)nx);
    uint32_t ex = rows == 1 ? (uint32_t)nx : (uint32_t)(per_row * info->den[0]);
    if (spill == 1) gpu_cmd_dispatch_spec(s, op, spec, n_spec, bindings, n_bindings, push, push_bytes, ex, (uint32_t)rows, 1);
    else gpu_cmd_dispatch_spec(s, op, spec, n_spec, bindings, n_bindings, push, push_bytes, ex, ny, (uint32_t)rows);
}

void gpu_cmd_fill(gpu_seq *s, gpu_buf dst, uint32_t word)
{
    GPU_ASSERT(s->recording, "fill: sequence is not recording");
    GPU_ASSERT(dst.size % 4 == 0 && dst.offset % 4 == 0, "fill needs 4-byte multiples");
    gpu_range r = range_of(dst);
    int w = 1;
    track(s, &r, &w, 1);
    vkCmdFillBuffer(s->cmd, gpu_chunk_of(s->ctx, dst)->buffer, dst.offset, dst.size, word);
}

void gpu_cmd_copy(gpu_seq *s, gpu_buf src, gpu_buf dst)
{
    GPU_ASSERT(s->recording, "copy: sequence is not recording");
    GPU_ASSERT(src.size == dst.size, "copy: sizes differ (%llu vs %llu)", (unsigned long long)src.size,
               (unsigned long long)dst.size);
    gpu_range r[2] = {range_of(src), range_of(dst)};
    int w[2] = {0, 1};
    track(s, r, w, 2);
    VkBufferCopy region = {src.offset, dst.offset, src.size};
    vkCmdCopyBuffer(s->cmd, gpu_chunk_of(s->ctx, src)->buffer, gpu_chunk_of(s->ctx, dst)->buffer, 1, &region);
}

void gpu_cmd_barrier(gpu_seq *s)
{
    barrier(s, ALL_WORK, ALL_ACCESS, ALL_WORK, ALL_ACCESS);
    s->n_barriers++;
    s->n_reads = s->n_writes = 0;
}

t2s_status gpu_seq_end(gpu_seq *s)
{
    if (!s->recording) return s->error;
    /* make every write visible to the host (downloads read mapped memory directly) */
    barrier(s, ALL_WORK, VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
            VK_ACCESS_HOST_READ_BIT);
    s->recording = 0;
    VK_CHECK(vkEndCommandBuffer(s->cmd));
    return s->error;
}

t2s_status gpu_seq_submit(gpu_seq *s)
{
    T2S_TRY(gpu_seq_end(s));
    if (s->submitted) T2S_TRY(gpu_seq_wait(s));
    VK_CHECK(vkResetFences(s->ctx->device, 1, &s->fence));
    VkSubmitInfo si = {.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO, .commandBufferCount = 1, .pCommandBuffers = &s->cmd};
    VK_CHECK(vkQueueSubmit(s->ctx->queue, 1, &si, s->fence));
    s->submitted = 1;
    return T2S_OK;
}

static void collect_profile(gpu_seq *s)
{
    if (!s->queries || !s->n_queries) return;
    uint64_t *ts = malloc(s->n_queries * sizeof *ts);
    if (ts && vkGetQueryPoolResults(s->ctx->device, s->queries, 0, s->n_queries, s->n_queries * sizeof *ts, ts,
                                    sizeof *ts, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS) {
        for (uint32_t i = 0; i + 1 < s->n_queries; i += 2) {
            gpu_op_state *st = &s->ctx->ops[s->query_ops[i / 2]];
            st->total_ns += (double)(ts[i + 1] - ts[i]) * s->ctx->prof.timestamp_period_ns;
            st->calls++;
        }
    }
    free(ts);
}

t2s_status gpu_seq_wait(gpu_seq *s)
{
    if (!s->submitted) return T2S_OK;
    VkResult r = vkWaitForFences(s->ctx->device, 1, &s->fence, VK_TRUE, UINT64_MAX);
    s->submitted = 0;
    VK_CHECK(r);
    collect_profile(s);
    return T2S_OK;
}

t2s_status gpu_seq_run(gpu_seq *s)
{
    T2S_TRY(gpu_seq_submit(s));
    return gpu_seq_wait(s);
}

gpu_ctx *gpu_seq_ctx(const gpu_seq *s) { return s->ctx; }
uint32_t gpu_seq_dispatch_count(const gpu_seq *s) { return s->n_dispatches; }
uint32_t gpu_seq_barrier_count(const gpu_seq *s) { return s->n_barriers; }

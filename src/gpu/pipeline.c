/* The op table (src/gpu/op_table.def) and lazily created compute pipelines, one per
 * (op, specialization constants), with a VkPipelineCache persisted under the cache directory. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/algo_versions.h"
#include "core/fs.h"
#include "core/hash.h"
#include "core/log.h"
#include "gpu/gpu_internal.h"
#include "spirv_facts.h"
#include "spirv_registry.h"

/* Rows of op_table.def joined with what tools/spv_reflect read from each row's module. */
static const gpu_op_info op_rows[GPU_OP_COUNT] = {
#define GPU_OP(name, spirv, den_x, den_y, den_z)                                                       \
    [GPU_OP_##name] = {#name, t2s_spv_##spirv, 0, t2s_spv_##spirv##_bindings, t2s_spv_##spirv##_write_mask, \
                       t2s_spv_##spirv##_push_bytes, t2s_spv_##spirv##_texel_mask, t2s_spv_##spirv##_image_mask, \
                       {den_x, den_y, den_z}, 1},
#include "gpu/op_table.def"
#undef GPU_OP
};
static const size_t *const op_words[GPU_OP_COUNT] = {
#define GPU_OP(name, spirv, den_x, den_y, den_z) [GPU_OP_##name] = &t2s_spv_##spirv##_words,
#include "gpu/op_table.def"
#undef GPU_OP
};

/* Build-time checks of the hand-written facts against the reflected ones: every denominator
 * non-zero; op_texel.def names distinct ops, each with texel bindings, floats 1 or 4; and as many
 * rows as ops with texel bindings, so none is missing. */
enum {
#define GPU_OP(name, spirv, den_x, den_y, den_z) op_texel_mask_##name = t2s_spv_##spirv##_texel_mask,
#include "gpu/op_table.def"
#undef GPU_OP
};
#define GPU_OP(name, spirv, den_x, den_y, den_z) \
    _Static_assert((den_x) > 0 && (den_y) > 0 && (den_z) > 0, "op_table.def row " #name ": a zero denominator");
#include "gpu/op_table.def"
#undef GPU_OP
#define GPU_OP_TEXEL(name, floats)                                                                          \
    enum { op_texel_row_##name = 1 }; /* a second row for one op is a redefinition */                       \
    _Static_assert(op_texel_mask_##name != 0, "op_texel.def row " #name ": its shader has no texel bindings"); \
    _Static_assert((floats) == 1 || (floats) == 4, "op_texel.def row " #name ": texel_floats is 1 or 4");
#include "gpu/op_texel.def"
#undef GPU_OP_TEXEL
enum {
    n_texel_rows = 0
#define GPU_OP_TEXEL(name, floats) +1
#include "gpu/op_texel.def"
#undef GPU_OP_TEXEL
    ,
    n_texel_ops = 0
#define GPU_OP(name, spirv, den_x, den_y, den_z) +(t2s_spv_##spirv##_texel_mask != 0)
#include "gpu/op_table.def"
#undef GPU_OP
};
_Static_assert(n_texel_rows == n_texel_ops, "an op with texel bindings has no op_texel.def row");

static gpu_op_info op_infos[GPU_OP_COUNT];
static int op_infos_ready;

const gpu_op_info *gpu_op_get(gpu_op op)
{
    GPU_ASSERT((unsigned)op < GPU_OP_COUNT, "op %d out of range", (int)op);
    if (!op_infos_ready) {
        for (int i = 0; i < GPU_OP_COUNT; i++) {
            op_infos[i] = op_rows[i];
            op_infos[i].spirv_words = *op_words[i];
        }
#define GPU_OP_TEXEL(name, floats) op_infos[GPU_OP_##name].texel_floats = (floats);
#include "gpu/op_texel.def"
#undef GPU_OP_TEXEL
        op_infos_ready = 1;
    }
    return &op_infos[op];
}

static void cache_path(gpu_ctx *ctx, char *out, size_t size)
{
    char dir[900];
    out[0] = 0;
    if (!t2s_cache_dir("pipelines", dir, sizeof dir)) return;
    /* the driver checks its own cache header; the key adds the shaders and the pipeline code */
    uint64_t key = t2s_cache_key("pipelines", T2S_ALGO_PIPELINES);
    snprintf(out, size, "%s/%08x-%08x-%08x-%016llx.bin", dir, ctx->prof.vendor_id, ctx->prof.device_id,
             ctx->prof.driver_version, (unsigned long long)key);
}

t2s_status gpu_pipelines_init(gpu_ctx *ctx)
{
    /* descriptor sets: the largest set of each descriptor type any op declares sizes the pools */
    for (int i = 0; i < GPU_OP_COUNT; i++) {
        const gpu_op_info *info = gpu_op_get((gpu_op)i);
        uint32_t texel = (uint32_t)__builtin_popcount(info->texel_mask), storage = info->n_bindings - texel;
        uint32_t image = (uint32_t)__builtin_popcount(info->image_mask);
        if (storage > ctx->set_storage_max) ctx->set_storage_max = storage;
        if (texel - image > ctx->set_texel_max) ctx->set_texel_max = texel - image;
        if (image > ctx->set_image_max) ctx->set_image_max = image;
    }
    cache_path(ctx, ctx->pipeline_cache_path, sizeof ctx->pipeline_cache_path);
    char *data = NULL;
    size_t size = 0;
    if (ctx->pipeline_cache_path[0] && t2s_read_file(ctx->pipeline_cache_path, &data, &size) != T2S_OK) {
        data = NULL;
        size = 0;
        t2s_clear_error();
    }
    VkPipelineCacheCreateInfo ci = {.sType = VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO,
                                    .initialDataSize = size,
                                    .pInitialData = data};
    VkResult r = vkCreatePipelineCache(ctx->device, &ci, NULL, &ctx->pipeline_cache);
    if (r != VK_SUCCESS && data) { /* stale or foreign cache: start empty */
        ci.initialDataSize = 0;
        ci.pInitialData = NULL;
        r = vkCreatePipelineCache(ctx->device, &ci, NULL, &ctx->pipeline_cache);
    }
    free(data);
    VK_CHECK(r);
    return T2S_OK;
}

void gpu_pipelines_destroy(gpu_ctx *ctx)
{
    if (!ctx->device) return;
    if (ctx->pipeline_cache) {
        size_t size = 0;
        if (ctx->pipeline_cache_path[0] && vkGetPipelineCacheData(ctx->device, ctx->pipeline_cache, &size, NULL) == VK_SUCCESS &&
            size > 0) {
            void *data = malloc(size);
            if (data && vkGetPipelineCacheData(ctx->device, ctx->pipeline_cache, &size, data) == VK_SUCCESS)
                if (t2s_write_file_atomic(ctx->pipeline_cache_path, data, size) != T2S_OK) t2s_clear_error();
            free(data);
        }
        vkDestroyPipelineCache(ctx->device, ctx->pipeline_cache, NULL);
    }
    for (int i = 0; i < GPU_OP_COUNT; i++) {
        gpu_op_state *st = &ctx->ops[i];
        for (uint32_t v = 0; v < st->n_variants; v++) vkDestroyPipeline(ctx->device, st->variants[v].pipeline, NULL);
        free(st->variants);
        if (st->layout) vkDestroyPipelineLayout(ctx->device, st->layout, NULL);
        if (st->update_template) vkDestroyDescriptorUpdateTemplate(ctx->device, st->update_template, NULL);
        if (st->set_layout) vkDestroyDescriptorSetLayout(ctx->device, st->set_layout, NULL);
        if (st->module) vkDestroyShaderModule(ctx->device, st->module, NULL);
    }
}

static t2s_status create_layout(gpu_ctx *ctx, gpu_op op)
{
    const gpu_op_info *info = gpu_op_get(op);
    gpu_op_state *st = &ctx->ops[op];
    VkDescriptorSetLayoutBinding b[16];
    for (uint32_t i = 0; i < info->n_bindings; i++)
        b[i] = (VkDescriptorSetLayoutBinding){.binding = i,
                                              .descriptorType = gpu_binding_type(info, i),
                                              .descriptorCount = 1,
                                              .stageFlags = VK_SHADER_STAGE_COMPUTE_BIT};
    VkDescriptorSetLayoutCreateInfo dci = {.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO,
                                           .flags = ctx->prof.push_descriptors
                                                        ? VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR
                                                        : 0,
                                           .bindingCount = info->n_bindings,
                                           .pBindings = b};
    VK_CHECK(vkCreateDescriptorSetLayout(ctx->device, &dci, NULL, &st->set_layout));
    if (!ctx->prof.push_descriptors) {
        /* descriptor sets are written through an update template (core since Vulkan 1.1): one
         * gpu_desc_entry per binding, in binding order */
        VkDescriptorUpdateTemplateEntry e[16];
        for (uint32_t i = 0; i < info->n_bindings; i++)
            e[i] = (VkDescriptorUpdateTemplateEntry){.dstBinding = i,
                                                     .descriptorCount = 1,
                                                     .descriptorType = b[i].descriptorType,
                                                     .offset = i * sizeof(gpu_desc_entry),
                                                     .stride = sizeof(gpu_desc_entry)};
        VkDescriptorUpdateTemplateCreateInfo tci = {.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_UPDATE_TEMPLATE_CREATE_INFO,
                                                    .descriptorUpdateEntryCount = info->n_bindings,
                                                    .pDescriptorUpdateEntries = e,
                                                    .templateType = VK_DESCRIPTOR_UPDATE_TEMPLATE_TYPE_DESCRIPTOR_SET,
                                                    .descriptorSetLayout = st->set_layout};
        VK_CHECK(vkCreateDescriptorUpdateTemplate(ctx->device, &tci, NULL, &st->update_template));
    }
    VkPushConstantRange pr = {.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT, .offset = 0, .size = info->push_bytes};
    VkPipelineLayoutCreateInfo lci = {.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO,
                                      .setLayoutCount = 1,
                                      .pSetLayouts = &st->set_layout,
                                      .pushConstantRangeCount = info->push_bytes ? 1 : 0,
                                      .pPushConstantRanges = &pr};
    VK_CHECK(vkCreatePipelineLayout(ctx->device, &lci, NULL, &st->layout));
    VkShaderModuleCreateInfo sci = {.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO,
                                    .codeSize = info->spirv_words * sizeof(uint32_t),
                                    .pCode = info->spirv};
    VK_CHECK(vkCreateShaderModule(ctx->device, &sci, NULL, &st->module));
    return T2S_OK;
}

t2s_status gpu_pipeline_get(gpu_ctx *ctx, gpu_op op, const uint32_t *spec, uint32_t n_spec, VkPipeline *out)
{
    GPU_ASSERT(n_spec <= 12, "at most 12 specialization constants");
    gpu_op_state *st = &ctx->ops[op];
    for (uint32_t v = 0; v < st->n_variants; v++)
        if (st->variants[v].n_spec == n_spec && (!n_spec || !memcmp(st->variants[v].spec, spec, n_spec * 4))) {
            *out = st->variants[v].pipeline;
            return T2S_OK;
        }
    if (!st->layout) T2S_TRY(create_layout(ctx, op));
    VkSpecializationMapEntry entries[12];
    for (uint32_t i = 0; i < n_spec; i++) entries[i] = (VkSpecializationMapEntry){i, i * 4, 4};
    VkSpecializationInfo si = {.mapEntryCount = n_spec, .pMapEntries = entries, .dataSize = n_spec * 4, .pData = spec};
    VkComputePipelineCreateInfo ci = {
        .sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO,
        .stage = {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO,
                  .stage = VK_SHADER_STAGE_COMPUTE_BIT,
                  .module = st->module,
                  .pName = "main",
                  .pSpecializationInfo = n_spec ? &si : NULL},
        .layout = st->layout};
    gpu_pipeline_variant *grown = realloc(st->variants, (st->n_variants + 1) * sizeof *grown);
    if (!grown) return T2S_NOMEM("realloc(pipeline variants)");
    st->variants = grown;
    VkPipeline p;
    VK_CHECK(vkCreateComputePipelines(ctx->device, ctx->pipeline_cache, 1, &ci, NULL, &p));
    gpu_pipeline_variant *v = &st->variants[st->n_variants++];
    memset(v, 0, sizeof *v);
    if (n_spec) memcpy(v->spec, spec, n_spec * 4);
    v->n_spec = n_spec;
    v->pipeline = p;
    *out = p;
    return T2S_OK;
}

static int by_time(const void *a, const void *b)
{
    const gpu_op_state *x = *(const gpu_op_state *const *)a, *y = *(const gpu_op_state *const *)b;
    return (x->total_ns < y->total_ns) - (x->total_ns > y->total_ns);
}

void gpu_print_profile(gpu_ctx *ctx)
{
    const gpu_op_state *rows[GPU_OP_COUNT];
    int n = 0;
    double total = 0;
    for (int i = 0; i < GPU_OP_COUNT; i++)
        if (ctx->ops[i].calls) { rows[n++] = &ctx->ops[i]; total += ctx->ops[i].total_ns; }
    if (!n) return;
    qsort(rows, (size_t)n, sizeof rows[0], by_time);
    fprintf(stderr, "text2scene: T2S_PROFILE on %s (%s)\n", ctx->prof.device_name, ctx->prof.driver_name);
    fprintf(stderr, "  %-28s %10s %12s %10s %6s\n", "op", "calls", "total ms", "us/call", "%");
    for (int i = 0; i < n; i++) {
        const gpu_op_state *st = rows[i];
        fprintf(stderr, "  %-28s %10llu %12.2f %10.1f %6.1f\n", gpu_op_get((gpu_op)(st - ctx->ops))->name,
                (unsigned long long)st->calls, st->total_ns / 1e6, st->total_ns / 1e3 / st->calls,
                100.0 * st->total_ns / (total > 0 ? total : 1));
    }
    fprintf(stderr, "  %-28s %10s %12.2f\n", "total", "", total / 1e6);
}

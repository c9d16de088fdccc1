/* The Vulkan compute runtime: device + profile, memory arenas, SPIR-V registry, pipelines,
 * recorded command sequences. Knows nothing about CLIP, meshes or losses: everything above
 * talks to it through buffer ranges (gpu_buf) and a small set of calls.
 *
 * Environment switches:
 *   T2S_DEVICE=<index|name substring>  pick a physical device (default: discrete > integrated >
 *                                      virtual > CPU, i.e. lavapipe last)
 *   T2S_VALIDATE=1                     enable VK_LAYER_KHRONOS_validation; every message is
 *                                      logged to stderr and counted (gpu_validation_messages)
 *   T2S_PROFILE=1                      timestamp every dispatch; per-op table on stderr at exit
 *   T2S_PROFILE_KIND=cpu|gpu           the kernel choices of the CPU profile (register tiles, fused
 *                                      row passes, the histogram's matmul path, mapped memory) or of
 *                                      the GPU one (shared-memory tiles, the generic attention and
 *                                      LNSF ops, the direct histogram, staging copies), whatever the
 *                                      device; default: cpu on VK_PHYSICAL_DEVICE_TYPE_CPU, else gpu
 *   T2S_DESCRIPTORS=push|sets          bind ops with VK_KHR_push_descriptor or with descriptor sets
 *                                      from per-sequence pools; default: push where the device has it
 *   T2S_NO_FP16=1                      treat the device as having no shaderFloat16, no
 *                                      storageBuffer16BitAccess and no fp16 texel formats (fp32 only)
 *   T2S_MAX_STORAGE_RANGE=<n>[K|M|G]   lower maxStorageBufferRange (tests: the plans that split work
 *   T2S_MAX_WORKGROUP_COUNT=<n>        at a limit run split on any device); lower maxComputeWorkGroupCount
 */
#ifndef T2S_GPU_GPU_H
#define T2S_GPU_GPU_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

typedef struct gpu_ctx gpu_ctx;
typedef struct gpu_seq gpu_seq;

/* Capabilities of the chosen device; picks kernel variants. */
typedef struct gpu_profile {
    char device_name[256];
    char driver_name[256];
    char driver_info[256];
    uint32_t vendor_id, device_id, api_version, driver_version;
    int device_type;            /* VkPhysicalDeviceType */
    const char *device_type_name; /* "discrete", "integrated", "virtual", "cpu", "other" */
    int is_cpu;                 /* the CPU profile is in force (CPU devices: barrier()+shared memory
                                   slow, register tiles + vec4 loads win, tiny workgroups slow):
                                   device_type == VK_PHYSICAL_DEVICE_TYPE_CPU unless T2S_PROFILE_KIND
                                   says otherwise; every kernel choice reads this, not the name */
    int profile_forced;         /* 1: T2S_PROFILE_KIND chose is_cpu; 0: the device type did */
    int push_descriptors;       /* 1: ops bound with vkCmdPushDescriptorSetKHR; 0: descriptor sets */
    int fp16_forced_off;        /* T2S_NO_FP16: the fp16 capabilities below read as absent */
    uint32_t subgroup_size;
    int texel_f16;              /* R16_SFLOAT and R16G16B16A16_SFLOAT uniform texel buffers (fp16 weights) */
    int image_texels;           /* R32G32B32A32_SFLOAT storage texel buffers (imageLoad kernels) */
    int image_texel_f16;        /* R16G16B16A16_SFLOAT storage texel buffers (their fp16 weights) */
    int subgroup_shuffle;       /* compute shaders may use subgroupShuffle (the CPU register-tile kernels) */
    uint32_t max_shared_bytes;
    uint32_t max_workgroup_invocations;
    uint32_t max_workgroup_size[3];
    uint32_t max_workgroup_count[3];
    uint64_t max_storage_range; /* maxStorageBufferRange: never bind more than this */
    uint64_t storage_align;     /* minStorageBufferOffsetAlignment */
    uint64_t texel_align;       /* minTexelBufferOffsetAlignment */
    uint64_t max_texel_elements; /* maxTexelBufferElements */
    uint32_t max_push_bytes;
    int fp16_arith, int8_arith, storage16, int64, atomic_int64, float_atomic_add;
    int fixed_words;            /* the deterministic fixed-point scatters and the rasterizer's
                                   visibility keys on 32-bit word pairs (the *_w32 kernels): the
                                   device lacks shaderInt64 or shaderBufferInt64Atomics, or
                                   T2S_NO_INT64=1 asks to behave as if it lacked both */
    int timestamps;             /* compute queue supports timestamps */
    float timestamp_period_ns;
    uint32_t heap_count;
    uint64_t heap_bytes[16];
    int heap_device_local[16];
    int unified_memory;         /* device-local memory is host-visible: buffers are mapped directly
                                   (not under T2S_PROFILE_KIND=gpu, which copies through staging) */
    int prefer_shared_tiles;    /* matmul etc.: shared-memory tiled variants (GPUs) vs register tiles */
} gpu_profile;

typedef struct gpu_options {
    const char *device;  /* overrides T2S_DEVICE when non-NULL */
    int validate;        /* -1: from T2S_VALIDATE, 0 off, 1 on */
    int profile;         /* -1: from T2S_PROFILE, 0 off, 1 on */
    const char *profile_kind; /* "cpu" / "gpu": overrides T2S_PROFILE_KIND when non-NULL */
    const char *descriptors;  /* "push" / "sets": overrides T2S_DESCRIPTORS when non-NULL */
} gpu_options;

/* What text2scene needs from a device, and what it falls back to without (src/gpu/requirements.def). */
enum {
#define GPU_REQ(id, kind, vulkan_name, needed_for, fallback) GPU_REQ_##id,
#include "gpu/requirements.def"
#undef GPU_REQ
    GPU_REQ_COUNT
};
typedef struct gpu_requirement {
    const char *id, *kind, *vulkan_name, *needed_for;
    const char *fallback; /* NULL: required */
} gpu_requirement;
const gpu_requirement *gpu_requirements(uint32_t *count);
/* The first required row (table order) whose bit is clear in present; -1 when none is missing. */
int gpu_first_missing_requirement(uint64_t present);

/* One line per physical device, for `text2scene info` (no context needed). */
typedef struct gpu_device_desc {
    char name[256];
    const char *type_name;
    uint32_t api_version;
    char driver[256];
    uint64_t present; /* bit GPU_REQ_x: the device has requirement x */
    int missing;      /* gpu_first_missing_requirement(present): -1 when text2scene can use it */
} gpu_device_desc;
t2s_status gpu_list_devices(gpu_device_desc *out, uint32_t max, uint32_t *count);

/* Sets llvmpipe's vector width for this CPU where the user has not (gpu/vector_width.c); called by
 * gpu_create and gpu_list_devices before their first instance. Returns what was chosen and why. */
const char *gpu_choose_vector_width(void);
t2s_status gpu_create(const gpu_options *opt, gpu_ctx **out);
void gpu_destroy(gpu_ctx *ctx); /* prints the T2S_PROFILE table, saves the pipeline cache */
const gpu_profile *gpu_get_profile(const gpu_ctx *ctx);
uint32_t gpu_device_index(const gpu_ctx *ctx);
/* Whether VK_LAYER_KHRONOS_validation is active on this context. */
int gpu_validation_enabled(const gpu_ctx *ctx);
/* Validation messages seen so far (0 when validation is off). */
uint32_t gpu_validation_messages(const gpu_ctx *ctx);

/* ---- Memory: few large chunks, sub-allocated. A gpu_buf is a range of one chunk. ---- */
/* What the elements of a range are, where an op reads it through a uniform texel buffer: the
 * view's format follows the range (R32 / R16 texels), so one op serves fp32 and fp16 operands.
 * Storage-buffer bindings ignore it (their element type is the shader's). */
typedef enum gpu_elem { GPU_ELEM_F32 = 0, GPU_ELEM_F16 = 1 } gpu_elem;

typedef struct gpu_buf {
    uint32_t chunk;   /* 1-based chunk id; 0 = null buffer */
    uint64_t offset;  /* bytes from the start of the chunk, multiple of storage_align */
    uint64_t size;    /* bytes */
    gpu_elem elem;    /* GPU_ELEM_F32 unless set by the owner (nn's fp16 weights); views keep it */
} gpu_buf;

t2s_status gpu_alloc(gpu_ctx *ctx, uint64_t bytes, gpu_buf *out); /* contents undefined */
void gpu_free(gpu_ctx *ctx, gpu_buf *b);                           /* null-safe; resets *b */
/* A sub-range [offset, offset+size) of b (same elem); offset must keep storage_align if it is bound. */
gpu_buf gpu_view(gpu_buf b, uint64_t offset, uint64_t size);
t2s_status gpu_upload(gpu_ctx *ctx, gpu_buf dst, uint64_t offset, const void *src, uint64_t bytes);
t2s_status gpu_download(gpu_ctx *ctx, gpu_buf src, uint64_t offset, void *dst, uint64_t bytes);
t2s_status gpu_fill(gpu_ctx *ctx, gpu_buf dst, uint32_t word); /* every 32-bit word = word */
uint64_t gpu_bytes_in_use(const gpu_ctx *ctx);
uint64_t gpu_bytes_peak(const gpu_ctx *ctx);   /* high-water mark of sub-allocations */
uint64_t gpu_bytes_reserved(const gpu_ctx *ctx); /* device memory actually allocated */
/* The high-water mark of sub-allocations since the previous call (or since the device opened),
 * and a new window starting at what is in use now: a stage's own peak (summary.json's
 * peak_device_bytes_by_stage, what `stylize --plan` is fitted to). */
uint64_t gpu_bytes_peak_window(gpu_ctx *ctx);

/* ---- Ops: one row each in src/gpu/op_table.def ---- */
typedef enum gpu_op {
#define GPU_OP(name, spirv, den_x, den_y, den_z) GPU_OP_##name,
#include "gpu/op_table.def"
#undef GPU_OP
    GPU_OP_COUNT
} gpu_op;

typedef struct gpu_op_info {
    const char *name;
    const uint32_t *spirv;
    size_t spirv_words;
    /* read from the SPIR-V at build time (tools/spv_reflect) */
    uint32_t n_bindings;   /* set 0, bindings 0..n_bindings-1 */
    uint32_t write_mask;   /* bit i set: the shader can write binding i (drives barrier placement) */
    uint32_t push_bytes;
    uint32_t texel_mask;   /* bit i set: binding i is read through a texel buffer view (read-only)
                              instead of a storage buffer */
    uint32_t image_mask;   /* bit i set: that view is a storage texel buffer (readonly imageBuffer,
                              read by imageLoad), else a uniform texel buffer; a subset of texel_mask */
    /* from src/gpu/op_table.def and op_texel.def */
    uint32_t den[3];       /* elements covered by one workgroup in x, y, z */
    uint32_t texel_floats; /* elements per texel of the texel views: 1 (R32 / R16) or 4 (RGBA) */
} gpu_op_info;
const gpu_op_info *gpu_op_get(gpu_op op);

/* ---- Recorded sequences: record once, submit many times ---- */
t2s_status gpu_seq_create(gpu_ctx *ctx, gpu_seq **out); /* starts recording */
void gpu_seq_destroy(gpu_seq *s);
/* Drop what was recorded and start recording again. */
t2s_status gpu_seq_reset(gpu_seq *s);
/* Dispatch enough workgroups to cover nx*ny*nz elements (ceil by the op's denominators).
 * Asserts the binding count, push-constant size and range alignment (bugs); more workgroups in a
 * dimension than maxComputeWorkGroupCount, or a range over maxStorageBufferRange, is a runtime
 * error of the sequence (gpu_seq_run returns it, naming the op and the limit): sizes come from
 * the user's settings, and a plan that can split its work does so before it gets here. Barriers are
 * inserted automatically where this dispatch touches a range an earlier one wrote (or writes a
 * range an earlier one read). spec/n_spec: specialization constants 0..n_spec-1 (uint32). */
void gpu_cmd_dispatch(gpu_seq *s, gpu_op op, const gpu_buf *bindings, uint32_t n_bindings,
                      const void *push, uint32_t push_bytes, uint32_t nx, uint32_t ny, uint32_t nz);
void gpu_cmd_dispatch_spec(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec,
                           const gpu_buf *bindings, uint32_t n_bindings, const void *push,
                           uint32_t push_bytes, uint32_t nx, uint32_t ny, uint32_t nz);
/* nx elements along x (ny along y) for an op whose shader takes its x index as
 *   gl_GlobalInvocationID.x + gl_WorkGroupID[spill] * gl_NumWorkGroups.x * den_x (its op_table.def row)
 * and bounds-checks it: when nx needs more workgroups than the device's maxComputeWorkGroupCount[0],
 * the excess spills into dimension spill (1: y, only with ny == 1; 2: z), whose denominator must
 * be 1. Any device then covers nx up to about 2^32 elements. */
void gpu_cmd_dispatch_wide(gpu_seq *s, gpu_op op, const uint32_t *spec, uint32_t n_spec, const gpu_buf *bindings,
                           uint32_t n_bindings, const void *push, uint32_t push_bytes, uint64_t nx, uint32_t ny,
                           int spill);
void gpu_cmd_fill(gpu_seq *s, gpu_buf dst, uint32_t word);
void gpu_cmd_copy(gpu_seq *s, gpu_buf src, gpu_buf dst); /* sizes must match */
void gpu_cmd_barrier(gpu_seq *s); /* explicit full compute/transfer barrier */
/* Finish recording (idempotent); returns the first recording error. */
t2s_status gpu_seq_end(gpu_seq *s);
t2s_status gpu_seq_submit(gpu_seq *s);
t2s_status gpu_seq_wait(gpu_seq *s);
t2s_status gpu_seq_run(gpu_seq *s); /* end (if needed) + submit + wait */
/* The context a sequence records for. */
gpu_ctx *gpu_seq_ctx(const gpu_seq *s);
uint32_t gpu_seq_dispatch_count(const gpu_seq *s);
uint32_t gpu_seq_barrier_count(const gpu_seq *s);

/* Programming errors (wrong binding count, push size...) abort with a message: they are bugs,
 * not input errors. */
#define GPU_ASSERT(cond, ...) \
    do { if (!(cond)) gpu_assert_fail(__FILE__, __LINE__, #cond, __VA_ARGS__); } while (0)
_Noreturn void gpu_assert_fail(const char *file, int line, const char *cond, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif

/* matmul / batched gemm: picks the register-tiled (CPU device) or shared-memory (GPU) variant from
 * the device profile; transposes, activation, bias and accumulation are specialisation constants so
 * each combination is its own branch-free pipeline. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nn/ops.h"
#include "nn/ops_internal.h"

typedef struct gemm_push {
    uint32_t m, n, k, batch_inner;
    uint32_t a_off, a_ld, a_so, a_si;
    uint32_t b_off, b_ld, b_so, b_si;
    uint32_t c_off, c_ld, c_so, c_si;
    uint32_t bias_off;
    float alpha;
} gemm_push;

/* Highest element index + 1 an operand touches (for the bounds assert). */
static uint64_t operand_extent(const nn_gemm_operand *o, uint32_t rows, uint32_t cols, uint32_t batch,
                               uint32_t batch_inner)
{
    uint32_t zo = (batch - 1) / batch_inner, zi = batch_inner - 1;
    if (batch <= batch_inner) zi = batch - 1;
    return (uint64_t)o->t->off + (uint64_t)zo * o->stride_outer + (uint64_t)zi * o->stride_inner +
           (uint64_t)(rows - 1) * o->ld + cols;
}

static void check_operand(const char *what, const nn_gemm_operand *o, uint32_t rows, uint32_t cols,
                          const nn_gemm_desc *d)
{
    GPU_ASSERT(o->t, "gemm: operand %s missing", what);
    if (o->t->slab32) { /* 32-column slabs of a stored rows x cols matrix: one matrix, ld = slab stride */
        GPU_ASSERT(o == &d->b, "gemm: operand %s is slab-stored; only B (weights) may be", what);
        GPU_ASSERT(d->batch == 1 && o->ld == rows * 32 && nn_rows(o->t) == rows && nn_cols(o->t) == cols,
                   "gemm: slab-stored B (%u x %u, ld %u) used as a %u x %u operand of a %u-batch product", nn_rows(o->t),
                   nn_cols(o->t), o->ld, rows, cols, d->batch);
        uint64_t ext = (uint64_t)o->t->off + (uint64_t)((cols + 31) / 32) * o->ld;
        GPU_ASSERT(ext * nn_elem_bytes(o->t) <= o->t->buf.size, "gemm: slab-stored B reaches element %llu of %llu",
                   (unsigned long long)ext, (unsigned long long)(o->t->buf.size / nn_elem_bytes(o->t)));
        return;
    }
    GPU_ASSERT(o->ld >= cols, "gemm: %s row stride %u < %u columns", what, o->ld, cols);
    GPU_ASSERT(o->t->dtype == NN_F32 || o == &d->b, "gemm: operand %s is fp16; only B (weights) may be", what);
    uint64_t ext = operand_extent(o, rows, cols, d->batch, d->batch_inner), eb = nn_elem_bytes(o->t);
    GPU_ASSERT(ext * eb <= o->t->buf.size, "gemm: %s reaches element %llu, its buffer holds %llu", what,
               (unsigned long long)ext, (unsigned long long)(o->t->buf.size / eb));
}

/* Subgroup size the CPU (texel) kernels are built for on this device, 0 where they cannot run:
 * they exchange A through subgroupShuffle in subgroups of 8 lanes (llvmpipe at 256 bits) or 16
 * (llvmpipe at 512 bits). */
static uint32_t cpu_tile_lanes(const gpu_profile *prof)
{
    if (!prof->subgroup_shuffle) return 0;
    return prof->subgroup_size == 8 || prof->subgroup_size == 16 ? prof->subgroup_size : 0;
}

int nn_gemm_f16_supported(const gpu_profile *prof)
{
    return prof->prefer_shared_tiles ? prof->storage16 : (cpu_tile_lanes(prof) && prof->texel_f16) || prof->storage16;
}

const char *nn_gemm_f16_missing(const gpu_profile *prof)
{
    if (nn_gemm_f16_supported(prof)) return NULL;
    /* the storage kernel (matmul.comp B_F16) declares only the StorageBuffer16BitAccess capability */
    if (prof->prefer_shared_tiles) return "storageBuffer16BitAccess (16-bit storage buffers)";
    return prof->texel_f16 ? "storageBuffer16BitAccess (16-bit storage buffers; the R16_SFLOAT texel kernels need "
                             "8- or 16-lane subgroup shuffles)"
                           : "storageBuffer16BitAccess (16-bit storage buffers) or R16_SFLOAT uniform texel buffers";
}

int nn_gemm_force_op = -1;

/* The vec4 CPU kernel loads whole vec4s along rows of A, B (or Aᵀ, Bᵀ): every row start must be a
 * multiple of 4 elements, and the dimension it loads along must be too. */
static int vec4_ok(const nn_gemm_desc *d, int ta, int tb)
{
    const nn_gemm_operand *o[2] = {&d->a, &d->b};
    for (int i = 0; i < 2; i++)
        if ((o[i]->t->off | o[i]->ld | o[i]->stride_outer | o[i]->stride_inner) & 3) return 0;
    if (ta && (d->m & 3)) return 0;
    if (!tb && (d->n & 3)) return 0;
    return 1; /* rows and columns beyond M, N are clamped in the shader: any M, N >= 1 */
}

/* The texel-buffer kernels bind A and B as texel views: offsets aligned to the texel alignment,
 * ranges whole texels (4 or 16 bytes of floats, 2 or 8 of halves). */
static int texel_ranges_ok(const gpu_profile *prof, const nn_gemm_desc *d, uint32_t texel_floats)
{
    const nn_tensor *t[2] = {d->a.t, d->b.t};
    for (int i = 0; i < 2; i++) {
        uint64_t texel_bytes = (uint64_t)texel_floats * nn_elem_bytes(t[i]);
        if (t[i]->buf.offset % prof->texel_align || t[i]->buf.size % texel_bytes ||
            t[i]->buf.size / texel_bytes > prof->max_texel_elements)
            return 0;
    }
    return 1;
}

static int texel_ok(const gpu_profile *prof, const nn_gemm_desc *d, uint32_t texel_floats)
{
    return texel_ranges_ok(prof, d, texel_floats) && (d->b.t->dtype == NN_F32 || prof->texel_f16);
}

/* The lane tile (cpul) reads A and B through rgba32f storage texel views (fp16 B: rgba16f). It
 * loads B as vec4s along N (along K where B is transposed), so B's row starts must be multiples
 * of 4 elements, and N too where B is not transposed; A is read element by element (any layout). */
static int lane_ok(const gpu_profile *prof, const nn_gemm_desc *d, int tb)
{
    const nn_gemm_operand *b = &d->b;
    if (!prof->image_texels || (b->t->dtype == NN_F16 && !prof->image_texel_f16)) return 0;
    if ((b->t->off | b->ld | b->stride_outer | b->stride_inner) & 3) return 0;
    if (!tb && (d->n & 3)) return 0;
    return texel_ranges_ok(prof, d, 4);
}

/* T2S_MATMUL_KERNEL=<name of gemm_kernels.def> ("auto" or unset: the profile's pick) forces a
 * kernel for the whole process, as nn_gemm_force_op does (which wins where set); a shape the
 * kernel cannot take falls back as a forced one does. Read once. */
static int env_force_op(void)
{
    static int cached = -2;
    if (cached != -2) return cached;
    const char *e = getenv("T2S_MATMUL_KERNEL");
    cached = -1;
    if (!e || !*e || !strcmp(e, "auto")) return cached;
#define NN_GEMM_KERNEL(name, op) if (!strcmp(e, #name)) cached = (int)(op);
#include "nn/gemm_kernels.def"
#undef NN_GEMM_KERNEL
#define NN_GEMM_KERNEL(name, op) " " #name
    static const char known[] =
#include "nn/gemm_kernels.def"
        ;
#undef NN_GEMM_KERNEL
    GPU_ASSERT(cached >= 0, "T2S_MATMUL_KERNEL=%s: not auto nor one of%s", e, known);
    return cached;
}

/* Each CPU tile's 16-lane build: nn_gemm decides on the 8-lane name and takes the other build
 * where the device runs 16-lane subgroups. */
static const gpu_op lane_builds[][2] = {
    {GPU_OP_nn_matmul_cpu4v, GPU_OP_nn_matmul_cpu4v16},     {GPU_OP_nn_matmul_cpu4v5, GPU_OP_nn_matmul_cpu4v5_16},
    {GPU_OP_nn_matmul_cpu4t, GPU_OP_nn_matmul_cpu4t16},     {GPU_OP_nn_matmul_cpu4vi, GPU_OP_nn_matmul_cpu4vi16},
    {GPU_OP_nn_matmul_cpu4vi5, GPU_OP_nn_matmul_cpu4vi5_16}, {GPU_OP_nn_matmul_cpul, GPU_OP_nn_matmul_cpul16},
};

/* op's 8-lane (lanes16 = 0) or 16-lane (1) build; op itself where it has none */
static gpu_op lane_build(gpu_op op, int lanes16)
{
    for (size_t i = 0; i < sizeof lane_builds / sizeof lane_builds[0]; i++)
        if (op == lane_builds[i][!lanes16]) return lane_builds[i][lanes16];
    return op;
}

static int is_lane_tile(gpu_op op)
{
    return op == GPU_OP_nn_matmul_cpul || op == GPU_OP_nn_matmul_cpul16 || op == GPU_OP_nn_matmul_cpul_h ||
           op == GPU_OP_nn_matmul_cpul16_h;
}

void nn_gemm(gpu_seq *s, const nn_gemm_desc *d)
{
    const gpu_profile *prof = nn_profile(s);
    int ta = (d->flags & NN_TRANS_A) != 0, tb = (d->flags & NN_TRANS_B) != 0, acc = (d->flags & NN_ACCUMULATE) != 0;
    GPU_ASSERT(d->batch >= 1 && d->batch_inner >= 1 && d->batch % d->batch_inner == 0,
               "gemm: batch %u / batch_inner %u", d->batch, d->batch_inner);
    GPU_ASSERT(!acc || d->act == NN_ACT_NONE, "gemm: NN_ACCUMULATE with an activation");
    if (d->m == 0 || d->n == 0) return;
    if (d->k > 0) {
        check_operand("A", &d->a, ta ? d->k : d->m, ta ? d->m : d->k, d);
        check_operand("B", &d->b, tb ? d->n : d->k, tb ? d->k : d->n, d);
    }
    check_operand("C", &d->c, d->m, d->n, d);
    if (d->bias) GPU_ASSERT(nn_numel(d->bias) == d->n, "gemm: bias has %llu elements, N = %u",
                            (unsigned long long)nn_numel(d->bias), d->n);
    gemm_push pc = {d->m, d->n, d->k, d->batch_inner,
                    d->a.t->off, d->a.ld, d->a.stride_outer, d->a.stride_inner,
                    d->b.t->off, d->b.ld, d->b.stride_outer, d->b.stride_inner,
                    d->c.t->off, d->c.ld, d->c.stride_outer, d->c.stride_inner,
                    d->bias ? d->bias->off : 0, d->alpha};
    /* A_VEC4 (the lane tile): A not transposed, vec4-aligned rows */
    const nn_gemm_operand *oa = &d->a;
    uint32_t a_vec4 = !ta && !((oa->t->off | oa->ld | oa->stride_outer | oa->stride_inner) & 3);
    uint32_t spec[7] = {(uint32_t)ta, (uint32_t)tb, (uint32_t)d->act, (uint32_t)acc, d->bias != NULL,
                        (uint32_t)(d->b.t->slab32 != 0), a_vec4};
    gpu_buf bind[4] = {d->a.t->buf, d->b.t->buf, d->bias ? d->bias->buf : d->a.t->buf, d->c.t->buf};
    /* CPU devices: the vec4 texel kernel where rows are vec4-aligned, else the scalar-texel one
     * (any ld/offset, e.g. the [T][T] attention scores with T = 50), else the plain one. The lane
     * tile (cpul: B's rows vec4-aligned) is forced only: behind cpu4v5 / cpu4v16 at every CLIP and
     * LNSF shape (docs/performance.md, "The lane tile"). */
    uint32_t lanes = cpu_tile_lanes(prof);
    int lane = lanes && lane_ok(prof, d, tb);
    int v4 = lanes && vec4_ok(d, ta, tb) && texel_ok(prof, d, 4), t1 = lanes && texel_ok(prof, d, 1);
    /* cpu4v5's 80-row workgroups (8 or 16 lanes) where cpu4v's 64-row ones leave more than 3% of
     * the rows idle and 80 leave fewer: M = 400 (CLIP at batch 8) is 5 x 80 but 7 x 64 (12% idle;
     * measured 10-22% faster at 8 lanes). Large M (LNSF's 60000 points) stays on cpu4v: under 0.1%
     * idle, nothing to gain. */
    uint32_t pad64 = (d->m + 63) / 64 * 64, pad80 = (d->m + 79) / 80 * 80;
    int rows80 = lanes && pad80 < pad64 && (uint64_t)(pad64 - d->m) * 32 > d->m;
    gpu_op op = prof->prefer_shared_tiles ? GPU_OP_nn_matmul_gpu
                : v4 && rows80           ? GPU_OP_nn_matmul_cpu4v5
                : v4                     ? GPU_OP_nn_matmul_cpu4v
                : t1                     ? GPU_OP_nn_matmul_cpu4t
                                         : GPU_OP_nn_matmul_cpu;
    /* 16 lanes, fp32 B: the same tiles through imageLoad (cpu4vi, cpu4vi5), 1.14-1.36x per
     * CPU-second at every CLIP and LNSF shape, where the texelFetch calls are half the time; at 8
     * lanes they are level, so the texelFetch tiles stay (docs/performance.md, "The vector width") */
    const int image4 = v4 && prof->image_texels && d->b.t->dtype == NN_F32;
    if (lanes == 16 && image4)
        op = op == GPU_OP_nn_matmul_cpu4v5 ? GPU_OP_nn_matmul_cpu4vi5 : op == GPU_OP_nn_matmul_cpu4v ? GPU_OP_nn_matmul_cpu4vi : op;
    const int env_op = env_force_op();
    if (env_op >= 0) op = (gpu_op)env_op;
    if (nn_gemm_force_op >= 0) op = (gpu_op)nn_gemm_force_op;
    op = lane_build(op, 0); /* the 16-lane builds are picked below by the device's subgroup size */
    if (op == GPU_OP_nn_matmul_cpul && !lane) op = GPU_OP_nn_matmul_cpu4v;
    /* the imageLoad tiles: rgba32f storage texel views of fp32 A and B */
    if (op == GPU_OP_nn_matmul_cpu4vi && !image4) op = GPU_OP_nn_matmul_cpu4v;
    if (op == GPU_OP_nn_matmul_cpu4vi5 && !image4) op = GPU_OP_nn_matmul_cpu4v5;
    /* a forced kernel the shape cannot use falls back (the tests force every variant everywhere) */
    if (op == GPU_OP_nn_matmul_cpu4v5 && !v4) op = GPU_OP_nn_matmul_cpu4v;
    if (op == GPU_OP_nn_matmul_cpu4v && !v4) op = t1 ? GPU_OP_nn_matmul_cpu4t : GPU_OP_nn_matmul_cpu;
    if (op == GPU_OP_nn_matmul_cpu4t && !t1) op = GPU_OP_nn_matmul_cpu;
    if (lanes == 16) op = lane_build(op, 1);
    if (d->b.t->dtype == NN_F16) {
        /* fp16 weights: the texel kernels read them as they are (the range is tagged
         * GPU_ELEM_F16, so its view has R16 texels); every other kernel gives way to the
         * float16_t storage one */
        GPU_ASSERT(nn_gemm_f16_supported(prof), "gemm: fp16 B, but the device has neither fp16 texel buffers "
                                                "nor 16-bit storage");
        GPU_ASSERT(d->b.t->buf.elem == GPU_ELEM_F16, "gemm: fp16 B whose range is not tagged GPU_ELEM_F16");
        if (op == GPU_OP_nn_matmul_cpul) op = GPU_OP_nn_matmul_cpul_h; /* rgba16f views */
        if (op == GPU_OP_nn_matmul_cpul16) op = GPU_OP_nn_matmul_cpul16_h;
        if (!gpu_op_get(op)->texel_mask) op = GPU_OP_nn_matmul_gpu_h;
        GPU_ASSERT(op != GPU_OP_nn_matmul_gpu_h || prof->storage16, "gemm: fp16 B of this shape needs 16-bit storage");
    }
    if (!is_lane_tile(op)) spec[6] = 0; /* the others have no A_VEC4: one pipeline each, not two */
    gpu_cmd_dispatch_spec(s, op, spec, 7, bind, 4, &pc, sizeof pc, d->n, d->m, d->batch);
}

void nn_matmul(gpu_seq *s, const nn_tensor *a, const nn_tensor *b, const nn_tensor *bias_or_null, nn_tensor *c,
               int flags, nn_act act)
{
    int ta = (flags & NN_TRANS_A) != 0, tb = (flags & NN_TRANS_B) != 0;
    uint32_t m = ta ? nn_cols(a) : nn_rows(a), k = ta ? nn_rows(a) : nn_cols(a);
    uint32_t kb = tb ? nn_cols(b) : nn_rows(b), n = tb ? nn_rows(b) : nn_cols(b);
    GPU_ASSERT(k == kb, "matmul: inner dims %u vs %u", k, kb);
    GPU_ASSERT(nn_rows(c) == m && nn_cols(c) == n, "matmul: C is %u x %u, want %u x %u", nn_rows(c), nn_cols(c), m, n);
    nn_gemm_desc d = {.m = m, .n = n, .k = k, .batch = 1, .batch_inner = 1,
                      .a = {a, a->ld, 0, 0}, .b = {b, b->ld, 0, 0}, .c = {c, c->ld, 0, 0},
                      .bias = bias_or_null, .alpha = 1.0f, .flags = flags, .act = act};
    nn_gemm(s, &d);
}

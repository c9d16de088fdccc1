#version 450
// C = act(alpha * op(A)·op(B) + bias) (+ C), batched over gl_WorkGroupID.z.
//
// cpu: for llvmpipe, which runs a workgroup as SIMD8 loops (one lane per invocation) and turns a
//   load whose address is the same for the whole workgroup into one scalar load + broadcast, but a
//   per-invocation load into 8 scalar loads. So each invocation owns ONE column and ROWS rows:
//   the A element of a row is workgroup-uniform (cheap) and every per-lane B load feeds ROWS
//   FMAs. No shared memory, no barrier().
// cpu4t / cpu4v: a vec4 register tile (CPU_VEC4 below) reading A and B through uniform texel
//   buffers (samplerBuffer; texel sizes in src/gpu/op_texel.def):
//   llvmpipe turns a texelFetch into a branch-free gather, while every per-lane SSBO load is a
//   loop over the lanes with a bounds-check branch per lane and component. cpu4v: vec4 texels
//   (R32G32B32A32, one fetch per vec4; vec4-aligned rows, as cpu4; each subgroup two 8-row
//   blocks sharing its B fetches); cpu4t: R32 texels, every
//   element clamped on its own, so any ld / offset / M, N (the attention gemms, K = T = 50).
//   Measured on lavapipe: cpu4v ~4x cpu4 at the CLIP shapes (shuffles, two row blocks, no
//   loop-carried pointers: see below), cpu4t ~3x cpu at attention P.V.
// cpu4v5: cpu4v with five subgroups (80 x 32 workgroups), for M where 80-row tiles leave fewer
//   rows idle than 64-row ones (M = 400, CLIP at batch 8: 5 x 80 vs 7 x 64; 10-22% faster);
//   cpu4v5_16: the same for 16-lane subgroups (five 16-row blocks, 80 x 64 workgroups).
// cpu4vi / cpu4vi16 (80-row: cpu4vi5 / cpu4vi5_16): cpu4v / cpu4v16 reading through imageLoad of
//   rgba32f storage texel views, which llvmpipe 22.3 emits inline (lp_build_img_op_soa) where
//   texelFetch is an out-of-line call that spills every live register: the 16-lane default for
//   fp32 B (1.14-1.36x cpu4v16 per CPU-second), level with cpu4v at 8 lanes (forced only there).
// cpul / cpul16: the lane tile, 24 accumulators per lane (CPU_LANE below); forced only.
// cpu4t16 / cpu4v16: the same tiles for 16-lane subgroups (llvmpipe with LP_NATIVE_VECTOR_WIDTH=512):
//   16-row blocks, 64 x 64 per workgroup. Measured on a 2-core AVX-512 Xeon: ~45x the plain kernel
//   they replace there. On Zen 5 the tool runs llvmpipe at 512 bits (gpu/vector_width.c).
//!variant cpu -DCPU_TILE=1
//!variant cpu4t -DCPU_VEC4=1 -DTEXEL=1
//!variant cpu4v -DCPU_VEC4=1 -DTEXEL=4 -DRB=2
//!variant cpu4v5 -DCPU_VEC4=1 -DTEXEL=4 -DRB=2 -DSGS_ROWS5=1
//!variant cpu4v5_16 -DCPU_VEC4=1 -DTEXEL=4 -DSG_LANES=16 -DSGS_ROWS5=1
//!variant cpu4t16 -DCPU_VEC4=1 -DTEXEL=1 -DSG_LANES=16
//!variant cpu4v16 -DCPU_VEC4=1 -DTEXEL=4 -DSG_LANES=16
//!variant cpu4vi -DCPU_VEC4=1 -DTEXEL=4 -DRB=2 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f
//!variant cpu4vi16 -DCPU_VEC4=1 -DTEXEL=4 -DSG_LANES=16 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f
//!variant cpu4vi5 -DCPU_VEC4=1 -DTEXEL=4 -DRB=2 -DSGS_ROWS5=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f
//!variant cpu4vi5_16 -DCPU_VEC4=1 -DTEXEL=4 -DSG_LANES=16 -DSGS_ROWS5=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f
//!variant cpul -DCPU_LANE=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f -DTM=6 -DKU=2
//!variant cpul16 -DCPU_LANE=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba32f -DSG_LANES=16 -DTM=6 -DKU=2
//!variant cpul_h -DCPU_LANE=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba16f -DTM=6 -DKU=2
//!variant cpul16_h -DCPU_LANE=1 -DIMAGE_TEXELS=1 -DB_FMT=rgba16f -DSG_LANES=16 -DTM=6 -DKU=2
//!variant gpu -DGPU_TILE=1
//!variant gpu_h -DGPU_TILE=1 -DB_F16=1
#extension GL_GOOGLE_include_directive : require
#include "gemm_common.glsl"

#ifdef CPU_TILE
#define COLS 64
#ifndef ROWS
#define ROWS 8
#endif
layout(local_size_x = COLS) in;

void main()
{
    uint z = gl_WorkGroupID.z;
    uint a_base = gemm_base(p.a_off, p.a_so, p.a_si, z);
    uint b_base = gemm_base(p.b_off, p.b_so, p.b_si, z);
    uint c_base = gemm_base(p.c_off, p.c_so, p.c_si, z);
    uint col = gl_GlobalInvocationID.x;
    uint colc = min(col, p.n - 1);           // edge columns compute a copy, never store
    uint row0 = gl_WorkGroupID.y * ROWS;
    uint ra[ROWS];
    float acc[ROWS];
    [[unroll]] for (uint i = 0; i < ROWS; i++) {
        ra[i] = a_base + a_index(min(row0 + i, p.m - 1), 0);  // edge rows: clamped, not stored
        acc[i] = 0.0;
    }
    uint astep = TRANS_A != 0 ? p.a_ld : 1;
    uint bstep = TRANS_B != 0 ? 1 : p.b_ld;
    uint bi = b_base + b_index(0, colc);
    uint k4 = p.k & ~3u;
    uint kk = 0;
    if (B_SLAB != 0) k4 = 0;   // slab-stored B: every element through b_index (the tail loop)
    for (; kk < k4; kk += 4) {
        float b0 = b_data[bi], b1 = b_data[bi + bstep], b2 = b_data[bi + 2 * bstep], b3 = b_data[bi + 3 * bstep];
        uint ak = kk * astep;
        [[unroll]] for (uint i = 0; i < ROWS; i++) {
            acc[i] = fma(a_data[ra[i] + ak], b0, acc[i]);
            acc[i] = fma(a_data[ra[i] + ak + astep], b1, acc[i]);
            acc[i] = fma(a_data[ra[i] + ak + 2 * astep], b2, acc[i]);
            acc[i] = fma(a_data[ra[i] + ak + 3 * astep], b3, acc[i]);
        }
        bi += 4 * bstep;
    }
    for (; kk < p.k; kk++) {
        float b0 = B_SLAB != 0 ? b_data[b_base + b_index(kk, colc)] : b_data[bi];
        [[unroll]] for (uint i = 0; i < ROWS; i++) acc[i] = fma(a_data[ra[i] + kk * astep], b0, acc[i]);
        bi += bstep;
    }
    if (col < p.n)
        [[unroll]] for (uint i = 0; i < ROWS; i++)
            if (row0 + i < p.m) gemm_store(c_base, row0 + i, col, acc[i]);
}
#endif

#ifdef CPU_VEC4
// The tile: llvmpipe executes every SSBO load as a loop over the 8 lanes (bounds check + branch per
// lane), whatever the address pattern, so loads dominate: a vec4 load costs little more than a
// float load. Each subgroup computes an (RB x R) x 4R C tile (R = its lanes, lane = 4 columns);
// per 4 k the lane does one vec4 load of A (its R x 4 A block cooperatively, rows or columns by
// TRANS_A) and four vec4 loads of B, then takes the A values from the other lanes with
// subgroupShuffle (a register shuffle) and does 16 R FMAs per row block. Needs vec4-aligned
// rows (checked on the host); K tail in scalars.
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#ifndef RB
// blocks of 8 rows per subgroup: every B fetch feeds RB x 128 FMAs. cpu4v: 2 (measured 5-27%
// faster than 1 at the CLIP shapes, the workgroup still 64 x 32; 3, 4, 5 and 8, 16 k per loop
// iteration and row pairs sharing each spilled B value were no better per CPU-second:
// docs/performance.md)
#define RB 1
#endif
#ifndef SG_LANES
#define SG_LANES 8   // subgroup size the kernel is built for (llvmpipe: 8 at 256 bits, 16 at 512)
#endif
#if RB != 1 && TEXEL != 4
#error "row blocks: the vec4 texel variant only"
#endif
#if defined(SGS_ROWS5)
#define SGS 5   // 80-row workgroups: M = 400 (CLIP at batch 8) without a part-empty tile
#elif SG_LANES == 16
#define SGS 4
#elif RB == 1
#define SGS 8
#elif RB == 2
#define SGS 4
#else
#define SGS 2
#endif
#define R SG_LANES   // rows per block: one A row (or a quarter-row group when transposed) per lane
#define WG_ROWS (SGS * R * RB)
#define WG_COLS (4 * SG_LANES)
#define KQ (SG_LANES / 4)   // transposed A: lanes per k
layout(local_size_x = SG_LANES * SGS) in;   // SGS subgroups stacked along M: WG_ROWS x WG_COLS per workgroup
#if defined(IMAGE_TEXELS)
// cpu4vi: A4 / B4 are imageLoads of storage texel views (gemm_common.glsl)
#elif TEXEL == 4
// vec4 texels: one branch-free fetch per vec4 (indices are element indices, multiples of 4)
#define A4(i) texelFetch(a_tex4, int((i) >> 2))
#define B4(i) texelFetch(b_tex4, int((i) >> 2))
#elif defined(TEXEL)
// element-indexed, no alignment needed: four branch-free texel fetches per vec4
#define A4(i) vec4(A_AT(i), A_AT((i) + 1), A_AT((i) + 2), A_AT((i) + 3))
#define B4(i) vec4(B_AT(i), B_AT((i) + 1), B_AT((i) + 2), B_AT((i) + 3))
#else
// storage-buffer vec4 loads (plain, or as 64-bit pairs) measured 3-4x slower than the texel
// reads at the CLIP shapes, so the tile has no storage-buffer build
#error "the vec4 register tile reads A and B through texel buffers (TEXEL = 1 or 4)"
#endif
// A value of lane l for every lane: subgroupShuffle, which llvmpipe compiles to one vpermd per
// component, not subgroupBroadcast, which inside a loop becomes a scan of the execution mask plus
// a stack round trip per component (measured: the whole kernel 1.8x faster at the CLIP shapes).
#define BCAST(v, l) subgroupShuffle(v, l)

void main()
{
    uint z = gl_WorkGroupID.z;
    uint a_base = gemm_base(p.a_off, p.a_so, p.a_si, z);
    uint b_base = gemm_base(p.b_off, p.b_so, p.b_si, z);
    uint c_base = gemm_base(p.c_off, p.c_so, p.c_si, z);
    uint lane = gl_SubgroupInvocationID;
    uint row0 = gl_WorkGroupID.y * WG_ROWS + gl_SubgroupID * (R * RB);
    uint col = gl_WorkGroupID.x * WG_COLS + lane * 4;
    // this lane's A load: non-trans: row row0+lane, 4 consecutive k; trans: k = 4q + lane/KQ,
    // rows row0 + 4*(lane%KQ) .. +3
    uint a_vi;
    if (TRANS_A != 0) a_vi = a_base + (lane / KQ) * p.a_ld + min(row0 + 4 * (lane % KQ), p.m - 4);
    else a_vi = a_base + min(row0 + lane, p.m - 1) * p.a_ld;
    uint a_vstep = TRANS_A != 0 ? 4 * p.a_ld : 4;
    uint a_vib[RB];   // blocks 1..: rows row0 + 8b ..
    [[unroll]] for (uint b = 1; b < RB; b++) {
        if (TRANS_A != 0) a_vib[b] = a_base + (lane / KQ) * p.a_ld + min(row0 + R * b + 4 * (lane % KQ), p.m - 4);
        else a_vib[b] = a_base + min(row0 + R * b + lane, p.m - 1) * p.a_ld;
    }
    // non-trans B: this lane's 4 columns in row 0 (rows b_rs apart); trans B reads through bt_rows
    uint b_vi = b_base + (B_SLAB != 0 ? slab_index(0, min(col, p.n - 4)) : min(col, p.n - 4));
    uint b_rs = B_SLAB != 0 ? 32 : p.b_ld;
#if TEXEL == 1
    // scalar texel fetches: every element is clamped on its own, so no shape needs alignment
    uvec4 a_e = uvec4(0, 1, 2, 3);   // this lane's 4 A elements relative to a_vi
    if (TRANS_A != 0) {
        uint r = row0 + 4 * (lane % KQ);
        a_vi = a_base + (lane / KQ) * p.a_ld;
        a_e = min(uvec4(r, r + 1, r + 2, r + 3), uvec4(p.m - 1));
    }
    uvec4 b_e = min(uvec4(col, col + 1, col + 2, col + 3), uvec4(p.n - 1));   // non-trans B columns
    if (B_SLAB != 0)
        b_e = uvec4(slab_index(0, b_e.x), slab_index(0, b_e.y), slab_index(0, b_e.z), slab_index(0, b_e.w));
    if (TRANS_B == 0) b_vi = b_base;
#define LOAD_A(i) vec4(A_AT((i) + a_e.x), A_AT((i) + a_e.y), A_AT((i) + a_e.z), A_AT((i) + a_e.w))
#define LOAD_BROW(i) vec4(B_AT((i) + b_e.x), B_AT((i) + b_e.y), B_AT((i) + b_e.z), B_AT((i) + b_e.w))
#else
#define LOAD_A(i) A4(i)
#define LOAD_BROW(i) B4(i)
#endif
    vec4 acc[R * RB];   // row row0 + i
    [[unroll]] for (uint i = 0; i < R * RB; i++) acc[i] = vec4(0.0);
    uint bt_rows[4];
    [[unroll]] for (uint j = 0; j < 4; j++) bt_rows[j] = b_base + min(col + j, p.n - 1) * (B_SLAB != 0 ? 32 : p.b_ld);
    // trans B: offset of k = kk (a multiple of 4) in a row of Bt
#define BT_K(kk) (B_SLAB != 0 ? ((kk) >> 5) * p.b_ld + ((kk) & 31) : (kk))
    uint k4 = p.k & ~3u;
    // one k-block: A (this lane's share) and B rows kk .. kk+3 of the lane's 4 columns. The
    // addresses derive from kk (no pointers carried across iterations: llvmpipe blends every
    // loop-carried value with the execution mask on each iteration). Measured: issuing the next
    // block's fetches before this block's FMAs (software pipelining) is 15% slower.
#define LOAD_BLOCK(kk, av, b0, b1, b2, b3)                                                      \
    {                                                                                           \
        av = LOAD_A(a_vi + ((kk) >> 2) * a_vstep);                                              \
        if (TRANS_B != 0) {                                                                     \
            uint bk = BT_K(kk);                                                                 \
            vec4 t0 = B4(bt_rows[0] + bk), t1 = B4(bt_rows[1] + bk);                            \
            vec4 t2 = B4(bt_rows[2] + bk), t3 = B4(bt_rows[3] + bk);                            \
            b0 = vec4(t0.x, t1.x, t2.x, t3.x); b1 = vec4(t0.y, t1.y, t2.y, t3.y);               \
            b2 = vec4(t0.z, t1.z, t2.z, t3.z); b3 = vec4(t0.w, t1.w, t2.w, t3.w);               \
        } else {                                                                                \
            uint bi = b_vi + (kk) * b_rs;                                                       \
            b0 = LOAD_BROW(bi); b1 = LOAD_BROW(bi + b_rs);                                      \
            b2 = LOAD_BROW(bi + 2 * b_rs); b3 = LOAD_BROW(bi + 3 * b_rs);                       \
        }                                                                                       \
    }
    // one k-block's 128 FMAs per lane
#define FMA_BLOCK(o, av, b0, b1, b2, b3)                                                           \
    [[unroll]] for (uint i = 0; i < R; i++) {                                                   \
        vec4 ai; /* A(row0 + i, kk .. kk+3) */                                                  \
        if (TRANS_A != 0) {                                                                     \
            /* lane KQ*q + (i >> 2) holds A rows 4*(i>>2).. at k = kk + q; component i & 3 */   \
            float x0 = BCAST(av, (i >> 2))[i & 3], x1 = BCAST(av, KQ + (i >> 2))[i & 3];        \
            float x2 = BCAST(av, 2 * KQ + (i >> 2))[i & 3];                                     \
            float x3 = BCAST(av, 3 * KQ + (i >> 2))[i & 3];                                     \
            ai = vec4(x0, x1, x2, x3);                                                          \
        } else {                                                                                \
            ai = BCAST(av, i);                                                                  \
        }                                                                                       \
        acc[(o) + i] = fma(vec4(ai.x), b0, acc[(o) + i]);                                       \
        acc[(o) + i] = fma(vec4(ai.y), b1, acc[(o) + i]);                                       \
        acc[(o) + i] = fma(vec4(ai.z), b2, acc[(o) + i]);                                       \
        acc[(o) + i] = fma(vec4(ai.w), b3, acc[(o) + i]);                                       \
    }
    // two blocks per iteration: llvmpipe blends the 32 accumulators with the loop mask once
    // per iteration, so fewer iterations mean fewer blends
    uint k8 = p.k & ~7u;
#define BLOCK(kk)                                                                               \
    {                                                                                           \
        vec4 av, b0, b1, b2, b3;                                                                \
        LOAD_BLOCK(kk, av, b0, b1, b2, b3);                                                     \
        FMA_BLOCK(0, av, b0, b1, b2, b3);                                                       \
        [[unroll]] for (uint b = 1; b < RB; b++) {                                              \
            vec4 avb = LOAD_A(a_vib[b] + ((kk) >> 2) * a_vstep);                                \
            FMA_BLOCK(R * b, avb, b0, b1, b2, b3);                                              \
        }                                                                                       \
    }
    for (uint kk = 0; kk < k8; kk += 8) {
        BLOCK(kk);
        BLOCK(kk + 4);
    }
    if (k8 < k4) BLOCK(k8);
    for (uint kk = k4; kk < p.k; kk++) {   // K tail: scalar loads
        vec4 bk;
        [[unroll]] for (uint j = 0; j < 4; j++) bk[j] = B_AT(b_base + b_index(kk, min(col + j, p.n - 1)));
        [[unroll]] for (uint i = 0; i < R * RB; i++)
            acc[i] = fma(vec4(A_AT(a_base + a_index(min(row0 + i, p.m - 1), kk))), bk, acc[i]);
    }
    [[unroll]] for (uint i = 0; i < R * RB; i++) {
        uint r = row0 + i;
        if (r < p.m)
            [[unroll]] for (uint j = 0; j < 4; j++)
                if (col + j < p.n) gemm_store(c_base, r, col + j, acc[i][j]);
    }
}
#endif

#ifdef CPU_LANE
// cpul / cpul16 (fp16 B: cpul_h / cpul16_h): a tile within llvmpipe's register budget. llvmpipe
// runs the invocations of a subgroup as the lanes of one SIMD vector, so every float an invocation
// keeps is a whole vector register: each lane owns TM rows x 4*CV columns of C, 4*TM*CV
// accumulators next to the 4*CV floats of B in flight. TM = 6: 24 accumulators, the budget of 32
// vector registers (AVX-512 at 16 lanes; at 8 lanes LLVM also uses ymm16-31 where the CPU has
// AVX-512VL; on an AVX2-only CPU, 16 ymm, this spills). B rows come from imageLoad of rgba32f
// (fp16 B: rgba16f) storage texel views, which llvmpipe emits inline (texelFetch is an out-of-line
// call that spills what is live). The rows of a subgroup are the same for all its lanes, so each A
// element is loaded by one lane and handed to the others by subgroupShuffle with a constant index
// (a register shuffle; subgroupBroadcast is a loop over the execution mask). Every address derives
// from kk (no loop-carried pointers: llvmpipe blends each one with the loop mask per iteration);
// no shared memory, no barrier (each is a coroutine suspend). What bounds it: docs/performance.md.
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#ifndef SG_LANES
#define SG_LANES 8
#endif
#ifndef TM
#define TM 2
#endif
#ifndef CV
#define CV 1   // vec4 column groups per lane, 4 * SG_LANES columns apart
#endif
#define LSGS 4   // subgroups per workgroup, stacked along M
#define L_ROWS (LSGS * TM)
#define L_COLS (4 * CV * SG_LANES)
// A: lane l loads row slot l % TM of the subgroup's TM rows, FQ = SG_LANES / TM lanes per slot
// (spare lanes repeat the last). Where A's rows are vec4-aligned and not transposed (A_VEC4), lane
// l loads A(row, kk + 4 (l / TM) .. + 3): one load covers KSTEP = 4 FQ k; else one element
// A(row, kk + l / TM) per load, KQ (FQ rounded down to a power of 2) k per load.
#define FQ (SG_LANES / TM)
#ifndef KU
#define KU 1   // A loads per loop iteration
#endif
#define KSTEP (4 * FQ * KU)
#if FQ >= 8
#define KQ 8
#elif FQ >= 4
#define KQ 4
#elif FQ >= 2
#define KQ 2
#else
#define KQ 1
#endif
#define NA (KSTEP / KQ)
// B of at most this many floats stays in a core's L2 cache whatever the workgroup order
#define L2_FLOATS (128u * 1024u)
layout(local_size_x = SG_LANES * LSGS) in;

void main()
{
    uint z = gl_WorkGroupID.z;
    uint a_base = gemm_base(p.a_off, p.a_so, p.a_si, z);
    uint b_base = gemm_base(p.b_off, p.b_so, p.b_si, z);
    uint c_base = gemm_base(p.c_off, p.c_so, p.c_si, z);
    // llvmpipe's threads take workgroups in x-major order; where B outgrows L2, consecutive
    // workgroups walk down M over one column strip (its B stays cached, A rows are few)
    uint wx = gl_WorkGroupID.x, wy = gl_WorkGroupID.y;
    if (p.k * p.n > L2_FLOATS) {
        uint lin = wy * gl_NumWorkGroups.x + wx;
        wy = lin % gl_NumWorkGroups.y;
        wx = lin / gl_NumWorkGroups.y;
    }
    uint lane = gl_SubgroupInvocationID;
    uint row0 = wy * L_ROWS + gl_SubgroupID * TM;
    uint col0 = wx * L_COLS + lane * 4;   // column group c: col0 + 4 * SG_LANES * c
    // this lane's A load: row slot lane % TM; k offset 4 (lane / TM) (A_VEC4) or lane / TM
    uint a_row = min(row0 + lane % TM, p.m - 1);
    uint a_lane = A_VEC4 != 0 ? a_base + a_row * p.a_ld + 4 * min(lane / TM, FQ - 1u)
                              : a_base + (TRANS_A != 0 ? min(lane / TM, KQ - 1u) * p.a_ld + a_row
                                                       : a_row * p.a_ld + min(lane / TM, KQ - 1u));
    uint a_kstep = TRANS_A != 0 ? p.a_ld : 1;
    // B: non-trans: row 0 of the group's 4 columns (rows b_rs apart; n is a multiple of 4, so a
    // group that starts inside N ends inside it); trans: the 4 rows of Bᵀ
    uint b_rs = B_SLAB != 0 ? 32 : p.b_ld;
    uint b_vi[CV];
    uint bt_rows[CV * 4];
    [[unroll]] for (uint c = 0; c < CV; c++) {
        uint cg = min(col0 + 4 * SG_LANES * c, p.n - 1);
        b_vi[c] = b_base + (B_SLAB != 0 ? slab_index(0, cg) : cg);
        [[unroll]] for (uint j = 0; j < 4; j++) bt_rows[4 * c + j] = b_base + min(cg + j, p.n - 1) * b_rs;
    }
    // trans B: offset of k = kk (a multiple of 4) in a row of Bᵀ
#define LBT_K(kk) (B_SLAB != 0 ? ((kk) >> 5) * p.b_ld + ((kk) & 31) : (kk))
    vec4 acc[TM * CV];   // acc[c * TM + i]: row row0 + i, column group c
    [[unroll]] for (uint i = 0; i < TM * CV; i++) acc[i] = vec4(0.0);
    uint kmain = p.k / KSTEP * KSTEP;
    for (uint kk = 0; kk < kmain; kk += KSTEP) {
        // A(row0 + i, kk + j) for every lane: from the lane that loaded it, by a constant-index shuffle
        vec4 av4[KU];   // av4[t] on lane s * TM + i: A(row0 + i, kk + 4 (t FQ + s) .. + 3)
        float av[NA];   // av[t] on lane s * TM + i: A(row0 + i, kk + t * KQ + s)
        if (A_VEC4 != 0) [[unroll]] for (uint t = 0; t < KU; t++) av4[t] = A4(a_lane + kk + 4 * FQ * t);
        else [[unroll]] for (uint t = 0; t < NA; t++) av[t] = A_AT(a_lane + (kk + t * KQ) * a_kstep);
#define A_OF(i, j) (A_VEC4 != 0 ? subgroupShuffle(av4[(j) / (4 * FQ)][(j) & 3], (((j) % (4 * FQ)) >> 2) * TM + (i)) \
                                : subgroupShuffle(av[(j) / KQ], ((j) % KQ) * TM + (i)))
        [[unroll]] for (uint kb = 0; kb < KSTEP; kb += 4) {
            if (TRANS_B != 0) {
                [[unroll]] for (uint c = 0; c < CV; c++) {
                    uint bk = LBT_K(kk + kb);
                    vec4 t0 = B4(bt_rows[4 * c] + bk), t1 = B4(bt_rows[4 * c + 1] + bk);
                    vec4 t2 = B4(bt_rows[4 * c + 2] + bk), t3 = B4(bt_rows[4 * c + 3] + bk);
                    vec4 b[4] = {vec4(t0.x, t1.x, t2.x, t3.x), vec4(t0.y, t1.y, t2.y, t3.y),
                                 vec4(t0.z, t1.z, t2.z, t3.z), vec4(t0.w, t1.w, t2.w, t3.w)};
                    [[unroll]] for (uint q = 0; q < 4; q++)
                        [[unroll]] for (uint i = 0; i < TM; i++) {
                            float a = A_OF(i, kb + q);
                            acc[c * TM + i] = fma(vec4(a), b[q], acc[c * TM + i]);
                        }
                }
            } else {
                [[unroll]] for (uint q = 0; q < 4; q++) {
                    uint j = kb + q;
                    vec4 b[CV];
                    [[unroll]] for (uint c = 0; c < CV; c++) b[c] = B4(b_vi[c] + (kk + j) * b_rs);
                    [[unroll]] for (uint i = 0; i < TM; i++) {
                        float a = A_OF(i, j);
                        [[unroll]] for (uint c = 0; c < CV; c++) acc[c * TM + i] = fma(vec4(a), b[c], acc[c * TM + i]);
                    }
                }
            }
        }
    }
    for (uint kk = kmain; kk < p.k; kk++) {   // K tail: element loads
        [[unroll]] for (uint c = 0; c < CV; c++) {
            uint cg = col0 + 4 * SG_LANES * c;
            vec4 bk;
            [[unroll]] for (uint j = 0; j < 4; j++) bk[j] = B_AT(b_base + b_index(kk, min(cg + j, p.n - 1)));
            [[unroll]] for (uint i = 0; i < TM; i++)
                acc[c * TM + i] = fma(vec4(A_AT(a_base + a_index(min(row0 + i, p.m - 1), kk))), bk, acc[c * TM + i]);
        }
    }
    [[unroll]] for (uint c = 0; c < CV; c++)
        [[unroll]] for (uint i = 0; i < TM; i++) {
            uint r = row0 + i, cg = col0 + 4 * SG_LANES * c;
            if (r < p.m)
                [[unroll]] for (uint j = 0; j < 4; j++)
                    if (cg + j < p.n) gemm_store(c_base, r, cg + j, acc[c * TM + i][j]);
        }
}
#endif

#ifdef GPU_TILE
// Classic shared-memory tiling: a 64x64 C tile per 256-invocation workgroup, 4x4 per invocation,
// K in slabs of 16 staged through shared memory.
#define BM 64
#define BN 64
#define BK 16
layout(local_size_x = 16, local_size_y = 16) in;
shared float sa[BK][BM];
shared float sb[BK][BN];

void main()
{
    uint z = gl_WorkGroupID.z;
    uint a_base = gemm_base(p.a_off, p.a_so, p.a_si, z);
    uint b_base = gemm_base(p.b_off, p.b_so, p.b_si, z);
    uint c_base = gemm_base(p.c_off, p.c_so, p.c_si, z);
    uint tx = gl_LocalInvocationID.x, ty = gl_LocalInvocationID.y;
    uint lid = ty * 16 + tx;
    uint row0 = gl_WorkGroupID.y * BM, col0 = gl_WorkGroupID.x * BN;
    float acc[4][4];
    [[unroll]] for (uint i = 0; i < 4; i++) [[unroll]] for (uint j = 0; j < 4; j++) acc[i][j] = 0.0;
    for (uint k0 = 0; k0 < p.k; k0 += BK) {
        // 1024 elements of each slab, 4 per invocation; out-of-range elements are zero
        [[unroll]] for (uint e = 0; e < 4; e++) {
            uint idx = lid + e * 256;
            uint kk, rr;
            if (TRANS_A != 0) { kk = idx / BM; rr = idx % BM; } else { rr = idx / BK; kk = idx % BK; }
            uint gr = row0 + rr, gk = k0 + kk;
            sa[kk][rr] = (gr < p.m && gk < p.k) ? a_data[a_base + a_index(gr, gk)] : 0.0;
            uint cc;
            if (TRANS_B != 0) { cc = idx / BK; kk = idx % BK; } else { kk = idx / BN; cc = idx % BN; }
            uint gc = col0 + cc; gk = k0 + kk;
            sb[kk][cc] = (gc < p.n && gk < p.k) ? B_AT(b_base + b_index(gk, gc)) : 0.0;
        }
        barrier();
        [[unroll]] for (uint kk = 0; kk < BK; kk++) {
            float av[4], bv[4];
            [[unroll]] for (uint i = 0; i < 4; i++) av[i] = sa[kk][ty + 16 * i];
            [[unroll]] for (uint j = 0; j < 4; j++) bv[j] = sb[kk][tx + 16 * j];
            [[unroll]] for (uint i = 0; i < 4; i++) [[unroll]] for (uint j = 0; j < 4; j++)
                acc[i][j] = fma(av[i], bv[j], acc[i][j]);
        }
        barrier();
    }
    [[unroll]] for (uint i = 0; i < 4; i++) [[unroll]] for (uint j = 0; j < 4; j++) {
        uint r = row0 + ty + 16 * i, c = col0 + tx + 16 * j;
        if (r < p.m && c < p.n) gemm_store(c_base, r, c, acc[i][j]);
    }
}
#endif

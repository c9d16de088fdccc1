#version 450
// C = act(alpha * op(A)·op(B) + bias) (+ C), batched over gl_WorkGroupID.z.
//
// cpu: for llvmpipe, which runs a workgroup as SIMD8 loops (one lane per invocation) and turns a
//   load whose address is the same for the whole workgroup into one scalar load + broadcast, but a
//   per-invocation load into 8 scalar loads. So each invocation owns ONE column and ROWS rows:
//   the A element of a row is workgroup-uniform (cheap) and every per-lane B load feeds ROWS
//   FMAs. No shared memory, no barrier().
//!variant cpu -DCPU_TILE=1
//!variant gpu -DGPU_TILE=1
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
        float b0 = b_data[bi];
        [[unroll]] for (uint i = 0; i < ROWS; i++) acc[i] = fma(a_data[ra[i] + kk * astep], b0, acc[i]);
        bi += bstep;
    }
    if (col < p.n)
        [[unroll]] for (uint i = 0; i < ROWS; i++)
            if (row0 + i < p.m) gemm_store(c_base, row0 + i, col, acc[i]);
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
            sb[kk][cc] = (gc < p.n && gk < p.k) ? b_data[b_base + b_index(gk, gc)] : 0.0;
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

#version 450
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
//!variant fwd_w32 -DFWD=1 -DWORDS32=1
//!variant bwd_w32 -DBWD=1 -DWORDS32=1
//!variant uvw -DUVW=1 -DWORDS32=1
// Histogram loss as matmuls (the CPU path, src/style/loss/hist.c): per pixel the 64+64 kernel values
// of each channel into a bin-major scratch K[img][c][half][bin][p] (rows of np4 floats, np4 =
// pixels of the pass rounded up to 4), contracted by matmuls:
//   fwd: half 0 = w * k(u_c - c_i), half 1 = k(v_c - c_j)   ->  nn_gemm: A_c = U · Vᵀ (K = pixels)
//   bwd: half 0 = k(v_c - c_j),     half 1 = k'(v_c - c_j)   ->  hist_bwd_mm: S = G · V, S' = G · V'
// One invocation per 4 consecutive pixels, so every store is a vec4, stored as two 64-bit words:
// llvmpipe stores lane by lane and component by component (with a bounds check each), so the
// stores dominate this shader and two 64-bit components cost about half of four floats. The
// *_w32 variants, for devices without shaderInt64, store the same bytes as four 32-bit words.
// Padding pixels (p >= np) get zeros.
// uvw: only each pixel's u_c, v_c and w (0 for padding pixels), layout [img][7][np4] (u_0, v_0, u_1,
// v_1, u_2, v_2, w), for hist_fwd_mm, which forms the forward's kernel values itself.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#ifndef WORDS32
#extension GL_ARB_gpu_shader_int64 : require
#endif
#include "hist_common.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Img { float img[]; };   // B x 3 x HW
layout(std430, set = 0, binding = 1) readonly buffer Mask { float mask[]; }; // B x HW (if has_mask)
#ifdef WORDS32
layout(std430, set = 0, binding = 2) writeonly buffer K { uvec4 kq[]; };
uvec4 pack4(vec4 v) { return floatBitsToUint(v); }
#else
layout(std430, set = 0, binding = 2) writeonly buffer K { u64vec2 kq[]; };   // vec4s: nb x 3 x 128 x np4/4
u64vec2 pack4(vec4 v)
{
    return u64vec2(packUint2x32(floatBitsToUint(v.xy)), packUint2x32(floatBitsToUint(v.zw)));
}
#endif
layout(push_constant) uniform Push { uint hw, b0, p0, np, np4, has_mask; } pc;
void main()
{
    uint t = gl_GlobalInvocationID.x, bl = gl_WorkGroupID.y, nq = pc.np4 / 4u;
    if (t >= nq) return;
    uint b = pc.b0 + bl;
    vec4 uq[3], vq[3], wq = vec4(0.0);
    [[unroll]] for (int k = 0; k < 4; k++) {
        uint pl = 4u * t + uint(k);
        uint p = pc.p0 + min(pl, pc.np - 1u);
        uint base = b * 3u * pc.hw + p;
        vec3 rgb = clamp(vec3(img[base], img[base + pc.hw], img[base + 2u * pc.hw]), 0.0, 1.0);
        float w = sqrt(dot(rgb, rgb) + float(HIST_EPS));
        if (pc.has_mask != 0u) w *= mask[b * pc.hw + p];
        wq[k] = pl < pc.np ? w : 0.0;
        vec2 uv[3];
        hist_uv(rgb, uv);
        [[unroll]] for (int c = 0; c < 3; c++) { uq[c][k] = uv[c].x; vq[c][k] = uv[c].y; }
    }
#ifdef UVW
    uint o7 = bl * 7u * nq + t;
    [[unroll]] for (int c = 0; c < 3; c++) {
        kq[o7 + uint(2 * c) * nq] = pack4(uq[c]);
        kq[o7 + uint(2 * c + 1) * nq] = pack4(vq[c]);
    }
    kq[o7 + 6u * nq] = pack4(wq);
#else
    bvec4 valid = lessThan(uvec4(4u * t) + uvec4(0u, 1u, 2u, 3u), uvec4(pc.np));
    vec4 live = vec4(valid);
    [[unroll]] for (int c = 0; c < 3; c++) {
        uint o = (bl * 3u + uint(c)) * 128u * nq + t;
        for (int i = 0; i < HIST_BINS; i++) {
            vec4 dv = vq[c] - vec4(hist_centre(i));
            vec4 kv = 1.0 / (1.0 + dv * dv * float(HIST_INV_SIGMA2));
#ifdef FWD
            vec4 du = uq[c] - vec4(hist_centre(i));
            kq[o + uint(i) * nq] = pack4(wq / (1.0 + du * du * float(HIST_INV_SIGMA2)));
            kq[o + uint(64 + i) * nq] = pack4(kv * live);
#else
            kq[o + uint(i) * nq] = pack4(kv * live);
            kq[o + uint(64 + i) * nq] = pack4((-2.0 * float(HIST_INV_SIGMA2)) * dv * kv * kv * live);
#endif
        }
    }
#endif
}

#version 450
// Histogram loss forward, matmul formulation with the kernel values computed in the tile (CPU
// devices, src/style/loss/hist.c): per chunk of 1024 pixels and channel c,
//   A_c(i, j) = sum_p U_i(p) V_j(p),  U_i = w k(u_c - c_i),  V_j = k(v_c - c_j),
// from each pixel's (u_c, v_c, w) (hist_kprep uvw: 7 floats per pixel) where nn_gemm reads the
// 384 kernel values per pixel that hist_kprep fwd stores; llvmpipe stores lane by lane, so those
// stores cost as much as the gemm. The tile is nn matmul's cpu4v / cpu4vi16 (a subgroup owns 16
// rows x 4 * SG_LANES columns, a lane 4 columns; each lane computes U of its rows for 4 pixels
// and subgroupShuffle shares them; V of its 4 columns for the same 4 pixels), and every sum runs
// over the pixels in order as there: the same bits as hist_kprep fwd + nn_gemm on the same device.
//!variant l8 -DSG_LANES=8
//!variant l16 -DSG_LANES=16
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#include "hist_common.glsl"
#define RB (16 / SG_LANES)   // blocks of SG_LANES rows: 16 rows per subgroup
layout(local_size_x = SG_LANES * 4) in;   // 4 subgroups: 64 rows x 4 * SG_LANES columns
// [bl][7][nq] vec4s of 4 pixels: u_0, v_0, u_1, v_1, u_2, v_2, w (0 for padding pixels)
layout(set = 0, binding = 0, rgba32f) uniform readonly imageBuffer uvw;
layout(std430, set = 0, binding = 1) writeonly buffer Part { vec4 part4[]; };   // slots of 3 x 64 x 64
layout(push_constant) uniform Push { uint np, nq, nch, slot0, nchunk; } pc;
void main()
{
    uint z = gl_WorkGroupID.z, c = z % 3u, ch = (z / 3u) % pc.nch, bl = z / (3u * pc.nch);
    uint lane = gl_SubgroupInvocationID;
    uint row0 = gl_SubgroupID * 16u, col0 = gl_WorkGroupID.x * (4u * SG_LANES) + lane * 4u;
    int u_at = int((bl * 7u + 2u * c) * pc.nq), v_at = u_at + int(pc.nq), w_at = int((bl * 7u + 6u) * pc.nq);
    uint q0 = ch * (HIST_CHUNK_PX / 4u), q1 = min(pc.nq, q0 + HIST_CHUNK_PX / 4u);
    vec4 acc[16];
    [[unroll]] for (int i = 0; i < 16; i++) acc[i] = vec4(0.0);
    for (uint q = q0; q < q1; q++) {
        vec4 u4 = imageLoad(uvw, u_at + int(q)), v4 = imageLoad(uvw, v_at + int(q)), w4 = imageLoad(uvw, w_at + int(q));
        vec4 live = vec4(lessThan(uvec4(4u * q) + uvec4(0u, 1u, 2u, 3u), uvec4(pc.np)));
        vec4 av[RB];   // U of row row0 + b * SG_LANES + lane at the 4 pixels
        [[unroll]] for (int b = 0; b < RB; b++) {
            vec4 du = u4 - vec4(hist_centre(int(row0 + uint(b) * SG_LANES + lane)));
            av[b] = w4 / (1.0 + du * du * float(HIST_INV_SIGMA2));
        }
        vec4 vj[4];    // V of column col0 + jj at the 4 pixels
        [[unroll]] for (int jj = 0; jj < 4; jj++) {
            vec4 dv = v4 - vec4(hist_centre(int(col0) + jj));
            vec4 kv = 1.0 / (1.0 + dv * dv * float(HIST_INV_SIGMA2));
            vj[jj] = kv * live;
        }
        vec4 b0 = vec4(vj[0].x, vj[1].x, vj[2].x, vj[3].x), b1 = vec4(vj[0].y, vj[1].y, vj[2].y, vj[3].y);
        vec4 b2 = vec4(vj[0].z, vj[1].z, vj[2].z, vj[3].z), b3 = vec4(vj[0].w, vj[1].w, vj[2].w, vj[3].w);
        [[unroll]] for (int i = 0; i < 16; i++) {
            vec4 ai = subgroupShuffle(av[i / SG_LANES], uint(i % SG_LANES));   // U of row row0 + i
            acc[i] = fma(vec4(ai.x), b0, acc[i]);
            acc[i] = fma(vec4(ai.y), b1, acc[i]);
            acc[i] = fma(vec4(ai.z), b2, acc[i]);
            acc[i] = fma(vec4(ai.w), b3, acc[i]);
        }
    }
    uint slot = pc.slot0 + bl * pc.nchunk + ch;
    [[unroll]] for (int i = 0; i < 16; i++)
        part4[(slot * 12288u + c * 4096u + (row0 + uint(i)) * 64u + col0) / 4u] = acc[i];
}

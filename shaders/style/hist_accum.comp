#version 450
//!variant gen -DGEN=1
// Histogram loss, pass 2 of the forward: partial histograms A[i][j] += rows[p][i] * k(v_p - c_j)
// over one chunk of CHUNK pixels of one image and one channel, for a block of ROWS rows. Lanes
// are columns j; the row block, channel, image and pixel index are workgroup-uniform, so the
// row weights are broadcast loads. Every chunk writes its own partial: no atomics, and the
// reduction in hist_reduce sums them in a fixed order, so results are bit-reproducible.
// The direct (GPU) path; CPU devices contract the kernel values with nn_gemm instead
// (hist_kprep.comp, src/style/loss/hist.c).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "hist_common.glsl"
#define CHUNK 1024
#define ROWS 16
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Rows { float rows[]; };
layout(std430, set = 0, binding = 1) readonly buffer V { vec4 vcol[]; };
// One partial per slot (image chunk, image-major) from slot0 on: the window of slots that the
// plan's part buffer holds now (src/style/loss/hist.c).
layout(std430, set = 0, binding = 2) writeonly buffer Part { float part[]; }; // window slots x 3 x 64 x 64
layout(push_constant) uniform Push { uint b0, p0, np, nb, nchunk, slot0; } pc;
void main()
{
    uint j = gl_LocalInvocationID.x;
    uint chunk_in_pass = gl_WorkGroupID.x;     // chunks of every image of the pass, image-major
    uint chunks_per_img = (pc.np + CHUNK - 1u) / CHUNK;
    uint bl = chunk_in_pass / chunks_per_img, ck = chunk_in_pass % chunks_per_img;
    if (bl >= pc.nb) return;
    uint i0 = gl_WorkGroupID.y * ROWS;
    uint c = gl_WorkGroupID.z;
    float cj = hist_centre(int(j));
    float acc[ROWS];
    [[unroll]] for (int r = 0; r < ROWS; r++) acc[r] = 0.0;
    uint first = ck * CHUNK, last = min(first + CHUNK, pc.np);
    for (uint p = first; p < last; p++) {
        uint q = bl * pc.np + p;
        float kv = hist_k(vcol[q][c] - cj);
        uint o = q * 192u + c * 64u + i0;
        [[unroll]] for (int r = 0; r < ROWS; r++) acc[r] = fma(rows[o + uint(r)], kv, acc[r]);
    }
    uint gchunk = (pc.p0 + first) / CHUNK;     // p0 is a multiple of CHUNK
    uint out_base = (((pc.b0 + bl) * pc.nchunk + gchunk - pc.slot0) * 3u + c) * 4096u + i0 * 64u + j;
    [[unroll]] for (int r = 0; r < ROWS; r++) part[out_base + uint(r) * 64u] = acc[r];
}

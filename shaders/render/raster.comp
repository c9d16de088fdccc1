#version 450
#extension GL_GOOGLE_include_directive : require
// w32: 32-bit visibility words in two passes (raster_common.glsl)
//!variant i64
//!variant w32 -DWORDS32=1
// Visibility pass, part 1: one invocation per (triangle, view). Sets the triangle up, rasterises
// it directly when its bounding box is small (the common case after subdivision) and otherwise
// splits the box into row chunks of about CHUNK_SAMPLES samples for render/raster_chunks, so a
// wall covering half the screen does not serialise on one invocation (lavapipe runs each
// invocation as one SIMD lane).
layout(local_size_x = 64) in;
#include "raster_common.glsl"

const uint SMALL_SAMPLES = 256u;
const uint CHUNK_SAMPLES = 256u;

void main()
{
    // triangles spill into z past the device's workgroup count in x (gpu_cmd_dispatch_wide)
    uint t = gl_GlobalInvocationID.x + gl_WorkGroupID.z * gl_NumWorkGroups.x * 64u, lv = gl_GlobalInvocationID.y;
    if (t >= pc.n_tri || lv >= pc.n_view) return;
    vec4 c0, c1, c2;
    tri_clip(t, pc.view_base + lv, c0, c1, c2);
    uvec4 bb;
    if (!tri_bbox(c0, c1, c2, pc.near, pc.sw, pc.sh, bb)) return;
    vec3 A, B, C;
    float det = tri_coeffs(c0, c1, c2, pc.sw, pc.sh, A, B, C);
    // det > 0: counter-clockwise as seen by the camera (front face); 0: degenerate or edge-on
    if (det == 0.0 || isnan(det) || (pc.cull != 0u && det < 0.0)) return;
    uint bw = bb.z - bb.x + 1u, bh = bb.w - bb.y + 1u;
    if (bw * bh <= SMALL_SAMPLES) {
        raster_rect(t, lv, bb, A, B, C);
        return;
    }
#ifdef WORDS32
    if (pc.pad != 0u) return; // the id pass: the depth pass's chunks are still in place
#endif
    uint rows = max(1u, CHUNK_SAMPLES / bw);
    uint n = (bh + rows - 1u) / rows;
    uint first = atomicAdd(counter[0], n);
    for (uint k = 0u; k < n; k++) {
        if (first + k >= pc.chunk_cap) break; // overflow: the host sees counter > cap and retries
        uint y0 = bb.y + k * rows, y1 = min(bb.w, y0 + rows - 1u);
        chunks[first + k] = uvec4(t, lv, bb.x | (bb.z << 16), y0 | (y1 << 16));
    }
}

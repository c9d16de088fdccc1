#version 450
#extension GL_GOOGLE_include_directive : require
// w32: 32-bit visibility words in two passes (raster_common.glsl)
//!variant i64
//!variant w32 -DWORDS32=1
// Visibility pass, part 2: one invocation per row chunk of a large triangle (see raster.comp).
// Dispatched over the chunk capacity; invocations past the number emitted exit at once.
layout(local_size_x = 64) in;
#include "raster_common.glsl"

void main()
{
    // x spills into y past the device's workgroup count (gpu_cmd_dispatch_wide)
    uint i = gl_GlobalInvocationID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x * 64u;
    if (i >= min(counter[0], pc.chunk_cap)) return;
    uvec4 ch = chunks[i];
    uint t = ch.x, lv = ch.y;
    vec4 c0, c1, c2;
    tri_clip(t, pc.view_base + lv, c0, c1, c2);
    vec3 A, B, C;
    tri_coeffs(c0, c1, c2, pc.sw, pc.sh, A, B, C);
    raster_rect(t, lv, uvec4(ch.z & 0xffffu, ch.w & 0xffffu, ch.z >> 16, ch.w >> 16), A, B, C);
}

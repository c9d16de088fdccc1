#version 450
// Displacement branch: positions are p_i = p0_i + d_i * dir_i, so dL/dd_i = dir_i . dL/dp_i.
// Reads the fixed-point position gradient (int64, value * scale) of render/shade_bwd (disp).
// w32: the gradient as 32-bit word pairs (shaders/gpu/fixed64_words.glsl), the same result bits.
//!variant i64
//!variant w32 -DWORDS32=1
#ifdef WORDS32
#extension GL_GOOGLE_include_directive : require
#include "gpu/fixed64_words.glsl"
#else
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#endif
layout(local_size_x = 256) in;
#ifdef WORDS32
layout(std430, set = 0, binding = 0) readonly buffer GPos { uint gpos[]; };
#define GPOS(i) fx_to_float(FX_LOAD(gpos, i))
#else
layout(std430, set = 0, binding = 0) readonly buffer GPos { int64_t gpos[]; };
#define GPOS(i) float(gpos[i])
#endif
layout(std430, set = 0, binding = 1) readonly buffer Dir { float dir[]; };
layout(std430, set = 0, binding = 2) writeonly buffer GOff { float goff[]; };
layout(push_constant) uniform Push { uint n; float inv_scale; } pc;
void main()
{
    // x spills into y past the device's workgroup count (gpu_cmd_dispatch_wide)
    uint i = gl_GlobalInvocationID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x * 256u;
    if (i >= pc.n) return;
    vec3 g = vec3(GPOS(3u * i), GPOS(3u * i + 1u), GPOS(3u * i + 2u)) * pc.inv_scale;
    goff[i] = dot(g, vec3(dir[3u * i], dir[3u * i + 1u], dir[3u * i + 2u]));
}

#version 450
// Fixed-point gradient accumulator (int64, value * scale) -> float: out[i] = in[i] / scale.
// Used after the deterministic atomic scatters of the render backward passes.
// w32: the accumulator as 32-bit word pairs (shaders/gpu/fixed64_words.glsl), the same result bits.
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
layout(std430, set = 0, binding = 0) readonly buffer In { uint acc[]; };
#define ACC(i) fx_to_float(FX_LOAD(acc, i))
#else
layout(std430, set = 0, binding = 0) readonly buffer In { int64_t acc[]; };
#define ACC(i) float(acc[i])
#endif
layout(std430, set = 0, binding = 1) writeonly buffer Out { float outv[]; };
layout(push_constant) uniform Push { uint n; float inv_scale; } pc;
void main()
{
    // x spills into y past the device's workgroup count (gpu_cmd_dispatch_wide)
    uint i = gl_GlobalInvocationID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x * 256u;
    if (i < pc.n) outv[i] = ACC(i) * pc.inv_scale;
}

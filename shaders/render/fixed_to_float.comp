#version 450
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
// Fixed-point gradient accumulator (int64, value * scale) -> float: out[i] = in[i] / scale.
// Used after the deterministic atomic scatters of the render backward passes.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer In { int64_t acc[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { float outv[]; };
layout(push_constant) uniform Push { uint n; float inv_scale; } pc;
void main()
{
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.n) outv[i] = float(acc[i]) * pc.inv_scale;
}

#version 450
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
// Displacement branch: positions are p_i = p0_i + d_i * dir_i, so dL/dd_i = dir_i . dL/dp_i.
// Reads the fixed-point position gradient (int64, value * scale) of render/shade_bwd (disp).
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer GPos { int64_t gpos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Dir { float dir[]; };
layout(std430, set = 0, binding = 2) writeonly buffer GOff { float goff[]; };
layout(push_constant) uniform Push { uint n; float inv_scale; } pc;
void main()
{
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.n) return;
    vec3 g = vec3(float(gpos[3u * i]), float(gpos[3u * i + 1u]), float(gpos[3u * i + 2u])) * pc.inv_scale;
    goff[i] = dot(g, vec3(dir[3u * i], dir[3u * i + 1u], dir[3u * i + 2u]));
}

#version 450
// Displacement branch, forward: p_i = p0_i + d_i * dir_i (dir: the base vertex normals).
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer P0 { float p0[]; };
layout(std430, set = 0, binding = 1) readonly buffer Dir { float dir[]; };
layout(std430, set = 0, binding = 2) readonly buffer Off { float off[]; };
layout(std430, set = 0, binding = 3) writeonly buffer P { float p[]; };
layout(push_constant) uniform Push { uint n; } pc;
void main()
{
    // x spills into y past the device's workgroup count (gpu_cmd_dispatch_wide)
    uint i = gl_GlobalInvocationID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x * 256u;
    if (i >= pc.n) return;
    for (uint c = 0u; c < 3u; c++) p[3u * i + c] = p0[3u * i + c] + off[i] * dir[3u * i + c];
}

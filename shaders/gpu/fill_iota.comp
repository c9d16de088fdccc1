#version 450
// Runtime self-test op: out[i] = base + i * step (used by tests/test_gpu_runtime.c).
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) writeonly buffer Out { float out_data[]; };
layout(push_constant) uniform Push { uint n; float step_value; } pc;
void main()
{
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.n) out_data[i] = float(i) * pc.step_value;
}

#version 450
// dst(r, c) = src(r, c) between 2-D views with their own row strides.
layout(local_size_x = 64, local_size_y = 4) in;
layout(std430, set = 0, binding = 0) readonly buffer Src { float s[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Dst { float d[]; };
layout(push_constant) uniform Push { uint rows, cols, s_off, s_ld, d_off, d_ld; } p;
void main()
{
    uint c = gl_GlobalInvocationID.x, r = gl_GlobalInvocationID.y;
    if (c < p.cols && r < p.rows) d[p.d_off + r * p.d_ld + c] = s[p.s_off + r * p.s_ld + c];
}

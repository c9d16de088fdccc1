#version 450
// LNSF input features, built once per object (positions are fixed while training):
// x0[n] = [cos(2 pi B p_n) (128) | sin(2 pi B p_n) (128) | eigenfunctions (128)], B in R^{128x3}.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { float pos[]; };   // N x 3, unit box
layout(std430, set = 0, binding = 1) readonly buffer Bm { float bmat[]; };   // 128 x 3
layout(std430, set = 0, binding = 2) readonly buffer Eig { float eig[]; };   // N x 128
layout(std430, set = 0, binding = 3) writeonly buffer X0 { float x0[]; };    // N x 384
layout(push_constant) uniform Push { uint n; } pc;
void main()
{
    uint e = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (e >= pc.n * 384u) return;
    uint n = e / 384u, k = e % 384u;
    if (k >= 256u) { x0[e] = eig[n * 128u + (k - 256u)]; return; }
    uint f = k & 127u;
    vec3 p = vec3(pos[3u * n], pos[3u * n + 1u], pos[3u * n + 2u]);
    vec3 b = vec3(bmat[3u * f], bmat[3u * f + 1u], bmat[3u * f + 2u]);
    // the phase is reduced to one period in the fractional part first: |B p| reaches ~40, where
    // fp32 cos(2 pi x) of the raw product would lose digits
    float ph = fract(dot(b, p)) * 6.28318530717958648;
    x0[e] = k < 128u ? cos(ph) : sin(ph);
}

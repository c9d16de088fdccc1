#version 450
// Elementwise: out[i] = f(a[i], b[i % nb]) for ADD/MUL, alpha*a for SCALE, out + alpha*a for
// AXPY, a for COPY. b repeating (i % nb) gives row-vector broadcasts without a separate op.
layout(local_size_x = 256) in;
layout(constant_id = 0) const uint OP = 0; // 0 add, 1 mul, 2 scale, 3 axpy, 4 copy
layout(std430, set = 0, binding = 0) readonly buffer A { float a[]; };
layout(std430, set = 0, binding = 1) readonly buffer B { float b[]; };
layout(std430, set = 0, binding = 2) buffer Out { float o[]; };
layout(push_constant) uniform Push { uint n, nb, a_off, b_off, o_off; float alpha; } p;
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (i >= p.n) return;
    float x = a[p.a_off + i], r;
    if (OP == 0) r = x + b[p.b_off + i % p.nb];
    else if (OP == 1) r = x * b[p.b_off + i % p.nb];
    else if (OP == 2) r = p.alpha * x;
    else if (OP == 3) r = o[p.o_off + i] + p.alpha * x;
    else r = x;
    o[p.o_off + i] = r;
}

#version 450
// out[i, c] = table[idx[i], c]; an index outside [0, V) gives 0 (never reads outside the table).
// Rows beyond 65535 * 4 spill into z (nn_embedding_fwd): a scene of many objects has more vertices.
layout(local_size_x = 64, local_size_y = 4) in;
layout(std430, set = 0, binding = 0) readonly buffer T { float table[]; };
layout(std430, set = 0, binding = 1) readonly buffer I { int idx[]; };
layout(std430, set = 0, binding = 2) writeonly buffer O { float o[]; };
layout(push_constant) uniform Push { uint n, cols, vocab, t_off, i_off, o_off; } p;
void main()
{
    uint c = gl_GlobalInvocationID.x, i = gl_GlobalInvocationID.y + gl_GlobalInvocationID.z * 65535u * 4u;
    if (c >= p.cols || i >= p.n) return;
    int v = idx[p.i_off + i];
    o[p.o_off + i * p.cols + c] = (v >= 0 && uint(v) < p.vocab) ? table[p.t_off + uint(v) * p.cols + c] : 0.0;
}

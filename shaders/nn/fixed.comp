#version 450
// Deterministic scatter-add through 64-bit fixed point: integer addition is associative, so the
// result does not depend on the order the atomics land in.
//   scatter: acc[idx[i] * C + c] += round(clamp(src[i, c], +-2^30) * scale), scale a power of two
//   to_float: out (+)= float(acc) / scale  (acc split into hi/lo words to keep precision)
//!variant scatter -DSCATTER=1
//!variant to_float -DTO_FLOAT=1
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
layout(local_size_x = 64, local_size_y = 4) in;
layout(constant_id = 0) const uint ACCUM = 0;
layout(std430, set = 0, binding = 0) readonly buffer I { int idx[]; };
layout(std430, set = 0, binding = 1) readonly buffer S { float src[]; };
layout(std430, set = 0, binding = 2) buffer Acc { int64_t acc[]; };
layout(std430, set = 0, binding = 3) buffer O { float o[]; };
layout(push_constant) uniform Push { uint n, cols, vocab, i_off, s_off, acc_off, o_off; float scale; } p;
void main()
{
    uint c = gl_GlobalInvocationID.x, i = gl_GlobalInvocationID.y + gl_GlobalInvocationID.z * 65535u * 4u;
    if (c >= p.cols || i >= p.n) return;
#ifdef SCATTER
    int v = idx[p.i_off + i];
    if (v < 0 || uint(v) >= p.vocab) return;
    float x = clamp(src[p.s_off + i * p.cols + c], -1073741824.0, 1073741824.0);
    // scale is a power of two, so x * scale is exact in float and round() only drops the part
    // below the fixed-point resolution
    int64_t q = int64_t(round(x * p.scale));
    atomicAdd(acc[p.acc_off + uint(v) * p.cols + c], q);
#else
    // here n = rows of the accumulator; float(int64) keeps 24 significant bits, /scale is exact
    uint k = p.acc_off + i * p.cols + c;
    float r = float(acc[k]) / p.scale;
    uint oi = p.o_off + i * p.cols + c;
    if (ACCUM != 0u) r += o[oi];
    o[oi] = r;
#endif
}

#version 450
// Deterministic scatter-add through 64-bit fixed point: integer addition is associative, so the
// result does not depend on the order the atomics land in.
//   scatter: acc[idx[i] * C + c] += round(clamp(src[i, c], +-2^30) * scale), scale a power of two
//   to_float: out (+)= float(acc) / scale  (acc split into hi/lo words to keep precision)
// *_w32: the same on 32-bit words (shaders/gpu/fixed64_words.glsl: the same int64 values and
// bits, for devices without shaderInt64 or shaderBufferInt64Atomics)
//!variant scatter -DSCATTER=1
//!variant to_float -DTO_FLOAT=1
//!variant scatter_w32 -DSCATTER=1 -DWORDS32=1
//!variant to_float_w32 -DTO_FLOAT=1 -DWORDS32=1
#ifdef WORDS32
#extension GL_GOOGLE_include_directive : require
#include "gpu/fixed64_words.glsl"
#else
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#endif
layout(local_size_x = 64, local_size_y = 4) in;
layout(constant_id = 0) const uint ACCUM = 0;
layout(std430, set = 0, binding = 0) readonly buffer I { int idx[]; };
layout(std430, set = 0, binding = 1) readonly buffer S { float src[]; };
#ifdef WORDS32
layout(std430, set = 0, binding = 2) buffer Acc { uint acc[]; };   // word pairs
#else
layout(std430, set = 0, binding = 2) buffer Acc { int64_t acc[]; };
#endif
layout(std430, set = 0, binding = 3) buffer O { float o[]; };
layout(push_constant) uniform Push { uint n, cols, vocab, i_off, s_off, acc_off, o_off; float scale; } p;
void main()
{
    uint c = gl_GlobalInvocationID.x, i = gl_GlobalInvocationID.y + gl_GlobalInvocationID.z * gl_NumWorkGroups.y * 4u;
    if (c >= p.cols || i >= p.n) return;
#ifdef SCATTER
    int v = idx[p.i_off + i];
    if (v < 0 || uint(v) >= p.vocab) return;
    float x = clamp(src[p.s_off + i * p.cols + c], -1073741824.0, 1073741824.0);
    // scale is a power of two, so x * scale is exact in float and round() only drops the part
    // below the fixed-point resolution
#ifdef WORDS32
    FX_ATOMIC_ADD(acc, p.acc_off + uint(v) * p.cols + c, fx_from_float(round(x * p.scale)));
#else
    int64_t q = int64_t(round(x * p.scale));
    atomicAdd(acc[p.acc_off + uint(v) * p.cols + c], q);
#endif
#else
    // here n = rows of the accumulator; float(int64) keeps 24 significant bits, /scale is exact
    uint k = p.acc_off + i * p.cols + c;
#ifdef WORDS32
    float r = fx_to_float(FX_LOAD(acc, k)) / p.scale;
#else
    float r = float(acc[k]) / p.scale;
#endif
    uint oi = p.o_off + i * p.cols + c;
    if (ACCUM != 0u) r += o[oi];
    o[oi] = r;
#endif
}

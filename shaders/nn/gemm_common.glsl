// Shared by the matmul variants: bindings, push constants, specialisation constants and the
// epilogue (alpha, bias, accumulate, activation). Element (r, c) of op(A) is A(r, c) etc.
#extension GL_EXT_control_flow_attributes : require

layout(constant_id = 0) const uint TRANS_A = 0;  // A stored K x M
layout(constant_id = 1) const uint TRANS_B = 0;  // B stored N x K
layout(constant_id = 2) const uint ACT = 0;      // nn_act
layout(constant_id = 3) const uint ACCUM = 0;    // C += result
layout(constant_id = 4) const uint HAS_BIAS = 0;
// B stored in 32-column slabs (nn_tensor_from_host_slab): element (r, c) of the stored matrix
// (N x K when TRANS_B, else K x N) at (c / 32) * b_ld + r * 32 + c % 32; b_ld is the slab stride
layout(constant_id = 5) const uint B_SLAB = 0;
// A not transposed, its base, row stride and batch strides multiples of 4 (the lane tile's vec4
// loads of A along k; the other variants ignore it)
layout(constant_id = 6) const uint A_VEC4 = 0;

#if defined(IMAGE_TEXELS)
// A and B as read-only storage texel buffers of vec4 (R32G32B32A32_SFLOAT views; fp16 B: the
// R16G16B16A16 view, B_FMT rgba16f): llvmpipe emits imageLoad inline, texelFetch as a call
layout(set = 0, binding = 0, rgba32f) uniform readonly imageBuffer a_img;
layout(set = 0, binding = 1, B_FMT) uniform readonly imageBuffer b_img;
#define A4(i) imageLoad(a_img, int((i) >> 2))
#define B4(i) imageLoad(b_img, int((i) >> 2))
#define A_AT(i) A4(i)[(i) & 3]
#define B_AT(i) B4(i)[(i) & 3]
#elif TEXEL == 4
// A and B as uniform texel buffers of vec4 (R32G32B32A32_SFLOAT views, src/gpu/op_texel.def)
layout(set = 0, binding = 0) uniform samplerBuffer a_tex4;
layout(set = 0, binding = 1) uniform samplerBuffer b_tex4;
#define A_AT(i) texelFetch(a_tex4, int(i) >> 2)[(i) & 3]
#define B_AT(i) texelFetch(b_tex4, int(i) >> 2)[(i) & 3]
#elif defined(TEXEL)
// A and B as uniform texel buffers (R32_SFLOAT views, see src/gpu/op_texel.def)
layout(set = 0, binding = 0) uniform samplerBuffer a_tex;
layout(set = 0, binding = 1) uniform samplerBuffer b_tex;
#define A_AT(i) texelFetch(a_tex, int(i)).x
#define B_AT(i) texelFetch(b_tex, int(i)).x
#elif defined(B_F16)
// fp16 weight storage: B holds IEEE halves, converted to fp32 on load (16-bit storage only; the
// arithmetic stays fp32)
#extension GL_EXT_shader_16bit_storage : require
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
layout(std430, set = 0, binding = 0) readonly buffer BufA { float a_data[]; };
layout(std430, set = 0, binding = 1) readonly buffer BufB { float16_t b_data[]; };
#define A_AT(i) a_data[i]
#define B_AT(i) float(b_data[i])
#else
layout(std430, set = 0, binding = 0) readonly buffer BufA { float a_data[]; };
layout(std430, set = 0, binding = 1) readonly buffer BufB { float b_data[]; };
#define A_AT(i) a_data[i]
#define B_AT(i) b_data[i]
#endif
layout(std430, set = 0, binding = 2) readonly buffer BufBias { float bias_data[]; };
layout(std430, set = 0, binding = 3) buffer BufC { float c_data[]; };

layout(push_constant) uniform Push {
    uint m, n, k, batch_inner;
    uint a_off, a_ld, a_so, a_si;
    uint b_off, b_ld, b_so, b_si;
    uint c_off, c_ld, c_so, c_si;
    uint bias_off;
    float alpha;
} p;

#include "act.glsl"

// Base element of batch item z for an operand (z = zo * batch_inner + zi).
uint gemm_base(uint off, uint so, uint si, uint z)
{
    uint zo = z / p.batch_inner, zi = z - zo * p.batch_inner;
    return off + zo * so + zi * si;
}

// Index of op(A)(r, kk) / op(B)(kk, c) relative to the operand base.
uint a_index(uint r, uint kk) { return TRANS_A != 0 ? kk * p.a_ld + r : r * p.a_ld + kk; }
uint slab_index(uint r, uint c) { return (c >> 5) * p.b_ld + r * 32 + (c & 31); }
uint b_index(uint kk, uint c)
{
    if (B_SLAB != 0) return TRANS_B != 0 ? slab_index(c, kk) : slab_index(kk, c);
    return TRANS_B != 0 ? c * p.b_ld + kk : kk * p.b_ld + c;
}

void gemm_store(uint c_base, uint r, uint col, float v)
{
    v *= p.alpha;
    if (HAS_BIAS != 0) v += bias_data[p.bias_off + col];
    uint i = c_base + r * p.c_ld + col;
    if (ACCUM != 0) v += c_data[i];
    c_data[i] = act_apply(ACT, v);
}

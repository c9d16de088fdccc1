#version 450
#extension GL_GOOGLE_include_directive : require
//!variant i64
//!variant w32 -DWORDS32=1
#ifdef WORDS32
#include "gpu/fixed64_words.glsl"
#else
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#endif
// Augmentation backward: dL/dsrc += bilinear weights * dL/dout, scattered as fixed-point int64
// atomics (round(g * scale); order-independent, so deterministic). Fill pixels pass nothing back.
// Convert with render/fixed_to_float afterwards. w32: the same sums on 32-bit word pairs
// (shaders/gpu/fixed64_words.glsl), the same accumulator bytes.
layout(local_size_x = 64) in;
#include "augment_common.glsl"
layout(std430, set = 0, binding = 0) readonly buffer GOut { float gout[]; };
layout(std430, set = 0, binding = 1) readonly buffer Par { AugParams par[]; };
#ifdef WORDS32
layout(std430, set = 0, binding = 2) buffer GSrc { uint gsrc[]; };
#else
layout(std430, set = 0, binding = 2) buffer GSrc { int64_t gsrc[]; };
#endif
layout(push_constant) uniform Push { uint sw, sh, s, n; float scale; } pc;
void main()
{
    uint x = gl_GlobalInvocationID.x, y = gl_GlobalInvocationID.y, b = gl_GlobalInvocationID.z;
    if (x >= pc.s || y >= pc.s || b >= pc.n) return;
    AugParams a = par[b];
    vec2 sp;
    if (!aug_source(a, x, y, sp)) return;
    uint idx[4];
    float wt[4];
    aug_taps(sp, pc.sw, pc.sh, idx, wt);
    uint plane = pc.s * pc.s, o = b * 3u * plane + y * pc.s + x;
    uint splane = pc.sw * pc.sh, base = a.src * 3u * splane;
    for (uint c = 0u; c < 3u; c++) {
        float g = gout[o + c * plane];
        if (g == 0.0) continue;
        for (uint k = 0u; k < 4u; k++)
            if (wt[k] != 0.0) {
#ifdef WORDS32
                FX_ATOMIC_ADD(gsrc, base + c * splane + idx[k], fx_from_float(round(clamp(g * wt[k] * pc.scale, -4.0e18, 4.0e18))));
#else
                atomicAdd(gsrc[base + c * splane + idx[k]], int64_t(round(clamp(g * wt[k] * pc.scale, -4.0e18, 4.0e18))));
#endif
            }
    }
}

#version 450
// fwd: y = act(x). bwd: dx (+)= dy * act'(saved); saved is y for RELU/TANH, x for QUICKGELU.
// fwd_t / bwd_t: x and dy read through uniform texel buffers (see layernorm.comp for why).
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
//!variant fwd_t -DFWD=1 -DTEXEL=1
//!variant bwd_t -DBWD=1 -DTEXEL=1
#extension GL_GOOGLE_include_directive : require
#include "act.glsl"
layout(local_size_x = 256) in;
layout(constant_id = 0) const uint ACT = 0;
layout(constant_id = 1) const uint ACCUM = 0;
#ifdef TEXEL
layout(set = 0, binding = 0) uniform samplerBuffer x_tex;   // x, or saved
layout(set = 0, binding = 1) uniform samplerBuffer dy_tex;  // bwd only
#define X(i) texelFetch(x_tex, int(i)).x
#define DY(i) texelFetch(dy_tex, int(i)).x
#else
layout(std430, set = 0, binding = 0) readonly buffer Xb { float x[]; };   // x, or saved
layout(std430, set = 0, binding = 1) readonly buffer DYb { float dy[]; }; // bwd only
#define X(i) x[i]
#define DY(i) dy[i]
#endif
layout(std430, set = 0, binding = 2) buffer Out { float o[]; };
layout(push_constant) uniform Push { uint n, x_off, dy_off, o_off; } p;
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (i >= p.n) return;
    float v = X(p.x_off + i);
#ifdef FWD
    o[p.o_off + i] = act_apply(ACT, v);
#else
    float g = DY(p.dy_off + i), d;
    if (ACT == 1u) d = v > 0.0 ? g : 0.0;
    else if (ACT == 2u) d = g * (1.0 - v * v);
    else if (ACT == 3u) {
        float sg = 1.0 / (1.0 + exp(-1.702 * v));
        d = g * (sg + 1.702 * v * sg * (1.0 - sg));
    } else d = g;
    if (ACCUM != 0u) d += o[p.o_off + i];
    o[p.o_off + i] = d;
#endif
}

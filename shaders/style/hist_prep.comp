#version 450
// Histogram loss, pass 1 of the forward: per pixel, the 64 row weights w*k(u_c - c_i) of each
// channel histogram (w = intensity I_y times the mask) into a scratch buffer, and v_c for the
// accumulation pass. Precomputing the rows lets hist_accum read them as uniform (broadcast)
// loads while each lane evaluates only its own column kernel: one division per 64 FMAs there.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "hist_common.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Img { float img[]; };   // B x 3 x HW
layout(std430, set = 0, binding = 1) readonly buffer Mask { float mask[]; }; // B x HW (if has_mask)
layout(std430, set = 0, binding = 2) writeonly buffer Rows { float rows[]; };// pass px x 3 x 64
layout(std430, set = 0, binding = 3) writeonly buffer V { vec4 vcol[]; };    // pass px: v_R, v_G, v_B
layout(push_constant) uniform Push { uint hw, b0, p0, np, nb, has_mask; } pc;
void main()
{
    uint q = gl_GlobalInvocationID.x;          // pixel within this pass
    if (q >= pc.np * pc.nb) return;
    uint b = pc.b0 + q / pc.np, p = pc.p0 + q % pc.np;
    uint base = b * 3u * pc.hw + p;
    vec3 rgb = clamp(vec3(img[base], img[base + pc.hw], img[base + 2u * pc.hw]), 0.0, 1.0);
    float w = sqrt(dot(rgb, rgb) + float(HIST_EPS));
    if (pc.has_mask != 0u) w *= mask[b * pc.hw + p];
    vec2 uv[3];
    hist_uv(rgb, uv);
    vcol[q] = vec4(uv[0].y, uv[1].y, uv[2].y, 0.0);
    uint o = q * 192u;
    [[unroll]] for (int c = 0; c < 3; c++)
        for (int i = 0; i < HIST_BINS; i++)
            rows[o + uint(c * 64 + i)] = w * hist_k(uv[c].x - hist_centre(i));
}

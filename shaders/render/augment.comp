#version 450
#extension GL_GOOGLE_include_directive : require
// Augmentation forward: out[b][c][y][x] (S x S) = bilinear sample of src[params[b].src] (planar
// 3 x H x W, sRGB) at the warped crop position, or the fill value (see augment_common.glsl).
layout(local_size_x = 64) in;
#include "augment_common.glsl"
layout(std430, set = 0, binding = 0) readonly buffer Src { float src[]; };
layout(std430, set = 0, binding = 1) readonly buffer Par { AugParams par[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Out { float outv[]; };
layout(push_constant) uniform Push { uint sw, sh, s, n; } pc;
void main()
{
    uint x = gl_GlobalInvocationID.x, y = gl_GlobalInvocationID.y, b = gl_GlobalInvocationID.z;
    if (x >= pc.s || y >= pc.s || b >= pc.n) return;
    AugParams a = par[b];
    uint plane = pc.s * pc.s, o = b * 3u * plane + y * pc.s + x;
    vec2 sp;
    if (!aug_source(a, x, y, sp)) {
        for (uint c = 0u; c < 3u; c++) outv[o + c * plane] = a.fill;
        return;
    }
    uint idx[4];
    float wt[4];
    aug_taps(sp, pc.sw, pc.sh, idx, wt);
    uint splane = pc.sw * pc.sh, base = a.src * 3u * splane;
    for (uint c = 0u; c < 3u; c++) {
        uint cb = base + c * splane;
        outv[o + c * plane] = wt[0] * src[cb + idx[0]] + wt[1] * src[cb + idx[1]] + wt[2] * src[cb + idx[2]] +
                              wt[3] * src[cb + idx[3]];
    }
}

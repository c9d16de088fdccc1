#version 450
#extension GL_GOOGLE_include_directive : require
// Shading pass, forward: one invocation per output pixel of each view. Reads the fixed per-sample
// barycentrics, interpolates vertex colours and normals, shades, composites the background,
// box-filters the ss x ss samples and writes sRGB in [0,1], planar: out[view][c][y][x].
// Also writes the coverage (fraction of samples on the mesh) as mask[view][y][x].
layout(local_size_x = 64) in;
#include "render_common.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Bary { uvec4 bary[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Col { float col[]; };
layout(std430, set = 0, binding = 3) readonly buffer Nrm { float nrm[]; };
layout(std430, set = 0, binding = 4) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 5) readonly buffer Views { View views[]; };
layout(std430, set = 0, binding = 6) readonly buffer BgImg { float bgimg[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Out { float img[]; };
layout(std430, set = 0, binding = 8) writeonly buffer Mask { float mask[]; };
layout(std430, set = 0, binding = 9) readonly buffer Albedo { vec4 albedo[]; }; // texture_samples.comp
layout(std430, set = 0, binding = 10) readonly buffer Spec { float spec[]; };  // pbr_samples.comp

layout(push_constant) uniform Push {
    uint w, h, ss, n_view, view_base, out_base, mask_base, use_albedo;
    float ka, kd, lx, ly, lz;
    uint use_spec;
} pc;

#include "shade_common.glsl"

void main()
{
    uint x = gl_GlobalInvocationID.x, y = gl_GlobalInvocationID.y, lv = gl_GlobalInvocationID.z;
    if (x >= pc.w || y >= pc.h || lv >= pc.n_view) return;
    float cov;
    vec3 c = resolve_pixel(lv, x, y, cov);
    uint plane = pc.w * pc.h, o = pc.out_base + lv * 3u * plane + y * pc.w + x;
    img[o] = linear_to_srgb(c.r);
    img[o + plane] = linear_to_srgb(c.g);
    img[o + 2u * plane] = linear_to_srgb(c.b);
    mask[pc.mask_base + lv * plane + y * pc.w + x] = cov;
}

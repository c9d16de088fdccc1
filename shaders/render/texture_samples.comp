#version 450
#extension GL_GOOGLE_include_directive : require
// Structure materials: per sample on a textured triangle, the texture colour (linear RGB) at
// planar or triplanar UVs of the world position; albedo[idx] = (rgb, 1), else (0, 0, 0, 0).
// Runs once per view set and texture assignment (geometry and textures are fixed while the
// structure stage compares materials); the shading passes use it in place of vertex colours.
layout(local_size_x = 64) in;
#include "render_common.glsl"

struct Material {
    uint tex_off, tex_w, tex_h, mode; // mode 0: planar, 1: triplanar
    vec4 axis_u;                      // planar: u = dot(p, xyz) + w; triplanar: x = tiles per unit
    vec4 axis_v;                      // planar: v = dot(p, xyz) + w
};

layout(std430, set = 0, binding = 0) readonly buffer Bary { uvec4 bary[]; };
layout(std430, set = 0, binding = 1) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 2) readonly buffer Nrm { float nrm[]; };
layout(std430, set = 0, binding = 3) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 4) readonly buffer TriMat { uint tri_mat[]; }; // NO_TRI: vertex colour
layout(std430, set = 0, binding = 5) readonly buffer Mats { Material mats[]; };
layout(std430, set = 0, binding = 6) readonly buffer Texels { float texels[]; }; // RGB, row 0 = v 0
layout(std430, set = 0, binding = 7) writeonly buffer Albedo { vec4 albedo[]; };

layout(push_constant) uniform Push { uint n_samples, pad0, pad1, pad2; } pc;

vec3 texel(Material m, int x, int y)
{
    uint i = m.tex_off + 3u * (uint(y) * m.tex_w + uint(x));
    return vec3(texels[i], texels[i + 1u], texels[i + 2u]);
}

// bilinear, repeating
vec3 sample_tex(Material m, vec2 uv)
{
    vec2 t = fract(uv) * vec2(m.tex_w, m.tex_h) - 0.5;
    vec2 f = floor(t), a = t - f;
    int w = int(m.tex_w), h = int(m.tex_h);
    int x0 = (int(f.x) % w + w) % w, y0 = (int(f.y) % h + h) % h;
    int x1 = (x0 + 1) % w, y1 = (y0 + 1) % h;
    return mix(mix(texel(m, x0, y0), texel(m, x1, y0), a.x), mix(texel(m, x0, y1), texel(m, x1, y1), a.x), a.y);
}

void main()
{
    // x spills into y past the device's workgroup count (gpu_cmd_dispatch_wide)
    uint idx = gl_GlobalInvocationID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x * 64u;
    if (idx >= pc.n_samples) return;
    uvec4 rec = bary[idx];
    if (rec.x == NO_TRI || tri_mat[rec.x] == NO_TRI) { albedo[idx] = vec4(0.0); return; }
    Material m = mats[tri_mat[rec.x]];
    uvec3 vi = uvec3(tri[3u * rec.x], tri[3u * rec.x + 1u], tri[3u * rec.x + 2u]);
    float l0 = uintBitsToFloat(rec.y), l1 = uintBitsToFloat(rec.z);
    vec3 lam = vec3(l0, l1, 1.0 - l0 - l1);
    vec3 p = vec3(0.0), n = vec3(0.0);
    for (uint k = 0u; k < 3u; k++) {
        p += lam[k] * vec3(pos[3u * vi[k]], pos[3u * vi[k] + 1u], pos[3u * vi[k] + 2u]);
        n += lam[k] * vec3(nrm[3u * vi[k]], nrm[3u * vi[k] + 1u], nrm[3u * vi[k] + 2u]);
    }
    vec3 c;
    if (m.mode == 1u) {
        // triplanar: the three axis projections blended by |n|^4 (sharp, seam-free on boxes)
        vec3 w = pow(abs(n) + 1e-6, vec3(4.0));
        w /= w.x + w.y + w.z;
        float s = m.axis_u.x;
        c = w.x * sample_tex(m, p.zy * s) + w.y * sample_tex(m, p.xz * s) + w.z * sample_tex(m, p.xy * s);
    } else {
        c = sample_tex(m, vec2(dot(p, m.axis_u.xyz) + m.axis_u.w, dot(p, m.axis_v.xyz) + m.axis_v.w));
    }
    albedo[idx] = vec4(c, 1.0);
}

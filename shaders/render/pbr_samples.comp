#version 450
#extension GL_GOOGLE_include_directive : require
// PBR surface pass: per sample on a triangle with a normal and roughness map, the shading normal
// bent by the tangent-space normal map and a normalised Blinn-Phong highlight whose roughness is
// the map's. It overwrites the sample record's light factor (bary.w) with the bent normal's,
// ka + kd * max(0, n'.l), so the shading passes and the colour gradient use it as they use the
// plain one, and writes the highlight (white, linear) per sample:
//   S = kd * f0 * (e + 8) / 8 * max(0, n'.h)^e * max(0, n'.l),  e = 2 / a^2 - 2,  a = r^2,
//   r = max(roughness, rough_min)
// (the lobe normalised so that its energy does not depend on e; the light's kd stands for its
// radiance times pi, as in the Lambert term). Geometry, views and maps are fixed while the maps
// are used, so this runs once after the visibility pass; nothing differentiates through it.
layout(local_size_x = 64) in;
#include "render_common.glsl"

// The maps of one material: t2s_render_material (texture_samples.comp), tex_off the first float
// of a 4-float texel map (tangent-space normal x, y, z in -1..1, roughness) in Texels.
struct Material {
    uint tex_off, tex_w, tex_h, mode; // mode 0: planar, 1: triplanar
    vec4 axis_u;                      // planar: u = dot(p, xyz) + w; triplanar: x = tiles per unit
    vec4 axis_v;                      // planar: v = dot(p, xyz) + w
};

layout(std430, set = 0, binding = 0) buffer Bary { uvec4 bary[]; };
layout(std430, set = 0, binding = 1) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 2) readonly buffer Nrm { float nrm[]; };
layout(std430, set = 0, binding = 3) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 4) readonly buffer Views { View views[]; };
layout(std430, set = 0, binding = 5) readonly buffer TriPbr { uint tri_pbr[]; }; // NO_TRI: no maps
layout(std430, set = 0, binding = 6) readonly buffer Mats { Material mats[]; };
layout(std430, set = 0, binding = 7) readonly buffer Texels { float texels[]; }; // row 0 = v 0
layout(std430, set = 0, binding = 8) writeonly buffer Spec { float spec[]; };

layout(push_constant) uniform Push {
    uint sw, sh, n_view, view_base;
    float ka, kd, lx, ly, lz, f0, rough_min;
} pc;

#include "light.glsl"

vec4 texel(Material m, int x, int y)
{
    uint i = m.tex_off + 4u * (uint(y) * m.tex_w + uint(x));
    return vec4(texels[i], texels[i + 1u], texels[i + 2u], texels[i + 3u]);
}

// bilinear, repeating (as the colour lookup)
vec4 sample_map(Material m, vec2 uv)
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
    uint sx = gl_GlobalInvocationID.x, sy = gl_GlobalInvocationID.y, lv = gl_GlobalInvocationID.z;
    if (sx >= pc.sw || sy >= pc.sh || lv >= pc.n_view) return;
    uint idx = (lv * pc.sh + sy) * pc.sw + sx;
    uvec4 rec = bary[idx];
    if (rec.x == NO_TRI || tri_pbr[rec.x] == NO_TRI) { spec[idx] = 0.0; return; }
    Material m = mats[tri_pbr[rec.x]];
    uvec3 vi = uvec3(tri[3u * rec.x], tri[3u * rec.x + 1u], tri[3u * rec.x + 2u]);
    float l0 = uintBitsToFloat(rec.y), l1 = uintBitsToFloat(rec.z);
    vec3 lam = vec3(l0, l1, 1.0 - l0 - l1);
    View vw = views[pc.view_base + lv];
    Light s = light_sample(vw, vi, lam); // the two-sided flip of the plain shading
    vec3 p = lam.x * vpos(vi.x) + lam.y * vpos(vi.y) + lam.z * vpos(vi.z);
    vec3 n = lam.x * vnrm(vi.x) + lam.y * vnrm(vi.y) + lam.z * vnrm(vi.z);
    if (dot(n, n) == 0.0) { spec[idx] = 0.0; return; }
    n = normalize(n);
    vec4 t;
    if (m.mode == 1u) {
        // triplanar: roughness blended as the colour is; the normal is left as it is (three
        // projections have no one tangent frame)
        vec3 w = pow(abs(n) + 1e-6, vec3(4.0));
        w /= w.x + w.y + w.z;
        float k = m.axis_u.x;
        t = w.x * sample_map(m, p.zy * k) + w.y * sample_map(m, p.xz * k) + w.z * sample_map(m, p.xy * k);
        t.xyz = vec3(0.0, 0.0, 1.0);
    } else {
        t = sample_map(m, vec2(dot(p, m.axis_u.xyz) + m.axis_u.w, dot(p, m.axis_v.xyz) + m.axis_v.w));
        // glTF's tangent frame: T along +u in the surface, B = cross(N, T) * w with w making B
        // run against v (the exporter's TANGENT, docs/pbr.md)
        vec3 gu = m.axis_u.xyz - n * dot(n, m.axis_u.xyz), gv = m.axis_v.xyz - n * dot(n, m.axis_v.xyz);
        if (dot(gu, gu) > 0.0) {
            vec3 T = normalize(gu), B = cross(n, T);
            if (dot(B, gv) > 0.0) B = -B;
            vec3 bent = t.x * T + t.y * B + t.z * n;
            if (dot(bent, bent) > 0.0) n = normalize(bent);
        }
    }
    vec3 nc = s.flip * (mat3(vw.view) * n);
    vec3 l = normalize(vec3(pc.lx, pc.ly, pc.lz));
    vec3 pv = (vw.view * vec4(p, 1.0)).xyz;
    vec3 h = normalize(l + normalize(-pv));
    float nl = dot(nc, l), nh = max(dot(nc, h), 0.0);
    float r = max(t.w, pc.rough_min), a = r * r, e = 2.0 / (a * a) - 2.0;
    spec[idx] = nl > 0.0 ? pc.kd * pc.f0 * (e + 8.0) * 0.125 * pow(nh, e) * nl : 0.0;
    bary[idx].w = floatBitsToUint(pc.ka + pc.kd * max(nl, 0.0));
}

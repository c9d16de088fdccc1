#version 450
#extension GL_GOOGLE_include_directive : require
// w32: the visibility key as two 32-bit words (raster_common.glsl)
//!variant i64
//!variant w32 -DWORDS32=1
#ifndef WORDS32
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#endif
// Visibility pass, part 3: per sample, the triangle id and perspective-correct barycentrics
// (lambda = u / sum(u), recomputed with exactly the arithmetic the coverage test used) and the
// light factor.
// Geometry is fixed within a view set, so this runs once and the shading passes only gather.
layout(local_size_x = 64) in;
#include "render_common.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Nrm { float nrm[]; };
layout(std430, set = 0, binding = 3) readonly buffer Views { View views[]; };
#ifdef WORDS32
layout(std430, set = 0, binding = 4) readonly buffer Vis { uint vis[]; };
#else
layout(std430, set = 0, binding = 4) readonly buffer Vis { uint64_t vis[]; };
#endif
// per sample: x = triangle (NO_TRI: background), y/z = float bits of lambda0/lambda1,
// w = float bits of the light factor (fixed for fixed geometry: the per-step shading pass then
// gathers only colours)
layout(std430, set = 0, binding = 5) writeonly buffer Bary { uvec4 bary[]; };

layout(push_constant) uniform Push { uint sw, sh, n_view, view_base; float ka, kd, lx, ly, lz; } pc;

#include "light.glsl"
vec3 vtx(uint i) { return vpos(i); }

void main()
{
    uint sx = gl_GlobalInvocationID.x, sy = gl_GlobalInvocationID.y, lv = gl_GlobalInvocationID.z;
    if (sx >= pc.sw || sy >= pc.sh || lv >= pc.n_view) return;
    uint idx = (lv * pc.sh + sy) * pc.sw + sx;
#ifdef WORDS32
    uint t = vis[2u * idx];
    if (t == 0xffffffffu && vis[2u * idx + 1u] == 0xffffffffu) { bary[idx] = uvec4(NO_TRI, 0u, 0u, 0u); return; }
#else
    uint64_t key = vis[idx];
    uint t = uint(key & 0xffffffffUL);
    if (key == 0xffffffffffffffffUL) { bary[idx] = uvec4(NO_TRI, 0u, 0u, 0u); return; }
#endif
    mat4 mvp = views[pc.view_base + lv].mvp;
    vec4 c0 = clip_of(mvp, vtx(tri[3u * t])), c1 = clip_of(mvp, vtx(tri[3u * t + 1u])),
         c2 = clip_of(mvp, vtx(tri[3u * t + 2u]));
    vec3 A, B, C;
    tri_coeffs(c0, c1, c2, pc.sw, pc.sh, A, B, C);
    vec3 u = max(tri_u(A, B, C, sx, sy), vec3(0.0));
    vec3 l = u / (u.x + u.y + u.z);
    uvec3 vi = uvec3(tri[3u * t], tri[3u * t + 1u], tri[3u * t + 2u]);
    float L = light_sample(views[pc.view_base + lv], vi, vec3(l.x, l.y, 1.0 - l.x - l.y)).L;
    bary[idx] = uvec4(t, floatBitsToUint(l.x), floatBitsToUint(l.y), floatBitsToUint(L));
}

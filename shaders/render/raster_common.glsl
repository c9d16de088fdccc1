// Bindings and helpers shared by render/raster.comp and render/raster_chunks.comp.
#ifndef WORDS32
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#endif
#include "render_common.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Views { View views[]; };
// one 64-bit key per sample: floatBitsToUint(depth) << 32 | triangle; positive floats order
// like their bit patterns, so atomicMin keeps the nearest surface (ties: lowest triangle id)
// WORDS32 (devices without 64-bit integers or their atomics): the same key as two 32-bit words
// (little-endian, as the 64-bit key lies in memory: word 2i the triangle, 2i+1 the depth bits),
// minimised in two dispatches of the same code: pass 0 (pc.pad == 0) keeps each sample's nearest
// depth by a 32-bit atomicMin, pass 1 the lowest triangle id among those at exactly that depth
// (recomputed by the same arithmetic). That is the 64-bit key's lexicographic minimum: the same
// triangle wins every sample, ties included, and the buffer ends with the same bytes.
#ifdef WORDS32
layout(std430, set = 0, binding = 3) buffer Vis { uint vis[]; };
#else
layout(std430, set = 0, binding = 3) buffer Vis { uint64_t vis[]; };
#endif
layout(std430, set = 0, binding = 4) buffer Chunks { uvec4 chunks[]; };
layout(std430, set = 0, binding = 5) buffer Counter { uint counter[]; }; // [0]: chunks requested

layout(push_constant) uniform Push {
    uint n_tri, n_view, view_base, sw, sh, chunk_cap, cull, pad;
    float near;
} pc;

vec3 vtx(uint i) { return vec3(pos[3u * i], pos[3u * i + 1u], pos[3u * i + 2u]); }

// Clip coordinates of triangle t in view v (index into the whole view set).
void tri_clip(uint t, uint v, out vec4 c0, out vec4 c1, out vec4 c2)
{
    mat4 mvp = views[v].mvp;
    c0 = clip_of(mvp, vtx(tri[3u * t]));
    c1 = clip_of(mvp, vtx(tri[3u * t + 1u]));
    c2 = clip_of(mvp, vtx(tri[3u * t + 2u]));
}

void raster_rect(uint t, uint lv, uvec4 r, vec3 A, vec3 B, vec3 C)
{
    uint base = lv * pc.sw * pc.sh;
    for (uint sy = r.y; sy <= r.w; sy++) {
        for (uint sx = r.x; sx <= r.z; sx++) {
            vec3 u = tri_u(A, B, C, sx, sy);
            float s = u.x + u.y + u.z;
            if (min(min(u.x, u.y), u.z) >= 0.0 && s > 0.0) {
                float w = 1.0 / s;
#ifdef WORDS32
                if (w >= pc.near) {
                    uint i = base + sy * pc.sw + sx, d = floatBitsToUint(w);
                    if (pc.pad == 0u) atomicMin(vis[2u * i + 1u], d);
                    else if (vis[2u * i + 1u] == d) atomicMin(vis[2u * i], t);
                }
#else
                if (w >= pc.near)
                    atomicMin(vis[base + sy * pc.sw + sx], (uint64_t(floatBitsToUint(w)) << 32) | uint64_t(t));
#endif
            }
        }
    }
}

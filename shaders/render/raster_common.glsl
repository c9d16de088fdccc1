// Bindings and helpers shared by render/raster.comp and render/raster_chunks.comp.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "render_common.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Views { View views[]; };
// one 64-bit key per sample: floatBitsToUint(depth) << 32 | triangle; positive floats order
// like their bit patterns, so atomicMin keeps the nearest surface (ties: lowest triangle id)
layout(std430, set = 0, binding = 3) buffer Vis { uint64_t vis[]; };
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
                if (w >= pc.near)
                    atomicMin(vis[base + sy * pc.sw + sx], (uint64_t(floatBitsToUint(w)) << 32) | uint64_t(t));
            }
        }
    }
}

// Text2Mesh-style shading shared by render/shade.comp and render/shade_bwd.comp. The including
// shader declares the buffers tri, col, nrm, pos, views, bary, bgimg, albedo, spec and the push
// block pc (fields w, h, ss, use_albedo, use_spec, ka, kd, lx, ly, lz).
//
// Per sample: colour c = sum lambda_i col_i (linear RGB), light factor L (light.glsl, stored
// per sample by vis_bary, or the bent normal's by pbr_samples), the highlight S of pbr_samples
// (pc.use_spec; white), shaded value clamp(c * L + S, 0, 1). Samples are box-filtered in linear RGB; the sRGB
// transfer function is applied once per output pixel, after the resolve.
#include "render_common.glsl"

BACKGROUND_FN(bgimg)

#include "light.glsl"

vec3 vattr3(uint i) { return vec3(col[3u * i], col[3u * i + 1u], col[3u * i + 2u]); }

// Per-sample record (render/vis_bary.comp): x triangle, y/z lambda0/lambda1 (float bits),
// w the light factor L, which is fixed for fixed geometry and so computed once per view set.
vec3 rec_lambda(uvec4 rec)
{
    float l0 = uintBitsToFloat(rec.y), l1 = uintBitsToFloat(rec.z);
    return vec3(l0, l1, 1.0 - l0 - l1);
}
uvec3 tri_vertices(uint t) { return uvec3(tri[3u * t], tri[3u * t + 1u], tri[3u * t + 2u]); }

// Colour path (every optimisation step): only the colours are gathered.
// Textured samples (pc.use_albedo, albedo.w > 0) take the texture colour instead.
vec3 shade_fast(uvec4 rec, uint si, out uvec3 vi, out vec3 lambda, out vec3 c)
{
    vi = tri_vertices(rec.x);
    lambda = rec_lambda(rec);
    c = lambda.x * vattr3(vi.x) + lambda.y * vattr3(vi.y) + lambda.z * vattr3(vi.z);
    if (pc.use_albedo != 0u) {
        vec4 a = albedo[si];
        if (a.w > 0.0) c = a.rgb;
    }
    vec3 v = c * uintBitsToFloat(rec.w);
    if (pc.use_spec != 0u) v += vec3(spec[si]);
    return v;
}

uint sample_index(uint lv, uint x, uint y, uint i, uint j)
{
    uint sw = pc.w * pc.ss, sh = pc.h * pc.ss;
    return (lv * sh + y * pc.ss + j) * sw + x * pc.ss + i;
}

// Box-filtered linear colour of output pixel (x, y) of local view lv; cov: covered fraction.
vec3 resolve_pixel(uint lv, uint x, uint y, out float cov)
{
    View vw = views[pc.view_base + lv];
    vec3 acc = vec3(0.0);
    uint hits = 0u, n = pc.ss * pc.ss;
    for (uint j = 0u; j < pc.ss; j++)
        for (uint i = 0u; i < pc.ss; i++) {
            uint si = sample_index(lv, x, y, i, j);
            uvec4 rec = bary[si];
            if (rec.x == NO_TRI) continue;
            uvec3 vi;
            vec3 lambda, c;
            acc += clamp(shade_fast(rec, si, vi, lambda, c), 0.0, 1.0);
            hits++;
        }
    if (hits < n) acc += float(n - hits) * background(vw, x, y, pc.w, pc.h);
    cov = float(hits) / float(n);
    return acc / float(n);
}

#version 450
#extension GL_GOOGLE_include_directive : require
//!variant col
//!variant disp -DDISP=1
//!variant col_w32 -DWORDS32=1
//!variant disp_w32 -DDISP=1 -DWORDS32=1
#ifdef WORDS32
#include "gpu/fixed64_words.glsl"
#else
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#endif
// Shading pass, backward: one invocation per 4 output pixels of a row. From dL/d(sRGB pixel) through the
// sRGB encoding (at the resolved value), the box filter, the clamp and the interpolation to
// dL/d(vertex colour), scattered as fixed-point int64 atomics (gcol[3*v+c] += round(g*scale)):
// integer addition is associative, so the result does not depend on the order (deterministic).
// The `disp` variant also scatters dL/d(vertex position) (gpos, same fixed point) through the
// barycentrics with the visibility held fixed: a pixel keeps its triangle and the screen-space
// motion of the vertices changes lambda (as nvdiffrast's interpolate backward; no silhouette
// gradients). Shading normals are the given vertex normals, not recomputed from positions.
// With the PBR surface pass (pc.use_spec) the light factor is the bent normal's and the sample
// has a highlight added: dv/dc is still L (the highlight does not depend on the colour), and the
// clamp is taken at the sum. The `disp` variant is not run with it (render.c refuses).
// *_w32: the same fixed-point values, sums and accumulator bytes on 32-bit word pairs
// (shaders/gpu/fixed64_words.glsl) for devices without 64-bit integers or their atomics.
layout(local_size_x = 64) in;
#include "render_common.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Bary { uvec4 bary[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Col { float col[]; };
layout(std430, set = 0, binding = 3) readonly buffer Nrm { float nrm[]; };
layout(std430, set = 0, binding = 4) readonly buffer Pos { float pos[]; };
layout(std430, set = 0, binding = 5) readonly buffer Views { View views[]; };
layout(std430, set = 0, binding = 6) readonly buffer BgImg { float bgimg[]; };
layout(std430, set = 0, binding = 7) readonly buffer GOut { float gout[]; };
#ifdef WORDS32
#define FIXED uvec2
#define FIXED_ZERO uvec2(0u)
#define FIXED_ADD(a, b) a = fx_add(a, b)
layout(std430, set = 0, binding = 8) buffer GCol { uint gcol[]; };
#else
#define FIXED int64_t
#define FIXED_ZERO 0L
#define FIXED_ADD(a, b) a += b
layout(std430, set = 0, binding = 8) buffer GCol { int64_t gcol[]; };
#endif
layout(std430, set = 0, binding = 9) readonly buffer Albedo { vec4 albedo[]; }; // texture_samples.comp
layout(std430, set = 0, binding = 10) readonly buffer Spec { float spec[]; };  // pbr_samples.comp
#ifdef DISP
#ifdef WORDS32
layout(std430, set = 0, binding = 11) buffer GPos { uint gpos[]; };
#else
layout(std430, set = 0, binding = 11) buffer GPos { int64_t gpos[]; };
#endif
#endif

layout(push_constant) uniform Push {
    uint w, h, ss, n_view, view_base, gout_base, use_albedo, use_spec;
    float ka, kd, lx, ly, lz, scale;
} pc;

#include "shade_common.glsl"

#ifdef WORDS32
uvec2 fixed_of(float g) { return fx_from_float(round(clamp(g * pc.scale, -4.0e18, 4.0e18))); }
#else
int64_t fixed_of(float g) { return int64_t(round(clamp(g * pc.scale, -4.0e18, 4.0e18))); }
#endif

// Samples of neighbouring pixels mostly lie on the same triangle (always on walls and floors),
// so each invocation walks PIXELS_PER_INVOCATION pixels of a row and merges the fixed-point
// contributions of consecutive samples on one triangle before issuing atomics: far fewer
// atomics on the same few addresses. Integer sums stay order-independent (deterministic).
const uint PIXELS_PER_INVOCATION = 4u;
uint pend_tri = NO_TRI;
uvec3 pend_vi;
FIXED pend_col[9];
#ifdef DISP
FIXED pend_pos[9];
#endif

void flush()
{
    if (pend_tri == NO_TRI) return;
    for (uint k = 0u; k < 3u; k++)
        for (uint ch = 0u; ch < 3u; ch++) {
#ifdef WORDS32
            FX_ATOMIC_ADD(gcol, 3u * pend_vi[k] + ch, pend_col[3u * k + ch]);
#ifdef DISP
            FX_ATOMIC_ADD(gpos, 3u * pend_vi[k] + ch, pend_pos[3u * k + ch]);
#endif
#else
            if (pend_col[3u * k + ch] != 0L) atomicAdd(gcol[3u * pend_vi[k] + ch], pend_col[3u * k + ch]);
#ifdef DISP
            if (pend_pos[3u * k + ch] != 0L) atomicAdd(gpos[3u * pend_vi[k] + ch], pend_pos[3u * k + ch]);
#endif
#endif
        }
    pend_tri = NO_TRI;
}

void pend(uint t, uvec3 vi)
{
    if (t == pend_tri) return;
    flush();
    pend_tri = t;
    pend_vi = vi;
    for (uint i = 0u; i < 9u; i++) {
        pend_col[i] = FIXED_ZERO;
#ifdef DISP
        pend_pos[i] = FIXED_ZERO;
#endif
    }
}

void pixel(uint lv, uint x, uint y)
{
    uint plane = pc.w * pc.h, o = pc.gout_base + lv * 3u * plane + y * pc.w + x;
    vec3 g = vec3(gout[o], gout[o + plane], gout[o + 2u * plane]);
    if (g == vec3(0.0)) return;
    float cov;
    vec3 avg = resolve_pixel(lv, x, y, cov);
    if (cov == 0.0) return;
    vec3 gs = g * vec3(linear_to_srgb_d(avg.r), linear_to_srgb_d(avg.g), linear_to_srgb_d(avg.b)) /
              float(pc.ss * pc.ss);
    View vw = views[pc.view_base + lv];
    vec3 l = normalize(vec3(pc.lx, pc.ly, pc.lz));
    uint sw = pc.w * pc.ss, sh = pc.h * pc.ss;
    for (uint j = 0u; j < pc.ss; j++)
        for (uint i = 0u; i < pc.ss; i++) {
            uvec4 rec = bary[sample_index(lv, x, y, i, j)];
            if (rec.x == NO_TRI) continue;
            uvec3 vi;
            vec3 lambda, c;
            uint si = sample_index(lv, x, y, i, j);
            vec3 v = shade_fast(rec, si, vi, lambda, c);
            float L = uintBitsToFloat(rec.w);
            // textured samples: the texture is not a parameter (no colour gradient), and its
            // colour is held constant under vertex motion
            float vcol = (pc.use_albedo != 0u && albedo[si].w > 0.0) ? 0.0 : 1.0;
            pend(rec.x, vi);
            vec3 gv = gs * vec3(greaterThan(v, vec3(0.0))) * vec3(lessThan(v, vec3(1.0)));
            for (uint k = 0u; k < 3u; k++) {
                vec3 gc = gv * (vcol * L * lambda[k]);
                for (uint ch = 0u; ch < 3u; ch++) FIXED_ADD(pend_col[3u * k + ch], fixed_of(gc[ch]));
            }
#ifdef DISP
            // dL/dlambda through colour and normal interpolation
            Light s = light_sample(vw, vi, lambda);
            mat3 R = mat3(vw.view);
            float gL = dot(gv, c);
            float len = length(s.n);
            vec3 nh = len > 0.0 ? s.n / len : vec3(0.0);
            vec3 gn = (s.d > 0.0 && len > 0.0) ? (pc.kd * gL) * (l - s.d * nh) / len : vec3(0.0);
            vec3 glam;
            for (uint k = 0u; k < 3u; k++)
                glam[k] = vcol * L * dot(gv, vattr3(vi[k])) + s.flip * dot(gn, R * vnrm(vi[k]));
            // lambda = u / sum(u), u = M^-1 p (see render_common.glsl)
            vec4 c0 = clip_of(vw.mvp, vpos(vi.x)), c1 = clip_of(vw.mvp, vpos(vi.y)),
                 c2 = clip_of(vw.mvp, vpos(vi.z));
            mat3 Mi = inverse(mat3(vec3(c0.x, c0.y, c0.w), vec3(c1.x, c1.y, c1.w), vec3(c2.x, c2.y, c2.w)));
            vec3 p = vec3(sample_ndc(x * pc.ss + i, y * pc.ss + j, sw, sh), 1.0);
            vec3 u = Mi * p;
            float S = u.x + u.y + u.z;
            vec3 lam = u / S;
            vec3 gu = (glam - vec3(dot(glam, lam))) / S;
            vec3 a = transpose(Mi) * gu; // dL/dM = -a u^T: column k of M is vertex k's (x, y, w)
            for (uint k = 0u; k < 3u; k++) {
                vec3 gclip = -u[k] * a;
                // clip.xyw = rows 0, 1, 3 of mvp applied to (pos, 1)
                vec3 gp = gclip.x * vec3(vw.mvp[0][0], vw.mvp[1][0], vw.mvp[2][0]) +
                          gclip.y * vec3(vw.mvp[0][1], vw.mvp[1][1], vw.mvp[2][1]) +
                          gclip.z * vec3(vw.mvp[0][3], vw.mvp[1][3], vw.mvp[2][3]);
                for (uint ch = 0u; ch < 3u; ch++) FIXED_ADD(pend_pos[3u * k + ch], fixed_of(gp[ch]));
            }
#endif
        }
}

void main()
{
    uint x0 = gl_GlobalInvocationID.x * PIXELS_PER_INVOCATION, y = gl_GlobalInvocationID.y,
         lv = gl_GlobalInvocationID.z;
    if (x0 >= pc.w || y >= pc.h || lv >= pc.n_view) return;
    for (uint x = x0; x < min(x0 + PIXELS_PER_INVOCATION, pc.w); x++) pixel(lv, x, y);
    flush();
}

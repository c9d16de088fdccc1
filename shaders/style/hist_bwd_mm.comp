#version 450
// Histogram loss backward, matmul formulation (the CPU path, src/style/loss/hist.c), fused: per
// channel S = G · V and S' = G · V' (G = dL/dA 64 x 64, V / V' = k / k' of v_c per pixel, from
// hist_kprep bwd, layout V[img][c][kind][j][p], rows of np4 pixels) as register tiles, consumed
// at once by the per-pixel chain rule, with ku_i = k(u_c - c_i):
//   dL/dw += sum_i ku_i S_i,  dL/du = w sum_i ku'_i S_i,  dL/dv = w sum_i ku_i S'_i,
// then through w = I_y * mask, I_y, the log-chroma and the clamp (as hist_bwd.comp). S never
// goes to memory (a separate gemm + apply spent as long storing and re-reading S as on FMAs).
// Tile (as nn matmul cpu4v): a lane owns 4 consecutive pixels; per 8 bins i the 8 lanes of a
// subgroup each fetch one G row segment (vec4 texel) and subgroupShuffle shares it (one vpermd per component
// on llvmpipe; subgroupBroadcast in a loop costs a scan of the execution mask), so one
// G fetch + 8 shuffles feed 8 x 4 x 4 x 2 FMAs per lane (16-bin tiles measured slower).
// Needs subgroups of >= 8 lanes; all lanes stay active (no early return) so the shuffles
// are defined.
// tile: V and V' of the lane's own 4 pixels formed in the loop from v_c (as hist_kprep bwd forms
// them, the same bits) instead of read from the 2 x 64 values per pixel hist_kprep bwd stores,
// which llvmpipe writes lane by lane; texel: read from them. The tile reads G through imageLoad
// of an rgba32f storage texel view, which llvmpipe emits inline, where a texelFetch is a call
// that spills the live accumulators (the backward 4-7 % faster at 512 bits); forming all 64 bins'
// V, V' once per channel instead of once per 8-bin block was slower (spilled arrays).
//!variant texel
//!variant tile -DV_IN_TILE=1 -DG_IMAGE=1
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#include "hist_common.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Img { float img[]; };
layout(std430, set = 0, binding = 1) readonly buffer Mask { float mask[]; };
#ifdef G_IMAGE
layout(set = 0, binding = 2, rgba32f) uniform readonly imageBuffer g_img;    // n_hist x 12288, vec4 texels
#define G4(i) imageLoad(g_img, (i))
#else
layout(set = 0, binding = 2) uniform samplerBuffer g_tex;                    // n_hist x 12288, vec4 texels
#define G4(i) texelFetch(g_tex, (i))
#endif
#ifdef V_IN_TILE
layout(std430, set = 0, binding = 3) buffer DImg { float dimg[]; };           // B x 3 x HW
#else
layout(set = 0, binding = 3) uniform samplerBuffer v_tex;                    // vec4 texels (4 pixels)
layout(std430, set = 0, binding = 4) buffer DImg { float dimg[]; };           // B x 3 x HW
#endif
layout(push_constant) uniform Push { uint hw, b0, p0, np, np4, has_mask, accumulate, pooled; } pc;
void main()
{
    uint bl = gl_WorkGroupID.y, nq = pc.np4 / 4u;
    uint t_out = gl_GlobalInvocationID.x, t = min(t_out, nq - 1u);  // tail lanes compute a copy
    uint lane = gl_SubgroupInvocationID & 7u;
    uint b = pc.b0 + bl;
    vec3 raw[4], rgb[4];
    vec4 iy, m, uq[3], vq[3];
    [[unroll]] for (int k = 0; k < 4; k++) {
        uint p = pc.p0 + min(4u * t + uint(k), pc.np - 1u);
        uint base = b * 3u * pc.hw + p;
        raw[k] = vec3(img[base], img[base + pc.hw], img[base + 2u * pc.hw]);
        rgb[k] = clamp(raw[k], 0.0, 1.0);
        iy[k] = sqrt(dot(rgb[k], rgb[k]) + float(HIST_EPS));
        m[k] = pc.has_mask != 0u ? mask[b * pc.hw + p] : 1.0;
        vec2 uv[3];
        hist_uv(rgb[k], uv);
        [[unroll]] for (int c = 0; c < 3; c++) { uq[c][k] = uv[c].x; vq[c][k] = uv[c].y; }
    }
    vec4 w = iy * m;
    vec4 live = vec4(lessThan(uvec4(4u * t) + uvec4(0u, 1u, 2u, 3u), uvec4(pc.np)));
    int g4 = int(((pc.pooled != 0u ? 0u : b) * 12288u) / 4u);
    vec4 dw = vec4(0.0), du[3], dv[3];
    [[unroll]] for (int c = 0; c < 3; c++) {
        int vrow = int((bl * 3u + uint(c)) * 128u * nq + t);   // + j * nq: V row j, + 64 nq: V'
        vec4 a = vec4(0.0), gu = vec4(0.0), gv = vec4(0.0);
        for (int i0 = 0; i0 < HIST_BINS; i0 += 8) {
            vec4 s[8], sd[8];
            [[unroll]] for (int r = 0; r < 8; r++) { s[r] = vec4(0.0); sd[r] = vec4(0.0); }
            int grow = g4 + (c * 4096 + (i0 + int(lane)) * 64) / 4;   // this lane's G row, vec4 units
            for (int kk = 0; kk < HIST_BINS; kk += 4) {
                vec4 gl = G4(grow + kk / 4);
#ifdef V_IN_TILE
                vec4 vk[4], ek[4];   // V, V' of bins kk .. kk+3 at the lane's 4 pixels
                [[unroll]] for (int jj = 0; jj < 4; jj++) {
                    vec4 dv = vq[c] - vec4(hist_centre(kk + jj));
                    vec4 kv = 1.0 / (1.0 + dv * dv * float(HIST_INV_SIGMA2));
                    vk[jj] = kv * live;
                    ek[jj] = (-2.0 * float(HIST_INV_SIGMA2)) * dv * kv * kv * live;
                }
                vec4 v0 = vk[0], v1 = vk[1], v2 = vk[2], v3 = vk[3], e0 = ek[0], e1 = ek[1], e2 = ek[2], e3 = ek[3];
#else
                vec4 v0 = texelFetch(v_tex, vrow + kk * int(nq)), v1 = texelFetch(v_tex, vrow + (kk + 1) * int(nq));
                vec4 v2 = texelFetch(v_tex, vrow + (kk + 2) * int(nq)), v3 = texelFetch(v_tex, vrow + (kk + 3) * int(nq));
                int vd = vrow + 64 * int(nq);
                vec4 e0 = texelFetch(v_tex, vd + kk * int(nq)), e1 = texelFetch(v_tex, vd + (kk + 1) * int(nq));
                vec4 e2 = texelFetch(v_tex, vd + (kk + 2) * int(nq)), e3 = texelFetch(v_tex, vd + (kk + 3) * int(nq));
#endif
                [[unroll]] for (int r = 0; r < 8; r++) {
                    vec4 g = subgroupShuffle(gl, uint(r));   // G[i0 + r][kk .. kk+3]
                    s[r] = fma(vec4(g.x), v0, s[r]); s[r] = fma(vec4(g.y), v1, s[r]);
                    s[r] = fma(vec4(g.z), v2, s[r]); s[r] = fma(vec4(g.w), v3, s[r]);
                    sd[r] = fma(vec4(g.x), e0, sd[r]); sd[r] = fma(vec4(g.y), e1, sd[r]);
                    sd[r] = fma(vec4(g.z), e2, sd[r]); sd[r] = fma(vec4(g.w), e3, sd[r]);
                }
            }
            [[unroll]] for (int r = 0; r < 8; r++) {
                vec4 d = uq[c] - vec4(hist_centre(i0 + r));
                vec4 ku = 1.0 / (1.0 + d * d * float(HIST_INV_SIGMA2));
                vec4 kud = (-2.0 * float(HIST_INV_SIGMA2)) * d * ku * ku;
                a = fma(ku, s[r], a);
                gu = fma(kud, s[r], gu);
                gv = fma(ku, sd[r], gv);
            }
        }
        dw += a;
        du[c] = gu * w;
        dv[c] = gv * w;
    }
    vec4 diy = dw * m;
    // log-chroma: d/d lR etc. (see hist_uv)
    vec4 dlr = du[0] + dv[0] - du[1] - du[2];
    vec4 dlg = -du[0] + du[1] + dv[1] - dv[2];
    vec4 dlb = -dv[0] - dv[1] + du[2] + dv[2];
    if (t_out >= nq) return;
    [[unroll]] for (int k = 0; k < 4; k++) {
        uint pl = 4u * t + uint(k);
        if (pl >= pc.np) break;
        vec3 g = diy[k] * rgb[k] / iy[k] + vec3(dlr[k], dlg[k], dlb[k]) / (rgb[k] + vec3(HIST_EPS));
        // clamp passes the gradient inside [0,1] only (as torch.clamp)
        g *= vec3(greaterThanEqual(raw[k], vec3(0.0))) * vec3(lessThanEqual(raw[k], vec3(1.0)));
        uint base = b * 3u * pc.hw + pc.p0 + pl;
        if (pc.accumulate != 0u) {
            dimg[base] += g.r; dimg[base + pc.hw] += g.g; dimg[base + 2u * pc.hw] += g.b;
        } else {
            dimg[base] = g.r; dimg[base + pc.hw] = g.g; dimg[base + 2u * pc.hw] = g.b;
        }
    }
}

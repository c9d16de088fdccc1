#version 450
// Histogram loss backward, matmul formulation (the CPU path, src/style/hist.c): nn_gemm has
// left S = G · V and S' = G · V' per channel (G = dL/dA, V / V' = k / k' of v_c, hist_kprep bwd),
// layout S[img][c][kind][i][p], rows of np4 pixels, read as vec4 texels (4 pixels per fetch;
// llvmpipe gathers texels without the per-lane branches of storage loads). Per pixel, with
// ku_i = k(u_c - c_i):  dL/dw += sum_i ku_i S_i,  dL/du = w sum_i ku'_i S_i,
// dL/dv = w sum_i ku_i S'_i, then through w = I_y * mask, I_y, the log-chroma and the clamp
// (as hist_bwd.comp). One invocation per 4 consecutive pixels.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "hist_common.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Img { float img[]; };
layout(std430, set = 0, binding = 1) readonly buffer Mask { float mask[]; };
layout(set = 0, binding = 2) uniform samplerBuffer s_tex;                    // vec4 texels
layout(std430, set = 0, binding = 3) buffer DImg { float dimg[]; };           // B x 3 x HW
layout(push_constant) uniform Push { uint hw, b0, p0, np, np4, has_mask, accumulate; } pc;
void main()
{
    uint t = gl_GlobalInvocationID.x, bl = gl_WorkGroupID.y, nq = pc.np4 / 4u;
    if (t >= nq) return;
    uint b = pc.b0 + bl;
    vec3 raw[4], rgb[4];
    vec4 iy, m, w, uq[3];
    [[unroll]] for (int k = 0; k < 4; k++) {
        uint p = pc.p0 + min(4u * t + uint(k), pc.np - 1u);
        uint base = b * 3u * pc.hw + p;
        raw[k] = vec3(img[base], img[base + pc.hw], img[base + 2u * pc.hw]);
        rgb[k] = clamp(raw[k], 0.0, 1.0);
        iy[k] = sqrt(dot(rgb[k], rgb[k]) + float(HIST_EPS));
        m[k] = pc.has_mask != 0u ? mask[b * pc.hw + p] : 1.0;
        vec2 uv[3];
        hist_uv(rgb[k], uv);
        [[unroll]] for (int c = 0; c < 3; c++) uq[c][k] = uv[c].x;
    }
    w = iy * m;
    vec4 dw = vec4(0.0), du[3], dv[3];
    [[unroll]] for (int c = 0; c < 3; c++) {
        int o = int((bl * 3u + uint(c)) * 128u * nq + t);
        vec4 a = vec4(0.0), gu = vec4(0.0), gv = vec4(0.0);
        for (int i = 0; i < HIST_BINS; i++) {
            vec4 d = uq[c] - vec4(hist_centre(i));
            vec4 ku = 1.0 / (1.0 + d * d * float(HIST_INV_SIGMA2));
            vec4 kud = (-2.0 * float(HIST_INV_SIGMA2)) * d * ku * ku;
            vec4 s = texelFetch(s_tex, o + i * int(nq));
            vec4 sd = texelFetch(s_tex, o + (64 + i) * int(nq));
            a = fma(ku, s, a);
            gu = fma(kud, s, gu);
            gv = fma(ku, sd, gv);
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

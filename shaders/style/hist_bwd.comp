#version 450
//!variant gen -DGEN=1
// Histogram loss backward: dL/dpixel from G = dL/dA (raw bins). Lanes are pixels; G is read
// with workgroup-uniform addresses (broadcast loads). Per channel with ku_i = k(u - c_i),
// kv_j = k(v - c_j) and s_i = sum_j G_ij kv_j, s'_i = sum_j G_ij kv'_j:
//   dL/dw += sum_i ku_i s_i,  dL/du = w sum_i ku'_i s_i,  dL/dv = w sum_i ku_i s'_i,
// then through w = I_y * mask, I_y = sqrt(|rgb|^2 + eps), the log-chroma and the [0,1] clamp.
// The direct (GPU) path; CPU devices use hist_kprep + hist_bwd_mm.comp (src/style/loss/hist.c).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "hist_common.glsl"
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Img { float img[]; };
layout(std430, set = 0, binding = 1) readonly buffer Mask { float mask[]; };
layout(std430, set = 0, binding = 2) readonly buffer Grad { float grad[]; };  // n_hist x 12288
layout(std430, set = 0, binding = 3) buffer DImg { float dimg[]; };           // B x 3 x HW
layout(push_constant) uniform Push { uint hw, has_mask, pooled, accumulate; } pc;
void main()
{
    // pixels spill into z past the device's workgroup count in x (gpu_cmd_dispatch_wide)
    uint p_out = gl_GlobalInvocationID.x + gl_WorkGroupID.z * gl_NumWorkGroups.x * 64u, b = gl_WorkGroupID.y;
    uint p = min(p_out, pc.hw - 1u);  // tail lanes compute a copy and do not store
    uint base = b * 3u * pc.hw + p;
    vec3 raw_rgb = vec3(img[base], img[base + pc.hw], img[base + 2u * pc.hw]);
    vec3 rgb = clamp(raw_rgb, 0.0, 1.0);
    float iy = sqrt(dot(rgb, rgb) + float(HIST_EPS));
    float m = pc.has_mask != 0u ? mask[b * pc.hw + p] : 1.0;
    float w = iy * m;
    vec2 uv[3];
    hist_uv(rgb, uv);
    uint gbase = (pc.pooled != 0u ? 0u : b) * 12288u;
    float dw = 0.0;
    vec2 duv[3];
    [[unroll]] for (int c = 0; c < 3; c++) {
        float kv[HIST_BINS], kvd[HIST_BINS];
        [[unroll]] for (int j = 0; j < HIST_BINS; j++) {
            float d = uv[c].y - hist_centre(j);
            float k = hist_k(d);
            kv[j] = k;
            kvd[j] = -2.0 * float(HIST_INV_SIGMA2) * d * k * k;
        }
        float a = 0.0, du = 0.0, dv = 0.0;
        uint gc = gbase + uint(c) * 4096u;
        for (int i = 0; i < HIST_BINS; i++) {
            float d = uv[c].x - hist_centre(i);
            float ku = hist_k(d);
            float kud = -2.0 * float(HIST_INV_SIGMA2) * d * ku * ku;
            float s = 0.0, sd = 0.0;
            uint gi = gc + uint(i) * 64u;
            [[unroll]] for (int j = 0; j < HIST_BINS; j++) {
                float g = grad[gi + uint(j)];
                s = fma(g, kv[j], s);
                sd = fma(g, kvd[j], sd);
            }
            a += ku * s;
            du += kud * s;
            dv += ku * sd;
        }
        dw += a;
        duv[c] = vec2(du, dv) * w;
    }
    float diy = dw * m;
    // log-chroma: d/d lR etc. (see hist_uv)
    float dlr = duv[0].x + duv[0].y - duv[1].x - duv[2].x;
    float dlg = -duv[0].x + duv[1].x + duv[1].y - duv[2].y;
    float dlb = -duv[0].y - duv[1].y + duv[2].x + duv[2].y;
    vec3 g = diy * rgb / iy + vec3(dlr, dlg, dlb) / (rgb + vec3(HIST_EPS));
    // clamp passes the gradient inside [0,1] only (as torch.clamp)
    g *= vec3(greaterThanEqual(raw_rgb, vec3(0.0))) * vec3(lessThanEqual(raw_rgb, vec3(1.0)));
    if (p_out >= pc.hw) return;
    if (pc.accumulate != 0u) {
        dimg[base] += g.r; dimg[base + pc.hw] += g.g; dimg[base + 2u * pc.hw] += g.b;
    } else {
        dimg[base] = g.r; dimg[base + pc.hw] = g.g; dimg[base + 2u * pc.hw] = g.b;
    }
}

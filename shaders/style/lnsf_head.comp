#version 450
// LNSF outputs from the tanh heads and their backward:
//   colour = clamp(base[part] + alpha * F, 0, 1)   offset = disp_scale * D
// fwd reads F = tanh(.) (N x 3) and D = tanh(.) (N); bwd writes the gradients with respect to
// the pre-tanh values, dZc = alpha * dcolour * [inside the clamp] * (1 - F^2) and
// dZd = disp_scale * doffset * (1 - D^2), so no separate tanh-backward pass is needed.
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer F { float f[]; };
layout(std430, set = 0, binding = 1) readonly buffer D { float dsp[]; };
layout(std430, set = 0, binding = 2) readonly buffer Part { int part[]; };
layout(std430, set = 0, binding = 3) readonly buffer Base { float base[]; };
#ifdef FWD
layout(std430, set = 0, binding = 4) writeonly buffer Col { float col[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Off { float off[]; };
#else
layout(std430, set = 0, binding = 4) readonly buffer DCol { float dcol[]; };
layout(std430, set = 0, binding = 5) readonly buffer DOff { float doff[]; };
layout(std430, set = 0, binding = 6) writeonly buffer DZc { float dzc[]; };
layout(std430, set = 0, binding = 7) writeonly buffer DZd { float dzd[]; };
#endif
layout(push_constant) uniform Push { uint n, has_disp; float alpha, disp_scale; } pc;
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * 65535u * 256u;
    if (i >= pc.n) return;
    uint pt = uint(part[i]);
    for (uint c = 0u; c < 3u; c++) {
        float fv = f[3u * i + c];
        float x = base[3u * pt + c] + pc.alpha * fv;
#ifdef FWD
        col[3u * i + c] = clamp(x, 0.0, 1.0);
#else
        float inside = (x >= 0.0 && x <= 1.0) ? 1.0 : 0.0;
        dzc[3u * i + c] = pc.alpha * dcol[3u * i + c] * inside * (1.0 - fv * fv);
#endif
    }
    if (pc.has_disp == 0u) return;
#ifdef FWD
    off[i] = pc.disp_scale * dsp[i];
#else
    dzd[i] = pc.disp_scale * doff[i] * (1.0 - dsp[i] * dsp[i]);
#endif
}

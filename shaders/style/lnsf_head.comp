#version 450
// LNSF outputs from the tanh heads and their backward:
//   colour = clamp(base[part] + alpha * F, 0, 1)   offset = disp_scale * D
// fwd reads F = tanh(.) (N x 3) and D = tanh(.) (N); bwd writes the gradients with respect to
// the pre-tanh values, dZc = alpha * dcolour * [inside the clamp] * (1 - F^2) and
// dZd = disp_scale * doffset * (1 - D^2), so no separate tanh-backward pass is needed. dZc rows
// are 4 wide, the 4th 0.
// indexed: row i is vertex idx[i] (the visible-set evaluation, style/field/lnsf_visible.c): F, D and
// part are the compact rows, colour / offset / their gradients are per vertex; a row with
// idx < 0 (padding) writes nothing forward and a zero gradient backward. indexed 2 (backward
// only): the same, except that F and D are per vertex (a forward over every vertex, as for the
// displacement head, whose offsets every vertex needs before the raster).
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
layout(std430, set = 0, binding = 6) readonly buffer Idx { int idx[]; };
#else
layout(std430, set = 0, binding = 4) readonly buffer DCol { float dcol[]; };
layout(std430, set = 0, binding = 5) readonly buffer DOff { float doff[]; };
layout(std430, set = 0, binding = 6) writeonly buffer DZc { float dzc[]; };
layout(std430, set = 0, binding = 7) writeonly buffer DZd { float dzd[]; };
layout(std430, set = 0, binding = 8) readonly buffer Idx { int idx[]; };
#endif
layout(push_constant) uniform Push { uint n, has_disp; float alpha, disp_scale; uint indexed; } pc;
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (i >= pc.n) return;
    int vi = pc.indexed != 0u ? idx[i] : int(i);
#ifdef FWD
    if (vi < 0) return;
#else
    if (vi < 0) {
        for (uint c = 0u; c < 4u; c++) dzc[4u * i + c] = 0.0;
        if (pc.has_disp != 0u) dzd[i] = 0.0;
        return;
    }
#endif
    uint v = uint(vi), pt = uint(part[i]), fi = pc.indexed == 2u ? v : i;
    for (uint c = 0u; c < 3u; c++) {
        float fv = f[3u * fi + c];
        float x = base[3u * pt + c] + pc.alpha * fv;
#ifdef FWD
        col[3u * v + c] = clamp(x, 0.0, 1.0);
#else
        float inside = (x >= 0.0 && x <= 1.0) ? 1.0 : 0.0;
        dzc[4u * i + c] = pc.alpha * dcol[3u * v + c] * inside * (1.0 - fv * fv);
#endif
    }
#ifndef FWD
    dzc[4u * i + 3u] = 0.0; // rows of 4: the products of the colour head take vec4 kernels
#endif
    if (pc.has_disp == 0u) return;
#ifdef FWD
    off[v] = pc.disp_scale * dsp[i];
#else
    dzd[i] = pc.disp_scale * doff[v] * (1.0 - dsp[fi] * dsp[fi]);
#endif
}

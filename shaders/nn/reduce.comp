#version 450
// Reductions with a fixed order (deterministic):
//   all:     out[0] = scale * sum(x): one workgroup, 256 strided partial sums, then a fixed tree.
//   bcast:   dx[i] (+)= scale * dout[0]  (backward of sum / mean).
//   rows:    out[c] (+)= sum_r x[r, c], one invocation per column.
//   l2:      out[r] = ||x[r, :]||, one invocation per row.
//   l2_bwd:  dx[r, :] = dout[r] * x[r, :] / max(norm[r], 1e-12).
//!variant all -DALL=1
//!variant bcast -DBCAST=1
//!variant rows -DROWS=1
//!variant l2 -DL2=1
//!variant l2_bwd -DL2_BWD=1
#ifdef ALL
layout(local_size_x = 256) in;
shared float part[256];
#else
layout(local_size_x = 64) in;
#endif
layout(constant_id = 0) const uint ACCUM = 0;
layout(std430, set = 0, binding = 0) readonly buffer X { float x[]; };
layout(std430, set = 0, binding = 1) readonly buffer Aux { float aux[]; }; // dout / norm
layout(std430, set = 0, binding = 2) readonly buffer Aux2 { float aux2[]; }; // dout (l2_bwd)
layout(std430, set = 0, binding = 3) buffer Out { float o[]; };
layout(push_constant) uniform Push { uint rows, cols, x_off, aux_off, aux2_off, o_off; float scale; } p;
void main()
{
#ifdef ALL
    uint t = gl_LocalInvocationID.x, n = p.rows * p.cols;
    float s = 0.0;
    for (uint i = t; i < n; i += 256u) s += x[p.x_off + i];
    part[t] = s;
    barrier();
    for (uint w = 128u; w > 0u; w >>= 1) {
        if (t < w) part[t] += part[t + w];
        barrier();
    }
    if (t == 0u) o[p.o_off] = p.scale * part[0];
#endif
#ifdef BCAST
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;
    if (i >= p.rows * p.cols) return;
    float d = p.scale * aux[p.aux_off];
    if (ACCUM != 0u) d += o[p.o_off + i];
    o[p.o_off + i] = d;
#endif
#ifdef ROWS
    uint c = gl_GlobalInvocationID.x;
    if (c >= p.cols) return;
    float s = 0.0;
    for (uint r = 0; r < p.rows; r++) s += x[p.x_off + r * p.cols + c];
    if (ACCUM != 0u) s += o[p.o_off + c];
    o[p.o_off + c] = s;
#endif
#ifdef L2
    uint r = gl_GlobalInvocationID.x;
    if (r >= p.rows) return;
    float s = 0.0;
    for (uint c = 0; c < p.cols; c++) { float v = x[p.x_off + r * p.cols + c]; s += v * v; }
    o[p.o_off + r] = sqrt(s);
#endif
#ifdef L2_BWD
    uint r = gl_GlobalInvocationID.x;
    if (r >= p.rows) return;
    float g = aux2[p.aux2_off + r] / max(aux[p.aux_off + r], 1e-12);
    for (uint c = 0; c < p.cols; c++) o[p.o_off + r * p.cols + c] = g * x[p.x_off + r * p.cols + c];
#endif
}

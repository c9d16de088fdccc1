#version 450
// Row passes of the LNSF MLP on CPU devices (src/style/lnsf.c), each fusing what the generic ops
// did in two passes, one vec4 (4 columns) per invocation:
//   emb_relu: h = relu(h + E[part]) per row (h holds x0 W1^T + b1; part < 0: padding, E row 0s).
//             The same additions in the same order as the matmul epilogue accumulating onto E[part].
//   relu_bwd: g = g * [h > 0] in place and db = sum over rows of the result, each column summed
//             row by row from 0 like nn_sum_rows (so the same bits), one invocation per 4 columns.
//   gather:   out[i] = x[idx[i]] (idx < 0: zeros), the visible-set rows' features.
//!variant emb_relu -DEMB_RELU=1
//!variant relu_bwd -DRELU_BWD=1
//!variant gather -DGATHER=1
#ifdef RELU_BWD
layout(local_size_x = 8) in;   // 64 column groups of a 256-wide layer: 8 workgroups
layout(std430, set = 0, binding = 0) readonly buffer H { vec4 h[]; };
layout(std430, set = 0, binding = 1) buffer G { vec4 g[]; };
layout(std430, set = 0, binding = 2) buffer DB { float db[]; };
layout(push_constant) uniform Push { uint rows, cols4, db_off; } pc;
void main()
{
    uint c = gl_GlobalInvocationID.x;
    if (c >= pc.cols4) return;
    vec4 s = vec4(0.0);
    for (uint r = 0u; r < pc.rows; r++) {
        uint i = r * pc.cols4 + c;
        vec4 hv = h[i], gv = g[i];
        vec4 d = vec4(hv.x > 0.0 ? gv.x : 0.0, hv.y > 0.0 ? gv.y : 0.0, hv.z > 0.0 ? gv.z : 0.0, hv.w > 0.0 ? gv.w : 0.0);
        g[i] = d;
        s += d;
    }
    for (uint k = 0u; k < 4u; k++) db[pc.db_off + 4u * c + k] = s[k];
}
#else
layout(local_size_x = 256) in;
#ifdef EMB_RELU
layout(std430, set = 0, binding = 0) buffer Hbuf { vec4 h[]; };
layout(std430, set = 0, binding = 1) readonly buffer E { vec4 e[]; };
layout(std430, set = 0, binding = 2) readonly buffer Part { int part[]; };
layout(push_constant) uniform Push { uint rows, cols4, e_off4; } pc;
#else
layout(std430, set = 0, binding = 0) readonly buffer X { vec4 x[]; };
layout(std430, set = 0, binding = 1) readonly buffer Idx { int idx[]; };
layout(std430, set = 0, binding = 2) writeonly buffer O { vec4 o[]; };
layout(push_constant) uniform Push { uint rows, cols4, unused; } pc;
#endif
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * 65535u * 256u;
    if (i >= pc.rows * pc.cols4) return;
    uint r = i / pc.cols4, c = i - r * pc.cols4;
#ifdef EMB_RELU
    int p = part[r];
    vec4 v = h[i] + (p >= 0 ? e[pc.e_off4 + uint(p) * pc.cols4 + c] : vec4(0.0));
    h[i] = max(v, vec4(0.0));
#else
    int v = idx[r];
    o[i] = v >= 0 ? x[uint(v) * pc.cols4 + c] : vec4(0.0);
#endif
}
#endif

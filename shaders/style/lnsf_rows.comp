#version 450
// Row passes of the LNSF MLP on CPU devices (src/style/field/lnsf.c), each fusing what the generic ops
// did in two passes, one vec4 (4 columns) per invocation:
//   emb_relu: h = relu(h + E[part]) per row (h holds x0 W1^T + b1; part < 0: padding, E row 0s).
//             The same additions in the same order as the matmul epilogue accumulating onto E[part].
//   relu_bwd: g = g * [h > 0] in place and db = sum over rows of the result, each column summed
//             row by row from 0 like nn_sum_rows (so the same bits), one invocation per 4 columns.
//   gather:   out[i] = x[idx[i]] (idx < 0: zeros), the visible-set rows' features.
//   relu_bwd_emb (layer 1): relu_bwd, and the part embedding's gradient from the same rows,
//             de[p] = sum of the rows of part p, through the 64-bit fixed point of
//             nn_embedding_bwd (shaders/nn/fixed.comp: the same rounding of each term, integer
//             sums, the same conversion), so the same bits; each invocation owns its columns of
//             the accumulator, so plain adds replace that pass's atomics.
// *_t: the same reading their row inputs through vec4 uniform texel buffers (llvmpipe runs every
// storage-buffer load as a loop over the lanes, a texelFetch as one gather: src/gpu/op_texel.def);
// the buffer written in place is then bound twice, as the texel view it is read through and as
// the storage buffer it is written through (each element read, then written, by one invocation).
//!variant emb_relu -DEMB_RELU=1
//!variant relu_bwd -DRELU_BWD=1
//!variant relu_bwd_emb -DRELU_BWD=1 -DEMB_GRAD=1
//!variant gather -DGATHER=1
//!variant emb_relu_t -DEMB_RELU=1 -DTEXEL=1
//!variant relu_bwd_t -DRELU_BWD=1 -DTEXEL=1
//!variant relu_bwd_emb_t -DRELU_BWD=1 -DEMB_GRAD=1 -DTEXEL=1
//!variant gather_t -DGATHER=1 -DTEXEL=1
#ifdef RELU_BWD
#ifdef EMB_GRAD
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#endif
layout(local_size_x = 8) in;   // 64 column groups of a 256-wide layer: 8 workgroups
#ifdef TEXEL
layout(set = 0, binding = 0) uniform samplerBuffer h_tex;
layout(set = 0, binding = 1) uniform samplerBuffer g_tex;
layout(std430, set = 0, binding = 2) writeonly buffer G { vec4 g[]; };
#define HV(i) texelFetch(h_tex, int(i))
#define GV(i) texelFetch(g_tex, int(i))
#define B0 3
#else
layout(std430, set = 0, binding = 0) readonly buffer H { vec4 h[]; };
layout(std430, set = 0, binding = 1) buffer G { vec4 g[]; };
#define HV(i) h[i]
#define GV(i) g[i]
#define B0 2
#endif
layout(std430, set = 0, binding = B0) buffer DB { float db[]; };
#ifdef EMB_GRAD
layout(std430, set = 0, binding = B0 + 1) readonly buffer Part { int part[]; };
layout(std430, set = 0, binding = B0 + 2) buffer Acc { i64vec4 acc[]; }; // [n_parts x cols4]
layout(push_constant) uniform Push { uint rows, cols4, db_off, de_off, n_parts; float scale; } pc;
#else
layout(push_constant) uniform Push { uint rows, cols4, db_off; } pc;
#endif
void main()
{
    uint c = gl_GlobalInvocationID.x;
    if (c >= pc.cols4) return;
#ifdef EMB_GRAD
    for (uint p = 0u; p < pc.n_parts; p++) acc[p * pc.cols4 + c] = i64vec4(0);
    // a run of rows of one part sums in registers, added to the accumulator when the part
    // changes (integer sums: any grouping gives the same total); the detail meshes' vertices
    // come part by part, so that is a handful of accumulator updates per column
    int run_p = -1;
    i64vec4 run = i64vec4(0);
#endif
    vec4 s = vec4(0.0);
    for (uint r = 0u; r < pc.rows; r++) {
        uint i = r * pc.cols4 + c;
        vec4 hv = HV(i), gv = GV(i);
        vec4 d = vec4(hv.x > 0.0 ? gv.x : 0.0, hv.y > 0.0 ? gv.y : 0.0, hv.z > 0.0 ? gv.z : 0.0, hv.w > 0.0 ? gv.w : 0.0);
        g[i] = d;
        s += d;
#ifdef EMB_GRAD
        int p = part[r];
        if (p != run_p) {
            if (run_p >= 0) acc[uint(run_p) * pc.cols4 + c] += run;
            run_p = p >= 0 && uint(p) < pc.n_parts ? p : -1;
            run = i64vec4(0);
        }
        vec4 x = clamp(d, -1073741824.0, 1073741824.0);
        run += i64vec4(round(x * pc.scale));
#endif
    }
#ifdef EMB_GRAD
    if (run_p >= 0) acc[uint(run_p) * pc.cols4 + c] += run;
#endif
    for (uint k = 0u; k < 4u; k++) db[pc.db_off + 4u * c + k] = s[k];
#ifdef EMB_GRAD
    for (uint p = 0u; p < pc.n_parts; p++) {
        i64vec4 a = acc[p * pc.cols4 + c];
        for (uint k = 0u; k < 4u; k++) db[pc.de_off + (p * pc.cols4 + c) * 4u + k] = float(a[k]) / pc.scale;
    }
#endif
}
#else
layout(local_size_x = 256) in;
#ifdef EMB_RELU
#ifdef TEXEL
layout(set = 0, binding = 0) uniform samplerBuffer h_tex;
layout(set = 0, binding = 1) uniform samplerBuffer e_tex;
layout(std430, set = 0, binding = 2) readonly buffer Part { int part[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Hbuf { vec4 h[]; };
#define HV(i) texelFetch(h_tex, int(i))
#define EV(i) texelFetch(e_tex, int(i))
#else
layout(std430, set = 0, binding = 0) buffer Hbuf { vec4 h[]; };
layout(std430, set = 0, binding = 1) readonly buffer E { vec4 e[]; };
layout(std430, set = 0, binding = 2) readonly buffer Part { int part[]; };
#define HV(i) h[i]
#define EV(i) e[i]
#endif
layout(push_constant) uniform Push { uint rows, cols4, e_off4; } pc;
#else
#ifdef TEXEL
layout(set = 0, binding = 0) uniform samplerBuffer x_tex;
#define XV(i) texelFetch(x_tex, int(i))
#else
layout(std430, set = 0, binding = 0) readonly buffer X { vec4 x[]; };
#define XV(i) x[i]
#endif
layout(std430, set = 0, binding = 1) readonly buffer Idx { int idx[]; };
layout(std430, set = 0, binding = 2) writeonly buffer O { vec4 o[]; };
layout(push_constant) uniform Push { uint rows, cols4, unused; } pc;
#endif
void main()
{
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (i >= pc.rows * pc.cols4) return;
    uint r = i / pc.cols4, c = i - r * pc.cols4;
#ifdef EMB_RELU
    int p = part[r];
    vec4 v = HV(i) + (p >= 0 ? EV(pc.e_off4 + uint(p) * pc.cols4 + c) : vec4(0.0));
    h[i] = max(v, vec4(0.0));
#else
    int v = idx[r];
    o[i] = v >= 0 ? XV(uint(v) * pc.cols4 + c) : vec4(0.0);
#endif
}
#endif

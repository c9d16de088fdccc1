#version 450
// Fused multi-head attention for head dim 64 on 8-lane subgroups (llvmpipe at 256 bits): one
// (image, head) pair per workgroup row (gl_WorkGroupID.y = b * H + h), one query (or key) row
// per lane, a workgroup = one subgroup of 8 rows.
//   fwd:      S = scale Q Kᵀ (causal: row r sees keys <= r), P = softmax(S) (saved in probs),
//             O = P V.
//   bwd_rows: per query row r: dP = dO Vᵀ, dS = P * (dP - rowsum(P * dP)) (written over dprobs),
//             dQ = scale dS K.
//   bwd_cols: per key row j: dV = Pᵀ dO, dK = scale dSᵀ Q.
// Why this shape on llvmpipe: the row every lane needs at step j (K_j, V_j, dO_i, Q_i) is
// fetched once by the subgroup, two vec4 texels per lane (a branch-free gather), and handed to
// all lanes with subgroupShuffle (a register permute); a storage-buffer load there would be a
// loop over the lanes, even with a lane-uniform address inside a loop. It replaces the composed
// path's three (forward) or five (backward) dispatches of [T][T] gemms and row softmax.
// Every loop runs over all T rows (masked entries get P = 0), so control flow stays uniform.
// Every sum runs in a fixed order: deterministic.
//!variant fwd -DFWD=1
//!variant bwd_rows -DBWD_ROWS=1
//!variant bwd_cols -DBWD_COLS=1
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#define D 64
#define D4 16   // vec4s per row
layout(local_size_x = 8) in;
// Q, K, V, dO: [B*T][H*64] operands as vec4 texels (op_texel.def); the [B*H][T][T] stacks and
// the outputs: storage buffers.
//   fwd:      in0 = Q, in1 = K, in2 = V; probs (out), out_a = O
//   bwd_rows: in0 = dO, in1 = V, in2 = K; probs = P, dsm = dS (out, the dprobs stack), out_a = dQ
//   bwd_cols: in0 = dO, in1 = Q; probs = P, dsm = dS, out_a = dK, out_b = dV
layout(set = 0, binding = 0) uniform samplerBuffer in0;
layout(set = 0, binding = 1) uniform samplerBuffer in1;
#if defined(FWD)
layout(set = 0, binding = 2) uniform samplerBuffer in2;
layout(std430, set = 0, binding = 3) buffer Probs { float probs[]; };
layout(std430, set = 0, binding = 4) buffer OutA { float out_a[]; };
#elif defined(BWD_ROWS)
layout(set = 0, binding = 2) uniform samplerBuffer in2;
layout(std430, set = 0, binding = 3) readonly buffer Probs { float probs[]; };
layout(std430, set = 0, binding = 4) buffer Dsm { float dsm[]; };
layout(std430, set = 0, binding = 5) buffer OutA { float out_a[]; };
#else
layout(std430, set = 0, binding = 2) readonly buffer Probs { float probs[]; };
layout(std430, set = 0, binding = 3) readonly buffer Dsm { float dsm[]; };
layout(std430, set = 0, binding = 4) buffer OutA { float out_a[]; };
layout(std430, set = 0, binding = 5) buffer OutB { float out_b[]; };
#endif
// *_off / *_ld: element offset and row stride of the [B*T][H*64] operands (multiples of 4);
// the stacks are contiguous from p_off / s_off.
layout(push_constant) uniform Push {
    uint t, heads, causal;
    uint in0_off, in0_ld, in1_off, in1_ld, in2_off, in2_ld;
    uint p_off, s_off;
    uint out0_off, out0_ld, out1_off, out1_ld;
    float scale;
} p;

// vec4 texel index of element (row, 0) of head h of image b.
int head_texel(uint off, uint ld, uint b, uint h, uint row) { return int((off + (b * p.t + row) * ld + h * D) >> 2); }

// Row `row` of a texel operand for every lane: lane l fetches vec4s l and l + 8, then each vec4
// goes round by shuffle. USE(e, v) consumes vec4 e of the row.
#define FOR_ROW(tex, off, ld, row, USE)                                                         \
    {                                                                                           \
        int t0 = head_texel(off, ld, b, h, row);                                                \
        vec4 f0 = texelFetch(tex, t0 + int(lane)), f1 = texelFetch(tex, t0 + 8 + int(lane));    \
        [[unroll]] for (uint e = 0; e < 8; e++) {                                               \
            vec4 v = subgroupShuffle(f0, e);                                                    \
            USE(e, v);                                                                          \
        }                                                                                       \
        [[unroll]] for (uint e = 0; e < 8; e++) {                                               \
            vec4 v = subgroupShuffle(f1, e);                                                    \
            USE(e + 8, v);                                                                      \
        }                                                                                       \
    }

// This lane's own row of in0.
void load_row(uint off, uint ld, uint b, uint h, uint row, out vec4 x[D4])
{
    int t0 = head_texel(off, ld, b, h, row);
    [[unroll]] for (uint e = 0; e < D4; e++) x[e] = texelFetch(in0, t0 + int(e));
}

// scale * x into row `row` of head h of image b of an output buffer.
#define STORE_ROW(buf, off, ld, row, vals, scl)                                                  \
    {                                                                                           \
        uint i0 = (off) + (b * p.t + (row)) * (ld) + h * D;                                     \
        [[unroll]] for (uint e = 0; e < D4; e++) {                                              \
            vec4 v = (scl) * vals[e];                                                           \
            buf[i0 + 4 * e] = v.x;                                                              \
            buf[i0 + 4 * e + 1] = v.y;                                                          \
            buf[i0 + 4 * e + 2] = v.z;                                                          \
            buf[i0 + 4 * e + 3] = v.w;                                                          \
        }                                                                                       \
    }

#define DOT_USE(e, v) s4v = fma(own[e], v, s4v)
#define ACC_USE(e, v) acc[e] = fma(vec4(wgt), v, acc[e])

void main()
{
    uint bh = gl_WorkGroupID.y, b = bh / p.heads, h = bh - b * p.heads;
    uint lane = gl_SubgroupInvocationID;
    uint row = gl_WorkGroupID.x * 8 + lane;
    bool live = row < p.t;
    uint r = min(row, p.t - 1);           // edge lanes compute a copy of the last row, never store
    uint stack = bh * p.t * p.t;          // this head's [T][T] matrix
    vec4 own[D4], acc[D4];
    [[unroll]] for (uint e = 0; e < D4; e++) acc[e] = vec4(0.0);
#ifdef FWD
    uint lim = p.causal != 0u ? r + 1 : p.t;
    load_row(p.in0_off, p.in0_ld, b, h, r, own);
    uint pr = p.p_off + stack + r * p.t;
    // pass 1: scores (kept in probs) and their max
    float mx = -3.0e38;
    for (uint j = 0; j < p.t; j++) {
        vec4 s4v = vec4(0.0);
        FOR_ROW(in1, p.in1_off, p.in1_ld, j, DOT_USE);
        float s = p.scale * ((s4v.x + s4v.y) + (s4v.z + s4v.w));
        if (live) probs[pr + j] = s;
        if (j < lim) mx = max(mx, s);
    }
    // pass 2: the softmax denominator (edge lanes read the last row's scores, maybe not yet
    // written: their results are never stored)
    float sum = 0.0;
    for (uint j = 0; j < p.t; j++) sum += j < lim ? exp(probs[pr + j] - mx) : 0.0;
    float inv = 1.0 / sum;
    // pass 3: P and O = P V
    for (uint j = 0; j < p.t; j++) {
        float wgt = j < lim ? exp(probs[pr + j] - mx) * inv : 0.0;
        if (live) probs[pr + j] = wgt;
        FOR_ROW(in2, p.in2_off, p.in2_ld, j, ACC_USE);
    }
    if (live) STORE_ROW(out_a, p.out0_off, p.out0_ld, r, acc, 1.0);
#endif
#ifdef BWD_ROWS
    load_row(p.in0_off, p.in0_ld, b, h, r, own);   // dO row r
    uint pr = p.p_off + stack + r * p.t, sr = p.s_off + stack + r * p.t;
    // pass 1: dP (kept in dS's place) and rowsum(P * dP)
    float dot = 0.0;
    for (uint j = 0; j < p.t; j++) {
        vec4 s4v = vec4(0.0);
        FOR_ROW(in1, p.in1_off, p.in1_ld, j, DOT_USE);
        float dp = (s4v.x + s4v.y) + (s4v.z + s4v.w);
        if (live) dsm[sr + j] = dp;
        dot = fma(probs[pr + j], dp, dot);
    }
    // pass 2: dS and dQ = scale dS K
    for (uint j = 0; j < p.t; j++) {
        float wgt = probs[pr + j] * (dsm[sr + j] - dot);
        if (live) dsm[sr + j] = wgt;
        FOR_ROW(in2, p.in2_off, p.in2_ld, j, ACC_USE);
    }
    if (live) STORE_ROW(out_a, p.out0_off, p.out0_ld, r, acc, p.scale);
#endif
#ifdef BWD_COLS
    // this lane: key row r; sums over the query rows i (causal: P = dS = 0 for i < r)
    vec4 dk[D4];
    [[unroll]] for (uint e = 0; e < D4; e++) dk[e] = vec4(0.0);
    for (uint i = 0; i < p.t; i++) {
        float wgt = probs[p.p_off + stack + i * p.t + r], ds = dsm[p.s_off + stack + i * p.t + r];
        FOR_ROW(in0, p.in0_off, p.in0_ld, i, ACC_USE);   // dV += P[i][r] dO_i
#define DK_USE(e, v) dk[e] = fma(vec4(ds), v, dk[e])
        FOR_ROW(in1, p.in1_off, p.in1_ld, i, DK_USE);    // dK += dS[i][r] Q_i
    }
    if (live) {
        STORE_ROW(out_a, p.out0_off, p.out0_ld, r, dk, p.scale);
        STORE_ROW(out_b, p.out1_off, p.out1_ld, r, acc, 1.0);
    }
#endif
}

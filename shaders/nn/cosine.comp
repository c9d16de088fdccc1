#version 450
// Row cosine similarity cos[r] = <a_r, b_r'> / (max(|a_r|, eps) max(|b_r'|, eps)), r' = r or 0
// when b has one row. One invocation per row (fixed order). bwd:
//   da_r = dout_r * (b/(|a||b|) - cos * a/|a|^2), db likewise; with a single-row b, db sums the
//   per-row terms over rows in order (variant bwd_b1, one invocation per column).
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
//!variant bwd_b1 -DBWD_B1=1
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer A { float a[]; };
layout(std430, set = 0, binding = 1) readonly buffer B { float b[]; };
layout(std430, set = 0, binding = 2) readonly buffer DO { float dout[]; };
layout(std430, set = 0, binding = 3) buffer O1 { float o1[]; }; // cos (fwd) / da
layout(std430, set = 0, binding = 4) buffer O2 { float o2[]; }; // db
layout(push_constant) uniform Push { uint rows, cols, a_off, b_off, d_off, o1_off, o2_off, b_rows, want_a, want_b; } p;
const float EPS = 1e-8;
void stats(uint r, out float ab, out float na, out float nb)
{
    uint ar = p.a_off + r * p.cols, br = p.b_off + (p.b_rows == 1u ? 0u : r) * p.cols;
    ab = 0.0; float aa = 0.0, bb = 0.0;
    for (uint c = 0; c < p.cols; c++) {
        float x = a[ar + c], y = b[br + c];
        ab += x * y; aa += x * x; bb += y * y;
    }
    na = max(sqrt(aa), EPS);
    nb = max(sqrt(bb), EPS);
}
void main()
{
    uint r = gl_GlobalInvocationID.x;
#ifdef BWD_B1
    uint c = r;  // one invocation per column: db[c] = sum_r dout_r (a_rc/(na nb) - cos_r b_c/nb^2)
    if (c >= p.cols) return;
    float s = 0.0;
    for (uint i = 0; i < p.rows; i++) {
        float ab, na, nb;
        stats(i, ab, na, nb);
        float cs = ab / (na * nb);
        s += dout[p.d_off + i] * (a[p.a_off + i * p.cols + c] / (na * nb) - cs * b[p.b_off + c] / (nb * nb));
    }
    o2[p.o2_off + c] = s;
#else
    if (r >= p.rows) return;
    float ab, na, nb;
    stats(r, ab, na, nb);
    float cs = ab / (na * nb);
#ifdef FWD
    o1[p.o1_off + r] = cs;
#else
    float g = dout[p.d_off + r];
    uint ar = p.a_off + r * p.cols, br = p.b_off + (p.b_rows == 1u ? 0u : r) * p.cols;
    for (uint c = 0; c < p.cols; c++) {
        float x = a[ar + c], y = b[br + c];
        if (p.want_a != 0u) o1[p.o1_off + r * p.cols + c] = g * (y / (na * nb) - cs * x / (na * na));
        if (p.want_b != 0u) o2[p.o2_off + r * p.cols + c] = g * (x / (na * nb) - cs * y / (nb * nb));
    }
#endif
#endif
}

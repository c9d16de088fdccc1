#version 450
// LayerNorm over rows of C elements, one invocation per row (rows run in SIMD lanes on CPU
// devices; a row's sums are always taken in the same order: deterministic).
//   fwd:   two passes (mean, then centred variance: no cancellation), eps 1e-5, affine.
//   bwd:   dx = rstd * (g - mean(g) - xhat * mean(g * xhat)), g = dy * gamma.
//   bwd_w: one invocation per column: dgamma = sum_r dy * xhat, dbeta = sum_r dy.
//   fwd_t / bwd_t: the same reading x, gamma, beta and dy through uniform texel buffers
//   (src/gpu/op_texel.def): on llvmpipe every storage-buffer load in these column loops is a
//   loop over the SIMD lanes with a branch per lane, a texel fetch one branch-free gather.
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
//!variant bwd_w -DBWD_W=1
//!variant fwd_t -DFWD=1 -DTEXEL=1
//!variant bwd_t -DBWD=1 -DTEXEL=1
layout(local_size_x = 64) in;
layout(constant_id = 0) const uint HAS_AFFINE = 1;
layout(constant_id = 1) const uint SAVE_STATS = 1;
layout(constant_id = 2) const uint ACCUM = 0;
#ifdef TEXEL
layout(set = 0, binding = 0) uniform samplerBuffer x_tex;
layout(set = 0, binding = 1) uniform samplerBuffer gamma_tex;
layout(set = 0, binding = 2) uniform samplerBuffer beta_tex;
layout(set = 0, binding = 5) uniform samplerBuffer dy_tex;
#define X(i) texelFetch(x_tex, int(i)).x
#define GAMMA(i) texelFetch(gamma_tex, int(i)).x
#define BETA(i) texelFetch(beta_tex, int(i)).x
#define DY(i) texelFetch(dy_tex, int(i)).x
#else
layout(std430, set = 0, binding = 0) readonly buffer Xb { float x[]; };
layout(std430, set = 0, binding = 1) readonly buffer G { float gamma[]; };
layout(std430, set = 0, binding = 2) readonly buffer Bt { float beta[]; };
layout(std430, set = 0, binding = 5) readonly buffer DYb { float dy[]; };
#define X(i) x[i]
#define GAMMA(i) gamma[i]
#define BETA(i) beta[i]
#define DY(i) dy[i]
#endif
layout(std430, set = 0, binding = 3) buffer Mean { float mean_[]; };
layout(std430, set = 0, binding = 4) buffer Rstd { float rstd_[]; };
layout(std430, set = 0, binding = 6) buffer Out { float o[]; };   // y, dx, or dgamma
layout(std430, set = 0, binding = 7) buffer Out2 { float o2[]; }; // dbeta (bwd_w)
layout(push_constant) uniform Push {
    uint rows, cols, x_off, g_off, b_off, m_off, r_off, dy_off, o_off, o2_off, has_o2;
    float eps;
} p;
void main()
{
    uint r = gl_GlobalInvocationID.x;
#ifdef BWD_W
    uint c = r;
    if (c >= p.cols) return;
    float dg = 0.0, db = 0.0;
    for (uint i = 0; i < p.rows; i++) {
        float g = DY(p.dy_off + i * p.cols + c);
        float xh = (X(p.x_off + i * p.cols + c) - mean_[p.m_off + i]) * rstd_[p.r_off + i];
        dg += g * xh;
        db += g;
    }
    if (ACCUM != 0u) dg += o[p.o_off + c];
    o[p.o_off + c] = dg;
    if (p.has_o2 != 0u) {
        if (ACCUM != 0u) db += o2[p.o2_off + c];
        o2[p.o2_off + c] = db;
    }
#else
    if (r >= p.rows) return;
    uint base = p.x_off + r * p.cols;
    float n = float(p.cols);
#ifdef FWD
    float s = 0.0;
    for (uint c = 0; c < p.cols; c++) s += X(base + c);
    float mu = s / n;
    float v = 0.0;
    for (uint c = 0; c < p.cols; c++) { float d = X(base + c) - mu; v += d * d; }
    float rs = inversesqrt(v / n + p.eps);
    for (uint c = 0; c < p.cols; c++) {
        float y = (X(base + c) - mu) * rs;
        if (HAS_AFFINE != 0u) y = y * GAMMA(p.g_off + c) + BETA(p.b_off + c);
        o[p.o_off + r * p.cols + c] = y;
    }
    if (SAVE_STATS != 0u) { mean_[p.m_off + r] = mu; rstd_[p.r_off + r] = rs; }
#else
    float mu = mean_[p.m_off + r], rs = rstd_[p.r_off + r];
    float sg = 0.0, sgx = 0.0;
    for (uint c = 0; c < p.cols; c++) {
        float g = DY(p.dy_off + r * p.cols + c);
        if (HAS_AFFINE != 0u) g *= GAMMA(p.g_off + c);
        float xh = (X(base + c) - mu) * rs;
        sg += g;
        sgx += g * xh;
    }
    sg /= n;
    sgx /= n;
    for (uint c = 0; c < p.cols; c++) {
        float g = DY(p.dy_off + r * p.cols + c);
        if (HAS_AFFINE != 0u) g *= GAMMA(p.g_off + c);
        float xh = (X(base + c) - mu) * rs;
        float d = rs * (g - sg - xh * sgx);
        uint oi = p.o_off + r * p.cols + c;
        if (ACCUM != 0u) d += o[oi];
        o[oi] = d;
    }
#endif
#endif
}

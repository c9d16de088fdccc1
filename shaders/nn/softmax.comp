#version 450
// Row softmax of scale * x, one invocation per row (max-subtracted, fixed summation order).
// causal_t > 0: row r sees columns <= r % causal_t; masked outputs are 0.
// bwd: dx = scale * y * (dy - sum(dy * y)).
//!variant fwd -DFWD=1
//!variant bwd -DBWD=1
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer X { float x[]; };   // x (fwd) / y (bwd)
layout(std430, set = 0, binding = 1) readonly buffer DY { float dy[]; }; // bwd
layout(std430, set = 0, binding = 2) buffer Out { float o[]; };
layout(push_constant) uniform Push { uint rows, cols, x_off, dy_off, o_off, causal_t; float scale; } p;
void main()
{
    uint r = gl_GlobalInvocationID.x;
    if (r >= p.rows) return;
    uint xb = p.x_off + r * p.cols, ob = p.o_off + r * p.cols;
#ifdef FWD
    uint lim = p.causal_t > 0u ? min(r % p.causal_t + 1u, p.cols) : p.cols;
    float mx = -3.0e38;
    for (uint c = 0; c < lim; c++) mx = max(mx, p.scale * x[xb + c]);
    float s = 0.0;
    for (uint c = 0; c < lim; c++) s += exp(p.scale * x[xb + c] - mx);
    float inv = 1.0 / s;
    for (uint c = 0; c < p.cols; c++) o[ob + c] = c < lim ? exp(p.scale * x[xb + c] - mx) * inv : 0.0;
#else
    uint db = p.dy_off + r * p.cols;
    float s = 0.0;
    for (uint c = 0; c < p.cols; c++) s += dy[db + c] * x[xb + c];
    for (uint c = 0; c < p.cols; c++) o[ob + c] = p.scale * x[xb + c] * (dy[db + c] - s);
#endif
}

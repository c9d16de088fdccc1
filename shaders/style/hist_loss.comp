#version 450
// Histogram loss, pass 4: one workgroup per histogram. Normalise the three channel histograms
// jointly, H = A / (sum A + eps); with a target T: L = (1/sqrt2) * ||sqrt H - sqrt T||_2 and
// the gradient with respect to the raw bins, G = scale * dL/dA, which hist_bwd spreads back to
// the pixels. Tree reductions in shared memory keep the sums in a fixed order.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer Raw { float raw[]; };
layout(std430, set = 0, binding = 1) readonly buffer Target { float target[]; }; // 12288
layout(std430, set = 0, binding = 2) writeonly buffer Hist { float hist[]; };    // n_hist x 12288
layout(std430, set = 0, binding = 3) writeonly buffer Loss { float loss[]; };    // n_hist
layout(std430, set = 0, binding = 4) writeonly buffer Grad { float grad[]; };    // n_hist x 12288
layout(push_constant) uniform Push { uint has_target; float scale; } pc;
#define PER 48  // 12288 / 256
shared float red[256];

float block_sum(float v)
{
    uint t = gl_LocalInvocationID.x;
    barrier();
    red[t] = v;
    barrier();
    for (uint s = 128u; s > 0u; s >>= 1) {
        if (t < s) red[t] += red[t + s];
        barrier();
    }
    return red[0];
}

void main()
{
    uint h = gl_WorkGroupID.x, t = gl_LocalInvocationID.x;
    uint base = h * 12288u;
    float part = 0.0;
    for (int k = 0; k < PER; k++) part += raw[base + t * PER + uint(k)];
    float S = block_sum(part) + 1e-6;
    float d2 = 0.0;
    for (int k = 0; k < PER; k++) {
        uint e = t * PER + uint(k);
        float H = raw[base + e] / S;
        hist[base + e] = H;
        if (pc.has_target != 0u) {
            float d = sqrt(H) - sqrt(target[e]);
            d2 += d * d;
        }
    }
    if (pc.has_target == 0u) return;
    float D = block_sum(d2);
    float L = sqrt(D) * 0.70710678118654752;
    if (t == 0u) loss[h] = L;
    // dL/dH_k = (sqrt H_k - sqrt T_k) / (2 sqrt2 sqrt(D) sqrt H_k); H_k > 0 because the kernel
    // never vanishes, but guard the all-masked (empty) histogram anyway.
    float inv = D > 0.0 ? pc.scale * 0.70710678118654752 / (2.0 * sqrt(D)) : 0.0;
    float gh[PER];
    float ghh = 0.0;
    for (int k = 0; k < PER; k++) {
        uint e = t * PER + uint(k);
        float H = raw[base + e] / S;
        float sh = sqrt(H);
        gh[k] = sh > 0.0 ? inv * (sh - sqrt(target[e])) / sh : 0.0;
        ghh += gh[k] * H;
    }
    float GH = block_sum(ghh);
    // H = A / S: dL/dA_k = (g_k - sum_j g_j H_j) / S
    for (int k = 0; k < PER; k++) grad[base + t * PER + uint(k)] = (gh[k] - GH) / S;
}

#version 450
// Histogram loss, pass 3: sum the per-chunk partial histograms in a fixed order (chunks, then
// images when pooled) into the raw histogram of each output (image, or the whole batch).
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Part { float part[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Raw { float raw[]; }; // n_hist x 12288
layout(push_constant) uniform Push { uint n_hist, imgs_per_hist, nchunk; } pc;
void main()
{
    uint e = gl_GlobalInvocationID.x;
    if (e >= pc.n_hist * 12288u) return;
    uint h = e / 12288u, k = e % 12288u;
    float s = 0.0;
    for (uint b = h * pc.imgs_per_hist; b < (h + 1u) * pc.imgs_per_hist; b++)
        for (uint ck = 0u; ck < pc.nchunk; ck++) s += part[(b * pc.nchunk + ck) * 12288u + k];
    raw[e] = s;
}

#version 450
// Histogram loss, pass 3: sum the per-chunk partial histograms in a fixed order (chunks, then
// images when pooled) into the raw histogram of each output (image, or the whole batch).
// The part buffer holds the window of slots [slot0, slot1) (slot = image chunk, image-major;
// histogram h owns slots [h*per, (h+1)*per)). A histogram whose first slot lies before the
// window continues the sum an earlier window left in raw: the additions are the same, in the
// same order, as with one window over all slots, so the result is the same to the last bit.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Part { float part[]; };
layout(std430, set = 0, binding = 1) buffer Raw { float raw[]; }; // n_hist x 12288
layout(push_constant) uniform Push { uint h0, nh, per, slot0, slot1; } pc;
void main()
{
    uint e = gl_GlobalInvocationID.x;
    if (e >= pc.nh * 12288u) return;
    uint h = pc.h0 + e / 12288u, k = e % 12288u;
    uint first = h * pc.per, last = first + pc.per;
    uint s0 = max(first, pc.slot0), s1 = min(last, pc.slot1);
    float s = s0 > first ? raw[h * 12288u + k] : 0.0;
    for (uint sl = s0; sl < s1; sl++) s += part[(sl - pc.slot0) * 12288u + k];
    raw[h * 12288u + k] = s;
}

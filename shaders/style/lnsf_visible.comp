#version 450
// The vertices a view set can see, for evaluating the LNSF at those rows only
// (src/style/field/lnsf_visible.c):
//   mark:    flag[v] = 1 for the three vertices of every triangle a sample of the visibility
//            buffer holds (render/vis_bary.comp records); plain stores of the same value, so
//            the order they land in does not matter.
//   compact: one workgroup: the flagged vertices in ascending order into idx (and their part
//            ids into part_c), then -1 up to n, and their number into count. Ascending order
//            keeps every reduction over rows in the order of the full evaluation.
//!variant mark -DMARK=1
//!variant compact -DCOMPACT=1
layout(local_size_x = 256) in;
#ifdef MARK
layout(std430, set = 0, binding = 0) readonly buffer Bary { uvec4 bary[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) buffer Flag { uint flag[]; };
layout(push_constant) uniform Push { uint n_samples; } pc;
void main()
{
    uint s = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (s >= pc.n_samples) return;
    uint t = bary[s].x;
    if (t == 0xffffffffu) return;
    flag[tri[3u * t]] = 1u;
    flag[tri[3u * t + 1u]] = 1u;
    flag[tri[3u * t + 2u]] = 1u;
}
#else
layout(std430, set = 0, binding = 0) readonly buffer Flag { uint flag[]; };
layout(std430, set = 0, binding = 1) readonly buffer Part { int part[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Idx { int idx[]; };
layout(std430, set = 0, binding = 3) writeonly buffer PartC { int part_c[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Count { uint count[]; };
layout(push_constant) uniform Push { uint n; } pc;
shared uint offs[256];
shared uint total;
void main()
{
    // invocation t owns the contiguous vertex range [lo, hi)
    uint t = gl_LocalInvocationID.x, per = (pc.n + 255u) / 256u;
    uint lo = min(t * per, pc.n), hi = min(lo + per, pc.n);
    uint c = 0u;
    for (uint i = lo; i < hi; i++) c += flag[i] != 0u ? 1u : 0u;
    offs[t] = c;
    barrier();
    if (t == 0u) { // exclusive scan of 256 counts
        uint acc = 0u;
        for (uint k = 0u; k < 256u; k++) {
            uint v = offs[k];
            offs[k] = acc;
            acc += v;
        }
        total = acc;
        count[0] = acc;
    }
    barrier();
    uint o = offs[t];
    for (uint i = lo; i < hi; i++)
        if (flag[i] != 0u) {
            idx[o] = int(i);
            part_c[o] = part[i];
            o++;
        }
    for (uint j = total + t; j < pc.n; j += 256u) {
        idx[j] = -1;
        part_c[j] = -1;
    }
}
#endif

#version 450
// Every way a binding is written or only read; test_spv_reflect.sh expects the facts below.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer In { float x[]; };
layout(std430, set = 0, binding = 1) buffer Out { float y[]; };          // written through an out argument
layout(std430, set = 0, binding = 2) buffer Count { uint count[]; };     // written by an atomic only
layout(std430, set = 0, binding = 3) buffer Plain { float plain[]; };    // not readonly, never written
layout(set = 0, binding = 4) uniform samplerBuffer tex;
layout(std430, set = 0, binding = 5) buffer Whole { float whole[]; };  // written by modf's out argument
layout(set = 0, binding = 6, rgba32f) uniform readonly imageBuffer img;  // a storage texel buffer, read
layout(push_constant) uniform Push { uint n; float scale; } pc;

void produce(uint i, out float v) { v = x[i] * pc.scale + plain[i] + texelFetch(tex, int(i)).x + imageLoad(img, int(i)).y; }

void main()
{
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.n) return;
    produce(i, y[i]);
    atomicAdd(count[0], 1u);
    float frac = modf(x[i], whole[i]);
    if (frac > 2.0) return; // never; keeps frac used
}

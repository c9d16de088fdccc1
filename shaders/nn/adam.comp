#version 450
// Adam step with the learning rate and step count read from a buffer (hyper), so one recorded
// step is resubmitted unchanged: hyper = {base lr, t (1-based), decay, decay period}.
//!variant step -DSTEP=1
//!variant advance -DADVANCE=1
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer H { float hyper[]; };
layout(std430, set = 0, binding = 1) buffer P { float prm[]; };
layout(std430, set = 0, binding = 2) readonly buffer G { float grad[]; };
layout(std430, set = 0, binding = 3) buffer M { float m1[]; };
layout(std430, set = 0, binding = 4) buffer V { float m2[]; };
layout(push_constant) uniform Push { uint n, h_off, p_off, g_off, m_off, v_off; float beta1, beta2, eps; } p;
void main()
{
#ifdef ADVANCE
    if (gl_GlobalInvocationID.x == 0u) hyper[p.h_off + 1] += 1.0;
#else
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u;
    if (i >= p.n) return;
    float t = hyper[p.h_off + 1];
    float lr = hyper[p.h_off];
    float period = hyper[p.h_off + 3];
    if (period > 0.0) lr *= pow(hyper[p.h_off + 2], floor((t - 1.0) / period));
    float g = grad[p.g_off + i];
    float m = p.beta1 * m1[p.m_off + i] + (1.0 - p.beta1) * g;
    float v = p.beta2 * m2[p.v_off + i] + (1.0 - p.beta2) * g * g;
    m1[p.m_off + i] = m;
    m2[p.v_off + i] = v;
    float mh = m / (1.0 - pow(p.beta1, t));
    float vh = v / (1.0 - pow(p.beta2, t));
    prm[p.p_off + i] -= lr * mh / (sqrt(vh) + p.eps);
#endif
}

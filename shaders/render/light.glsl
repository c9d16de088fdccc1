// The light factor of a surface sample (Text2Mesh-style shading): L = ka + kd * max(0, n.l)
// with n the camera-space interpolated vertex normal, flipped when its triangle (oriented by its
// vertex normals) faces away from the eye (two-sided: room walls are seen from inside whatever
// their winding). The flip is decided per triangle, not per interpolated normal, so it stays
// constant while vertices move, which keeps the shading smooth for the position gradient.
// Needs buffers nrm, pos (float, 3 per vertex) and push fields ka, kd, lx, ly, lz.
#ifndef LIGHT_GLSL
#define LIGHT_GLSL

vec3 vnrm(uint i) { return vec3(nrm[3u * i], nrm[3u * i + 1u], nrm[3u * i + 2u]); }
vec3 vpos(uint i) { return vec3(pos[3u * i], pos[3u * i + 1u], pos[3u * i + 2u]); }

struct Light {
    vec3 n;      // interpolated camera-space normal, flipped (unnormalised)
    float flip;  // +1 or -1
    float d;     // n/|n| . l
    float L;     // light factor
};

Light light_sample(View vw, uvec3 vi, vec3 lambda)
{
    Light s;
    mat3 R = mat3(vw.view);
    vec3 n = R * (lambda.x * vnrm(vi.x) + lambda.y * vnrm(vi.y) + lambda.z * vnrm(vi.z));
    vec3 q0 = vpos(vi.x), q1 = vpos(vi.y), q2 = vpos(vi.z);
    vec3 fn = cross(q1 - q0, q2 - q0);
    if (dot(fn, vnrm(vi.x) + vnrm(vi.y) + vnrm(vi.z)) < 0.0) fn = -fn;
    vec3 p = (vw.view * vec4(lambda.x * q0 + lambda.y * q1 + lambda.z * q2, 1.0)).xyz;
    s.flip = dot(R * fn, -p) < 0.0 ? -1.0 : 1.0;
    s.n = s.flip * n;
    float len = length(s.n);
    vec3 l = normalize(vec3(pc.lx, pc.ly, pc.lz));
    s.d = len > 0.0 ? dot(s.n, l) / len : 0.0;
    s.L = pc.ka + pc.kd * max(s.d, 0.0);
    return s;
}

#endif

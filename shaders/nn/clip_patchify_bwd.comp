#version 450
// Backward of clip_patchify: d pixels [B][3][S][S] from d patch rows [B*T][3*P*P]. Patches do not
// overlap (stride = kernel), so every pixel reads exactly one patch element: a gather, no
// scatter, deterministic. Pixels outside the patch grid (S not a multiple of P) get 0.
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer DPatches { float dpa[]; };
layout(std430, set = 0, binding = 1) writeonly buffer DPixels { float dpx[]; };

layout(push_constant) uniform Push {
    uint batch, size, psz, grid, tokens, in_off, out_off;
    float std0, std1, std2;
} p;

void main()
{
    uint i = gl_GlobalInvocationID.x, plane = gl_GlobalInvocationID.y; // plane = b*3 + c
    if (i >= p.size * p.size || plane >= p.batch * 3u) return;
    uint b = plane / 3u, c = plane - b * 3u, y = i / p.size, x = i - y * p.size;
    uint gy = y / p.psz, gx = x / p.psz;
    float v = 0.0;
    if (gy < p.grid && gx < p.grid) {
        uint pp = p.psz * p.psz;
        uint row = b * p.tokens + 1u + gy * p.grid + gx;
        uint k = c * pp + (y - gy * p.psz) * p.psz + (x - gx * p.psz);
        float sd = c == 0u ? p.std0 : (c == 1u ? p.std1 : p.std2);
        v = dpa[p.in_off + row * 3u * pp + k] / sd;
    }
    dpx[p.out_off + plane * p.size * p.size + i] = v;
}

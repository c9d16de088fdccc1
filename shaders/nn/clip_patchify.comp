#version 450
// CLIP image tower input: planar sRGB pixels [B][3][S][S] in [0,1] -> normalised patch rows
// [B*T][3*P*P] (T = 1 + grid^2 tokens, columns in the conv weight's [c][ky][kx] order), so the
// 32x32/stride-32 patch embedding becomes one matmul. Row 0 of every image (the class-token
// slot) is written as zeros: the matmul then gives a zero row there and the class embedding
// arrives with the positional embedding, keeping the token assembly a plain broadcast add.
layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Pixels { float px[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Patches { float pa[]; };

layout(push_constant) uniform Push {
    uint batch, size, psz, grid, tokens, in_off, out_off;
    float mean0, mean1, mean2, std0, std1, std2;
} p;

void main()
{
    uint pp = p.psz * p.psz, k = gl_GlobalInvocationID.x, row = gl_GlobalInvocationID.y;
    if (k >= 3u * pp || row >= p.batch * p.tokens) return;
    uint b = row / p.tokens, t = row - b * p.tokens;
    float v = 0.0;
    if (t > 0u) {
        uint gy = (t - 1u) / p.grid, gx = (t - 1u) - gy * p.grid;
        uint c = k / pp, r = k - c * pp, ky = r / p.psz, kx = r - ky * p.psz;
        float raw = px[p.in_off + ((b * 3u + c) * p.size + gy * p.psz + ky) * p.size + gx * p.psz + kx];
        float mean = c == 0u ? p.mean0 : (c == 1u ? p.mean1 : p.mean2);
        float sd = c == 0u ? p.std0 : (c == 1u ? p.std1 : p.std2);
        v = (raw - mean) / sd; // divide (not * 1/std) to round like the reference
    }
    pa[p.out_off + row * 3u * pp + k] = v;
}

// Augmentation parameters of one output image (20 floats; t2s_augment_params in
// src/render/augment.h). The output pixel centre (x+0.5, y+0.5) of an S x S image maps through
// the homography H (row-major 3x3, output pixels -> unit square of the warped crop) to (qx, qy);
// outside [0,1]^2 (or behind, q.z <= 0) the pixel takes the fill value (sRGB). Inside, the source
// point is (x0 + qx*cw, y0 + qy*ch) in source pixels, sampled bilinearly with the pixel centres
// at +0.5 and clamp-to-edge. The crop is axis-aligned: random crop + perspective warp + resize in
// one sampling step.
struct AugParams { float H[9]; float x0, y0, cw, ch; float fill; uint src; float pad0, pad1, pad2, pad3, pad4; };

bool aug_source(AugParams a, uint x, uint y, out vec2 s)
{
    vec3 o = vec3(float(x) + 0.5, float(y) + 0.5, 1.0);
    vec3 q = vec3(a.H[0] * o.x + a.H[1] * o.y + a.H[2], a.H[3] * o.x + a.H[4] * o.y + a.H[5],
                  a.H[6] * o.x + a.H[7] * o.y + a.H[8]);
    if (q.z <= 0.0) return false;
    vec2 uv = q.xy / q.z;
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0) return false;
    s = vec2(a.x0 + uv.x * a.cw, a.y0 + uv.y * a.ch) - 0.5;
    return true;
}

// bilinear taps (clamp-to-edge): 4 pixel indices and weights
void aug_taps(vec2 s, uint sw, uint sh, out uint idx[4], out float wt[4])
{
    vec2 f = floor(s);
    vec2 t = s - f;
    int x0 = int(f.x), y0 = int(f.y);
    int xa = clamp(x0, 0, int(sw) - 1), xb = clamp(x0 + 1, 0, int(sw) - 1);
    int ya = clamp(y0, 0, int(sh) - 1), yb = clamp(y0 + 1, 0, int(sh) - 1);
    idx[0] = uint(ya) * sw + uint(xa); wt[0] = (1.0 - t.x) * (1.0 - t.y);
    idx[1] = uint(ya) * sw + uint(xb); wt[1] = t.x * (1.0 - t.y);
    idx[2] = uint(yb) * sw + uint(xa); wt[2] = (1.0 - t.x) * t.y;
    idx[3] = uint(yb) * sw + uint(xb); wt[3] = t.x * t.y;
}

// Shared by the render shaders: the per-view record, triangle setup in homogeneous clip space,
// perspective-correct barycentrics and the sRGB transfer function.
//
// Rasterisation is "2D homogeneous" (Olano & Greer 1997): for a pixel with NDC point
// p = (px, py, 1) and the matrix M whose columns are the clip-space (x, y, w) of the three
// vertices, u = M^-1 p equals lambda / W, where lambda are the perspective-correct barycentrics
// and W the clip w (view depth) of the surface point. A pixel is covered when all u >= 0 and
// sum(u) > 0 (the point is in front of the eye); W = 1 / sum(u). This needs no polygon clipping:
// triangles crossing the eye plane are handled exactly, and the near plane is a per-pixel test
// W >= near. Only the bounding box uses the near-clipped polygon.
#ifndef RENDER_COMMON_GLSL
#define RENDER_COMMON_GLSL

// std430 layout; matches t2s_render_view in src/render/render.h (176 bytes)
struct View {
    mat4 mvp;      // world -> clip (OpenGL conventions: camera looks down -z, clip.w = -z_view)
    mat4 view;     // world -> camera; its 3x3 part rotates normals (rigid cameras)
    vec4 bg_a;     // background colour A (linear RGB)
    vec4 bg_b;     // background colour B (checker) / x: noise sigma (sRGB units)
    uvec4 bg_i;    // x: kind (0 solid, 1 checker, 2 noise, 3 image), y: seed, z: checker cell px / image index
};

const uint NO_TRI = 0xffffffffu;

vec4 clip_of(mat4 mvp, vec3 p) { return mvp * vec4(p, 1.0); }

// Coefficients so that u(sx, sy) = A*sx + B*sy + C for the sample grid pixel index (sx, sy) of an
// sw x sh grid (row 0 at the top, pixel centres at +0.5). Returns the determinant of M.
float tri_coeffs(vec4 c0, vec4 c1, vec4 c2, uint sw, uint sh, out vec3 A, out vec3 B, out vec3 C)
{
    mat3 M = mat3(vec3(c0.x, c0.y, c0.w), vec3(c1.x, c1.y, c1.w), vec3(c2.x, c2.y, c2.w));
    float det = determinant(M);
    mat3 Mi = inverse(M);
    float fw = float(sw), fh = float(sh);
    A = Mi[0] * (2.0 / fw);
    B = Mi[1] * (-2.0 / fh);
    C = Mi[0] * (1.0 / fw - 1.0) + Mi[1] * (1.0 - 1.0 / fh) + Mi[2];
    return det;
}

vec3 tri_u(vec3 A, vec3 B, vec3 C, uint sx, uint sy) { return fma(A, vec3(float(sx)), fma(B, vec3(float(sy)), C)); }

// NDC point of a sample pixel index
vec2 sample_ndc(uint sx, uint sy, uint sw, uint sh)
{
    return vec2((2.0 * float(sx) + 1.0) / float(sw) - 1.0, 1.0 - (2.0 * float(sy) + 1.0) / float(sh));
}

void bbox_add(vec4 v, uint sw, uint sh, inout vec2 lo, inout vec2 hi)
{
    vec2 ndc = v.xy / v.w;
    // continuous pixel coordinates, pixel centres at k + 0.5; clamped so huge values stay finite
    vec2 q = vec2((ndc.x + 1.0) * 0.5 * float(sw), (1.0 - ndc.y) * 0.5 * float(sh));
    q = clamp(q, vec2(-2.0), vec2(float(sw) + 2.0, float(sh) + 2.0));
    lo = min(lo, q);
    hi = max(hi, q);
}

// Conservative sample-pixel bounding box of the part of the triangle with w >= near,
// clamped to the grid. false when nothing of it can be visible.
bool tri_bbox(vec4 c0, vec4 c1, vec4 c2, float near, uint sw, uint sh, out uvec4 bb)
{
    vec4 c[3] = vec4[3](c0, c1, c2);
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    bool any_in = false;
    for (int i = 0; i < 3; i++) {
        vec4 a = c[i], b = c[(i + 1) % 3];
        bool ain = a.w >= near, bin = b.w >= near;
        if (ain) { bbox_add(a, sw, sh, lo, hi); any_in = true; }
        if (ain != bin) {
            float t = (near - a.w) / (b.w - a.w);
            vec4 m = mix(a, b, t);
            m.w = near;
            bbox_add(m, sw, sh, lo, hi);
        }
    }
    // trivially outside one side of the frustum (all three vertices)
    if (!any_in) return false;
    if (c0.x > c0.w && c1.x > c1.w && c2.x > c2.w) return false;
    if (c0.x < -c0.w && c1.x < -c1.w && c2.x < -c2.w) return false;
    if (c0.y > c0.w && c1.y > c1.w && c2.y > c2.w) return false;
    if (c0.y < -c0.w && c1.y < -c1.w && c2.y < -c2.w) return false;
    ivec2 i0 = ivec2(floor(lo - 0.5)), i1 = ivec2(ceil(hi - 0.5));
    i0 = max(i0, ivec2(0));
    i1 = min(i1, ivec2(int(sw) - 1, int(sh) - 1));
    if (i0.x > i1.x || i0.y > i1.y) return false;
    bb = uvec4(i0, i1);
    return true;
}

float linear_to_srgb(float v)
{
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}
// derivative of linear_to_srgb (0 outside [0,1], where the clamp holds)
float linear_to_srgb_d(float v)
{
    if (v < 0.0 || v > 1.0) return 0.0;
    return v <= 0.0031308 ? 12.92 : 1.055 / 2.4 * pow(max(v, 1e-30), 1.0 / 2.4 - 1.0);
}
float srgb_to_linear(float v)
{
    v = clamp(v, 0.0, 1.0);
    return v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4);
}

// Integer hash (PCG-style) for background noise: depends only on (seed, pixel, channel), so
// the background of a view is the same in the forward and the backward pass and at any
// supersampling factor.
uint hash_u32(uint x)
{
    x = x * 747796405u + 2891336453u;
    x = ((x >> ((x >> 28u) + 4u)) ^ x) * 277803737u;
    return (x >> 22u) ^ x;
}
float hash_normal(uint seed, uint px, uint py, uint ch)
{
    uint h1 = hash_u32(seed ^ hash_u32(px * 0x9E3779B9u ^ hash_u32(py * 0x85EBCA6Bu ^ hash_u32(ch))));
    uint h2 = hash_u32(h1 ^ 0x68E31DA4u);
    float u1 = (float(h1 >> 8) + 1.0) * (1.0 / 16777217.0);
    float u2 = float(h2 >> 8) * (1.0 / 16777216.0);
    return sqrt(-2.0 * log(u1)) * cos(6.2831853 * u2);
}

// Linear background colour of output pixel (x, y) of a view; bgimg: 3 x H x W planar linear images.
#define BACKGROUND_FN(bgimg_array)                                                              \
vec3 background(View v, uint x, uint y, uint w, uint h)                                        \
{                                                                                              \
    uint kind = v.bg_i.x;                                                                      \
    if (kind == 1u) {                                                                          \
        uint cell = max(v.bg_i.z, 1u);                                                         \
        return (((x / cell) + (y / cell)) & 1u) == 0u ? v.bg_a.rgb : v.bg_b.rgb;              \
    }                                                                                          \
    if (kind == 2u) {                                                                          \
        vec3 c;                                                                                \
        for (uint ch = 0u; ch < 3u; ch++)                                                      \
            c[ch] = srgb_to_linear(v.bg_a[ch] + v.bg_b.x * hash_normal(v.bg_i.y, x, y, ch));   \
        return c;                                                                              \
    }                                                                                          \
    if (kind == 3u) {                                                                          \
        uint base = v.bg_i.z * 3u * w * h + y * w + x;                                         \
        return vec3(bgimg_array[base], bgimg_array[base + w * h], bgimg_array[base + 2u * w * h]); \
    }                                                                                          \
    return v.bg_a.rgb;                                                                         \
}

#endif

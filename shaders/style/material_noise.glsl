// Tileable noise for the procedural material library (Material library: see src/style/materials/materials.h).
// Every function is periodic on an integer lattice: lattice corners are wrapped modulo `per`
// before hashing, so a texture built from them repeats seamlessly over uv in [0,1).
// mat_hash, mat_gnoise and mat_fbm are mirrored exactly in src/style/materials/materials_ref.c (the test
// compares the brick family against it): change both together.

uint mat_mix32(uint x)
{
    // lowbias32 (Wellons): good avalanche, integer-only so host and device agree bit for bit
    x ^= x >> 16; x *= 0x7feb352du;
    x ^= x >> 15; x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}
uint mat_hash(uint a, uint b, uint c) { return mat_mix32(a ^ mat_mix32(b ^ mat_mix32(c))); }
float mat_u01(uint h) { return float(h >> 8) * (1.0 / 16777216.0); }
float mat_rand(uint a, uint b, uint c) { return mat_u01(mat_hash(a, b, c)); }
int mat_wrap(int a, int n) { int r = a % n; return r < 0 ? r + n : r; }

// Gradient (Perlin-style) noise, period `per` lattice cells in x and y; roughly [-1, 1].
float mat_grad(ivec2 c, ivec2 per, uint s, vec2 d)
{
    uint h = mat_hash(uint(mat_wrap(c.x, per.x)), uint(mat_wrap(c.y, per.y)), s);
    vec2 g = vec2(float(h & 0xffffu), float(h >> 16)) * (2.0 / 65535.0) - 1.0;
    return g.x * d.x + g.y * d.y;
}
float mat_gnoise(vec2 p, ivec2 per, uint s)
{
    vec2 i = floor(p);
    vec2 f = p - i;
    ivec2 c = ivec2(i);
    vec2 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    float n00 = mat_grad(c, per, s, f);
    float n10 = mat_grad(c + ivec2(1, 0), per, s, f - vec2(1.0, 0.0));
    float n01 = mat_grad(c + ivec2(0, 1), per, s, f - vec2(0.0, 1.0));
    float n11 = mat_grad(c + ivec2(1, 1), per, s, f - vec2(1.0, 1.0));
    float nx0 = n00 + (n10 - n00) * u.x;
    float nx1 = n01 + (n11 - n01) * u.x;
    return 1.5 * (nx0 + (nx1 - nx0) * u.y);
}
// Fractal sum over `oct` octaves starting at `freq` cells per tile (uv in [0,1)); each octave
// doubles the frequency and the period so the sum stays tileable. Normalised to about [-1, 1].
float mat_fbm(vec2 uv, int freq, int oct, float gain, uint s)
{
    float sum = 0.0, amp = 1.0, norm = 0.0;
    int f = freq;
    for (int k = 0; k < oct; k++) {
        sum += amp * mat_gnoise(uv * float(f), ivec2(f), s + uint(k) * 7919u);
        norm += amp;
        amp *= gain;
        f *= 2;
    }
    return sum / norm;
}
// Anisotropic fbm: separate integer frequencies in x and y (grain, fibres).
float mat_fbm2(vec2 uv, ivec2 freq, int oct, float gain, uint s)
{
    float sum = 0.0, amp = 1.0, norm = 0.0;
    ivec2 f = freq;
    for (int k = 0; k < oct; k++) {
        sum += amp * mat_gnoise(uv * vec2(f), f, s + uint(k) * 7919u);
        norm += amp;
        amp *= gain;
        f *= 2;
    }
    return sum / norm;
}

// Periodic Voronoi on a per x per grid of jittered points: f1/f2 nearest distances (in cells),
// `border` the distance to the nearest cell edge (the exact two-pass construction), `cell` the
// wrapped id of the nearest cell.
void mat_voronoi(vec2 uv, int per, float jitter, uint s, out float f1, out float border, out ivec2 cell)
{
    vec2 p = uv * float(per);
    vec2 i = floor(p);
    vec2 f = p - i;
    ivec2 c = ivec2(i);
    vec2 best_r = vec2(0.0);
    ivec2 best_o = ivec2(0);
    f1 = 1e9;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            ivec2 o = ivec2(dx, dy);
            ivec2 w = ivec2(mat_wrap(c.x + dx, per), mat_wrap(c.y + dy, per));
            uint h = mat_hash(uint(w.x), uint(w.y), s);
            vec2 pt = 0.5 + jitter * (vec2(float(h & 0xffffu), float(h >> 16)) * (1.0 / 65535.0) - 0.5);
            vec2 r = vec2(o) + pt - f;
            float d = dot(r, r);
            if (d < f1) { f1 = d; best_r = r; best_o = o; }
        }
    f1 = sqrt(f1);
    cell = ivec2(mat_wrap(c.x + best_o.x, per), mat_wrap(c.y + best_o.y, per));
    border = 1e9;
    for (int dy = -2; dy <= 2; dy++)
        for (int dx = -2; dx <= 2; dx++) {
            ivec2 o = best_o + ivec2(dx, dy);
            ivec2 w = ivec2(mat_wrap(c.x + o.x, per), mat_wrap(c.y + o.y, per));
            uint h = mat_hash(uint(w.x), uint(w.y), s);
            vec2 pt = 0.5 + jitter * (vec2(float(h & 0xffffu), float(h >> 16)) * (1.0 / 65535.0) - 0.5);
            vec2 r = vec2(o) + pt - f;
            vec2 dr = r - best_r;
            if (dot(dr, dr) > 1e-6) border = min(border, dot(0.5 * (best_r + r), normalize(dr)));
        }
}

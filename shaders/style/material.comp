#version 450
#extension GL_GOOGLE_include_directive : require
//!variant color
//!variant pbr -DT2S_MAT_PBR=1
// Procedural structure materials (Material library: see src/style/materials/materials.h for the
// parameter layout and how candidates are enumerated; src/style/materials/materials.def lists the
// families: family <id> is drawn by fam_<id in lower case>(uv) below).
// One invocation per texel of candidate z = gl_GlobalInvocationID.z; every family is a
// function of uv in [0,1)^2 that is periodic with period 1, so the texture tiles seamlessly.
// Output: linear RGB, planar: out_px[((z*3 + c)*size + y)*size + x], y = 0 the top row.
// The pbr variant (T2S_MAT_PBR) writes, in the same layout, each family's relief_<id>(uv) from
// the same layout, ids and seeds as its colour: plane 0 the relief height (0 the bottom of a
// joint, 1 the face), plane 1 the joint mask (grout, mortar, seams, pores: 0..1), plane 2 a
// variation signal (-1..1) that src/style/materials/materials_pbr.c turns into roughness with
// the family's materials.def columns; user images are flat (0.5, 0, 0).
layout(local_size_x = 16, local_size_y = 16) in;
layout(std430, set = 0, binding = 0) readonly buffer Params { uint prm[]; };  // count x 48 words
layout(std430, set = 0, binding = 1) writeonly buffer Out { float out_px[]; }; // n x 3 x size^2
layout(std430, set = 0, binding = 2) readonly buffer User { uint user_px[]; }; // RGBA8 sRGB
layout(push_constant) uniform Push { uint first; uint n; uint size; uint user_size; } pc;

#include "material_noise.glsl"
#include "material_layout.glsl"
// T2S_MAT_<ID> (the family ids) and T2S_MAT_FAMILY_CASES, the switch's cases: written by the build
// (tools/gen_materials_glsl/) from src/style/materials/materials.def into build/spirv/glsl/
#include "materials_def.glsl"

#define MAT_WORDS 48u
uint g_base;
uint g_seed;
float g_px; // one texel in uv units (antialiasing width)

float P(int k) { return uintBitsToFloat(prm[g_base + 28u + uint(k)]); }
int PI(int k) { return int(P(k)); }
vec3 C(int k)
{
    uint o = g_base + 16u + 3u * uint(k);
    return vec3(uintBitsToFloat(prm[o]), uintBitsToFloat(prm[o + 1u]), uintBitsToFloat(prm[o + 2u]));
}
float aa_step(float edge, float d, float w) { return smoothstep(edge - w, edge + w, d); }

// ---- wood: rings of a virtual log cut at a random depth, warped, with fibres and pores ----
// g: along (x) and across (y) the board, in board widths; id decorrelates boards.
vec3 wood(vec2 g, uint id, vec3 light, vec3 dark, float ringf, float contrast, float pores)
{
    uint s = g_seed;
    float cy = mat_rand(id, 1u, s) * 8.0 - 4.0;
    float dz = 0.4 + mat_rand(id, 2u, s) * 3.0;
    vec2 off = vec2(mat_rand(id, 3u, s), mat_rand(id, 4u, s)) * 512.0;
    ivec2 big = ivec2(1 << 20);
    float warp = mat_gnoise(vec2(g.x * 0.35, g.y * 1.2) + off, big, s ^ 0x1234u) * 0.55
               + mat_gnoise(vec2(g.x * 1.3, g.y * 3.0) + off, big, s ^ 0x3456u) * 0.12;
    float q = length(vec2(g.y - cy, dz)) * ringf * (0.8 + 0.4 * mat_rand(id, 6u, s)) + warp * ringf * 0.35;
    float t = fract(q);
    float late = smoothstep(0.45, 0.88, t) * (1.0 - smoothstep(0.9, 1.0, t));
    float fibre = mat_gnoise(vec2(g.x * 5.0, g.y * 70.0) + off, big, s ^ 0x77u);
    float fine = mat_gnoise(vec2(g.x * 14.0, g.y * 160.0) + off, big, s ^ 0x99u);
    float pore = smoothstep(0.55, 0.8, mat_gnoise(vec2(g.x * 28.0, g.y * 220.0) + off, big, s ^ 0xabu)) * late;
    vec3 c = mix(light, dark, clamp(late * contrast + 0.12 * fibre, 0.0, 1.0));
    c *= 1.0 + 0.05 * fibre + 0.04 * fine - pores * 0.35 * pore;
    // board-to-board tone: some boards are a little darker or warmer
    c *= 0.88 + 0.24 * mat_rand(id, 7u, s);
    return c;
}
vec3 board_tones(uint id, out vec3 dark)
{
    float t = mat_rand(id, 5u, g_seed);
    vec3 light = mix(C(0), C(1), t * t);
    dark = light * C(2);
    return light;
}

// 0: wood planks. P0 rows, P1 boards per row, P2 joint width (board widths), P3 ring frequency,
// P4 ring contrast, P5 pores. flags bit 0: boards run vertically.
vec3 fam_planks(vec2 uv)
{
    int rows = PI(0), per_row = PI(1);
    float rowf = uv.y * float(rows);
    float r = floor(rowf);
    int ri = mat_wrap(int(r), rows);
    float xr = uv.x * float(per_row) + mat_rand(uint(ri), 11u, g_seed);
    float k = floor(xr);
    uint id = mat_hash(uint(ri), uint(mat_wrap(int(k), per_row)), g_seed);
    mat_block b;
    b.local = vec2(xr - k, rowf - r);
    b.len = float(rows) / float(per_row);
    vec3 dark, light = board_tones(id, dark);
    vec3 c = wood(vec2(b.local.x * b.len, b.local.y), id, light, dark, P(3), P(4), P(5));
    float d = mat_block_edge(b), px = g_px * float(rows);
    c *= 0.9 + 0.1 * smoothstep(0.0, 0.1, d);
    return c * mix(0.3, 1.0, aa_step(P(2) * 0.5, d, px));
}

// 1: parquet. P0 layout (2 herringbone, 3 basket weave), P1 block ratio, P2 periods per tile,
// P3 joint width, P4 ring frequency, P5 contrast, P6 sheen difference between directions.
vec3 fam_parquet(vec2 uv)
{
    mat_block b = mat_layout(uv, PI(0), PI(1), PI(2), PI(2), g_seed);
    vec3 dark, light = board_tones(b.id, dark);
    vec3 c = wood(vec2(b.local.x * b.len, b.local.y), b.id, light, dark, P(4), P(5), 0.4);
    if (b.vertical) c *= 1.0 - P(6);
    float d = mat_block_edge(b), px = g_px * float(2 * PI(1) * PI(2));
    c *= 0.9 + 0.1 * smoothstep(0.0, 0.08, d);
    return c * mix(0.35, 1.0, aa_step(P(3) * 0.5, d, px));
}

// 2: tiles. P0 layout (grid/running/herringbone), P1 ratio, P2 blocks (or periods) across x,
// P3 blocks down y, P4 grout width (units), P5 colour variation, P6 speckle, P7 cloudiness.
// C0/C1 tile colours, C2 grout.
vec3 fam_tiles(vec2 uv)
{
    int mode = PI(0);
    mat_block b = mat_layout(uv, mode, PI(1), PI(2), PI(3), g_seed);
    float units_y = mode >= LAYOUT_HERRING ? float(2 * PI(1) * PI(3)) : float(PI(3));
    float t = mat_rand(b.id, 1u, g_seed);
    vec3 c = mix(C(0), C(1), t * P(5));
    c *= 1.0 + P(5) * 0.12 * (mat_rand(b.id, 2u, g_seed) - 0.5);
    c *= 1.0 + P(7) * 0.08 * mat_fbm(uv, 6, 4, 0.5, g_seed ^ 0x21u);
    float sp = mat_fbm(uv, 96, 2, 0.5, g_seed ^ 0x33u);
    c *= 1.0 - P(6) * 0.5 * smoothstep(0.35, 0.6, sp);
    float d = mat_block_edge(b), px = g_px * units_y;
    float g = P(4) * 0.5;
    // glazed edge: a little darker where the tile rounds over into the grout
    c *= 0.88 + 0.12 * smoothstep(g, g + 0.035, d);
    vec3 grout = C(2) * (0.9 + 0.1 * mat_fbm(uv, 128, 2, 0.5, g_seed ^ 0x45u));
    grout *= 0.8 + 0.2 * smoothstep(0.0, g + 0.01, d); // recessed: shadowed next to the tile
    return mix(grout, c, aa_step(g, d, px));
}

// 3: marble. P0/P1 integer vein direction, P2 warp, P3 vein width, P4 vein strength,
// P5 cloudiness, P6 secondary veins. C0 base, C1 veins, C2 clouds.
vec3 fam_marble(vec2 uv)
{
    uint s = g_seed;
    float w = mat_fbm(uv, 2, 6, 0.55, s);
    float w2 = mat_fbm(uv, 3, 6, 0.6, s ^ 0x5u);
    float ph = 6.2831853 * (P(0) * uv.x + P(1) * uv.y) + P(2) * 6.0 * w;
    float width = P(3) * (0.25 + 0.75 * (0.5 + 0.5 * mat_fbm(uv, 4, 3, 0.5, s ^ 0x7u)));
    float v1 = 1.0 - smoothstep(0.0, width, abs(sin(ph)));
    float ph2 = 6.2831853 * (P(1) * 2.0 * uv.x - P(0) * 3.0 * uv.y) + P(2) * 9.0 * w2;
    float v2 = 1.0 - smoothstep(0.0, width * 0.35, abs(sin(ph2)));
    float clouds = 0.5 + 0.5 * mat_fbm(uv, 2, 5, 0.6, s ^ 0x9u);
    vec3 c = mix(C(0), C(2), P(5) * smoothstep(0.3, 0.8, clouds));
    float vein = clamp(v1 * P(4) + v2 * P(6), 0.0, 1.0);
    c = mix(c, C(1), vein);
    c *= 1.0 + 0.025 * mat_gnoise(uv * 256.0, ivec2(256), s ^ 0xbu);
    return c;
}

// Relief lighting: brightness from the slope of a height field h (light from the top left),
// the cue that makes plaster, stucco and concrete read as surfaces rather than flat noise.
float relief(vec2 uv, int freq, int oct, float gain, uint s, float strength)
{
    float e = g_px;
    float h0 = mat_fbm(uv, freq, oct, gain, s);
    float hx = mat_fbm(uv + vec2(e, 0.0), freq, oct, gain, s);
    float hy = mat_fbm(uv + vec2(0.0, e), freq, oct, gain, s);
    return strength * ((h0 - hx) + (h0 - hy)) / (e * float(freq));
}

// 4: plaster / paint. P0 mode (0 flat paint, 1 venetian plaster, 2 stucco), P1 mottling,
// P2 relief strength.
vec3 fam_plaster(vec2 uv)
{
    uint s = g_seed;
    int mode = PI(0);
    vec3 c = C(0);
    float m = P(1) * (0.6 * mat_fbm(uv, 2, 5, 0.55, s) + 0.4 * mat_fbm(uv, 8, 3, 0.5, s ^ 0x3u));
    if (mode == 0) {
        m += relief(uv, 128, 2, 0.5, s ^ 0x11u, P(2) * 0.02);
    } else if (mode == 1) {
        float streak = 1.0 - abs(mat_fbm2(uv, ivec2(6, 14), 4, 0.55, s ^ 0x13u));
        m += 1.5 * P(1) * (streak - 0.6) + relief(uv, 24, 3, 0.5, s ^ 0x17u, P(2) * 0.02);
    } else {
        m += relief(uv, 32, 5, 0.6, s ^ 0x19u, P(2) * 0.05);
    }
    return c * (1.0 + m);
}

// 5: wallpaper stripes. P0 stripes per tile, P1 duty, P2 pinstripe width (0: none), P3 second
// stripe offset (0: none). flags bit 0: horizontal. C0 ground, C1 stripe, C2 pinstripe.
vec3 fam_stripes(vec2 uv)
{
    float u = (int(prm[g_base + 3u]) & 1) != 0 ? uv.y : uv.x;
    float n = P(0);
    float t = fract(u * n), e = g_px * n * 0.75;
    float d = abs(t - 0.5);
    vec3 c = mix(C(0), C(1), 1.0 - aa_step(P(1) * 0.5, d, e));
    if (P(3) > 0.0) {
        float d2 = abs(fract(t + 0.5) - 0.5);
        c = mix(c, mix(C(1), C(0), 0.5), 1.0 - aa_step(P(3) * 0.5, d2, e));
    }
    if (P(2) > 0.0) {
        float dp = min(abs(t - 0.5 + P(1) * 0.5 + P(2)), abs(t - 0.5 - P(1) * 0.5 - P(2)));
        c = mix(c, C(2), 1.0 - aa_step(P(2) * 0.5, dp, e));
    }
    float paper = mat_fbm(uv, 128, 2, 0.5, g_seed ^ 0x5u);
    float fibre = mat_fbm2(uv, ivec2(256, 16), 2, 0.5, g_seed ^ 0x7u);
    return c * (1.0 + 0.025 * paper + 0.02 * fibre);
}

float sd_ellipse(vec2 p, vec2 r) { return (length(p / r) - 1.0) * min(r.x, r.y); }
vec2 rot2(vec2 p, float a) { float c = cos(a), s = sin(a); return vec2(c * p.x + s * p.y, -s * p.x + c * p.y); }

// 6: damask. P0 motifs per tile, P1..P5 motif shape, P6 outline, C0 ground, C1 motif.
// The motif's signed distance (motif < 0) in cell units, shared by the colour and the relief.
float damask_sd(vec2 uv)
{
    int n = PI(0);
    float gx = uv.x * float(n);
    float col = floor(gx);
    float gy = uv.y * float(n) - (mat_wrap(int(col), 2) == 1 ? 0.5 : 0.0);
    vec2 q = vec2(fract(gx), fract(gy)) * 2.0 - 1.0;
    q.y = -q.y;
    q.x = abs(q.x); // mirror symmetry, as woven damask
    float d = sd_ellipse(q - vec2(0.0, -0.12), vec2(0.13 * P(1), 0.42));
    d = min(d, sd_ellipse(rot2(q - vec2(0.28, 0.1 * P(2)), 0.7), vec2(0.11, 0.3 * P(2))));
    d = min(d, sd_ellipse(rot2(q - vec2(0.42, -0.35), -0.5), vec2(0.08, 0.22 * P(3))));
    vec2 f = q - vec2(0.0, 0.62);
    float a = atan(f.y, f.x);
    d = min(d, length(f) - (0.13 + 0.05 * P(4) * cos(8.0 * a)));
    d = min(d, abs(length(q - vec2(0.6, -0.62)) - 0.2) - 0.035 * P(5));
    d = min(d, length(q - vec2(0.78, 0.05)) - 0.055);
    d = min(d, abs(abs(q.x) + abs(q.y - 0.05) - 0.95) - 0.012);
    d = max(d, max(q.x, abs(q.y)) - 0.97); // nothing reaches the cell border (half-drop seams)
    return d;
}
vec3 fam_damask(vec2 uv)
{
    int n = PI(0);
    float d = damask_sd(uv);
    float e = g_px * float(n) * 2.0;
    float fill = 1.0 - aa_step(0.0, d, e);
    float outline = (1.0 - aa_step(0.012 * P(6), abs(d), e)) * P(6);
    vec3 c = mix(C(0), C(1), fill);
    c *= 1.0 - 0.25 * outline;
    // woven sheen: the motif's threads run the other way and catch the light differently
    float weave = mat_fbm2(uv, ivec2(256, 32), 1, 0.5, g_seed ^ 0x3u);
    c *= 1.0 + 0.03 * weave * (fill * 2.0 - 1.0) + 0.015 * mat_fbm(uv, 128, 2, 0.5, g_seed ^ 0x9u);
    return c;
}

// 7: brick, running bond. Mirrored in src/style/materials/materials_ref.c (keep them equal).
// P0 bricks per row, P1 courses, P2 mortar width (course heights), P3 colour variation,
// P4 edge roughness, P5 mottling, P6 brick length in course heights. C0/C1 brick, C2 mortar.
// The brick under uv: its id, d the distance to its edge in course heights (with the edge
// roughness), px one texel in course heights; shared by the colour and the relief.
uint brick_cell(vec2 uv, out float d, out float px)
{
    uint s = g_seed;
    int nb = PI(0), nr = PI(1);
    float py = uv.y * float(nr);
    float row = floor(py);
    int r = int(row);
    float xr = uv.x * float(nb) - (mat_wrap(r, 2) == 1 ? 0.5 : 0.0);
    float colf = floor(xr);
    uint id = mat_hash(uint(mat_wrap(int(colf), nb)), uint(mat_wrap(r, nr)), s);
    float lu = xr - colf, lv = py - row;
    d = min(min(lu, 1.0 - lu) * P(6), min(lv, 1.0 - lv));
    d += P(4) * 0.06 * mat_fbm(uv, 32, 3, 0.5, s + 3u);
    px = g_px * float(nr);
    return id;
}
vec3 fam_brick(vec2 uv)
{
    uint s = g_seed;
    float d, px;
    uint id = brick_cell(uv, d, px);
    float m = smoothstep(P(2) * 0.5 - px, P(2) * 0.5 + px, d);
    float t = mat_rand(id, 1u, s);
    vec3 bc = mix(C(0), C(1), t);
    bc *= 1.0 - P(3) * 0.5 + P(3) * mat_rand(id, 2u, s);
    bc *= 1.0 + P(5) * 0.25 * mat_fbm(uv, 16, 4, 0.55, s + 11u);
    bc *= 1.0 + 0.07 * mat_gnoise(uv * 256.0, ivec2(256), s + 17u);
    bc *= 0.9 + 0.1 * smoothstep(P(2) * 0.5, P(2) * 0.5 + 0.15, d);
    vec3 mc = C(2) * (0.9 + 0.1 * mat_fbm(uv, 64, 2, 0.5, s + 23u));
    return mix(mc, bc, m);
}

// 8: concrete. P0 blotch amplitude, P1 pore density, P2 formwork panels per tile (0: none).
vec3 fam_concrete(vec2 uv)
{
    uint s = g_seed;
    float large = mat_fbm(uv, 2, 6, 0.55, s);
    float mid = mat_fbm(uv, 16, 3, 0.5, s ^ 0x3u);
    float fine = mat_gnoise(uv * 256.0, ivec2(256), s ^ 0x5u);
    // cloudy, not stained: the darker patches (C1) and the large blotches stay within a few per
    // cent, which at room distance reads as cast concrete rather than as damp
    vec3 c = C(0) * (1.0 + P(0) * (0.08 * large + 0.05 * mid) + 0.05 * fine);
    c = mix(c, c * C(1), 0.5 * P(0) * smoothstep(0.1, 0.5, mat_fbm(uv, 3, 4, 0.5, s ^ 0x7u)));
    c *= 1.0 + relief(uv, 48, 2, 0.5, s ^ 0xdu, 0.008);
    float f1, border;
    ivec2 cell;
    mat_voronoi(uv, 64, 0.9, s ^ 0x9u, f1, border, cell);
    // pores (bug holes) are shallow dimples, shaded softly from the rim in: a sharp dark dot reads
    // as a speck of dirt at room distance, and so would the tie holes below
    float pr = mat_rand(uint(cell.x), uint(cell.y), s ^ 0xbu);
    if (pr < P(1)) {
        float rad = 0.04 + 0.08 * pr / max(P(1), 1e-3);
        c *= mix(0.9, 1.0, smoothstep(0.2 * rad, rad + g_px * 64.0, f1));
    }
    int panels = PI(2);
    if (panels > 0) {
        // formwork panels 1:2 (2*panels across, panels down) with a 2x3 grid of tie holes each
        vec2 cnt = vec2(float(2 * panels), float(panels));
        vec2 g = fract(uv * cnt);
        float e = min(min(g.x, 1.0 - g.x) / cnt.x, min(g.y, 1.0 - g.y) / cnt.y);
        c *= mix(0.8, 1.0, aa_step(0.0015, e, g_px));
        // plugged tie holes: a shallow cone, darkest at its centre
        vec2 th = (fract(uv * cnt * vec2(2.0, 3.0)) - 0.5) / (cnt * vec2(2.0, 3.0));
        c *= mix(0.82, 1.0, smoothstep(0.0015, 0.006 + g_px, length(th)));
    }
    return c;
}

// 9: carpet. P0 mode (0 cut pile, 1 loop pile, 2 flecked), P1 fleck density, P2 loops per tile.
vec3 fam_carpet(vec2 uv)
{
    uint s = g_seed;
    float fib = mat_fbm(uv, 192, 2, 0.6, s);
    float tuft = mat_fbm(uv, 48, 3, 0.5, s ^ 0x3u);
    float shade = mat_fbm(uv, 3, 4, 0.5, s ^ 0x5u);
    vec3 c = C(0) * (0.9 + 0.12 * fib + 0.08 * tuft + 0.05 * shade);
    int mode = PI(0);
    if (mode == 1) {
        float n = P(2);
        vec2 g = fract(uv * vec2(n, n * 0.5)) - 0.5;
        float row = floor(uv.y * n * 0.5);
        g.x = fract(uv.x * n + 0.5 * mod(row, 2.0)) - 0.5;
        float loop = 1.0 - smoothstep(0.2, 0.5, length(g * vec2(1.0, 0.8)));
        c *= 0.7 + 0.35 * loop;
    }
    if (mode >= 1) {
        float f1, border;
        ivec2 cell;
        mat_voronoi(uv, 160, 1.0, s ^ 0x7u, f1, border, cell);
        float h = mat_rand(uint(cell.x), uint(cell.y), s ^ 0x9u);
        if (h < P(1)) c = mix(c, C(h < P(1) * 0.5 ? 1 : 2) * (0.9 + 0.12 * fib), 1.0 - smoothstep(0.25, 0.45, f1));
    }
    return c;
}

// 10: fabric weave. P0 threads per tile (multiple of 4), P1 weave (0 plain, 1 twill, 2 basket,
// 3 herringbone twill), P2 slub (thickness/colour irregularity). C0 warp, C1 weft.
vec3 fam_fabric(vec2 uv)
{
    uint s = g_seed;
    int n = PI(0);
    vec2 g = uv * float(n);
    ivec2 c = ivec2(floor(g));
    vec2 f = g - vec2(c);
    int weave = PI(1);
    bool warp_up;
    if (weave == 0) warp_up = mat_wrap(c.x + c.y, 2) == 0;
    else if (weave == 1) warp_up = mat_wrap(c.x - c.y, 4) < 2;
    else if (weave == 2) warp_up = mat_wrap(c.x / 2 + c.y / 2, 2) == 0;
    else warp_up = mat_wrap((mat_wrap(c.x / 8, 2) == 0 ? c.x - c.y : c.x + c.y), 4) < 2;
    float across = warp_up ? f.x : f.y;
    float along = warp_up ? f.y : f.x;
    int thread = warp_up ? c.x : c.y;
    vec2 slub_p = warp_up ? vec2(float(mat_wrap(c.x, n)), uv.y * float(n / 4)) : vec2(float(mat_wrap(c.y, n)), uv.x * float(n / 4));
    float slub = mat_gnoise(slub_p + 0.5, ivec2(n, n / 4), s ^ (warp_up ? 0x3u : 0x5u));
    float half_w = 0.42 + 0.06 * P(2) * slub;
    float x = (across - 0.5) / half_w;
    float prof = sqrt(max(0.0, 1.0 - x * x));
    float dip = 0.72 + 0.28 * sin(3.14159265 * along);
    vec3 col = warp_up ? C(0) : C(1);
    col *= 1.0 + 0.08 * P(2) * slub + 0.06 * (mat_rand(uint(mat_wrap(thread, n)), warp_up ? 1u : 2u, s) - 0.5);
    float twist = 0.94 + 0.06 * sin(6.2831853 * (along * 3.0 + across));
    float lit = mix(0.35, 1.0, prof * dip) * twist;
    return col * lit;
}

// 11: stone. P0 stones per tile, P1 jitter, P2 joint width (cells), P3 colour variation,
// P4 edge rounding. C0/C1 stones, C2 joints.
vec3 fam_stone(vec2 uv)
{
    uint s = g_seed;
    int per = PI(0);
    float f1, border;
    ivec2 cell;
    vec2 w = vec2(mat_fbm(uv, 4, 3, 0.5, s ^ 0x3u), mat_fbm(uv, 4, 3, 0.5, s ^ 0x5u)) * (0.15 / float(per));
    mat_voronoi(uv + w, per, P(1), s, f1, border, cell);
    border += 0.05 * mat_fbm(uv, 24, 3, 0.5, s ^ 0x7u);
    uint id = mat_hash(uint(cell.x), uint(cell.y), s);
    float t = mat_rand(id, 1u, s);
    vec3 c = mix(C(0), C(1), t) * (1.0 - 0.5 * P(3) + P(3) * mat_rand(id, 2u, s));
    vec2 off = vec2(float(cell.x), float(cell.y)) * 0.37;
    c *= 1.0 + 0.12 * mat_fbm(uv, 8, 5, 0.55, s ^ id);
    c *= 1.0 + 0.06 * mat_gnoise(uv * 256.0, ivec2(256), s ^ 0x9u);
    float layers = mat_fbm2(uv + off, ivec2(2, 24), 2, 0.5, s ^ 0xbu);
    c *= 1.0 + 0.05 * layers;
    float g = P(2) * 0.5, px = g_px * float(per);
    c *= 1.0 - P(4) * (1.0 - smoothstep(g, g + 0.12, border));
    vec3 joint = C(2) * (0.85 + 0.15 * mat_fbm(uv, 96, 2, 0.5, s ^ 0xdu));
    return mix(joint, c, aa_step(g, border, px * 1.5));
}

// 12: terrazzo. P0 chip density, P1 large chips per tile, P2 chip gap (cells), P3 small chips
// per tile. C0 matrix, C1..C3 chip colours.
void terrazzo_layer(vec2 uv, int per, float density, float gap, uint s, inout vec3 c)
{
    float f1, border;
    ivec2 cell;
    mat_voronoi(uv, per, 1.0, s, f1, border, cell);
    uint id = mat_hash(uint(cell.x), uint(cell.y), s);
    float h = mat_rand(id, 1u, s);
    if (h < density) {
        float k = mat_rand(id, 2u, s);
        vec3 chip = k < 0.45 ? C(1) : (k < 0.8 ? C(2) : C(3));
        chip *= 0.8 + 0.4 * mat_rand(id, 3u, s);
        chip *= 1.0 + 0.08 * mat_gnoise(uv * 512.0, ivec2(512), s ^ 0x3u);
        float gg = gap * (0.6 + 0.8 * mat_rand(id, 4u, s));
        float e = border + 0.03 * mat_fbm(uv, per * 4, 2, 0.5, s ^ 0x5u);
        c = mix(c, chip, aa_step(gg, e, g_px * float(per)));
    }
}
vec3 fam_terrazzo(vec2 uv)
{
    uint s = g_seed;
    vec3 c = C(0) * (1.0 + 0.04 * mat_fbm(uv, 4, 4, 0.5, s) + 0.03 * mat_gnoise(uv * 384.0, ivec2(384), s ^ 0x1u));
    terrazzo_layer(uv, PI(3), P(0), P(2), s ^ 0x100u, c);
    terrazzo_layer(uv, PI(1), P(0), P(2), s ^ 0x200u, c);
    return c;
}

// ---- relief (the pbr variant): vec3(height 0..1, joint 0..1, variation -1..1) per family ----
// Each repeats its family's layout (same ids, seeds and widths) so seams sit where the colour
// draws them; heights are smooth over a few texels so the normal map does not alias.
vec3 relief_planks(vec2 uv)
{
    int rows = PI(0), per_row = PI(1);
    float rowf = uv.y * float(rows);
    float r = floor(rowf);
    int ri = mat_wrap(int(r), rows);
    float xr = uv.x * float(per_row) + mat_rand(uint(ri), 11u, g_seed);
    float k = floor(xr);
    mat_block b;
    b.local = vec2(xr - k, rowf - r);
    b.len = float(rows) / float(per_row);
    float d = mat_block_edge(b), px = g_px * float(rows), g = P(2) * 0.5;
    float grain = mat_gnoise(vec2(b.local.x * b.len * 5.0, b.local.y * 70.0) + 64.0 * mat_rand(uint(ri), 3u, g_seed),
                             ivec2(1 << 20), g_seed ^ 0x77u);
    float h = smoothstep(g - px, g + 2.0 * px + 0.04, d) * (0.96 + 0.04 * grain);
    return vec3(h, 1.0 - aa_step(g, d, px), grain);
}
vec3 relief_parquet(vec2 uv)
{
    mat_block b = mat_layout(uv, PI(0), PI(1), PI(2), PI(2), g_seed);
    float d = mat_block_edge(b), px = g_px * float(2 * PI(1) * PI(2)), g = P(3) * 0.5;
    float grain = mat_gnoise(vec2(b.local.x * b.len * 5.0, b.local.y * 70.0) + 64.0 * mat_rand(b.id, 3u, g_seed),
                             ivec2(1 << 20), g_seed ^ 0x77u);
    float h = smoothstep(g - px, g + 2.0 * px + 0.04, d) * (0.96 + 0.04 * grain);
    return vec3(h, 1.0 - aa_step(g, d, px), grain + (b.vertical ? 0.5 : -0.5));
}
vec3 relief_tiles(vec2 uv)
{
    int mode = PI(0);
    mat_block b = mat_layout(uv, mode, PI(1), PI(2), PI(3), g_seed);
    float units_y = mode >= LAYOUT_HERRING ? float(2 * PI(1) * PI(3)) : float(PI(3));
    float d = mat_block_edge(b), px = g_px * units_y, g = P(4) * 0.5;
    float cloud = mat_fbm(uv, 6, 4, 0.5, g_seed ^ 0x21u);
    // the glaze rounds over into the grout; the face itself is flat with a faint wave
    float h = smoothstep(g - px, g + 0.035 + px, d) * (0.98 + 0.02 * cloud);
    return vec3(h, 1.0 - aa_step(g, d, px), cloud);
}
vec3 relief_marble(vec2 uv)
{
    uint s = g_seed;
    float w = mat_fbm(uv, 2, 6, 0.55, s);
    float ph = 6.2831853 * (P(0) * uv.x + P(1) * uv.y) + P(2) * 6.0 * w;
    float width = P(3) * (0.25 + 0.75 * (0.5 + 0.5 * mat_fbm(uv, 4, 3, 0.5, s ^ 0x7u)));
    float vein = (1.0 - smoothstep(0.0, width, abs(sin(ph)))) * P(4);
    // polished: veins etch a little deeper than the stone around them
    return vec3(1.0 - 0.5 * vein, 0.0, vein * 2.0 - 1.0);
}
vec3 relief_plaster(vec2 uv)
{
    uint s = g_seed;
    int mode = PI(0);
    float h = mode == 0 ? mat_fbm(uv, 128, 2, 0.5, s ^ 0x11u)
            : mode == 1 ? mat_fbm(uv, 24, 3, 0.5, s ^ 0x17u) : mat_fbm(uv, 32, 5, 0.6, s ^ 0x19u);
    float m = mat_fbm(uv, 2, 5, 0.55, s);
    // venetian plaster is burnished (glossy) where the trowel passed, stucco is raised and dull
    float var = mode == 1 ? -0.5 - 0.5 * abs(mat_fbm2(uv, ivec2(6, 14), 4, 0.55, s ^ 0x13u)) : m;
    return vec3(0.5 + 0.5 * h * min(P(2) * (mode == 2 ? 2.5 : 1.0), 1.0), 0.0, var);
}
vec3 relief_stripes(vec2 uv)
{
    float u = (int(prm[g_base + 3u]) & 1) != 0 ? uv.y : uv.x;
    float n = P(0);
    float t = fract(u * n), e = g_px * n * 0.75;
    float stripe = 1.0 - aa_step(P(1) * 0.5, abs(t - 0.5), e);
    float paper = mat_fbm(uv, 128, 2, 0.5, g_seed ^ 0x5u);
    float fibre = mat_fbm2(uv, ivec2(256, 16), 2, 0.5, g_seed ^ 0x7u);
    // the printed stripe is a satin ink, a hair above the paper and glossier
    return vec3(0.5 + 0.2 * paper + 0.15 * fibre + 0.15 * stripe, 0.0, -stripe);
}
vec3 relief_damask(vec2 uv)
{
    int n = PI(0);
    float d = damask_sd(uv);
    float e = g_px * float(n) * 2.0;
    float fill = 1.0 - smoothstep(-2.0 * e, 2.0 * e, d);
    float weave = mat_fbm2(uv, ivec2(256, 32), 1, 0.5, g_seed ^ 0x3u);
    // the motif is embossed: raised, smoother (its threads float over the ground)
    return vec3(0.3 + 0.6 * fill + 0.1 * weave, 1.0 - fill, weave);
}
vec3 relief_brick(vec2 uv)
{
    uint s = g_seed;
    float d, px;
    brick_cell(uv, d, px);
    float g = P(2) * 0.5;
    float face = mat_fbm(uv, 16, 4, 0.55, s + 11u);
    // the mortar joint is struck back from the face; the arris is rounded over ~0.1 course
    float h = smoothstep(g - px, g + 0.1 + px, d) * (0.9 + 0.1 * face);
    return vec3(h, 1.0 - smoothstep(g - px, g + px, d), face);
}
vec3 relief_concrete(vec2 uv)
{
    uint s = g_seed;
    float h = 0.6 + 0.25 * mat_fbm(uv, 48, 2, 0.5, s ^ 0xdu) + 0.1 * mat_fbm(uv, 16, 3, 0.5, s ^ 0x3u);
    float joint = 0.0;
    float f1, border;
    ivec2 cell;
    mat_voronoi(uv, 64, 0.9, s ^ 0x9u, f1, border, cell);
    float pr = mat_rand(uint(cell.x), uint(cell.y), s ^ 0xbu);
    if (pr < P(1)) {
        float rad = 0.06 + 0.14 * pr / max(P(1), 1e-3);
        float pore = 1.0 - smoothstep(rad - g_px * 64.0, rad + g_px * 64.0, f1);
        h *= 1.0 - pore;
        joint = max(joint, pore);
    }
    int panels = PI(2);
    if (panels > 0) {
        vec2 cnt = vec2(float(2 * panels), float(panels));
        vec2 g = fract(uv * cnt);
        float e = min(min(g.x, 1.0 - g.x) / cnt.x, min(g.y, 1.0 - g.y) / cnt.y);
        float seam = 1.0 - smoothstep(0.0015 - g_px, 0.0015 + 2.0 * g_px, e);
        vec2 th = (fract(uv * cnt * vec2(2.0, 3.0)) - 0.5) / (cnt * vec2(2.0, 3.0));
        float hole = 1.0 - smoothstep(0.006 - g_px, 0.006 + g_px, length(th));
        h *= (1.0 - 0.5 * seam) * (1.0 - hole);
        joint = max(joint, max(seam, hole));
    }
    return vec3(h, joint, mat_fbm(uv, 3, 4, 0.5, s ^ 0x7u));
}
vec3 relief_carpet(vec2 uv)
{
    uint s = g_seed;
    float fib = mat_fbm(uv, 192, 2, 0.6, s);
    float tuft = mat_fbm(uv, 48, 3, 0.5, s ^ 0x3u);
    float h = 0.6 + 0.2 * fib + 0.2 * tuft;
    if (PI(0) == 1) {
        float n = P(2);
        vec2 g;
        float row = floor(uv.y * n * 0.5);
        g.y = fract(uv.y * n * 0.5) - 0.5;
        g.x = fract(uv.x * n + 0.5 * mod(row, 2.0)) - 0.5;
        h = 0.3 + 0.6 * (1.0 - smoothstep(0.2, 0.5, length(g * vec2(1.0, 0.8)))) + 0.1 * fib;
    }
    return vec3(h, 0.0, fib);
}
vec3 relief_fabric(vec2 uv)
{
    uint s = g_seed;
    int n = PI(0);
    vec2 g = uv * float(n);
    ivec2 c = ivec2(floor(g));
    vec2 f = g - vec2(c);
    int weave = PI(1);
    bool warp_up;
    if (weave == 0) warp_up = mat_wrap(c.x + c.y, 2) == 0;
    else if (weave == 1) warp_up = mat_wrap(c.x - c.y, 4) < 2;
    else if (weave == 2) warp_up = mat_wrap(c.x / 2 + c.y / 2, 2) == 0;
    else warp_up = mat_wrap((mat_wrap(c.x / 8, 2) == 0 ? c.x - c.y : c.x + c.y), 4) < 2;
    float across = warp_up ? f.x : f.y;
    float along = warp_up ? f.y : f.x;
    float x = (across - 0.5) / 0.46;
    float prof = sqrt(max(0.0, 1.0 - x * x));
    float dip = 0.72 + 0.28 * sin(3.14159265 * along);
    return vec3(prof * dip, 1.0 - prof, warp_up ? 0.3 : -0.3);
}
vec3 relief_stone(vec2 uv)
{
    uint s = g_seed;
    int per = PI(0);
    float f1, border;
    ivec2 cell;
    vec2 w = vec2(mat_fbm(uv, 4, 3, 0.5, s ^ 0x3u), mat_fbm(uv, 4, 3, 0.5, s ^ 0x5u)) * (0.15 / float(per));
    mat_voronoi(uv + w, per, P(1), s, f1, border, cell);
    border += 0.05 * mat_fbm(uv, 24, 3, 0.5, s ^ 0x7u);
    uint id = mat_hash(uint(cell.x), uint(cell.y), s);
    float g = P(2) * 0.5, px = g_px * float(per);
    float face = mat_fbm(uv, 8, 5, 0.55, s ^ id);
    // cleft faces: each stone rounds down into the joint by its edge rounding P4
    float h = smoothstep(g - px, g + 0.04 + 0.12 * P(4) + px, border) * (0.85 + 0.15 * face);
    return vec3(h, 1.0 - aa_step(g, border, px * 1.5), face);
}
vec3 relief_terrazzo(vec2 uv)
{
    // ground and polished flat: only the faintest waviness
    return vec3(0.5 + 0.1 * mat_fbm(uv, 4, 4, 0.5, g_seed), 0.0, mat_fbm(uv, 8, 3, 0.5, g_seed ^ 0x7u));
}

// User textures: RGBA8 sRGB, user_size^2 texels per slot, sampled bilinearly with wrap-around.
vec3 user_texel(uint slot, int x, int y)
{
    int n = int(pc.user_size);
    uint v = user_px[slot * uint(n * n) + uint(mat_wrap(y, n) * n + mat_wrap(x, n))];
    vec3 e = vec3(float(v & 255u), float((v >> 8) & 255u), float((v >> 16) & 255u)) / 255.0;
    // exact sRGB decode (IEC 61966-2-1), as t2s_srgb_to_linear
    return mix(e / 12.92, pow((e + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), e));
}
vec3 fam_user(vec2 uv)
{
    uint slot = prm[g_base + 2u];
    if ((prm[g_base + 3u] & 1u) != 0u) uv = vec2(uv.y, 1.0 - uv.x); // rotated 90 degrees
    vec2 p = uv * float(pc.user_size) - 0.5;
    vec2 i = floor(p), f = p - i;
    int x = int(i.x), y = int(i.y);
    vec3 a = mix(user_texel(slot, x, y), user_texel(slot, x + 1, y), f.x);
    vec3 b = mix(user_texel(slot, x, y + 1), user_texel(slot, x + 1, y + 1), f.x);
    return mix(a, b, f.y);
}

void main()
{
    uint x = gl_GlobalInvocationID.x, y = gl_GlobalInvocationID.y, z = gl_GlobalInvocationID.z;
    if (x >= pc.size || y >= pc.size || z >= pc.n) return;
    g_base = (pc.first + z) * MAT_WORDS;
    uint family = prm[g_base];
    g_seed = prm[g_base + 1u];
    g_px = 1.0 / float(pc.size);
    vec2 uv = (vec2(float(x), float(y)) + 0.5) * g_px;
    // families that have a direction (planks, parquet, tiles) swap axes here (stripes handle theirs
    // inside)
    if (family <= T2S_MAT_TILES && (prm[g_base + 3u] & 1u) != 0u) uv = uv.yx;
    uint plane = pc.size * pc.size, at = z * 3u * plane + y * pc.size + x;
#ifdef T2S_MAT_PBR
    vec3 r;
    switch (family) {
    T2S_MAT_RELIEF_CASES(r, uv) // case T2S_MAT_<ID>: r = relief_<id>(uv); break; for every family
    default: r = vec3(0.5, 0.0, 0.0); break; // user images: flat (or their own maps, on the host)
    }
    out_px[at] = clamp(r.x, 0.0, 1.0);
    out_px[at + plane] = clamp(r.y, 0.0, 1.0);
    out_px[at + 2u * plane] = clamp(r.z, -1.0, 1.0);
#else
    vec3 c;
    switch (family) {
    T2S_MAT_FAMILY_CASES(c, uv) // case T2S_MAT_<ID>: c = fam_<id>(uv); break; for every family
    default: c = fam_user(uv); break;
    }
    // tint: one 3x3 matrix (white balance, hue rotation about grey, saturation, value)
    uint o = g_base + 4u;
    vec3 t;
    t.r = uintBitsToFloat(prm[o + 0u]) * c.r + uintBitsToFloat(prm[o + 1u]) * c.g + uintBitsToFloat(prm[o + 2u]) * c.b;
    t.g = uintBitsToFloat(prm[o + 3u]) * c.r + uintBitsToFloat(prm[o + 4u]) * c.g + uintBitsToFloat(prm[o + 5u]) * c.b;
    t.b = uintBitsToFloat(prm[o + 6u]) * c.r + uintBitsToFloat(prm[o + 7u]) * c.g + uintBitsToFloat(prm[o + 8u]) * c.b;
    t = clamp(t, 0.0, 1.0);
    out_px[at] = t.r;
    out_px[at + plane] = t.g;
    out_px[at + 2u * plane] = t.b;
#endif
}

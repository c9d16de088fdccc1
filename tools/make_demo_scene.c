/* Generates the built-in demo bedroom in assets/demo/ from primitives:
 *   room.obj (groups Floor, Ceiling, Wall_North/East/South/West, surfaces facing into the room),
 *   one OBJ per piece of furniture with one `g <part>` per part a designer would colour on its own,
 *   scene.json (the manifest placing them; see docs/scene-format.md) and target.png (a
 *   procedural mid-century interior used as the demo target image).
 * Every object is modelled in its own frame: metres, y up, standing on y = 0, centred on x/z,
 * its front facing +z; scene.json places it. Closed parts are wound counter-clockwise seen from
 * outside (positive signed volume); the test checks that and that the output is byte-identical
 * from run to run (no clocks, no unseeded randomness; numbers printed with fixed precision).
 * The structure grids are the project's t2s_shape_rect; the books and the target's noise draw
 * from the project's counter-based RNG (core/rng: Philox) with one fixed seed.
 *
 * usage: make_demo_scene [OUTDIR]   (default: <source>/assets/demo) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/rng.h"
#include "core/status.h"
#include "geom/shapes.h"
#include "io/image.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---------------------------------------------------------------- growable text buffer */

typedef struct sbuf { char *p; size_t n, cap; } sbuf;

static void sb_printf(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(sbuf *b, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->p ? b->p + b->n : NULL, b->p ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) abort();
        if (b->p && b->n + (size_t)k < b->cap) { b->n += (size_t)k; return; }
        size_t cap = b->cap ? b->cap * 2 : 65536;
        while (cap < b->n + (size_t)k + 1) cap *= 2;
        char *np = realloc(b->p, cap);
        if (!np) { fprintf(stderr, "make_demo_scene: out of memory\n"); exit(1); }
        b->p = np;
        b->cap = cap;
    }
}

/* Fixed 4 decimals (0.1 mm), trailing zeros dropped, no "-0". */
static const char *num(char *buf, double v)
{
    if (fabs(v) < 5e-5) v = 0.0;
    snprintf(buf, 32, "%.4f", v);
    char *e = buf + strlen(buf) - 1;
    while (*e == '0') *e-- = 0;
    if (*e == '.') *e = 0;
    if (!strcmp(buf, "-0")) strcpy(buf, "0");
    return buf;
}

/* ---------------------------------------------------------------- mesh builder */

typedef struct builder {
    double *v;       /* xyz */
    uint32_t nv, vcap;
    uint32_t *f;     /* 3 per face */
    uint32_t *fg;    /* group per face */
    uint32_t nf, fcap;
    char names[128][32];
    uint32_t ng;
    uint32_t cur;    /* current group */
    uint32_t prim0;  /* first vertex of the primitive being built (welding range) */
    /* placement of the primitive being built: p' = R p + t */
    double R[9], t[3];
} builder;

static void b_group(builder *b, const char *name)
{
    for (uint32_t i = 0; i < b->ng; i++)
        if (!strcmp(b->names[i], name)) { b->cur = i; return; }
    if (b->ng == 128) { fprintf(stderr, "make_demo_scene: too many groups\n"); exit(1); }
    snprintf(b->names[b->ng], sizeof b->names[0], "%s", name);
    b->cur = b->ng++;
}

static void b_place(builder *b, double tx, double ty, double tz, double ry_deg, double rx_deg)
{
    /* R = Ry · Rx */
    double cy = cos(ry_deg * M_PI / 180), sy = sin(ry_deg * M_PI / 180);
    double cx = cos(rx_deg * M_PI / 180), sx = sin(rx_deg * M_PI / 180);
    double Ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy};
    double Rx[9] = {1, 0, 0, 0, cx, -sx, 0, sx, cx};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double s = 0;
            for (int k = 0; k < 3; k++) s += Ry[3 * r + k] * Rx[3 * k + c];
            b->R[3 * r + c] = s;
        }
    b->t[0] = tx; b->t[1] = ty; b->t[2] = tz;
}

static void b_begin(builder *b, double tx, double ty, double tz)
{
    b_place(b, tx, ty, tz, 0, 0);
    b->prim0 = b->nv;
}

/* Add a vertex in primitive coordinates; identical points within a primitive are welded. */
static uint32_t b_vertex(builder *b, double x, double y, double z)
{
    double p[3];
    for (int r = 0; r < 3; r++) p[r] = b->R[3 * r] * x + b->R[3 * r + 1] * y + b->R[3 * r + 2] * z + b->t[r];
    for (uint32_t i = b->prim0; i < b->nv; i++)
        if (fabs(b->v[3 * i] - p[0]) < 1e-9 && fabs(b->v[3 * i + 1] - p[1]) < 1e-9 && fabs(b->v[3 * i + 2] - p[2]) < 1e-9)
            return i;
    if (b->nv == b->vcap) {
        b->vcap = b->vcap ? 2 * b->vcap : 1024;
        b->v = realloc(b->v, sizeof(double) * 3 * b->vcap);
        if (!b->v) exit(1);
    }
    memcpy(b->v + 3 * b->nv, p, sizeof p);
    return b->nv++;
}

static void b_tri(builder *b, uint32_t i, uint32_t j, uint32_t k)
{
    if (i == j || j == k || i == k) return; /* welded away (e.g. a pole) */
    if (b->nf == b->fcap) {
        b->fcap = b->fcap ? 2 * b->fcap : 1024;
        b->f = realloc(b->f, sizeof(uint32_t) * 3 * b->fcap);
        b->fg = realloc(b->fg, sizeof(uint32_t) * b->fcap);
        if (!b->f || !b->fg) exit(1);
    }
    b->f[3 * b->nf] = i;
    b->f[3 * b->nf + 1] = j;
    b->f[3 * b->nf + 2] = k;
    b->fg[b->nf++] = b->cur;
}

/* quad a b c d counter-clockwise seen from the side it faces */
static void b_quad(builder *b, uint32_t a, uint32_t c1, uint32_t c2, uint32_t d)
{
    b_tri(b, a, c1, c2);
    b_tri(b, a, c2, d);
}

static void b_free(builder *b)
{
    free(b->v);
    free(b->f);
    free(b->fg);
    memset(b, 0, sizeof *b);
}

/* ---------------------------------------------------------------- primitives */

/* Sample positions along one axis of a rounded box of half extent h and radius r: the flat
 * middle in `mid` segments, each rounded end in `cs` segments spaced evenly in angle (the
 * projection below maps t in [h-r, h] to the arc with angle atan((t-(h-r))/r) ≤ 45°). */
static int axis_samples(double h, double r, int cs, int mid, double *out)
{
    int n = 0;
    double a = h - r;
    if (r <= 0) cs = 0;
    for (int k = cs; k >= 1; k--) out[n++] = -(a + r * tan(M_PI / 4 * k / cs));
    for (int k = 0; k <= mid; k++) out[n++] = -a + 2 * a * k / mid;
    for (int k = 1; k <= cs; k++) out[n++] = a + r * tan(M_PI / 4 * k / cs);
    if (cs == 0) { out[0] = -h; out[n - 1] = h; }
    return n;
}

static int mid_segments(double len, double max_edge)
{
    int m = (int)ceil(len / max_edge - 1e-9);
    return m < 1 ? 1 : m;
}

/* Box of half extents (hx, hy, hz) centred at the primitive origin with rounded edges of
 * radius r (0 = sharp), `cs` segments per quarter of an edge, flat faces split so that no
 * edge is longer than max_edge. `puff` > 0 bulges the y faces (pillows, cushions). */
static void rounded_box(builder *b, double hx, double hy, double hz, double r, int cs, double max_edge, double puff)
{
    double h[3] = {hx, hy, hz};
    double s[3][64];
    int ns[3];
    for (int a = 0; a < 3; a++) {
        double rr = r > h[a] ? h[a] : r;
        ns[a] = axis_samples(h[a], rr, cs, mid_segments(2 * (h[a] - rr), max_edge), s[a]);
    }
    /* faces: normal axis n, sign sg; tangent axes u, v with u × v = sg·n */
    for (int n = 0; n < 3; n++)
        for (int sg = -1; sg <= 1; sg += 2) {
            int u = (n + 1) % 3, v = (n + 2) % 3;
            if (sg < 0) { int t = u; u = v; v = t; }
            uint32_t idx[64][64];
            for (int i = 0; i < ns[u]; i++)
                for (int j = 0; j < ns[v]; j++) {
                    double P[3];
                    P[n] = sg * h[n];
                    P[u] = s[u][i];
                    P[v] = s[v][j];
                    double q[3];
                    for (int a = 0; a < 3; a++) {
                        double lim = h[a] - (r > h[a] ? h[a] : r);
                        double c = P[a] < -lim ? -lim : P[a] > lim ? lim : P[a];
                        q[a] = c;
                    }
                    double d[3] = {P[0] - q[0], P[1] - q[1], P[2] - q[2]};
                    double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                    double out[3];
                    for (int a = 0; a < 3; a++) {
                        double rr = r > h[a] ? h[a] : r;
                        (void)rr;
                        out[a] = len > 0 && r > 0 ? q[a] + r * d[a] / len : P[a];
                    }
                    if (puff > 0) {
                        double ux = out[0] / hx, uz = out[2] / hz;
                        double f = 1.0 - puff * (ux * ux + uz * uz) * 0.5;
                        out[1] *= f;
                    }
                    idx[i][j] = b_vertex(b, out[0], out[1], out[2]);
                }
            for (int i = 0; i + 1 < ns[u]; i++)
                for (int j = 0; j + 1 < ns[v]; j++)
                    b_quad(b, idx[i][j], idx[i + 1][j], idx[i + 1][j + 1], idx[i][j + 1]);
        }
}

/* Closed frustum along +y from y = 0 (radius r0) to y = hgt (radius r1), `seg` sides. */
static void frustum(builder *b, double r0, double r1, double hgt, int seg)
{
    uint32_t bot[128], top[128];
    for (int i = 0; i < seg; i++) {
        double a = 2 * M_PI * i / seg;
        bot[i] = b_vertex(b, r0 * sin(a), 0, r0 * cos(a));
        top[i] = b_vertex(b, r1 * sin(a), hgt, r1 * cos(a));
    }
    uint32_t cb = b_vertex(b, 0, 0, 0), ct = b_vertex(b, 0, hgt, 0);
    for (int i = 0; i < seg; i++) {
        int j = (i + 1) % seg;
        /* angle increases from +z towards +x: seen from outside that is clockwise... so the
         * side quad (bot i, bot j, top j, top i) is ordered to face outwards */
        b_quad(b, bot[i], bot[j], top[j], top[i]);
        b_tri(b, ct, top[i], top[j]);
        b_tri(b, cb, bot[j], bot[i]);
    }
}

static void cylinder(builder *b, double r, double hgt, int seg) { frustum(b, r, r, hgt, seg); }

/* Thin-walled open frustum (lamp shade): outer surface, inner surface, rims. */
static void shade_shell(builder *b, double r0, double r1, double hgt, double th, int seg)
{
    uint32_t ob[128], ot[128], ib[128], it[128];
    for (int i = 0; i < seg; i++) {
        double a = 2 * M_PI * i / seg, sa = sin(a), ca = cos(a);
        ob[i] = b_vertex(b, r0 * sa, 0, r0 * ca);
        ot[i] = b_vertex(b, r1 * sa, hgt, r1 * ca);
        ib[i] = b_vertex(b, (r0 - th) * sa, 0, (r0 - th) * ca);
        it[i] = b_vertex(b, (r1 - th) * sa, hgt, (r1 - th) * ca);
    }
    for (int i = 0; i < seg; i++) {
        int j = (i + 1) % seg;
        b_quad(b, ob[i], ob[j], ot[j], ot[i]);   /* outside */
        b_quad(b, ib[j], ib[i], it[i], it[j]);   /* inside, facing the axis */
        b_quad(b, ot[i], ot[j], it[j], it[i]);   /* top rim, facing up */
        b_quad(b, ib[i], ib[j], ob[j], ob[i]);   /* bottom rim, facing down */
    }
}

/* UV sphere of radii (rx, ry, rz) centred at the primitive origin. */
static void ellipsoid(builder *b, double rx, double ry, double rz, int seg, int rings)
{
    uint32_t idx[33][65];
    for (int i = 0; i <= rings; i++) {
        double th = M_PI * i / rings; /* 0 at the top */
        for (int j = 0; j < seg; j++) {
            double ph = 2 * M_PI * j / seg;
            idx[i][j] = b_vertex(b, rx * sin(th) * sin(ph), ry * cos(th), rz * sin(th) * cos(ph));
        }
        idx[i][seg] = idx[i][0];
    }
    for (int i = 0; i < rings; i++)
        for (int j = 0; j < seg; j++)
            b_quad(b, idx[i][j], idx[i + 1][j], idx[i + 1][j + 1], idx[i][j + 1]);
}

/* Helpers that place then build: a box given by its min/max corners (object frame). */
static void box_mm(builder *b, double x0, double y0, double z0, double x1, double y1, double z1, double r, int cs)
{
    b_begin(b, (x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2);
    rounded_box(b, (x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2, r, cs, 0.25, 0);
}

static void cyl_at(builder *b, double x, double y0, double z, double r, double y1, int seg)
{
    b_begin(b, x, y0, z);
    cylinder(b, r, y1 - y0, seg);
}

/* Cylinder lying along an axis: ry/rx rotate the +y cylinder (rx = 90: along +z; then ry). */
static void cyl_dir(builder *b, double x, double y, double z, double ry, double rx, double r, double len, int seg)
{
    b_place(b, x, y, z, ry, rx);
    b->prim0 = b->nv;
    cylinder(b, r, len, seg);
}

/* ---------------------------------------------------------------- OBJ output */

static t2s_status write_obj(const char *dir, const char *file, const builder *b, const char *title)
{
    sbuf s = {0};
    char a[32], c[32], d[32];
    sb_printf(&s, "# text2scene demo bedroom: %s\n", title);
    sb_printf(&s, "# generated by tools/make_demo_scene.c (do not edit); metres, y up, front +z\n");
    sb_printf(&s, "# %u vertices, %u triangles, %u parts\n", b->nv, b->nf, b->ng);
    for (uint32_t i = 0; i < b->nv; i++)
        sb_printf(&s, "v %s %s %s\n", num(a, b->v[3 * i]), num(c, b->v[3 * i + 1]), num(d, b->v[3 * i + 2]));
    /* faces grouped by part, in build order within a part */
    for (uint32_t g = 0; g < b->ng; g++) {
        sb_printf(&s, "g %s\n", b->names[g]);
        for (uint32_t f = 0; f < b->nf; f++)
            if (b->fg[f] == g) sb_printf(&s, "f %u %u %u\n", b->f[3 * f] + 1, b->f[3 * f + 1] + 1, b->f[3 * f + 2] + 1);
    }
    char path[4096];
    t2s_path_join(path, sizeof path, dir, file);
    t2s_status st = t2s_write_file_atomic(path, s.p, s.n);
    free(s.p);
    return st;
}

/* ---------------------------------------------------------------- the room */

/* A grid on a rectangle (the project's t2s_shape_rect): origin o, edge vectors u and v (u × v is
 * the facing direction), added to the current group as one primitive. */
static void grid(builder *b, const double o[3], const double u[3], const double v[3], int nu, int nv)
{
    float of[3], uf[3], vf[3];
    for (int k = 0; k < 3; k++) of[k] = (float)o[k], uf[k] = (float)u[k], vf[k] = (float)v[k];
    t2s_mesh m;
    if (t2s_shape_rect(of, uf, vf, (uint32_t)nu, (uint32_t)nv, &m) != T2S_OK) {
        fprintf(stderr, "make_demo_scene: %s\n", t2s_last_error());
        exit(1);
    }
    b->prim0 = b->nv;
    b_place(b, 0, 0, 0, 0, 0);
    uint32_t base = b->nv;
    for (uint32_t i = 0; i < m.nv; i++) b_vertex(b, m.pos[3 * i], m.pos[3 * i + 1], m.pos[3 * i + 2]);
    for (uint32_t f = 0; f < m.nf; f++) b_tri(b, base + m.tri[3 * f], base + m.tri[3 * f + 1], base + m.tri[3 * f + 2]);
    t2s_mesh_free(&m);
}

#define ROOM_W 4.0   /* x */
#define ROOM_H 2.7   /* y */
#define ROOM_D 4.5   /* z */
#define CELL 0.3     /* grid cell of the structure surfaces */

static void build_room(builder *b)
{
    double X = ROOM_W / 2, Z = ROOM_D / 2, H = ROOM_H;
    int nx = mid_segments(ROOM_W, CELL), nz = mid_segments(ROOM_D, CELL), ny = mid_segments(ROOM_H, CELL);
    b_group(b, "Floor");      /* faces +y: u = +z, v = +x  (z × x = y) */
    grid(b, (double[]){-X, 0, -Z}, (double[]){0, 0, 2 * Z}, (double[]){2 * X, 0, 0}, nz, nx);
    b_group(b, "Ceiling");    /* faces -y: u = +x, v = +z */
    grid(b, (double[]){-X, H, -Z}, (double[]){2 * X, 0, 0}, (double[]){0, 0, 2 * Z}, nx, nz);
    b_group(b, "Wall_North"); /* z = -Z, faces +z: u = +x, v = +y */
    grid(b, (double[]){-X, 0, -Z}, (double[]){2 * X, 0, 0}, (double[]){0, H, 0}, nx, ny);
    b_group(b, "Wall_East");  /* x = +X, faces -x: u = +z, v = +y */
    grid(b, (double[]){X, 0, -Z}, (double[]){0, 0, 2 * Z}, (double[]){0, H, 0}, nz, ny);
    b_group(b, "Wall_South"); /* z = +Z, faces -z: u = -x, v = +y */
    grid(b, (double[]){X, 0, Z}, (double[]){-2 * X, 0, 0}, (double[]){0, H, 0}, nx, ny);
    b_group(b, "Wall_West");  /* x = -X, faces +x: u = -z, v = +y */
    grid(b, (double[]){-X, 0, Z}, (double[]){0, 0, -2 * Z}, (double[]){0, H, 0}, nz, ny);
}

/* ---------------------------------------------------------------- furniture */

static void build_bed(builder *b)
{
    /* 1.6 m wide (a double/queen), 2.1 m long with the headboard at -z, foot at +z */
    b_group(b, "frame");
    box_mm(b, -0.80, 0.12, -1.02, 0.80, 0.32, 1.00, 0.015, 1);
    b_group(b, "legs");
    for (int i = 0; i < 4; i++) cyl_at(b, i & 1 ? 0.72 : -0.72, 0.0, i & 2 ? 0.92 : -0.94, 0.03, 0.12, 16);
    b_group(b, "headboard");
    box_mm(b, -0.84, 0.05, -1.10, 0.84, 1.15, -1.02, 0.03, 2);
    b_group(b, "mattress");
    box_mm(b, -0.77, 0.32, -1.00, 0.77, 0.54, 0.98, 0.05, 2);
    b_group(b, "pillows");
    for (int i = 0; i < 2; i++) {
        b_place(b, i ? 0.37 : -0.37, 0.62, -0.80, 0, -12); /* leaning back a little */
        b->prim0 = b->nv;
        rounded_box(b, 0.33, 0.075, 0.21, 0.06, 3, 0.12, 0.55);
    }
    b_group(b, "duvet");
    box_mm(b, -0.80, 0.40, -0.42, 0.80, 0.60, 1.03, 0.06, 3);
}

static void build_nightstand(builder *b)
{
    /* 0.45 w × 0.40 d × 0.55 h, two drawers with a bar handle each, splayed-free short legs */
    b_group(b, "legs");
    for (int i = 0; i < 4; i++) cyl_at(b, i & 1 ? 0.19 : -0.19, 0.0, i & 2 ? 0.16 : -0.16, 0.016, 0.13, 12);
    b_group(b, "body");
    box_mm(b, -0.225, 0.12, -0.20, 0.225, 0.55, 0.19, 0.006, 1);
    b_group(b, "drawers");
    box_mm(b, -0.205, 0.14, 0.19, 0.205, 0.325, 0.21, 0.003, 1);
    box_mm(b, -0.205, 0.345, 0.19, 0.205, 0.53, 0.21, 0.003, 1);
    b_group(b, "handles");
    for (int d = 0; d < 2; d++) {
        double y = d ? 0.44 : 0.235;
        cyl_dir(b, -0.05, y, 0.232, 90, 90, 0.006, 0.10, 10);              /* bar along +x */
        cyl_dir(b, -0.04, y, 0.205, 0, 90, 0.004, 0.03, 8);                /* posts along +z */
        cyl_dir(b, 0.04, y, 0.205, 0, 90, 0.004, 0.03, 8);
    }
}

static void build_lamp(builder *b)
{
    b_group(b, "base");
    cyl_at(b, 0, 0, 0, 0.075, 0.02, 32);
    b_begin(b, 0, 0.075, 0);
    ellipsoid(b, 0.06, 0.055, 0.06, 24, 12);
    b_group(b, "stem");
    cyl_at(b, 0, 0.12, 0, 0.008, 0.30, 12);
    b_group(b, "shade");
    b_begin(b, 0, 0.27, 0);
    shade_shell(b, 0.15, 0.10, 0.20, 0.004, 40);
}

static void build_wardrobe(builder *b)
{
    /* 1.0 w × 0.6 d × 2.0 h, two doors with vertical bar handles, recessed plinth */
    b_group(b, "plinth");
    box_mm(b, -0.47, 0.0, -0.27, 0.47, 0.08, 0.25, 0, 0);
    b_group(b, "body");
    box_mm(b, -0.50, 0.08, -0.30, 0.50, 2.00, 0.28, 0.008, 1);
    b_group(b, "doors");
    box_mm(b, -0.494, 0.095, 0.28, -0.004, 1.985, 0.30, 0.004, 1);
    box_mm(b, 0.004, 0.095, 0.28, 0.494, 1.985, 0.30, 0.004, 1);
    b_group(b, "handles");
    for (int i = 0; i < 2; i++) {
        double x = i ? 0.04 : -0.04;
        cyl_at(b, x, 0.90, 0.325, 0.009, 1.25, 12);
        cyl_dir(b, x, 0.93, 0.295, 0, 90, 0.005, 0.03, 8);
        cyl_dir(b, x, 1.22, 0.295, 0, 90, 0.005, 0.03, 8);
    }
}

static void build_desk(builder *b)
{
    /* 1.2 w × 0.6 d × 0.75 h, tapered legs, one drawer under the top */
    b_group(b, "top");
    box_mm(b, -0.60, 0.72, -0.30, 0.60, 0.75, 0.30, 0.01, 2);
    b_group(b, "legs");
    for (int i = 0; i < 4; i++) {
        b_begin(b, i & 1 ? 0.54 : -0.54, 0, i & 2 ? 0.24 : -0.24);
        frustum(b, 0.016, 0.024, 0.72, 16);
    }
    b_group(b, "drawer");
    box_mm(b, -0.28, 0.62, -0.26, 0.28, 0.72, 0.285, 0.004, 1);
    b_group(b, "handle");
    cyl_dir(b, -0.06, 0.67, 0.305, 90, 90, 0.006, 0.12, 10);
    cyl_dir(b, -0.05, 0.67, 0.28, 0, 90, 0.004, 0.03, 8);
    cyl_dir(b, 0.05, 0.67, 0.28, 0, 90, 0.004, 0.03, 8);
}

static void build_chair(builder *b)
{
    /* seat at 0.47 m; rear legs run up into the back */
    b_group(b, "legs");
    cyl_at(b, -0.19, 0, 0.18, 0.016, 0.44, 12);
    cyl_at(b, 0.19, 0, 0.18, 0.016, 0.44, 12);
    cyl_at(b, -0.19, 0, -0.19, 0.017, 0.86, 12);
    cyl_at(b, 0.19, 0, -0.19, 0.017, 0.86, 12);
    b_group(b, "seat");
    box_mm(b, -0.225, 0.44, -0.22, 0.225, 0.49, 0.23, 0.018, 2);
    b_group(b, "back");
    box_mm(b, -0.20, 0.58, -0.215, 0.20, 0.84, -0.185, 0.012, 2);
}

/* the books' sizes and gaps: the project's counter-based RNG, one fixed stream */
#define DEMO_SEED 20230618u
static t2s_rng book_rng;
static double rnd(void) { return t2s_rng_uniform(&book_rng); }

static void build_bookshelf(builder *b)
{
    /* 0.8 w × 0.3 d × 1.8 h, five shelves, books on four of them */
    const double W = 0.40, D = 0.15, T = 0.018;
    b_group(b, "uprights");
    box_mm(b, -W, 0, -D, -W + T, 1.8, D, 0.002, 1);
    box_mm(b, W - T, 0, -D, W, 1.8, D, 0.002, 1);
    b_group(b, "boards");
    const double shelf_y[6] = {0.06, 0.42, 0.78, 1.14, 1.50, 1.782};
    for (int i = 0; i < 6; i++) box_mm(b, -W + T, shelf_y[i], -D + 0.01, W - T, shelf_y[i] + T, D, 0.002, 1);
    b_group(b, "back");
    box_mm(b, -W + T, 0.0, -D, W - T, 1.8, -D + 0.01, 0, 0);
    int book = 0;
    static const double fill[4] = {0.40, 0.22, 0.45, 0.28}; /* metres of books per shelf */
    for (int s = 0; s < 4; s++) {
        double y0 = shelf_y[s] + T, x = -W + T + 0.02 + 0.04 * rnd();
        double x_end = x + fill[s];
        while (1) {
            double w = 0.028 + 0.035 * rnd(), h = 0.19 + 0.11 * rnd(), d = 0.15 + 0.08 * rnd();
            if (h > shelf_y[s + 1] - y0 - 0.02) h = shelf_y[s + 1] - y0 - 0.02;
            if (x + w > x_end) break;
            char name[32];
            snprintf(name, sizeof name, "book_%02d", ++book);
            b_group(b, name);
            box_mm(b, x, y0, D - 0.01 - d, x + w, y0 + h, D - 0.01, 0.002, 1);
            x += w + 0.002 + (rnd() < 0.15 ? 0.02 : 0);
        }
    }
    /* a short stack lying flat on shelf 2 */
    double y = shelf_y[1] + T;
    for (int i = 0; i < 3; i++) {
        double h = 0.03 + 0.015 * rnd(), w = 0.22 - 0.02 * i + 0.02 * rnd(), d = 0.16 + 0.03 * rnd();
        char name[32];
        snprintf(name, sizeof name, "book_%02d", ++book);
        b_group(b, name);
        box_mm(b, W - T - 0.04 - w, y, D - 0.01 - d, W - T - 0.04, y + h, D - 0.01, 0.002, 1);
        y += h;
    }
}

static void build_rug(builder *b)
{
    /* 2.0 × 1.4 m, field with a contrasting border */
    b_group(b, "field");
    box_mm(b, -0.92, 0.0, -0.62, 0.92, 0.008, 0.62, 0.003, 1);
    b_group(b, "border");
    box_mm(b, -1.0, 0.0, -0.70, 1.0, 0.01, -0.62, 0.003, 1);
    box_mm(b, -1.0, 0.0, 0.62, 1.0, 0.01, 0.70, 0.003, 1);
    box_mm(b, -1.0, 0.0, -0.62, -0.92, 0.01, 0.62, 0.003, 1);
    box_mm(b, 0.92, 0.0, -0.62, 1.0, 0.01, 0.62, 0.003, 1);
}

static void build_painting(builder *b)
{
    /* 0.9 × 0.6 m, hung with its back on z = 0 and its centre at the origin */
    const double X = 0.45, Y = 0.30, F = 0.05, DZ = 0.035;
    b_group(b, "frame");
    box_mm(b, -X, Y - F, 0, X, Y, DZ, 0.004, 1);
    box_mm(b, -X, -Y, 0, X, -Y + F, DZ, 0.004, 1);
    box_mm(b, -X, -Y + F, 0, -X + F, Y - F, DZ, 0.004, 1);
    box_mm(b, X - F, -Y + F, 0, X, Y - F, DZ, 0.004, 1);
    b_group(b, "canvas");
    box_mm(b, -X + F - 0.005, -Y + F - 0.005, 0.004, X - F + 0.005, Y - F + 0.005, 0.022, 0, 0);
}

/* ---------------------------------------------------------------- target image */

/* a random number in [0, 1) for lattice point (x, y) of noise layer seed: Philox at counter (x, y) */
static double hash2(int x, int y, uint32_t seed)
{
    uint32_t w[4];
    t2s_philox4x32(t2s_rng_key(DEMO_SEED, seed, 0), (uint64_t)(uint32_t)x | (uint64_t)(uint32_t)y << 32, 0, w);
    return (double)(w[0] >> 8) / 16777216.0;
}

/* smooth value noise in [0,1] */
static double vnoise(double x, double y, uint32_t seed)
{
    int xi = (int)floor(x), yi = (int)floor(y);
    double fx = x - xi, fy = y - yi;
    fx = fx * fx * (3 - 2 * fx);
    fy = fy * fy * (3 - 2 * fy);
    double a = hash2(xi, yi, seed), b = hash2(xi + 1, yi, seed), c = hash2(xi, yi + 1, seed), d = hash2(xi + 1, yi + 1, seed);
    return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy;
}

static void mix3(double *c, const double *k, double t)
{
    for (int i = 0; i < 3; i++) c[i] = c[i] + (k[i] - c[i]) * t;
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* signed distance to a rounded rectangle (centre, half size, radius) */
static double sd_rrect(double x, double y, double cx, double cy, double hx, double hy, double r)
{
    double qx = fabs(x - cx) - hx + r, qy = fabs(y - cy) - hy + r;
    double ox = qx > 0 ? qx : 0, oy = qy > 0 ? qy : 0;
    return sqrt(ox * ox + oy * oy) + (qx > qy ? (qx < 0 ? qx : 0) : (qy < 0 ? qy : 0)) - r;
}

/* A stylised mid-century living corner, as an sRGB image: cream wall with a soft light falloff,
 * walnut floor with grain, teal sofa, mustard cushion and armchair, rust and olive accents, a
 * walnut sideboard, a round mirror, a little grain everywhere so the colour histogram is that
 * of a photo rather than of a few flat colours. */
static t2s_status make_target(const char *dir)
{
    const int N = 512;
    t2s_image img;
    T2S_TRY(t2s_image_alloc(&img, N, N, 1));
    const double cream[3] = {0.93, 0.87, 0.75}, walnut[3] = {0.42, 0.26, 0.15}, walnut_dark[3] = {0.27, 0.16, 0.09};
    const double teal[3] = {0.12, 0.42, 0.44}, mustard[3] = {0.86, 0.63, 0.16}, rust[3] = {0.70, 0.33, 0.16};
    const double olive[3] = {0.48, 0.50, 0.24}, brass[3] = {0.78, 0.62, 0.33};
    for (int py = 0; py < N; py++)
        for (int px = 0; px < N; px++) {
            double x = (px + 0.5) / N, y = (py + 0.5) / N; /* y down */
            double c[3];
            /* wall: cream, warmer and darker away from a light at the upper left */
            double l = sqrt((x - 0.25) * (x - 0.25) + (y - 0.1) * (y - 0.1));
            for (int k = 0; k < 3; k++) c[k] = cream[k] * (1.05 - 0.35 * l);
            c[2] *= 0.97;
            /* floor below the skirting line, walnut planks with grain */
            double horizon = 0.70;
            if (y > horizon) {
                /* plank rows running left-right, staggered joints, grain along the planks */
                double fy = (y - horizon) / (1 - horizon);
                double row = floor(fy * 7), in_row = fy * 7 - row;
                double u = x * 2.2 + 0.37 * row + 0.21 * hash2((int)row, 0, 17);
                double plank = floor(u);
                double tone = 0.85 + 0.3 * hash2((int)row, (int)plank, 21);
                double grain = 0.5 + 0.5 * sin(in_row * 40 + 5 * vnoise(x * 9, row * 3.1 + plank, 7) + plank * 1.7);
                for (int k = 0; k < 3; k++) c[k] = walnut[k] * tone * (0.88 + 0.2 * grain) * (0.8 + 0.3 * fy);
                if (in_row < 0.04 || u - plank < 0.006) mix3(c, walnut_dark, 0.7);
            } else if (y > horizon - 0.015) {
                mix3(c, walnut_dark, 0.6); /* skirting */
            }
            /* round mirror with a brass rim, upper right */
            double dm = sqrt((x - 0.74) * (x - 0.74) + (y - 0.24) * (y - 0.24));
            if (dm < 0.13) {
                double sky[3] = {0.70, 0.80, 0.78};
                for (int k = 0; k < 3; k++) c[k] = sky[k] * (0.9 + 0.15 * (0.24 - y) / 0.13);
            } else if (dm < 0.14) {
                for (int k = 0; k < 3; k++) c[k] = brass[k];
            }
            /* abstract painting, upper left: rust circle and olive block on off-white */
            if (sd_rrect(x, y, 0.26, 0.25, 0.13, 0.11, 0.005) < 0) {
                double paper[3] = {0.95, 0.92, 0.85};
                for (int k = 0; k < 3; k++) c[k] = paper[k];
                if (sqrt((x - 0.22) * (x - 0.22) + (y - 0.23) * (y - 0.23)) < 0.06) for (int k = 0; k < 3; k++) c[k] = rust[k];
                if (x > 0.27 && x < 0.36 && y > 0.20 && y < 0.33) mix3(c, olive, 0.9);
                if (x > 0.16 && x < 0.30 && y > 0.30 && y < 0.33) mix3(c, teal, 0.9);
            } else if (sd_rrect(x, y, 0.26, 0.25, 0.14, 0.12, 0.008) < 0) {
                for (int k = 0; k < 3; k++) c[k] = walnut_dark[k];
            }
            /* walnut sideboard on the right with tapered legs */
            if (x > 0.58 && x < 0.96 && y > 0.48 && y < 0.66) {
                double g = vnoise(x * 60, y * 6, 11);
                for (int k = 0; k < 3; k++) c[k] = walnut[k] * (0.9 + 0.25 * g);
                if (fabs(x - 0.71) < 0.002 || fabs(x - 0.84) < 0.002) mix3(c, walnut_dark, 0.8);
                if (y > 0.56 && y < 0.565 && (fabs(x - 0.645) < 0.02 || fabs(x - 0.775) < 0.02 || fabs(x - 0.90) < 0.02)) mix3(c, brass, 1.0);
            }
            for (int leg = 0; leg < 2; leg++) {
                double lx = leg ? 0.93 : 0.61;
                if (y > 0.66 && y < 0.76 && fabs(x - lx - (leg ? 1 : -1) * (y - 0.66) * 0.15) < 0.006 * (1.2 - (y - 0.66) * 3)) mix3(c, walnut_dark, 1.0);
            }
            /* a vase on the sideboard */
            if (sd_rrect(x, y, 0.66, 0.43, 0.025, 0.05, 0.02) < 0) mix3(c, mustard, 0.95);
            /* teal sofa on the left, walnut base, two mustard/rust cushions */
            double sofa = sd_rrect(x, y, 0.28, 0.62, 0.25, 0.10, 0.04);
            if (sofa < 0) {
                double shade = 0.85 + 0.25 * (0.62 - y) / 0.1 + 0.06 * vnoise(x * 200, y * 200, 5);
                for (int k = 0; k < 3; k++) c[k] = teal[k] * shade;
                if (y > 0.64 && y < 0.645) mix3(c, (double[]){0.08, 0.3, 0.32}, 0.8); /* seat seam */
            }
            if (y > 0.715 && y < 0.735 && x > 0.05 && x < 0.51) mix3(c, walnut, 1.0);
            if (sd_rrect(x, y, 0.14, 0.57, 0.05, 0.045, 0.02) < 0) mix3(c, mustard, 1.0);
            if (sd_rrect(x, y, 0.40, 0.575, 0.045, 0.04, 0.02) < 0) mix3(c, rust, 1.0);
            /* mustard armchair in the foreground right */
            if (sd_rrect(x, y, 0.80, 0.86, 0.16, 0.11, 0.05) < 0) {
                double shade = 0.8 + 0.3 * (0.86 - y) / 0.11 + 0.05 * vnoise(x * 180, y * 180, 9);
                for (int k = 0; k < 3; k++) c[k] = mustard[k] * shade;
            }
            /* olive rug under everything in front */
            double rug = sd_rrect(x, y, 0.35, 0.88, 0.30, 0.07, 0.01);
            if (rug < 0 && sd_rrect(x, y, 0.80, 0.86, 0.16, 0.11, 0.05) >= 0) {
                double st = 0.85 + 0.15 * sin(x * 220) * vnoise(x * 30, y * 30, 13);
                for (int k = 0; k < 3; k++) c[k] = olive[k] * st;
                if (rug > -0.012) for (int k = 0; k < 3; k++) c[k] = cream[k] * 0.9;
            }
            /* photographic grain and a soft vignette */
            double grain = (hash2(px, py, 1) - 0.5) * 0.035 + (vnoise(x * 40, y * 40, 2) - 0.5) * 0.03;
            double vig = 1.0 - 0.25 * ((x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5));
            float *o = img.px + 4 * ((size_t)py * N + px);
            for (int k = 0; k < 3; k++) o[k] = (float)clampd(c[k] * vig + grain, 0, 1);
            o[3] = 1.0f;
        }
    char path[4096];
    t2s_path_join(path, sizeof path, dir, "target.png");
    t2s_status st = t2s_image_write_png(path, &img, 0);
    t2s_image_free(&img);
    return st;
}

/* ---------------------------------------------------------------- manifest */

typedef struct placed {
    const char *id, *mesh, *cls, *text;
    double t[3];
    double rot[3];     /* rotation_deg, used when quat is all zero */
    double quat[4];
} placed;

static t2s_status write_manifest(const char *dir)
{
    static const placed objs[] = {
        {"bed", "bed.obj", "bed", "a bed with white pillows and a wool blanket", {-0.3, 0, -1.14}, {0, 0, 0}, {0}},
        {"nightstand_left", "nightstand.obj", "nightstand", "a wooden nightstand with brass handles", {-1.38, 0, -2.04}, {0, 0, 0}, {0}},
        {"nightstand_right", "nightstand.obj", "nightstand", "a wooden nightstand with brass handles", {0.78, 0, -2.04}, {0, 0, 0}, {0}},
        {"lamp", "lamp.obj", "lamp", "a table lamp with a linen shade", {0.80, 0.55, -2.07}, {0, 25, 0}, {0}},
        {"wardrobe", "wardrobe.obj", "wardrobe", "a tall wooden wardrobe", {-1.69, 0, 1.25}, {0, 90, 0}, {0}},
        {"desk", "desk.obj", "desk", "a wooden writing desk", {1.69, 0, 0.35}, {0, -90, 0}, {0}},
        /* the chair faces the desk, turned 100 degrees about y (given as a quaternion) */
        {"chair", "chair.obj", "chair", "a wooden chair with a cushioned seat", {1.18, 0, 0.38}, {0, 0, 0},
         {0, 0.766044, 0, 0.642788}},
        {"bookshelf", "bookshelf.obj", "bookshelf", "a bookshelf with colorful books", {1.15, 0, 2.09}, {0, 180, 0}, {0}},
        {"rug", "rug.obj", "rug", "a patterned wool rug", {-0.3, 0, 0.45}, {0, 0, 0}, {0}},
        {"painting", "painting.obj", "painting", "an abstract painting in a wooden frame", {-0.3, 1.55, -2.25}, {0, 0, 0}, {0}},
    };
    sbuf s = {0};
    char a[32], b[32], c[32], d[32];
    sb_printf(&s, "{\n  \"name\": \"demo-bedroom\",\n  \"scene_text\": \"a bedroom\",\n  \"up\": \"+y\",\n");
    sb_printf(&s, "  \"structure\": [\n");
    sb_printf(&s, "    {\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},\n");
    sb_printf(&s, "    {\"mesh\": \"room.obj\", \"node\": \"Ceiling\", \"class\": \"ceiling\"},\n");
    sb_printf(&s, "    {\"mesh\": \"room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\"}\n  ],\n");
    sb_printf(&s, "  \"objects\": [\n");
    size_t n = sizeof objs / sizeof objs[0];
    for (size_t i = 0; i < n; i++) {
        const placed *o = &objs[i];
        sb_printf(&s, "    {\"id\": \"%s\", \"mesh\": \"%s\", \"class\": \"%s\",\n     \"text\": \"%s\",\n", o->id, o->mesh,
                  o->cls, o->text);
        sb_printf(&s, "     \"transform\": {\"translation\": [%s, %s, %s], ", num(a, o->t[0]), num(b, o->t[1]), num(c, o->t[2]));
        if (o->quat[3] != 0)
            sb_printf(&s, "\"rotation_quat\": [%s, %s, %s, %s]}}", num(a, o->quat[0]), num(b, o->quat[1]), num(c, o->quat[2]),
                      num(d, o->quat[3]));
        else
            sb_printf(&s, "\"rotation_deg\": [%s, %s, %s]}}", num(a, o->rot[0]), num(b, o->rot[1]), num(c, o->rot[2]));
        sb_printf(&s, "%s\n", i + 1 < n ? "," : "");
    }
    sb_printf(&s, "  ]\n}\n");
    char path[4096];
    t2s_path_join(path, sizeof path, dir, "scene.json");
    t2s_status st = t2s_write_file_atomic(path, s.p, s.n);
    free(s.p);
    return st;
}

/* ---------------------------------------------------------------- main */

typedef struct job { const char *file, *title; void (*build)(builder *); } job;

int main(int argc, char **argv)
{
    if (argc > 2 || (argc == 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")))) {
        fprintf(stderr, "usage: %s [OUTDIR]   (default: %s/assets/demo)\n", argv[0], T2S_SOURCE_DIR);
        return argc > 2 ? 2 : 0;
    }
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", argc == 2 ? argv[1] : T2S_SOURCE_DIR "/assets/demo");
    if (t2s_mkdir_p(dir) != T2S_OK) {
        fprintf(stderr, "make_demo_scene: %s\n", t2s_last_error());
        return 1;
    }
    static const job jobs[] = {
        {"room.obj", "room structure (4.0 x 2.7 x 4.5 m), surfaces face into the room", build_room},
        {"bed.obj", "bed", build_bed},
        {"nightstand.obj", "nightstand", build_nightstand},
        {"lamp.obj", "table lamp", build_lamp},
        {"wardrobe.obj", "wardrobe", build_wardrobe},
        {"desk.obj", "desk", build_desk},
        {"chair.obj", "chair", build_chair},
        {"bookshelf.obj", "bookshelf with books", build_bookshelf},
        {"rug.obj", "rug", build_rug},
        {"painting.obj", "framed painting", build_painting},
    };
    t2s_rng_init(&book_rng, t2s_rng_key(DEMO_SEED, 0x424f4f4bu /* "BOOK" */, 0));
    for (size_t i = 0; i < sizeof jobs / sizeof jobs[0]; i++) {
        builder b;
        memset(&b, 0, sizeof b);
        jobs[i].build(&b);
        t2s_status st = write_obj(dir, jobs[i].file, &b, jobs[i].title);
        b_free(&b);
        if (st != T2S_OK) {
            fprintf(stderr, "make_demo_scene: %s\n", t2s_last_error());
            return 1;
        }
    }
    if (write_manifest(dir) != T2S_OK || make_target(dir) != T2S_OK) {
        fprintf(stderr, "make_demo_scene: %s\n", t2s_last_error());
        return 1;
    }
    return 0;
}

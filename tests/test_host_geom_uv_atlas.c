/* UV atlas (src/geom/uv_atlas.h): the layout check itself (accepts a clean layout, catches
 * overlap, fold-over, degenerate and out-of-range UVs); atlases of closed surfaces that are not
 * disks (cube, cylinder, cone, sphere, torus), of meshes with valid file UVs (kept) and
 * overlapping ones (regenerated), of the demo objects, the lounge furniture and the Princeton
 * chairs split by a human segmentation (thin parts, many pieces). Every atlas: valid at the
 * texture size, the texels of two charts at least the gutter apart, face order and positions
 * kept, no chart across a part, density spread and wasted share under stated bounds; the same
 * input gives the same bytes. Figures are printed. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "geom/shapes.h"
#include "geom/uv_atlas.h"
#include "io/off.h"
#include "io/scene.h"

/* Bounds the generated atlases must keep (measured 2026-12, with margin; see docs/stylize.md). */
#define MAX_SPREAD 1.35
#define MAX_WASTED 0.55

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* ---- the layout check ---- */

static t2s_mesh uv_mesh(uint32_t nv, const float *uv, uint32_t nf, const uint32_t *tri)
{
    t2s_mesh m = {0};
    m.nv = nv;
    m.nf = nf;
    m.pos = calloc(3 * nv, sizeof(float));
    m.uv = malloc(sizeof(float) * 2 * nv);
    m.tri = malloc(sizeof(uint32_t) * 3 * nf);
    assert_non_null(m.pos);
    assert_non_null(m.uv);
    assert_non_null(m.tri);
    memcpy(m.uv, uv, sizeof(float) * 2 * nv);
    memcpy(m.tri, tri, sizeof(uint32_t) * 3 * nf);
    for (uint32_t v = 0; v < nv; v++) m.pos[3 * v] = uv[2 * v], m.pos[3 * v + 1] = uv[2 * v + 1];
    return m;
}

static void test_layout_check(void **state)
{
    (void)state;
    /* a quad of two triangles meeting on the diagonal, plus a mirrored (clockwise) triangle */
    const float uv[] = {0.1f, 0.1f, 0.5f, 0.1f, 0.5f, 0.5f, 0.1f, 0.5f, 0.6f, 0.6f, 0.6f, 0.9f, 0.9f, 0.6f};
    const uint32_t good[] = {0, 1, 2, 0, 2, 3, 4, 5, 6};
    t2s_mesh m = uv_mesh(7, uv, 3, good);
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 1);
    assert_int_equal(t2s_uv_layout_valid(&m, 64), 1);
    t2s_mesh_free(&m);
    /* the second triangle folded over the first (same side of the diagonal) */
    const uint32_t fold[] = {0, 1, 2, 0, 1, 3, 4, 5, 6};
    m = uv_mesh(7, uv, 3, fold);
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    t2s_mesh_free(&m);
    /* two identical triangles (a reused texture region) */
    const uint32_t twice[] = {0, 1, 2, 2, 1, 0, 4, 5, 6};
    m = uv_mesh(7, uv, 3, twice);
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    t2s_mesh_free(&m);
    /* zero uv area */
    const float flat[] = {0.1f, 0.1f, 0.2f, 0.2f, 0.3f, 0.3f};
    const uint32_t one[] = {0, 1, 2};
    m = uv_mesh(3, flat, 1, one);
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    t2s_mesh_free(&m);
    /* out of [0,1], and not finite */
    const float out[] = {0.1f, 0.1f, 1.2f, 0.1f, 0.1f, 0.5f};
    m = uv_mesh(3, out, 1, one);
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    m.uv[2] = NAN;
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    free(m.uv);
    m.uv = NULL;
    assert_int_equal(t2s_uv_layout_valid(&m, 1024), 0);
    t2s_mesh_free(&m);
}

/* ---- checking one atlas ---- */

typedef struct figures { uint32_t charts; double spread, wasted, seconds; int from_file; } figures;

/* Texel (i, j)'s square [i, i+1] x [j, j+1] meets the counter-clockwise triangle p (texel units). */
static int square_meets(const double p[3][2], int i, int j)
{
    for (int k = 0; k < 3; k++) {
        const double *a = p[k], *b = p[(k + 1) % 3];
        double ex = b[0] - a[0], ey = b[1] - a[1];
        /* the corner where the edge function is largest */
        double x = i + (ey < 0 ? 1 : 0), y = j + (ex > 0 ? 1 : 0);
        if (ex * (y - a[1]) - ey * (x - a[0]) < 0) return 0;
    }
    return 1;
}

/* Every texel any triangle touches belongs to one chart, and no texel of another chart lies
 * within `gutter` texels (Chebyshev) of it. */
static void check_gutter(const char *name, const t2s_uv_atlas *a)
{
    const int S = (int)a->texture_size, g = (int)a->gutter_px;
    int32_t *owner = malloc(sizeof(int32_t) * S * S);
    assert_non_null(owner);
    for (int i = 0; i < S * S; i++) owner[i] = -1;
    const t2s_mesh *m = &a->mesh;
    for (uint32_t f = 0; f < m->nf; f++) {
        double p[3][2];
        for (int k = 0; k < 3; k++)
            for (int d = 0; d < 2; d++) p[k][d] = (double)m->uv[2 * m->tri[3 * f + k] + d] * S;
        double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
        if (area < 0)
            for (int d = 0; d < 2; d++) {
                double t = p[1][d];
                p[1][d] = p[2][d];
                p[2][d] = t;
            }
        int i0 = (int)floor(fmin(p[0][0], fmin(p[1][0], p[2][0]))), i1 = (int)floor(fmax(p[0][0], fmax(p[1][0], p[2][0])));
        int j0 = (int)floor(fmin(p[0][1], fmin(p[1][1], p[2][1]))), j1 = (int)floor(fmax(p[0][1], fmax(p[1][1], p[2][1])));
        for (int j = j0 < 0 ? 0 : j0; j <= j1 && j < S; j++)
            for (int i = i0 < 0 ? 0 : i0; i <= i1 && i < S; i++) {
                if (!square_meets(p, i, j)) continue;
                int32_t *o = &owner[j * S + i];
                if (*o >= 0 && *o != (int32_t)a->chart_of_face[f])
                    fail_msg("%s: texel (%d, %d) is touched by charts %d and %u", name, i, j, *o, a->chart_of_face[f]);
                *o = (int32_t)a->chart_of_face[f];
            }
    }
    for (int j = 0; j < S; j++)
        for (int i = 0; i < S; i++) {
            int32_t c = owner[j * S + i];
            if (c < 0) continue;
            for (int y = j - g < 0 ? 0 : j - g; y <= j + g && y < S; y++)
                for (int x = i - g < 0 ? 0 : i - g; x <= i + g && x < S; x++)
                    if (owner[y * S + x] >= 0 && owner[y * S + x] != c)
                        fail_msg("%s: charts %d and %d are %d texels apart at (%d, %d), gutter %d", name, c,
                                 owner[y * S + x], abs(x - i) > abs(y - j) ? abs(x - i) : abs(y - j), i, j, g);
        }
    free(owner);
}

static figures check_atlas(const char *name, const t2s_mesh *in, const uint32_t *part, const t2s_uv_atlas_opts *opts,
                           double max_spread, double max_wasted)
{
    t2s_uv_atlas a;
    double t0 = now_s();
    t2s_status st = t2s_uv_atlas_build(in, part, opts, &a);
    double secs = now_s() - t0;
    if (st != T2S_OK) fail_msg("%s: %s", name, t2s_last_error());
    const t2s_mesh *m = &a.mesh;
    assert_int_equal(m->nf, in->nf);
    assert_non_null(m->uv);
    if (!t2s_uv_layout_valid(m, a.texture_size)) fail_msg("%s: layout not valid at %u", name, a.texture_size);
    for (uint32_t f = 0; f < m->nf; f++)
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->tri[3 * f + k];
            assert_true(v < m->nv);
            if (a.vertex_of[v] != in->tri[3 * f + k])
                fail_msg("%s: face %u corner %d copies input vertex %u, not %u", name, f, k, a.vertex_of[v], in->tri[3 * f + k]);
        }
    for (uint32_t v = 0; v < m->nv; v++) {
        assert_true(a.vertex_of[v] < in->nv);
        assert_memory_equal(m->pos + 3 * v, in->pos + 3 * a.vertex_of[v], sizeof(float) * 3);
        if (in->nrm) assert_memory_equal(m->nrm + 3 * v, in->nrm + 3 * a.vertex_of[v], sizeof(float) * 3);
    }
    if (in->face_group) assert_memory_equal(m->face_group, in->face_group, sizeof(uint32_t) * in->nf);
    /* charts: in range, each inside one part */
    uint32_t *chart_part = malloc(sizeof(uint32_t) * (a.n_charts ? a.n_charts : 1));
    assert_non_null(chart_part);
    for (uint32_t c = 0; c < a.n_charts; c++) chart_part[c] = UINT32_MAX;
    for (uint32_t f = 0; f < m->nf; f++) {
        uint32_t c = a.chart_of_face[f], p = part ? part[f] : 0;
        assert_true(c < a.n_charts);
        if (chart_part[c] == UINT32_MAX) chart_part[c] = p;
        else if (chart_part[c] != p) fail_msg("%s: chart %u holds faces of parts %u and %u", name, c, chart_part[c], p);
    }
    free(chart_part);
    if (!a.from_file) check_gutter(name, &a);
    printf("%-28s faces %6u  charts %5u  spread %.3f  wasted %.3f  %.2f s%s\n", name, in->nf, a.n_charts,
           a.density_spread, a.wasted_share, secs, a.from_file ? "  (file UVs)" : "");
    fflush(stdout);
    if (!a.from_file) {
        if (!(a.density_spread <= max_spread)) fail_msg("%s: density spread %.3f > %.3f", name, a.density_spread, max_spread);
        if (!(a.wasted_share <= max_wasted)) fail_msg("%s: wasted share %.3f > %.3f", name, a.wasted_share, max_wasted);
    }
    figures fig = {a.n_charts, a.density_spread, a.wasted_share, secs, a.from_file};
    t2s_uv_atlas_free(&a);
    return fig;
}

/* ---- closed shapes ---- */

/* Closed cylinder (r0 = r1) or cone (r1 = 0: apex) around y, n segments, capped. */
static t2s_mesh lathe(uint32_t n, uint32_t rows, float r0, float r1, float height)
{
    t2s_mesh m = {0};
    uint32_t ring = n, nv = ring * (rows + 1) + 2;
    m.nv = nv;
    m.nf = 2 * n * rows + 2 * n;
    m.pos = malloc(sizeof(float) * 3 * nv);
    m.tri = malloc(sizeof(uint32_t) * 3 * m.nf);
    assert_non_null(m.pos);
    assert_non_null(m.tri);
    for (uint32_t j = 0; j <= rows; j++) {
        float t = (float)j / rows, r = r0 + (r1 - r0) * t;
        if (j == rows && r1 == 0) r = 0.02f * r0; /* nearly an apex, still a closed ring */
        for (uint32_t i = 0; i < n; i++) {
            float a = 6.2831853f * i / n;
            float *p = m.pos + 3 * (j * ring + i);
            p[0] = r * cosf(a), p[1] = height * t, p[2] = -r * sinf(a);
        }
    }
    uint32_t bottom = ring * (rows + 1), top = bottom + 1, f = 0;
    m.pos[3 * bottom] = 0, m.pos[3 * bottom + 1] = 0, m.pos[3 * bottom + 2] = 0;
    m.pos[3 * top] = 0, m.pos[3 * top + 1] = height, m.pos[3 * top + 2] = 0;
    for (uint32_t j = 0; j < rows; j++)
        for (uint32_t i = 0; i < n; i++) {
            uint32_t a = j * ring + i, b = j * ring + (i + 1) % n, c = a + ring, d = b + ring;
            uint32_t *t = m.tri + 3 * f;
            t[0] = a, t[1] = b, t[2] = d, t[3] = a, t[4] = d, t[5] = c;
            f += 2;
        }
    for (uint32_t i = 0; i < n; i++) {
        uint32_t *t = m.tri + 3 * f;
        t[0] = bottom, t[1] = (i + 1) % n, t[2] = i;
        t[3] = top, t[4] = rows * ring + i, t[5] = rows * ring + (i + 1) % n;
        f += 2;
    }
    return m;
}

static void test_closed_shapes(void **state)
{
    (void)state;
    t2s_mesh m;
    const float lo[3] = {-0.5f, 0, -0.5f}, hi[3] = {0.5f, 1, 0.5f};
    assert_int_equal(t2s_shape_box(lo, hi, 4, &m), T2S_OK);
    figures f = check_atlas("cube", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_true(f.charts >= 6); /* a closed surface is never one chart */
    t2s_mesh_free(&m);
    m = lathe(48, 8, 0.3f, 0.3f, 1.2f);
    f = check_atlas("cylinder", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_true(f.charts >= 2);
    t2s_mesh_free(&m);
    m = lathe(40, 6, 0.5f, 0.0f, 0.9f);
    check_atlas("cone", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    t2s_mesh_free(&m);
    assert_int_equal(t2s_shape_icosphere(4, &m), T2S_OK);
    f = check_atlas("sphere", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_true(f.charts >= 2);
    t2s_mesh_free(&m);
    assert_int_equal(t2s_shape_torus(64, 24, 1.0f, 0.25f, &m), T2S_OK);
    check_atlas("torus", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    /* other sizes and gutters */
    t2s_uv_atlas_opts o = {.texture_size = 512};
    check_atlas("torus 512", &m, NULL, &o, MAX_SPREAD, MAX_WASTED);
    o = (t2s_uv_atlas_opts){.texture_size = 2048, .gutter_px = 3};
    check_atlas("torus 2048 gutter 3", &m, NULL, &o, MAX_SPREAD, MAX_WASTED);
    t2s_mesh_free(&m);
}

/* ---- file UVs ---- */

static void test_file_uvs(void **state)
{
    (void)state;
    t2s_mesh m;
    assert_int_equal(t2s_shape_grid(12, 2.0f, &m), T2S_OK);
    m.uv = malloc(sizeof(float) * 2 * m.nv);
    assert_non_null(m.uv);
    for (uint32_t v = 0; v < m.nv; v++) m.uv[2 * v] = m.pos[3 * v] / 2.0f, m.uv[2 * v + 1] = m.pos[3 * v + 1] / 2.0f;
    figures f = check_atlas("grid, file UVs", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_int_equal(f.from_file, 1);
    assert_int_equal(f.charts, 1);
    assert_true(f.spread < 1.001 && f.wasted < 1e-5);
    t2s_uv_atlas_opts o = {.ignore_file_uvs = 1};
    f = check_atlas("grid, file UVs ignored", &m, NULL, &o, MAX_SPREAD, MAX_WASTED);
    assert_int_equal(f.from_file, 0);
    /* the texture repeated twice across the grid: overlapping, so regenerated */
    for (uint32_t v = 0; v < m.nv; v++) m.uv[2 * v] = fmodf(m.pos[3 * v], 1.0f) + (m.pos[3 * v] >= 2.0f ? 1.0f : 0.0f);
    f = check_atlas("grid, overlapping file UVs", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_int_equal(f.from_file, 0);
    t2s_mesh_free(&m);
}

/* ---- meshes with trouble ---- */

/* A double-sided sheet (every face also reversed on the same vertices: non-manifold edges),
 * zero-area faces (a repeated vertex; three collinear vertices), and confetti: 400 separate tiny
 * triangles beside it, each its own chart. */
static void test_messy_meshes(void **state)
{
    (void)state;
    t2s_mesh m;
    assert_int_equal(t2s_shape_grid(10, 1.0f, &m), T2S_OK);
    uint32_t nf = m.nf;
    m.tri = realloc(m.tri, sizeof(uint32_t) * 3 * (2 * nf + 2));
    assert_non_null(m.tri);
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t *t = m.tri + 3 * (nf + f);
        t[0] = m.tri[3 * f], t[1] = m.tri[3 * f + 2], t[2] = m.tri[3 * f + 1];
    }
    uint32_t *d = m.tri + 6 * nf;
    d[0] = 0, d[1] = 0, d[2] = 12; /* repeated vertex */
    d[3] = 0, d[4] = 1, d[5] = 2;  /* collinear: the grid's first row */
    m.nf = 2 * nf + 2;
    figures f = check_atlas("double-sided + degenerate", &m, NULL, NULL, MAX_SPREAD, MAX_WASTED);
    assert_true(f.charts >= 3); /* front, back, the zero-area faces */
    t2s_mesh_free(&m);

    const float lo[3] = {0, 0, 0}, hi[3] = {1, 0.02f, 1}; /* a thin slab */
    assert_int_equal(t2s_shape_box(lo, hi, 8, &m), T2S_OK);
    uint32_t base = m.nv, n = 400;
    m.pos = realloc(m.pos, sizeof(float) * 3 * (m.nv + 3 * n));
    m.tri = realloc(m.tri, sizeof(uint32_t) * 3 * (m.nf + n));
    assert_non_null(m.pos);
    assert_non_null(m.tri);
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(7, 0, 0));
    for (uint32_t i = 0; i < n; i++) {
        float c[3] = {2 + t2s_rng_uniform(&r), t2s_rng_uniform(&r), t2s_rng_uniform(&r)};
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++) m.pos[3 * (base + 3 * i + k) + a] = c[a] + 0.01f * t2s_rng_uniform(&r);
        for (int k = 0; k < 3; k++) m.tri[3 * (m.nf + i) + k] = base + 3 * i + k;
    }
    m.nv += 3 * n;
    m.nf += n;
    f = check_atlas("thin slab + confetti", &m, NULL, NULL, MAX_SPREAD, 0.9);
    assert_true(f.charts >= n + 6);
    /* parts interleaved face by face, with ids far apart: charts still never cross one */
    uint32_t *part = malloc(sizeof(uint32_t) * m.nf);
    assert_non_null(part);
    for (uint32_t i = 0; i < m.nf; i++) part[i] = i % 2 ? 4000000000u : 7u;
    f = check_atlas("checkerboard parts", &m, part, NULL, MAX_SPREAD, 0.9);
    free(part);
    t2s_mesh_free(&m);
}

/* ---- scenes and real meshes ---- */

static void check_scene(const char *path, const char *label)
{
    t2s_scene s;
    if (t2s_scene_load(path, NULL, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    for (uint32_t i = 0; i < s.n_objects; i++) {
        char name[128];
        snprintf(name, sizeof name, "%s %s", label, s.objects[i].id);
        const t2s_mesh *m = &s.objects[i].mesh;
        figures f = check_atlas(name, m, m->face_group, NULL, MAX_SPREAD, MAX_WASTED);
        if (f.from_file) { /* the generated atlas too, when the file's own layout was kept */
            snprintf(name, sizeof name, "%s %s (gen)", label, s.objects[i].id);
            t2s_uv_atlas_opts o = {.ignore_file_uvs = 1};
            check_atlas(name, m, m->face_group, &o, MAX_SPREAD, MAX_WASTED);
        }
    }
    t2s_scene_free(&s);
}

static void test_demo_objects(void **state)
{
    (void)state;
    check_scene(T2S_SOURCE_DIR "/assets/demo/scene.json", "demo");
}

static void test_lounge_objects(void **state)
{
    (void)state;
    char buf[1024];
    if (!tu_shared_data("scenes/lounge/scene.json", buf, sizeof buf)) {
        skip();
        return;
    }
    check_scene(buf, "lounge");
}

/* Princeton chairs with the first human segmentation as parts: thin legs and rails, parts
 * that are many small pieces. */
static void test_segbench_chairs(void **state)
{
    (void)state;
    char buf[1024], rel[256];
    if (!tu_shared_data("segbench/off/101.off", buf, sizeof buf)) {
        skip();
        return;
    }
    /* AddressSanitizer's build runs about 15 times slower: three of the ten chairs there */
#ifdef __SANITIZE_ADDRESS__
    const int step = 4;
    printf("segbench: chairs 101, 105, 109 only (sanitizer build)\n");
#else
    const int step = 1;
#endif
    for (int id = 101; id <= 110; id += step) {
        snprintf(rel, sizeof rel, "segbench/off/%d.off", id);
        assert_non_null(tu_shared_data(rel, buf, sizeof buf));
        t2s_mesh m;
        if (t2s_off_load(buf, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
        snprintf(rel, sizeof rel, "segbench/seg/%d/%d_0.seg", id, id);
        assert_non_null(tu_shared_data(rel, buf, sizeof buf));
        FILE *fp = fopen(buf, "r");
        assert_non_null(fp);
        uint32_t *part = malloc(sizeof(uint32_t) * m.nf);
        assert_non_null(part);
        for (uint32_t f = 0; f < m.nf; f++) assert_int_equal(fscanf(fp, "%u", &part[f]), 1);
        fclose(fp);
        char name[64];
        snprintf(name, sizeof name, "segbench %d", id);
        check_atlas(name, &m, part, NULL, MAX_SPREAD, MAX_WASTED);
        free(part);
        t2s_mesh_free(&m);
    }
}

/* ---- determinism and errors ---- */

static void test_deterministic(void **state)
{
    (void)state;
    t2s_scene s;
    if (t2s_scene_load(T2S_SOURCE_DIR "/assets/demo/scene.json", NULL, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    int i = t2s_scene_find_object(&s, "chair");
    assert_true(i >= 0);
    const t2s_mesh *m = &s.objects[i].mesh;
    t2s_uv_atlas_opts o = {.ignore_file_uvs = 1};
    t2s_uv_atlas a, b;
    assert_int_equal(t2s_uv_atlas_build(m, m->face_group, &o, &a), T2S_OK);
    assert_int_equal(t2s_uv_atlas_build(m, m->face_group, &o, &b), T2S_OK);
    assert_int_equal(a.mesh.nv, b.mesh.nv);
    assert_memory_equal(a.mesh.uv, b.mesh.uv, sizeof(float) * 2 * a.mesh.nv);
    assert_memory_equal(a.mesh.tri, b.mesh.tri, sizeof(uint32_t) * 3 * a.mesh.nf);
    assert_memory_equal(a.chart_of_face, b.chart_of_face, sizeof(uint32_t) * a.mesh.nf);
    t2s_uv_atlas_free(&a);
    t2s_uv_atlas_free(&b);
    t2s_scene_free(&s);
}

static void test_bad_options(void **state)
{
    (void)state;
    t2s_mesh m;
    assert_int_equal(t2s_shape_icosphere(1, &m), T2S_OK);
    t2s_uv_atlas a;
    t2s_uv_atlas_opts o = {.texture_size = 256};
    assert_int_equal(t2s_uv_atlas_build(&m, NULL, &o, &a), T2S_E_USAGE);
    assert_non_null(strstr(t2s_last_error(), "texture size"));
    assert_null(a.mesh.uv);
    o = (t2s_uv_atlas_opts){.texture_size = 1024, .gutter_px = 500};
    assert_int_equal(t2s_uv_atlas_build(&m, NULL, &o, &a), T2S_E_USAGE);
    m.tri[0] = m.nv; /* index out of range */
    assert_int_equal(t2s_uv_atlas_build(&m, NULL, NULL, &a), T2S_E_INPUT);
    t2s_mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layout_check),   cmocka_unit_test(test_closed_shapes),
        cmocka_unit_test(test_file_uvs),       cmocka_unit_test(test_messy_meshes),
        cmocka_unit_test(test_demo_objects),
        cmocka_unit_test(test_lounge_objects), cmocka_unit_test(test_segbench_chairs),
        cmocka_unit_test(test_deterministic),  cmocka_unit_test(test_bad_options),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* The displacement normal map of the textured export (style/services/relief.h), on a square
 * tilted in space and subdivided as the detail stage subdivides:
 *   - offsets read back from a displaced copy (signed, along the normal);
 *   - zero displacement bakes to exactly (0, 0, 1) and a ramp to the normal it tilts to,
 *     in the exporter's tangent frame (x along +u, y up the image), wherever the ramp is one
 *     plane (away from its creases), through the GPU bake of the export. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "geom/subdivide.h"
#include "io/mesh.h"
#include "render/render.h"
#include "render/uv_bake.h"
#include "style/services/relief.h"
#include "testutil.h"

/* The unit square in (s, t), uv = (s, 1 - t) (glTF: v down the image), placed in space by the
 * orthonormal axes a (along s), b (along t), at origin o, scaled to `side` metres. */
static const float A[3] = {0.6f, 0.0f, 0.8f}, B[3] = {0.0f, 1.0f, 0.0f}, O[3] = {1.0f, 0.5f, -2.0f};
static const float SIDE = 0.8f;

static void square(t2s_mesh *m)
{
    static const float st[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    static const uint32_t tri[6] = {0, 1, 2, 0, 2, 3};
    memset(m, 0, sizeof *m);
    m->nv = 4, m->nf = 2;
    m->pos = malloc(sizeof(float) * 12), m->uv = malloc(sizeof(float) * 8), m->nrm = malloc(sizeof(float) * 12);
    m->tri = malloc(sizeof tri);
    memcpy(m->tri, tri, sizeof tri);
    const float n[3] = {A[1] * B[2] - A[2] * B[1], A[2] * B[0] - A[0] * B[2], A[0] * B[1] - A[1] * B[0]};
    for (int v = 0; v < 4; v++) {
        for (int k = 0; k < 3; k++) m->pos[3 * v + k] = O[k] + SIDE * (st[v][0] * A[k] + st[v][1] * B[k]), m->nrm[3 * v + k] = n[k];
        m->uv[2 * v] = st[v][0], m->uv[2 * v + 1] = 1.0f - st[v][1];
    }
}

/* The test displacement at (s, t): zero on s, t < 0.5, a ramp along s beyond (slope GS per
 * metre), along t beyond (slope GT). */
#define GS 0.20
#define GT -0.35
static double offset_at(double s, double t) { return GS * SIDE * fmax(0, s - 0.5) + GT * SIDE * fmax(0, t - 0.5); }

static void st_of(const float *p, double *s, double *t)
{
    double d[3];
    for (int k = 0; k < 3; k++) d[k] = p[k] - O[k];
    *s = (d[0] * A[0] + d[1] * A[1] + d[2] * A[2]) / SIDE;
    *t = (d[0] * B[0] + d[1] * B[1] + d[2] * B[2]) / SIDE;
}

static void test_offsets_read_back(void **state)
{
    (void)state;
    t2s_mesh sq;
    square(&sq);
    t2s_subdiv sd;
    assert_int_equal(t2s_geom_subdivide(&sq, 500, &sd), T2S_OK);
    t2s_mesh disp;
    assert_int_equal(t2s_mesh_copy(&sd.mesh, &disp), T2S_OK);
    float *n = malloc(sizeof(float) * 3 * sd.mesh.nv), *off = malloc(sizeof(float) * sd.mesh.nv);
    t2s_mesh_vertex_normals(&sd.mesh, n);
    for (uint32_t v = 0; v < sd.mesh.nv; v++) {
        double s, t;
        st_of(sd.mesh.pos + 3 * v, &s, &t);
        for (int k = 0; k < 3; k++) disp.pos[3 * v + k] += (float)offset_at(s, t) * n[3 * v + k];
    }
    stz_relief_offsets(&sd.mesh, n, &disp, off);
    int neg = 0;
    for (uint32_t v = 0; v < sd.mesh.nv; v++) {
        double s, t;
        st_of(sd.mesh.pos + 3 * v, &s, &t);
        assert_true(fabs(off[v] - offset_at(s, t)) < 1e-6);
        neg += off[v] < -1e-3;
    }
    assert_true(neg > 0); /* the t ramp goes below the surface: the sign survives */
    free(n), free(off);
    t2s_mesh_free(&disp), t2s_subdiv_free(&sd), t2s_mesh_free(&sq);
}

static void test_zero_and_ramp(void **state)
{
    (void)state;
    t2s_mesh sq;
    square(&sq);
    t2s_subdiv sd;
    assert_int_equal(t2s_geom_subdivide(&sq, 4000, &sd), T2S_OK);
    float *off = malloc(sizeof(float) * sd.mesh.nv);
    for (uint32_t v = 0; v < sd.mesh.nv; v++) {
        double s, t;
        st_of(sd.mesh.pos + 3 * v, &s, &t);
        off[v] = (float)offset_at(s, t);
    }
    /* the soup the export bakes: every small triangle with its own corners */
    const uint32_t nf = sd.mesh.nf;
    t2s_mesh soup = {.nv = 3 * nf, .nf = nf};
    soup.pos = malloc(sizeof(float) * 9 * nf), soup.uv = malloc(sizeof(float) * 6 * nf);
    soup.tri = malloc(sizeof(uint32_t) * 3 * nf), soup.col = malloc(sizeof(float) * 12 * nf);
    for (uint32_t t = 0; t < nf; t++)
        for (int k = 0; k < 3; k++) {
            const uint32_t v = sd.mesh.tri[3 * t + k], w = 3 * t + (uint32_t)k;
            memcpy(soup.pos + 3 * w, sd.mesh.pos + 3 * v, 12);
            memcpy(soup.uv + 2 * w, sd.mesh.uv + 2 * v, 8);
            soup.tri[w] = w;
        }
    assert_int_equal(stz_relief_corner_normals(&sq, &sd.mesh, sd.face_map, off, soup.col), T2S_OK);
    const uint32_t size = 128;
    t2s_image img;
    assert_int_equal(t2s_uv_bake_colors(tu_gpu, &soup, size, 4, &img, NULL), T2S_OK);
    /* texel (x, y) at uv ((x+.5)/size, (y+.5)/size): s = u, t = 1 - v */
    const double ls = sqrt(GS * GS + 1), lt = sqrt(GT * GT + 1), lst = sqrt(GS * GS + GT * GT + 1);
    uint32_t checked[4] = {0};
    double worst = 0;
    for (uint32_t y = 0; y < size; y++)
        for (uint32_t x = 0; x < size; x++) {
            const double s = (x + 0.5) / size, t = 1.0 - (y + 0.5) / size;
            if (fabs(s - 0.5) < 0.1 || fabs(t - 0.5) < 0.1 || s < 0.05 || s > 0.95 || t < 0.05 || t > 0.95) continue;
            const int q = (s > 0.5) + 2 * (t > 0.5);
            /* tangent frame: +x along +u = +s, +y up the image = +t; n = normalize(-grad d, 1) */
            const double want[4][3] = {{0, 0, 1}, {-GS / ls, 0, 1 / ls}, {0, -GT / lt, 1 / lt}, {-GS / lst, -GT / lst, 1 / lst}};
            const float *px = img.px + 4 * ((size_t)y * size + x);
            for (int k = 0; k < 3; k++) {
                const double got = 2.0 * px[k] - 1.0, e = fabs(got - want[q][k]);
                if (e > worst) worst = e;
                if (q == 0) assert_true(e < 1e-6); /* no displacement: exactly flat before quantisation */
                else if (e > 1e-3) fail_msg("texel (%u, %u), quadrant %d: n[%d] %.5f, want %.5f", x, y, q, k, got, want[q][k]);
            }
            checked[q]++;
        }
    printf("relief normals: %u/%u/%u/%u texels checked per quadrant, worst component error %.2e\n", checked[0], checked[1],
           checked[2], checked[3], worst);
    for (int q = 0; q < 4; q++) assert_true(checked[q] > 500);
    /* quantised as the export writes it: the flat quadrant is 128, 128, 255 */
    void *png;
    size_t png_size;
    img.srgb = 1;
    assert_int_equal(t2s_image_encode_png(&img, 0, &png, &png_size), T2S_OK);
    t2s_image back;
    assert_int_equal(t2s_image_load_memory(png, png_size, "normal map", &back), T2S_OK);
    const float *flat = back.px + 4 * ((size_t)(size * 3 / 4) * size + size / 4);
    assert_true(fabsf(flat[0] - 128.0f / 255) < 1e-4f && fabsf(flat[1] - 128.0f / 255) < 1e-4f && fabsf(flat[2] - 1.0f) < 1e-4f);
    free(png);
    t2s_image_free(&back), t2s_image_free(&img);
    t2s_mesh_free(&soup), free(off), t2s_subdiv_free(&sd), t2s_mesh_free(&sq);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_offsets_read_back),
        cmocka_unit_test(test_zero_and_ramp),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

/* Cleanup (welding seams, duplicates, degenerate and flipped faces, components, face maps),
 * subdivision (longest edges first, shape kept, face map), OFF read/write and its errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "geom/clean.h"
#include "geom/edges.h"
#include "geom/shapes.h"
#include "geom/subdivide.h"
#include "io/off.h"

/* Unshare every vertex (a "triangle soup" with seams everywhere), flip every third face,
 * duplicate face 5 (reversed) and add a degenerate face. */
static void make_soup(const t2s_mesh *m, t2s_mesh *s)
{
    memset(s, 0, sizeof *s);
    s->nf = m->nf + 2;
    s->nv = 3 * s->nf;
    s->pos = malloc(sizeof(float) * 3 * s->nv);
    s->tri = malloc(sizeof(uint32_t) * 3 * s->nf);
    for (uint32_t f = 0; f < s->nf; f++) {
        uint32_t src = f < m->nf ? f : 5;
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->tri[3 * src + k];
            float *p = s->pos + 3 * (3 * f + k);
            memcpy(p, m->pos + 3 * v, sizeof(float) * 3);
            p[0] += 1e-8f * (float)((f * 3 + k) % 5); /* seams that are not bit-exact */
            s->tri[3 * f + k] = 3 * f + k;
        }
        if (f % 3 == 1 || f == m->nf) { uint32_t t = s->tri[3 * f + 1]; s->tri[3 * f + 1] = s->tri[3 * f + 2]; s->tri[3 * f + 2] = t; }
    }
    /* last face degenerate: all three corners at one point */
    uint32_t f = s->nf - 1;
    for (int k = 0; k < 3; k++) memcpy(s->pos + 3 * (3 * f + k), m->pos, sizeof(float) * 3);
}

static double signed_volume(const t2s_mesh *m)
{
    double v = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1], *c = m->pos + 3 * m->tri[3 * f + 2];
        v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
    }
    return v;
}

static void test_clean_soup(void **state)
{
    (void)state;
    t2s_mesh sphere, soup;
    assert_int_equal(t2s_shape_icosphere(3, &sphere), T2S_OK);
    make_soup(&sphere, &soup);
    t2s_clean c;
    assert_int_equal(t2s_geom_clean(&soup, NULL, &c), T2S_OK);
    assert_int_equal(c.mesh.nv, sphere.nv);
    assert_int_equal(c.mesh.nf, sphere.nf);
    assert_int_equal(c.stats.duplicate_faces, 1);
    assert_int_equal(c.stats.degenerate_faces, 1);
    assert_int_equal(c.stats.components, 1);
    assert_int_equal(c.stats.boundary_edges, 0);
    assert_int_equal(c.stats.nonmanifold_edges, 0);
    assert_int_equal(c.stats.orientation_conflicts, 0);
    assert_true(c.stats.flipped_faces > 0);
    /* consistently outward: volume of the unit icosphere, positive */
    double vol = signed_volume(&c.mesh);
    assert_true(vol > 4.0 && vol < 4.2);
    /* maps: kept faces in input order, duplicate -> original, degenerate -> none */
    for (uint32_t f = 0; f < c.mesh.nf; f++) {
        assert_int_equal(c.face_map[f], f);
        assert_int_equal(c.input_face[f], f);
    }
    assert_int_equal(c.input_face[sphere.nf], 5);
    assert_int_equal(c.input_face[sphere.nf + 1], T2S_NONE);
    uint32_t lab[2000], out[2000];
    for (uint32_t f = 0; f < c.mesh.nf; f++) lab[f] = f;
    t2s_clean_labels_to_input(&c, &soup, lab, 999, out);
    assert_int_equal(out[sphere.nf], 5);
    assert_true(out[sphere.nf + 1] != 999); /* degenerate face takes a neighbour's label */
    t2s_clean_free(&c);
    /* two separate spheres: two components */
    t2s_mesh two;
    t2s_mesh_copy(&sphere, &two);
    t2s_mesh b;
    t2s_mesh_copy(&sphere, &b);
    for (uint32_t i = 0; i < b.nv; i++) b.pos[3 * i] += 3;
    t2s_shape_append(&two, &b);
    assert_int_equal(t2s_geom_clean(&two, NULL, &c), T2S_OK);
    assert_int_equal(c.stats.components, 2);
    assert_int_equal(c.component[0], 0);
    assert_int_equal(c.component[c.mesh.nf - 1], 1);
    t2s_clean_free(&c);
    t2s_mesh_free(&two); t2s_mesh_free(&b); t2s_mesh_free(&sphere); t2s_mesh_free(&soup);
}

static void test_subdivide(void **state)
{
    (void)state;
    /* a box with 2 triangles per side (a table top), plus one small fine sphere far away */
    float lo[3] = { 0, 0, 0 }, hi[3] = { 2, 1, 0.1f };
    t2s_mesh box;
    assert_int_equal(t2s_shape_box(lo, hi, 1, &box), T2S_OK);
    assert_int_equal(box.nf, 12);
    double vol0 = signed_volume(&box);
    t2s_subdiv s;
    assert_int_equal(t2s_geom_subdivide(&box, 5000, &s), T2S_OK);
    assert_true(s.mesh.nf >= 5000 && s.mesh.nf < 5100);
    printf("subdivided 12 -> %u faces, %u vertices, longest edge %.3f -> %.3f\n", s.mesh.nf, s.mesh.nv, s.max_edge_before,
           s.max_edge_after);
    assert_true(s.max_edge_after < 0.1f * s.max_edge_before);
    assert_float_equal(signed_volume(&s.mesh), vol0, 1e-4); /* shape unchanged */
    /* every new face lies inside its input face's plane and inside the box */
    for (uint32_t f = 0; f < s.mesh.nf; f++) {
        uint32_t g = s.face_map[f];
        assert_true(g < 12);
        const float *a = box.pos + 3 * box.tri[3 * g], *b = box.pos + 3 * box.tri[3 * g + 1], *c = box.pos + 3 * box.tri[3 * g + 2];
        double n[3] = { (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                        (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) };
        for (int k = 0; k < 3; k++) {
            const float *p = s.mesh.pos + 3 * s.mesh.tri[3 * f + k];
            double dist = (p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1] + (p[2] - a[2]) * n[2];
            assert_true(fabs(dist) < 1e-5);
        }
    }
    /* still watertight and consistently oriented */
    t2s_edges E;
    assert_int_equal(t2s_edges_build(s.mesh.tri, s.mesh.nf, &E), T2S_OK);
    for (uint32_t e = 0; e < E.n; e++) {
        assert_int_equal(E.off[e + 1] - E.off[e], 2);
        int d0 = t2s_tri_edge_dir(s.mesh.tri + 3 * E.face[E.off[e]], E.v[2 * e], E.v[2 * e + 1]);
        int d1 = t2s_tri_edge_dir(s.mesh.tri + 3 * E.face[E.off[e] + 1], E.v[2 * e], E.v[2 * e + 1]);
        assert_int_equal(d0, -d1);
    }
    t2s_edges_free(&E);
    t2s_subdiv_free(&s);
    t2s_mesh_free(&box);
}

static void test_off_io(void **state)
{
    (void)state;
    char dir[512], path[600];
    tu_tmpdir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/quad.off", dir);
    tu_write_text(path, "# a comment\nCOFF\n4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 128\n"
                     "0 1 0 255 255 255 255 # trailing\n4 0 1 2 3\n");
    t2s_mesh m;
    assert_int_equal(t2s_off_load(path, &m), T2S_OK);
    assert_int_equal(m.nv, 4);
    assert_int_equal(m.nf, 2); /* quad fan-triangulated */
    assert_non_null(m.col);
    assert_float_equal(m.col[0], 1.0f, 1e-6);
    assert_float_equal(m.col[4 * 2 + 3], 128 / 255.0f, 1e-6);
    assert_int_equal(m.face_group[1], 0);
    snprintf(path, sizeof path, "%s/out.off", dir);
    assert_int_equal(t2s_off_write(path, &m), T2S_OK);
    t2s_mesh r;
    assert_int_equal(t2s_off_load(path, &r), T2S_OK);
    assert_int_equal(r.nf, 2);
    assert_memory_equal(r.tri, m.tri, sizeof(uint32_t) * 6);
    for (int i = 0; i < 12; i++) assert_float_equal(r.pos[i], m.pos[i], 1e-6);
    for (int i = 0; i < 16; i++) assert_float_equal(r.col[i], m.col[i], 2e-3);
    t2s_mesh_free(&r);
    t2s_mesh_free(&m);
    /* errors name the file and the line */
    snprintf(path, sizeof path, "%s/bad.off", dir);
    tu_write_text(path, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    assert_int_equal(t2s_off_load(path, &m), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "bad.off:6"));
    assert_non_null(strstr(t2s_last_error(), "vertex 7"));
    tu_write_text(path, "OFF\n3 1 0\n0 0 0\n1 0\n");
    assert_int_equal(t2s_off_load(path, &m), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "bad.off:4"));
    tu_write_text(path, "PLY\n");
    assert_int_equal(t2s_off_load(path, &m), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "not an OFF file"));
    tu_write_text(path, "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    assert_int_equal(t2s_off_load(path, &m), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "ends after 1 of 2 faces"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_soup),
        cmocka_unit_test(test_subdivide),
        cmocka_unit_test(test_off_io),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* OBJ through tinyobjloader and the t2s_mesh_load dispatch: groups -> face_group in file
 * order, polygons fan-triangulated in order, attribute splitting, colours, bad input. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/mesh.h"
#include "io/obj.h"

static char g_dir[512];
static int setup(void **state) { tu_tmpdir(g_dir, sizeof g_dir); return 0; }
static int teardown(void **state)
{
    tu_rmtree(g_dir);
    return 0;
}

static const char *put(const char *name, const char *text)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    assert_int_equal(t2s_write_file_atomic(path, text, strlen(text)), T2S_OK);
    return path;
}

static void test_groups_and_order(void **state)
{
    const char *p = put("two.obj",
                        "# two groups\n"
                        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
                        "g seat\nf 1 2 3 4\n"
                        "g back\nf 1 2 5\nf 2 3 5\n");
    t2s_mesh m;
    if (t2s_mesh_load(p, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(m.nv, 5);  /* positions only: file numbering kept */
    assert_int_equal(m.nf, 4);
    /* tinyobjloader splits the quad along its 1-3 diagonal; polygons stay in file order */
    const uint32_t tri[12] = {0, 1, 3, 1, 2, 3, 0, 1, 4, 1, 2, 4};
    assert_memory_equal(m.tri, tri, sizeof tri);
    assert_int_equal(m.face_group[0], m.face_group[1]);
    assert_int_equal(m.face_group[2], m.face_group[3]);
    assert_true(m.face_group[2] > m.face_group[0]);
    assert_null(m.nrm);
    assert_null(m.col);
    t2s_mesh_free(&m);
}

static void test_attributes_and_colours(void **state)
{
    const char *p = put("attr.obj",
                        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 0.5 0.5 0.5\n"
                        "vn 0 0 1\nvn 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                        "o quad\nf 1/1/1 2/2/1 3/3/1\nf 1/1/2 3/3/2 4/4/2\n");
    t2s_mesh m;
    if (t2s_obj_load(p, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(m.nf, 2);
    assert_int_equal(m.nv, 6);  /* six distinct (v, vt, vn) corners */
    assert_non_null(m.nrm);
    assert_non_null(m.uv);
    assert_non_null(m.col);
    /* corner 0 of face 1 is position 1 with normal -z */
    uint32_t v = m.tri[3];
    assert_true(m.pos[3 * v] == 0 && m.pos[3 * v + 1] == 0 && m.nrm[3 * v + 2] == -1);
    /* colours are taken as sRGB and stored linear */
    v = m.tri[5];
    assert_true(fabs(m.col[4 * v] - 0.214041140) < 1e-6);
    t2s_mesh_free(&m);
}

static void expect_bad(const char *path, const char *needle)
{
    t2s_mesh m;
    t2s_status s = t2s_mesh_load(path, &m);
    assert_int_equal(s, T2S_E_INPUT);
    const char *e = t2s_last_error();
    if (!strstr(e, path) || !strstr(e, needle) || strchr(e, '\n')) fail_msg("bad error line: %s (want %s)", e, needle);
    assert_null(m.pos);
    assert_null(m.tri);
}

static void test_bad_obj(void **state)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/missing.obj", g_dir);
    expect_bad(path, "cannot open");
    expect_bad(put("noface.obj", "v 0 0 0\nv 1 0 0\n"), "no faces");
    expect_bad(put("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "out of range");
    snprintf(path, sizeof path, "%s/thing.stl", g_dir);
    expect_bad(put("thing.stl", "solid x\n"), "unknown mesh format");
}

/* tinyobjloader reads "nan", "inf" and any other word as 0: the loader reads the vertex lines'
 * numbers itself and names the line */
static void test_non_finite_vertices(void **state)
{
    const char *tri = "f 1 2 3\n";
    char text[256];
    snprintf(text, sizeof text, "v 0 0 0\nv 1 0 0\nv nan 1 0\n%s", tri);
    expect_bad(put("nan.obj", text), ".obj:3: vertex position 'nan' is not a finite number");
    snprintf(text, sizeof text, "# a comment\nv 0 0 0\n\tv 1 -inf 0\r\nv 0 1 0\n%s", tri);
    expect_bad(put("inf.obj", text), ".obj:3: vertex position '-inf' is not a finite number");
    snprintf(text, sizeof text, "v 0 0 0\nv 1 0 0\nv 0 1 1e999\n%s", tri);
    expect_bad(put("big.obj", text), ".obj:3: vertex position '1e999'");
    snprintf(text, sizeof text, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 NaN\n%s", tri);
    expect_bad(put("nrm.obj", text), ".obj:4: vertex normal 'NaN'");
    snprintf(text, sizeof text, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 zero\n%s", tri);
    expect_bad(put("word.obj", text), ".obj:4: vertex texture coordinate 'zero'");
    snprintf(text, sizeof text, "v 0 0 0\nv 0x1p0 0 0\nv 0 1 0\n%s", tri);
    expect_bad(put("hex.obj", text), ".obj:2: vertex position '0x1p0'");
    /* exponents, signs, vertex colours, a trailing comment, other v-words: all still read */
    const char *p = put("fine.obj", "v 0 0 0 0.5 0.5 0.5\nv 1.5E+0 -0 +0\nv 0 1e-3 0. # up\nvp 0.5\n"
                                    "vertex_thing nan\nf 1 2 3\n");
    t2s_mesh m;
    if (t2s_mesh_load(p, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_true(m.pos[3] == 1.5f && fabsf(m.pos[7] - 1e-3f) < 1e-9f);
    t2s_mesh_free(&m);
}

static void test_off_dispatch(void **state)
{
    const char *q = put("tri.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
    t2s_mesh m;
    if (t2s_mesh_load(q, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(m.nv, 4);
    assert_int_equal(m.nf, 2);
    t2s_mesh_free(&m);
    /* counts the file cannot hold are refused before anything is allocated for them (a header
     * claiming a billion faces asked for 13 GB) */
    expect_bad(put("faces.off", "OFF\n3 1111111111 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "1111111111 faces");
    expect_bad(put("verts.off", "OFF\n1111111111 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "1111111111 vertices");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_groups_and_order),
        cmocka_unit_test(test_attributes_and_colours),
        cmocka_unit_test(test_bad_obj),
        cmocka_unit_test(test_non_finite_vertices),
        cmocka_unit_test(test_off_dispatch),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

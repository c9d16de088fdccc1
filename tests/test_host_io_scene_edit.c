/* Scene edits without a device (src/io/scene_edit.h, t2s_scene_apply_edit): the anchor, a move
 * (one float add per coordinate), a turn about the anchor (exact at 90°, front and transform
 * turned with the mesh), duplicate and remove, the file frame of "+z" manifests, the JSON form of
 * edits, and bad edits that change nothing. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/scene_edit.h"
#include "style/edit.h"

static char tmp[4096];

/* A 1 × 2 × 0.5 box standing on y = 0 around the origin, in two groups. */
static const char *BOX_OBJ =
    "v -0.5 0 -0.25\nv 0.5 0 -0.25\nv 0.5 0 0.25\nv -0.5 0 0.25\n"
    "v -0.5 2 -0.25\nv 0.5 2 -0.25\nv 0.5 2 0.25\nv -0.5 2 0.25\n"
    "g bottom\nf 1 2 3\nf 1 3 4\n"
    "g top\nf 5 7 6\nf 5 8 7\n";

static void load(const char *up, t2s_scene *s)
{
    char p[4200], obj[4200], json[2048];
    snprintf(obj, sizeof obj, "%s/box.obj", tmp);
    tu_write_text(obj, BOX_OBJ);
    snprintf(json, sizeof json,
             "{\"up\": \"%s\", \"objects\": ["
             "{\"id\": \"a\", \"mesh\": \"box.obj\", \"class\": \"box\", \"transform\": {\"translation\": [1, 0, -1]}},"
             "{\"id\": \"b\", \"mesh\": \"box.obj\", \"class\": \"box\", \"text\": \"a tall box\"},"
             "{\"id\": \"c\", \"mesh\": \"box.obj\", \"class\": \"box\", \"transform\": {\"translation\": [-2, 0, 0]}}]}",
             up);
    snprintf(p, sizeof p, "%s/scene.json", tmp);
    tu_write_text(p, json);
    if (t2s_scene_load(p, NULL, s) != T2S_OK) fail_msg("load: %s", t2s_last_error());
}

static t2s_edit edit_of(t2s_edit_op op, const char *id)
{
    t2s_edit e;
    memset(&e, 0, sizeof e);
    e.op = op;
    snprintf(e.id, sizeof e.id, "%s", id);
    return e;
}

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(tmp, sizeof tmp);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tu_rmtree(tmp);
}

static void test_anchor_and_move(void **state)
{
    (void)state;
    t2s_scene s;
    load("+y", &s);
    float a[3];
    t2s_scene_object_anchor(&s.objects[0], a);
    assert_true(a[0] == 1 && a[1] == 0 && a[2] == -1);
    t2s_mesh before;
    assert_int_equal(t2s_mesh_copy(&s.objects[0].mesh, &before), T2S_OK);
    t2s_edit e = edit_of(T2S_EDIT_MOVE, "a");
    e.xyz[0] = 2.5f, e.xyz[1] = 0.75f, e.xyz[2] = 3;
    t2s_placement p;
    assert_int_equal(t2s_scene_apply_edit(&s, &e, &p), T2S_OK);
    for (uint32_t v = 0; v < before.nv; v++)
        for (int k = 0; k < 3; k++) /* one float add: bit-exact */
            assert_true(s.objects[0].mesh.pos[3 * v + k] == before.pos[3 * v + k] + (e.xyz[k] - a[k]));
    t2s_scene_object_anchor(&s.objects[0], a);
    assert_true(fabsf(a[0] - 2.5f) < 1e-6f && fabsf(a[1] - 0.75f) < 1e-6f && fabsf(a[2] - 3) < 1e-6f);
    /* the transform still maps the file's box onto the mesh */
    const float *M = s.objects[0].transform;
    assert_true(fabsf(M[12] - 2.5f) < 1e-6f && fabsf(M[13] - 0.75f) < 1e-6f && fabsf(M[14] - 3) < 1e-6f);
    /* the other objects are untouched, faces and groups too */
    assert_int_equal(s.objects[0].mesh.nf, before.nf);
    assert_memory_equal(s.objects[0].mesh.face_group, before.face_group, sizeof(uint32_t) * before.nf);
    t2s_mesh_free(&before);
    t2s_scene_free(&s);
}

static void test_rotate_about_the_anchor(void **state)
{
    (void)state;
    t2s_scene s;
    load("+y", &s);
    t2s_edit e = edit_of(T2S_EDIT_ROTATE, "a");
    e.yaw_deg = 90;
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    float lo[3], hi[3];
    t2s_mesh_bounds(&s.objects[0].mesh, lo, hi);
    /* the box's 1 m along x now runs along z, about the same anchor (1, 0, -1), exactly */
    assert_true(lo[0] == 0.75f && hi[0] == 1.25f && lo[2] == -1.5f && hi[2] == -0.5f && lo[1] == 0 && hi[1] == 2);
    /* +z turns into +x (as rotation_deg [0, 90, 0]) */
    const float *f = s.objects[0].front;
    assert_true(fabsf(f[0] - 1) < 1e-6f && fabsf(f[2]) < 1e-6f);
    /* the transform turns too: the file's +x axis is now -z */
    const float *M = s.objects[0].transform;
    assert_true(fabsf(M[0]) < 1e-6f && fabsf(M[2] + 1) < 1e-6f);
    assert_true(fabsf(M[12] - 1) < 1e-6f && fabsf(M[14] + 1) < 1e-6f);
    /* any angle: the anchor stays on the vertical through it */
    float before[3], after[3];
    t2s_scene_object_anchor(&s.objects[1], before);
    e = edit_of(T2S_EDIT_ROTATE, "b");
    e.yaw_deg = 33;
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    float lo2[3], hi2[3];
    t2s_mesh_bounds(&s.objects[1].mesh, lo2, hi2);
    after[0] = 0.5f * (lo2[0] + hi2[0]), after[2] = 0.5f * (lo2[2] + hi2[2]);
    assert_true(fabsf(after[0] - before[0]) < 1e-5f && fabsf(after[2] - before[2]) < 1e-5f);
    t2s_scene_free(&s);
}

static void test_duplicate_remove_restyle(void **state)
{
    (void)state;
    t2s_scene s;
    load("+y", &s);
    t2s_edit e = edit_of(T2S_EDIT_DUPLICATE, "b");
    snprintf(e.new_id, sizeof e.new_id, "b2");
    e.xyz[0] = 0, e.xyz[1] = 0, e.xyz[2] = 2;
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    assert_int_equal(s.n_objects, 4);
    const t2s_scene_object *b = &s.objects[1], *d = &s.objects[3];
    assert_string_equal(d->id, "b2");
    assert_string_equal(d->text, "a tall box");
    assert_int_equal(d->n_parts, b->n_parts);
    assert_string_equal(d->part_names[1], b->part_names[1]);
    for (uint32_t v = 0; v < b->mesh.nv; v++) {
        assert_true(d->mesh.pos[3 * v] == b->mesh.pos[3 * v]);
        assert_true(d->mesh.pos[3 * v + 2] == b->mesh.pos[3 * v + 2] + 2);
    }
    e = edit_of(T2S_EDIT_REMOVE, "a");
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    assert_int_equal(s.n_objects, 3);
    assert_int_equal(t2s_scene_find_object(&s, "a"), -1);
    assert_string_equal(s.objects[0].id, "b");
    assert_string_equal(s.objects[1].id, "c");
    assert_string_equal(s.objects[2].id, "b2");
    e = edit_of(T2S_EDIT_RESTYLE, "c");
    snprintf(e.text, sizeof e.text, "a red box");
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    assert_string_equal(s.objects[1].text, "a red box");
    t2s_scene_free(&s);
}

static void test_bad_edits_change_nothing(void **state)
{
    (void)state;
    t2s_scene s;
    load("+y", &s);
    t2s_mesh before;
    assert_int_equal(t2s_mesh_copy(&s.objects[0].mesh, &before), T2S_OK);
    struct {
        t2s_edit e;
        const char *says;
    } cases[4];
    cases[0].e = edit_of(T2S_EDIT_MOVE, "sofa"), cases[0].says = "no object 'sofa' in the scene (objects: a, b, c)";
    cases[1].e = edit_of(T2S_EDIT_DUPLICATE, "a"), cases[1].says = "the id 'b' is already taken";
    snprintf(cases[1].e.new_id, sizeof cases[1].e.new_id, "b");
    cases[2].e = edit_of(T2S_EDIT_DUPLICATE, "a"), cases[2].says = "has a '/'";
    snprintf(cases[2].e.new_id, sizeof cases[2].e.new_id, "x/y");
    cases[3].e = edit_of(T2S_EDIT_DUPLICATE, "a"), cases[3].says = "starts with '.'";
    snprintf(cases[3].e.new_id, sizeof cases[3].e.new_id, "..");
    for (int i = 0; i < 4; i++) {
        assert_int_equal(t2s_scene_apply_edit(&s, &cases[i].e, NULL), T2S_E_INPUT);
        if (!strstr(t2s_last_error(), cases[i].says)) fail_msg("'%s' does not say '%s'", t2s_last_error(), cases[i].says);
        assert_int_equal(s.n_objects, 3);
        assert_memory_equal(s.objects[0].mesh.pos, before.pos, sizeof(float) * 3 * before.nv);
    }
    t2s_mesh_free(&before);
    t2s_scene_free(&s);
}

static void test_up_z_file_frame(void **state)
{
    (void)state;
    t2s_scene s;
    load("+z", &s);
    /* file (x, y, z) is (x, z, -y) inside: a move to file (1, 2, 0.5) puts the anchor at (1, 0.5, -2) */
    t2s_edit e = edit_of(T2S_EDIT_MOVE, "b");
    e.xyz[0] = 1, e.xyz[1] = 2, e.xyz[2] = 0.5f;
    assert_int_equal(t2s_scene_apply_edit(&s, &e, NULL), T2S_OK);
    float a[3], f[3];
    t2s_scene_object_anchor(&s.objects[1], a);
    assert_true(fabsf(a[0] - 1) < 1e-6f && fabsf(a[1] - 0.5f) < 1e-6f && fabsf(a[2] + 2) < 1e-6f);
    t2s_scene_point_to_file(&s, a, f);
    assert_true(fabsf(f[0] - 1) < 1e-6f && fabsf(f[1] - 2) < 1e-6f && fabsf(f[2] - 0.5f) < 1e-6f);
    t2s_scene_free(&s);
}

static void test_json_round_trip(void **state)
{
    (void)state;
    t2s_edit in[5];
    in[0] = edit_of(T2S_EDIT_MOVE, "bed"), in[0].xyz[0] = 0.1f, in[0].xyz[1] = -2, in[0].xyz[2] = 1e-7f;
    in[1] = edit_of(T2S_EDIT_ROTATE, "bed"), in[1].yaw_deg = 33.3f;
    in[2] = edit_of(T2S_EDIT_REMOVE, "lamp");
    in[3] = edit_of(T2S_EDIT_DUPLICATE, "chair"), in[3].xyz[0] = 1.0f / 3;
    snprintf(in[3].new_id, sizeof in[3].new_id, "chair 2");
    in[4] = edit_of(T2S_EDIT_RESTYLE, "rug");
    snprintf(in[4].text, sizeof in[4].text, "a \"persian\" rug");
    for (int i = 0; i < 5; i++) {
        cJSON *j = t2s_edit_to_json(&in[i]);
        char *text = cJSON_PrintUnformatted(j);
        cJSON *back = cJSON_Parse(text);
        t2s_edit out;
        assert_int_equal(t2s_edit_from_json(back, "log", &out), T2S_OK);
        assert_memory_equal(&out, &in[i], sizeof out); /* the floats to the bit */
        free(text);
        cJSON_Delete(j), cJSON_Delete(back);
    }
    const char *bad[] = {"{\"op\": \"fly\", \"id\": \"a\"}", "{\"op\": \"move\", \"id\": \"a\", \"to\": [1, 2]}",
                         "{\"op\": \"rotate\", \"id\": \"a\"}", "{\"op\": \"move\", \"to\": [1, 2, 3]}"};
    for (int i = 0; i < 4; i++) {
        cJSON *j = cJSON_Parse(bad[i]);
        t2s_edit out;
        assert_int_equal(t2s_edit_from_json(j, "log", &out), T2S_E_INPUT);
        assert_non_null(strstr(t2s_last_error(), "log: "));
        cJSON_Delete(j);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_anchor_and_move),          cmocka_unit_test(test_rotate_about_the_anchor),
        cmocka_unit_test(test_duplicate_remove_restyle), cmocka_unit_test(test_bad_edits_change_nothing),
        cmocka_unit_test(test_up_z_file_frame),          cmocka_unit_test(test_json_round_trip),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

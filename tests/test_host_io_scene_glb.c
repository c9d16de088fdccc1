/* Scenes from glTF: a single labeled .glb (extras t2s_class / t2s_text / t2s_structure, written
 * with io/export.h), unlabeled nodes skipped or labeled from their names, and manifests that
 * select glTF nodes by glob. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/export.h"
#include "io/scene.h"

static char tmp[4096];

static const char *at(const char *name)
{
    static char p[4][4200];
    static int k;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", tmp, name);
    return p[k];
}

/* closed tetrahedron, wound outwards */
static float TET_POS[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
static uint32_t TET_TRI[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
static float QUAD_POS[] = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1};
static uint32_t QUAD_TRI[] = {0, 3, 2, 0, 2, 1};

static t2s_mesh tet(void) { return (t2s_mesh){.nv = 4, .nf = 4, .pos = TET_POS, .tri = TET_TRI}; }
static t2s_mesh quad(void) { return (t2s_mesh){.nv = 4, .nf = 2, .pos = QUAD_POS, .tri = QUAD_TRI}; }

/* translate (1, 0, 0) · rotate 90° about +y, column-major */
static const float BED_M[16] = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1};

static void write_labeled(const char *file, const char *floor_label)
{
    t2s_mesh T = tet(), Q = quad();
    t2s_export_node n[] = {
        {.name = "Room", .parent = -1, .material = -1},
        {.name = "Floor", .parent = 0, .mesh = &Q, .material = -1, .t2s_structure = floor_label},
        {.name = "Wall_A", .parent = 0, .mesh = &Q, .material = -1, .t2s_structure = "wall"},
        {.name = "Bed", .parent = -1, .matrix = BED_M, .material = -1, .t2s_class = "bed",
         .t2s_text = "a bed with white pillows"},
        {.name = "frame", .parent = 3, .mesh = &T, .material = 0},
        {.name = "mattress", .parent = 3, .mesh = &T, .material = 1},
        {.name = "Lamp", .parent = 3, .mesh = &T, .material = -1, .t2s_class = "lamp"},
        {.name = "Plant.001", .parent = -1, .mesh = &T, .material = -1},
        {.name = "Wall_B", .parent = 0, .mesh = &Q, .material = -1},
    };
    /* the parts' glTF material names reach t2s_scene_object.part_materials */
    const t2s_export_material mats[] = {{.name = "Oak_Varnished", .base_color = {1, 1, 1, 1}},
                                        {.name = "Linen", .base_color = {1, 1, 1, 1}}};
    if (t2s_export_glb(at(file), n, sizeof n / sizeof n[0], mats, 2, NULL) != T2S_OK) fail_msg("%s", t2s_last_error());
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

static int has_vertex(const t2s_mesh *m, float x, float y, float z)
{
    for (uint32_t i = 0; i < m->nv; i++)
        if (fabsf(m->pos[3 * i] - x) < 1e-5f && fabsf(m->pos[3 * i + 1] - y) < 1e-5f && fabsf(m->pos[3 * i + 2] - z) < 1e-5f)
            return 1;
    return 0;
}

static void test_labeled(void **state)
{
    (void)state;
    write_labeled("scene.glb", "floor");
    t2s_scene s;
    if (t2s_scene_load(at("scene.glb"), NULL, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_string_equal(s.name, "scene");
    assert_string_equal(s.scene_text, "a bedroom");
    /* Plant.001 and Wall_B are unlabeled: skipped (with a warning) */
    assert_int_equal(s.n_structure, 2);
    assert_string_equal(s.structure[0].name, "Floor");
    assert_int_equal(s.structure[0].cls, T2S_STRUCT_FLOOR);
    assert_string_equal(s.structure[1].name, "Wall_A");
    assert_int_equal(s.structure[1].cls, T2S_STRUCT_WALL);
    assert_int_equal(s.n_objects, 2);
    const t2s_scene_object *bed = &s.objects[0], *lamp = &s.objects[1];
    assert_string_equal(bed->id, "Bed");
    assert_string_equal(bed->cls, "bed");
    assert_string_equal(bed->text, "a bed with white pillows");
    /* unlabeled children are parts; the labeled child is an object of its own */
    assert_int_equal(bed->n_parts, 2);
    assert_string_equal(bed->part_names[0], "frame");
    assert_string_equal(bed->part_names[1], "mattress");
    assert_non_null(bed->part_materials);
    assert_string_equal(bed->part_materials[0], "Oak_Varnished");
    assert_string_equal(bed->part_materials[1], "Linen");
    assert_int_equal(bed->mesh.nf, 8);
    assert_int_equal(bed->mesh.face_group[0], 0);
    assert_int_equal(bed->mesh.face_group[7], 1);
    /* world space: (0,0,1) → rotate → (1,0,0) → translate → (2,0,0); front +z → +x */
    assert_true(has_vertex(&bed->mesh, 2, 0, 0));
    assert_true(has_vertex(&bed->mesh, 1, 0, -1));
    assert_true(bed->front[0] > 0.9999f);
    assert_string_equal(lamp->id, "Lamp");
    assert_string_equal(lamp->cls, "lamp");
    assert_null(lamp->text);
    assert_int_equal(lamp->n_parts, 1);
    assert_string_equal(lamp->part_names[0], "Lamp");
    assert_null(lamp->part_materials[0]); /* no material */
    assert_true(has_vertex(&lamp->mesh, 2, 0, 0)); /* inherits the Bed transform */
    t2s_scene_free(&s);

    /* label_from_names: Wall_B → wall, Plant.001 → class "plant" */
    t2s_scene_opts o = {.label_from_names = 1, .scene_text = "a kids' room"};
    if (t2s_scene_load(at("scene.glb"), &o, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_string_equal(s.scene_text, "a kids' room");
    assert_int_equal(s.n_structure, 3);
    assert_string_equal(s.structure[2].name, "Wall_B");
    assert_int_equal(s.structure[2].cls, T2S_STRUCT_WALL);
    assert_int_equal(s.n_objects, 3);
    int p = t2s_scene_find_object(&s, "Plant.001");
    assert_true(p >= 0);
    assert_string_equal(s.objects[p].cls, "plant");
    t2s_scene_free(&s);
}

static void test_label_from_names_wrapped(void **state)
{
    (void)state;
    /* nothing labeled, everything under one "Scene" root (as many exporters write it) */
    t2s_mesh T = tet();
    t2s_export_node n[] = {
        {.name = "Scene", .parent = -1, .material = -1},
        {.name = "Chair_2", .parent = 0, .mesh = &T, .material = -1},
        {.name = "Desk", .parent = 0, .material = -1},
        {.name = "top", .parent = 2, .mesh = &T, .material = -1},
        {.name = "legs", .parent = 2, .mesh = &T, .material = -1},
        {.name = "Floor", .parent = 0, .mesh = &T, .material = -1},
        {.name = "Floor_Lamp.002", .parent = 0, .mesh = &T, .material = -1},
        {.name = "Wall_north", .parent = 0, .mesh = &T, .material = -1},
    };
    if (t2s_export_glb(at("plain.glb"), n, sizeof n / sizeof n[0], NULL, 0, NULL) != T2S_OK) fail_msg("%s", t2s_last_error());
    t2s_scene s;
    assert_int_equal(t2s_scene_load(at("plain.glb"), NULL, &s), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "plain.glb: no node is labeled"));
    t2s_scene_opts o = {.label_from_names = 1};
    if (t2s_scene_load(at("plain.glb"), &o, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(s.n_objects, 3);
    assert_string_equal(s.objects[0].cls, "chair");
    assert_string_equal(s.objects[2].cls, "floor lamp"); /* not the floor */
    assert_string_equal(s.objects[1].id, "Desk");
    assert_string_equal(s.objects[1].cls, "desk");
    assert_int_equal(s.objects[1].n_parts, 2);
    assert_string_equal(s.objects[1].part_names[1], "legs");
    assert_int_equal(s.n_structure, 2);
    assert_int_equal(s.structure[0].cls, T2S_STRUCT_FLOOR);
    assert_string_equal(s.structure[1].name, "Wall_north");
    assert_int_equal(s.structure[1].cls, T2S_STRUCT_WALL);
    t2s_scene_free(&s);
}

static void test_bad_label(void **state)
{
    (void)state;
    write_labeled("bad.glb", "door");
    t2s_scene s;
    assert_int_equal(t2s_scene_load(at("bad.glb"), NULL, &s), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "bad.glb: node 'Floor': unknown t2s_structure 'door' (expected wall, floor or ceiling)"));
    assert_int_equal(s.n_objects, 0);
}

static void test_manifest_selects_gltf_nodes(void **state)
{
    (void)state;
    write_labeled("scene.glb", "floor");
    FILE *f = fopen(at("m.json"), "w");
    assert_non_null(f);
    fputs("{\"structure\": [{\"mesh\": \"scene.glb\", \"node\": \"Wall_?\", \"class\": \"wall\"}],"
          " \"objects\": [{\"id\": \"bed\", \"mesh\": \"scene.glb\", \"node\": \"Bed\", \"class\": \"bed\","
          "  \"transform\": {\"translation\": [0, 1, 0]}}]}", f);
    fclose(f);
    t2s_scene s;
    if (t2s_scene_load(at("m.json"), NULL, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(s.n_structure, 2);
    assert_string_equal(s.structure[0].name, "Wall_A");
    assert_string_equal(s.structure[1].name, "Wall_B");
    assert_int_equal(s.n_objects, 1);
    /* a node selects its whole subtree; manifests ignore the extras */
    assert_int_equal(s.objects[0].n_parts, 3);
    assert_string_equal(s.objects[0].part_names[2], "Lamp");
    assert_true(has_vertex(&s.objects[0].mesh, 2, 1, 0)); /* node world matrix, then the manifest's */
    t2s_scene_free(&s);

    f = fopen(at("m2.json"), "w");
    fputs("{\"objects\": [{\"id\": \"x\", \"mesh\": \"scene.glb\", \"node\": \"Sofa*\", \"class\": \"sofa\"}]}", f);
    fclose(f);
    assert_int_equal(t2s_scene_load(at("m2.json"), NULL, &s), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "m2.json: objects[0] (\"x\"): node 'Sofa*' matches no node in 'scene.glb' "
                                             "(nodes: 'Room', 'Floor', 'Wall_A', 'Wall_B', 'Bed', "));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_labeled),
        cmocka_unit_test(test_label_from_names_wrapped),
        cmocka_unit_test(test_bad_label),
        cmocka_unit_test(test_manifest_selects_gltf_nodes),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

/* Scene manifests: transforms (Euler order, quaternion, matrix, scale, mirroring), up axis,
 * front vectors, node globs over OBJ groups, structure material groups, and every validation
 * error, each with the one line it must produce. Meshes and manifests are written into a temp
 * dir. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "core/status.h"
#include "io/room_type.h"
#include "io/scene.h"

static char tmp[4096];

static void put(const char *name, const char *text)
{
    char p[4200];
    snprintf(p, sizeof p, "%s/%s", tmp, name);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static const char *at(const char *name)
{
    static char p[4][4200];
    static int k;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", tmp, name);
    return p[k];
}

/* One triangle with a vertex at (0,1,0) and (0,0,1) and (1,0,0), two groups of a tetrahedron. */
static const char *TETRA_OBJ =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "g base\nf 1 3 2\n"
    "g sides\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

static const char *ROOM_OBJ =
    "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv -1 2 -1\nv 1 2 -1\n"
    "g Floor\nf 1 4 3\nf 1 3 2\n"
    "g Wall_1\nf 1 2 6\nf 1 6 5\n"
    "o Wall_2\nf 4 1 5\n"
    "g Trim\nf 2 3 6\n";

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(tmp, sizeof tmp);
    put("tetra.obj", TETRA_OBJ);
    put("room.obj", ROOM_OBJ);
    put("tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tu_rmtree(tmp);
}

static void xf(const char *json, float m[16])
{
    cJSON *j = cJSON_Parse(json);
    assert_non_null(j);
    t2s_status st = t2s_scene_parse_transform(j, "t", m);
    cJSON_Delete(j);
    if (st != T2S_OK) fail_msg("transform %s: %s", json, t2s_last_error());
}

static void apply(const float m[16], const float p[3], float q[3])
{
    for (int r = 0; r < 3; r++) q[r] = m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r];
}

#define TOL 1e-5f
static void expect_point(const float m[16], float x, float y, float z, float ex, float ey, float ez)
{
    float p[3] = {x, y, z}, q[3];
    apply(m, p, q);
    if (fabsf(q[0] - ex) > TOL || fabsf(q[1] - ey) > TOL || fabsf(q[2] - ez) > TOL)
        fail_msg("(%g %g %g) -> (%g %g %g), expected (%g %g %g)", x, y, z, q[0], q[1], q[2], ex, ey, ez);
}

static void test_euler_order(void **state)
{
    (void)state;
    float m[16];
    /* X first, then Y: (0,1,0) -Rx90-> (0,0,1) -Ry90-> (1,0,0). Y-then-X would give (0,0,1). */
    xf("{\"rotation_deg\": [90, 90, 0]}", m);
    expect_point(m, 0, 1, 0, 1, 0, 0);
    /* then Z: (1,0,0) -Rx- (1,0,0) -Ry90-> (0,0,-1) -Rz90-> (0,0,-1); (0,1,0) → x → ... */
    xf("{\"rotation_deg\": [0, 90, 90]}", m);
    expect_point(m, 1, 0, 0, 0, 0, -1);
    expect_point(m, 0, 0, 1, 0, 1, 0); /* z -Ry90-> x -Rz90-> y */
    xf("{\"rotation_deg\": [0, 0, 90]}", m);
    expect_point(m, 1, 0, 0, 0, 1, 0); /* right-handed, counter-clockwise */
}

static void test_trs_order(void **state)
{
    (void)state;
    float m[16];
    /* M = T·R·S: scale first, then rotate, then translate */
    xf("{\"translation\": [1, 2, 3], \"rotation_deg\": [0, 90, 0], \"scale\": [2, 1, 1]}", m);
    expect_point(m, 1, 0, 0, 1, 2, 1);     /* (2,0,0) → (0,0,-2) → (1,2,1) */
    expect_point(m, 0, 0, 1, 2, 2, 3);
    xf("{\"scale\": 0.5}", m);
    expect_point(m, 2, 4, -6, 1, 2, -3);
    xf("{}", m);
    expect_point(m, 1, 2, 3, 1, 2, 3);
}

static void test_quat_and_matrix(void **state)
{
    (void)state;
    float m[16];
    /* 90° about +y as [x, y, z, w] */
    xf("{\"rotation_quat\": [0, 0.70710678, 0, 0.70710678]}", m);
    expect_point(m, 0, 0, 1, 1, 0, 0);
    /* equals rotation_deg [0, 90, 0] */
    float e[16];
    xf("{\"rotation_deg\": [0, 90, 0]}", e);
    for (int i = 0; i < 16; i++) assert_true(fabsf(m[i] - e[i]) < TOL);
    /* column-major: translation in elements 12..14 */
    xf("{\"matrix\": [0,1,0,0, -1,0,0,0, 0,0,1,0, 5,6,7,1]}", m);
    expect_point(m, 1, 0, 0, 5, 7, 7);      /* x → +y, then translate */
    expect_point(m, 0, 1, 0, 4, 6, 7);      /* y → -x */
}

static const char *BAD_TRANSFORMS[][2] = {
    {"{\"rotation\": [0,0,0]}", "unknown key 'rotation'"},
    {"{\"translation\": [0, 0]}", "translation must have 3 numbers, not 2"},
    {"{\"translation\": [0, \"a\", 0]}", "translation element 1 is not a number"},
    {"{\"translation\": [0, 1e999, 0]}", "translation element 1 is not a finite number"},
    {"{\"rotation_deg\": [0, 0, 1e40]}", "rotation_deg element 2 is not a finite number"},
    {"{\"scale\": 0}", "scale has a zero component"},
    {"{\"scale\": [1, 0, 1]}", "scale has a zero component"},
    {"{\"scale\": \"big\"}", "scale must be a number or an array of 3 numbers"},
    {"{\"rotation_deg\": [0,0,0], \"rotation_quat\": [0,0,0,1]}", "either rotation_deg or rotation_quat"},
    {"{\"rotation_quat\": [0,0,0,0]}", "rotation_quat [x, y, z, w] has zero length"},
    {"{\"matrix\": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0]}", "matrix must have 16 numbers, not 15"},
    {"{\"matrix\": [1,0,0,1, 0,1,0,0, 0,0,1,0, 0,0,0,1]}", "matrix is not affine"},
    {"{\"matrix\": [1,0,0,0, 0,1,0,0, 0,0,0,0, 0,0,0,1]}", "matrix is singular"},
    {"{\"matrix\": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], \"scale\": 2}", "'matrix' cannot be combined"},
    {"[1, 2, 3]", "transform: must be an object"},
};

static void test_bad_transforms(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof BAD_TRANSFORMS / sizeof BAD_TRANSFORMS[0]; i++) {
        cJSON *j = cJSON_Parse(BAD_TRANSFORMS[i][0]);
        assert_non_null(j);
        float m[16];
        t2s_status st = t2s_scene_parse_transform(j, "objects[0]", m);
        cJSON_Delete(j);
        if (st != T2S_E_INPUT) fail_msg("%s: accepted", BAD_TRANSFORMS[i][0]);
        if (!strstr(t2s_last_error(), BAD_TRANSFORMS[i][1]) || strncmp(t2s_last_error(), "objects[0]: transform: ", 23))
            fail_msg("%s: message '%s' lacks '%s'", BAD_TRANSFORMS[i][0], t2s_last_error(), BAD_TRANSFORMS[i][1]);
    }
}

/* Signed volume ×6 of the closed tetrahedron: > 0 when wound outwards. */
static double volume6(const t2s_mesh *m)
{
    double v = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1], *c = m->pos + 3 * m->tri[3 * f + 2];
        v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return v;
}

static int has_vertex(const t2s_mesh *m, float x, float y, float z)
{
    for (uint32_t i = 0; i < m->nv; i++)
        if (fabsf(m->pos[3 * i] - x) < TOL && fabsf(m->pos[3 * i + 1] - y) < TOL && fabsf(m->pos[3 * i + 2] - z) < TOL)
            return 1;
    return 0;
}

static void load_ok(const char *manifest_name, const char *json, t2s_scene *s)
{
    put(manifest_name, json);
    if (t2s_scene_load(at(manifest_name), NULL, s) != T2S_OK) fail_msg("%s", t2s_last_error());
}

static void test_load_objects(void **state)
{
    (void)state;
    t2s_scene s;
    load_ok("a.json",
            "{\"name\": \"t\", \"objects\": ["
            " {\"id\": \"plain\", \"mesh\": \"tetra.obj\", \"class\": \"box\"},"
            " {\"id\": \"moved\", \"mesh\": \"tetra.obj\", \"class\": \"box\", \"text\": \"a red box\","
            "  \"transform\": {\"translation\": [10, 0, 0], \"rotation_deg\": [0, 90, 0]}},"
            " {\"id\": \"mirrored\", \"mesh\": \"tetra.obj\", \"class\": \"box\", \"transform\": {\"scale\": [-1, 1, 1]}},"
            " {\"id\": \"sides\", \"mesh\": \"tetra.obj\", \"class\": \"box\", \"node\": \"s*\", \"front\": [1, 0, 0],"
            "  \"transform\": {\"rotation_deg\": [0, 90, 0]}}"
            "]}",
            &s);
    assert_string_equal(s.name, "t");
    assert_string_equal(s.scene_text, "a bedroom");
    assert_int_equal(s.n_structure, 0);
    assert_int_equal(s.n_objects, 4);
    const t2s_scene_object *o = &s.objects[0];
    assert_string_equal(o->id, "plain");
    assert_null(o->text);
    assert_int_equal(o->mesh.nf, 4);
    assert_int_equal(o->n_parts, 2);
    assert_string_equal(o->part_names[0], "base");
    assert_string_equal(o->part_names[1], "sides");
    assert_int_equal(o->mesh.face_group[0], 0);
    assert_int_equal(o->mesh.face_group[3], 1);
    assert_true(volume6(&o->mesh) > 0);
    assert_true(fabsf(o->front[2] - 1) < TOL);

    o = &s.objects[1];
    assert_string_equal(o->text, "a red box");
    assert_true(has_vertex(&o->mesh, 10, 0, -1)); /* (1,0,0) → (0,0,-1) → +10 x */
    assert_true(has_vertex(&o->mesh, 11, 0, 0));  /* (0,0,1) → (1,0,0) */
    assert_true(fabsf(o->front[0] - 1) < TOL && fabsf(o->front[2]) < TOL); /* +z turned to +x */

    o = &s.objects[2];
    assert_true(has_vertex(&o->mesh, -1, 0, 0));
    assert_true(volume6(&o->mesh) > 0); /* winding reversed with the mirror: still outwards */
    assert_int_equal(o->mesh.nf, 4);

    o = &s.objects[3]; /* only the "sides" group, renumbered from 0 */
    assert_int_equal(o->mesh.nf, 3);
    assert_int_equal(o->n_parts, 1);
    assert_string_equal(o->part_names[0], "sides");
    for (uint32_t f = 0; f < 3; f++) assert_int_equal(o->mesh.face_group[f], 0);
    assert_int_equal(o->mesh.nv, 4);
    assert_true(fabsf(o->front[2] + 1) < TOL); /* custom front +x, turned 90° about y → -z */
    assert_int_equal(t2s_scene_find_object(&s, "sides"), 3);
    assert_int_equal(t2s_scene_find_object(&s, "nope"), -1);
    t2s_scene_free(&s);
}

static void test_up_z(void **state)
{
    (void)state;
    t2s_scene s;
    load_ok("z.json", "{\"up\": \"+z\", \"scene_text\": \"a study\", \"objects\": ["
                      "{\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"box\"}]}", &s);
    assert_int_equal(s.up_z, 1);
    assert_string_equal(s.scene_text, "a study");
    assert_string_equal(s.name, "z"); /* file stem when unnamed */
    const t2s_scene_object *o = &s.objects[0];
    assert_true(has_vertex(&o->mesh, 0, 1, 0));  /* file z up → y */
    assert_true(has_vertex(&o->mesh, 0, 0, -1)); /* file y → -z */
    assert_true(volume6(&o->mesh) > 0);
    /* default front in a z-up file is -y, which becomes +z */
    assert_true(fabsf(o->front[2] - 1) < TOL);
    t2s_scene_free(&s);
}

/* The room type: the manifest's "room" (a name or one of its words), else the first room word of
 * the scene_text the file gives, never of the "a bedroom" default; a "room" naming no type is
 * kept for the message and not overruled by the text. */
static void test_room_type(void **state)
{
    (void)state;
    static const struct { const char *keys, *room, *from; } cases[] = {
        {"\"room\": \"kitchen\", \"scene_text\": \"a bedroom\"", "kitchen", "room"},
        {"\"room\": \" Living Room \"", "living room", "room"},
        {"\"room\": \"lounge\"", "living room", "room"},
        {"\"scene_text\": \"a cosy lounge with a fireplace\"", "living room", "scene_text"},
        {"\"scene_text\": \"a long hallway, then a bathroom\"", "hall", "scene_text"},
        {"\"scene_text\": \"a Scandinavian dining area\"", "dining room", "scene_text"},
        {"\"scene_text\": \"a bedroom\"", "bedroom", "scene_text"},
        {"\"scene_text\": \"bedrooms? no: a studio with a den-like corner\"", "living room", "scene_text"},
        {"\"scene_text\": \"a concert hall\"", "hall", "scene_text"},
        {"\"scene_text\": \"a warm room\"", NULL, NULL},
        {"\"scene_text\": \"a bathtub\"", NULL, NULL}, /* whole words only */
        {"\"name\": \"no text\"", NULL, NULL},      /* the default "a bedroom" names no room */
        {"\"room\": \"garage\", \"scene_text\": \"a kitchen\"", NULL, NULL},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char text[512];
        snprintf(text, sizeof text, "{%s, \"objects\": [{\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"box\"}]}",
                 cases[i].keys);
        put("room.json", text);
        t2s_scene s;
        if (t2s_scene_load(at("room.json"), NULL, &s) != T2S_OK) fail_msg("%s: %s", text, t2s_last_error());
        if (!cases[i].room) {
            if (s.room_from) fail_msg("%s: room %s from %s, want none", text, t2s_room_type_name(s.room), s.room_from);
        } else {
            if (!s.room_from) fail_msg("%s: no room, want %s", text, cases[i].room);
            assert_string_equal(t2s_room_type_name(s.room), cases[i].room);
            assert_string_equal(s.room_from, cases[i].from);
        }
        if (strstr(cases[i].keys, "garage")) assert_string_equal(s.room_key, "garage");
        t2s_scene_free(&s);
    }
    /* --scene-text style options count as given text */
    t2s_scene_opts o = {.scene_text = "an office"};
    put("room.json", "{\"objects\": [{\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"box\"}]}");
    t2s_scene s;
    assert_int_equal(t2s_scene_load(at("room.json"), &o, &s), T2S_OK);
    assert_string_equal(s.room_from, "scene_text");
    assert_int_equal(s.room, T2S_ROOM_OFFICE);
    t2s_scene_free(&s);
    /* the table's words */
    assert_int_equal(t2s_room_type_parse("WC"), T2S_ROOM_BATHROOM);
    assert_int_equal(t2s_room_type_parse("dining"), T2S_ROOM_DINING);
    assert_int_equal(t2s_room_type_parse("living"), T2S_ROOM_UNKNOWN);
    assert_int_equal(t2s_room_type_parse(""), T2S_ROOM_UNKNOWN);
    assert_int_equal(t2s_room_type_in_text(NULL), T2S_ROOM_UNKNOWN);
    assert_null(t2s_room_type_name(T2S_N_ROOM_TYPES));
}

static void test_structure_globs(void **state)
{
    (void)state;
    t2s_scene s;
    load_ok("r.json",
            "{\"structure\": ["
            " {\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},"
            " {\"mesh\": \"room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\"},"
            " {\"mesh\": \"room.obj\", \"node\": \"[T]ri?\", \"class\": \"CEILING\", \"name\": \"top\"},"
            " {\"mesh\": \"tri.off\", \"class\": \"wall\", \"transform\": {\"translation\": [0, 0, 5]}}"
            "], \"objects\": []}",
            &s);
    assert_int_equal(s.n_objects, 0);
    assert_int_equal(s.n_structure, 5);
    assert_string_equal(s.structure[0].name, "Floor");
    assert_int_equal(s.structure[0].cls, T2S_STRUCT_FLOOR);
    assert_int_equal(s.structure[0].mesh.nf, 2);
    assert_string_equal(s.structure[1].name, "Wall_1");
    assert_int_equal(s.structure[1].mesh.nf, 2);
    assert_string_equal(s.structure[2].name, "Wall_2"); /* an `o` name is selectable too */
    assert_int_equal(s.structure[2].mesh.nf, 1);
    assert_int_equal(s.structure[2].cls, T2S_STRUCT_WALL);
    assert_string_equal(s.structure[3].name, "top");
    assert_int_equal(s.structure[3].cls, T2S_STRUCT_CEILING);
    assert_string_equal(s.structure[4].name, "tri");
    assert_true(has_vertex(&s.structure[4].mesh, 1, 0, 5));
    assert_string_equal(t2s_structure_class_name(s.structure[1].cls), "wall");
    float lo[3], hi[3];
    t2s_scene_bounds(&s, lo, hi);
    assert_true(lo[1] == 0 && hi[1] == 2 && hi[2] == 5);
    t2s_scene_free(&s);
}

/* "group": elements of an entry carry it (every match of a glob), absent means NULL (the class). */
static void test_structure_groups(void **state)
{
    (void)state;
    t2s_scene s;
    load_ok("g.json",
            "{\"structure\": ["
            " {\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},"
            " {\"mesh\": \"room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\", \"group\": \"feature\"},"
            " {\"mesh\": \"room.obj\", \"node\": \"Trim\", \"class\": \"wall\", \"group\": \"wall\"}"
            "], \"objects\": []}",
            &s);
    assert_int_equal(s.n_structure, 4);
    assert_null(s.structure[0].group);
    assert_string_equal(s.structure[1].group, "feature");
    assert_string_equal(s.structure[2].group, "feature");
    assert_string_equal(s.structure[3].group, "wall");
    t2s_scene_free(&s);
}

/* A manifest that must fail with T2S_E_INPUT and a message containing `want`. */
static void expect_error(const char *json, const char *want)
{
    put("bad.json", json);
    t2s_scene s;
    t2s_clear_error();
    t2s_status st = t2s_scene_load(at("bad.json"), NULL, &s);
    if (st != T2S_E_INPUT) fail_msg("accepted (status %d): %s", (int)st, json);
    const char *e = t2s_last_error();
    if (!strstr(e, want)) fail_msg("message '%s' lacks '%s'", e, want);
    /* every message names the manifest first, and is one line */
    if (strncmp(e, at("bad.json"), strlen(at("bad.json")))) fail_msg("message '%s' does not name the manifest", e);
    if (strchr(e, '\n')) fail_msg("message '%s' is not one line", e);
    assert_int_equal(s.n_objects, 0);
    assert_int_equal(s.n_structure, 0);
    assert_null(s.objects);
    t2s_scene_free(&s);
}

#define OBJ1(fields) "{\"objects\": [{" fields "}]}"

static void test_errors(void **state)
{
    (void)state;
    expect_error(OBJ1("\"id\": \"lamp\", \"mesh\": \"lamp.obj\", \"class\": \"lamp\""),
                 ": objects[0] (\"lamp\"): mesh 'lamp.obj': cannot open: No such file or directory");
    expect_error("{\"structure\": [{\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"door\"}]}",
                 ": structure[0]: unknown class 'door' for structure (expected wall, floor or ceiling)");
    expect_error("{\"structure\": [{\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"floor\", \"group\": 3}]}",
                 ": structure[0]: \"group\" must be a string");
    expect_error("{\"structure\": [{\"mesh\": \"room.obj\", \"class\": \"floor\", \"name\": \"f\", \"group\": \"\"}]}",
                 ": structure[0] (\"f\"): \"group\" is empty");
    expect_error("{\"structure\": [{\"mesh\": \"room.obj\", \"node\": \"Window*\", \"class\": \"wall\"}]}",
                 ": structure[0]: node 'Window*' matches no group in 'room.obj' (groups: 'Floor', 'Wall_1', 'Wall_2', 'Trim')");
    expect_error("{\"objects\": [{\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\"},"
                 " {\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"y\"}]}",
                 ": objects[1] (\"a\"): duplicate object id \"a\" (first used by objects[0])");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"transform\": {\"scale\": 0}"),
                 ": objects[0] (\"a\"): transform: scale has a zero component");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"transform\": {\"translation\": [1e400, 0, 0]}"),
                 ": objects[0] (\"a\"): transform: translation element 0 is not a finite number");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"front\": [0, 0, 0]"),
                 ": objects[0] (\"a\"): front must not be the zero vector");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"front\": [0, 1e999, 0]"),
                 "front element 1 is not a finite number");
    expect_error(OBJ1("\"mesh\": \"tetra.obj\", \"class\": \"x\""), ": objects[0]: missing \"id\"");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\""), ": objects[0] (\"a\"): missing \"class\"");
    expect_error(OBJ1("\"id\": \"a\", \"class\": \"x\""), ": objects[0] (\"a\"): missing \"mesh\"");
    expect_error(OBJ1("\"id\": 3, \"mesh\": \"tetra.obj\", \"class\": \"x\""), ": objects[0]: \"id\" must be a string");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"\""), "\"class\" is empty");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tri.off\", \"class\": \"x\", \"node\": \"*\""),
                 "mesh 'tri.off' has no named nodes or groups to select");
    expect_error(OBJ1("\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"node\": \"legs\""),
                 "node 'legs' matches no group in 'tetra.obj' (groups: 'base', 'sides')");
    expect_error("{\"up\": \"-x\", \"objects\": [{\"id\": \"a\", \"mesh\": \"tetra.obj\", \"class\": \"x\"}]}",
                 ": \"up\" must be \"+y\" or \"+z\", not \"-x\"");
    expect_error("{\"objects\": {}}", ": \"objects\" must be an array");
    expect_error("{\"objects\": [42]}", ": objects[0]: must be an object");
    expect_error("{}", "the scene has no structure and no objects");
    expect_error("[]", "the manifest must be a JSON object");
    expect_error("{\"objects\": [\n{\"id\": \"a\",,}]}", ": invalid JSON near line 2");
    /* several problems: all reported (the others on stderr), the first in the error */
    expect_error("{\"objects\": [{\"id\": \"a\", \"mesh\": \"nope.obj\", \"class\": \"x\"},"
                 " {\"id\": \"b\", \"mesh\": \"tetra.obj\", \"class\": \"x\", \"transform\": {\"scale\": [1, 1]}}]}",
                 ": objects[0] (\"a\"): mesh 'nope.obj': cannot open: No such file or directory (and 1 more problems, listed above)");
    /* a mesh that exists but does not load: the loader's line, prefixed with manifest and entry */
    put("broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    expect_error(OBJ1("\"id\": \"br\", \"mesh\": \"broken.obj\", \"class\": \"x\""), ": objects[0] (\"br\"): mesh 'broken.obj': ");
}

static void test_obj_names_and_paths(void **state)
{
    (void)state;
    /* faces before any g/o line, a multi-name g line (one name, as tinyobjloader reads it),
     * an o line; the manifest in a subfolder reaching up with ".." */
    put("names.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                     "f 1 3 2\n"
                     "g left  arm\nf 1 2 4\n"
                     "o thing\nf 1 4 3\nf 2 3 4\n");
    char sub[4200];
    snprintf(sub, sizeof sub, "%s/sub", tmp);
    assert_int_equal(t2s_mkdir_p(sub), T2S_OK);
    t2s_scene s;
    load_ok("sub/n.json",
            "{\"objects\": [{\"id\": \"all\", \"mesh\": \"../names.obj\", \"class\": \"x\"},"
            " {\"id\": \"arm\", \"mesh\": \"../names.obj\", \"class\": \"x\", \"node\": \"left arm\"},"
            " {\"id\": \"off\", \"mesh\": \"../tri.off\", \"class\": \"x\"}]}",
            &s);
    const t2s_scene_object *o = &s.objects[0];
    assert_int_equal(o->n_parts, 3);
    assert_string_equal(o->part_names[0], "part0");
    assert_string_equal(o->part_names[1], "left arm");
    assert_string_equal(o->part_names[2], "thing");
    assert_int_equal(o->mesh.face_group[3], 2);
    o = &s.objects[1];
    assert_int_equal(o->mesh.nf, 1);
    assert_int_equal(o->n_parts, 1);
    o = &s.objects[2]; /* OFF: one part */
    assert_int_equal(o->n_parts, 1);
    assert_non_null(o->mesh.face_group);
    assert_int_equal(o->mesh.face_group[0], 0);
    t2s_scene_free(&s);
}

/* An OFF object names no parts: its polygons (a quad and a triangle here) are not groups. */
static void test_off_object_is_one_part(void **state)
{
    (void)state;
    put("poly.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n4 0 1 2 3\n3 0 1 4\n");
    t2s_scene s;
    load_ok("off.json", "{\"name\": \"t\", \"objects\": [{\"id\": \"p\", \"mesh\": \"poly.off\", \"class\": \"box\"}]}", &s);
    assert_int_equal(s.n_objects, 1);
    assert_int_equal(s.objects[0].mesh.nf, 3);
    assert_int_equal(s.objects[0].n_parts, 1);
    for (uint32_t f = 0; f < s.objects[0].mesh.nf; f++) assert_int_equal(s.objects[0].mesh.face_group[f], 0);
    t2s_scene_free(&s);
}

static void test_not_a_scene(void **state)
{
    (void)state;
    t2s_scene s;
    assert_int_equal(t2s_scene_load(at("tetra.obj"), NULL, &s), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "not a scene"));
    assert_int_equal(t2s_scene_load(at("missing.json"), NULL, &s), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "cannot open"));
    t2s_scene_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euler_order),     cmocka_unit_test(test_trs_order),
        cmocka_unit_test(test_quat_and_matrix), cmocka_unit_test(test_bad_transforms),
        cmocka_unit_test(test_load_objects),    cmocka_unit_test(test_up_z),            cmocka_unit_test(test_room_type),
        cmocka_unit_test(test_structure_globs), cmocka_unit_test(test_structure_groups), cmocka_unit_test(test_errors),
        cmocka_unit_test(test_obj_names_and_paths), cmocka_unit_test(test_not_a_scene),
        cmocka_unit_test(test_off_object_is_one_part),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

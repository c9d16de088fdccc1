/* The built-in demo bedroom (assets/demo, written by tools/make_demo_scene): it loads with the
 * expected objects, classes, texts and parts; every object stands inside the room where it
 * should (on the floor, on the nightstand, on a wall); closed parts are wound outwards;
 * structure surfaces face into the room; the committed files are exactly what the generator
 * writes (it is deterministic) and stay small. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fs.h"
#include "io/image.h"
#include "io/scene.h"

static const char *DEMO_FILES[] = {"room.obj",      "bed.obj",      "nightstand.obj", "lamp.obj",
                                   "wardrobe.obj",  "desk.obj",     "chair.obj",      "bookshelf.obj",
                                   "rug.obj",       "painting.obj", "scene.json",     "target.png"};
#define N_DEMO_FILES (sizeof DEMO_FILES / sizeof DEMO_FILES[0])

static t2s_scene demo;

static int setup(void **state)
{
    (void)state;
    if (t2s_scene_load(T2S_SOURCE_DIR "/assets/demo/scene.json", NULL, &demo) != T2S_OK) {
        fprintf(stderr, "demo scene: %s\n", t2s_last_error());
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    t2s_scene_free(&demo);
    return 0;
}

static const t2s_scene_object *obj(const char *id)
{
    int i = t2s_scene_find_object(&demo, id);
    if (i < 0) fail_msg("demo scene has no object '%s'", id);
    return &demo.objects[i];
}

static void bounds(const t2s_mesh *m, float lo[3], float hi[3]) { t2s_mesh_bounds(m, lo, hi); }

/* Signed volume of the faces of part p (×6); > 0 when the closed part is wound outwards. */
static double part_volume6(const t2s_mesh *m, int p)
{
    double v = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        if (p >= 0 && (int)m->face_group[f] != p) continue;
        const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1], *c = m->pos + 3 * m->tri[3 * f + 2];
        v += (double)a[0] * (b[1] * c[2] - b[2] * c[1]) - (double)a[1] * (b[0] * c[2] - b[2] * c[0]) +
             (double)a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return v;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Every part is closed and consistently wound: each directed edge occurs once and its reverse
 * occurs once, within the part. Returns the number of offending edges. */
static size_t part_bad_edges(const t2s_mesh *m, uint32_t p)
{
    uint64_t *e = malloc(sizeof(uint64_t) * 3 * m->nf);
    size_t n = 0, bad = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        if (m->face_group[f] != p) continue;
        for (int k = 0; k < 3; k++) e[n++] = (uint64_t)m->tri[3 * f + k] << 32 | m->tri[3 * f + (k + 1) % 3];
    }
    qsort(e, n, sizeof *e, cmp_u64);
    for (size_t i = 0; i < n; i++) {
        uint64_t r = e[i] << 32 | e[i] >> 32;
        int dup = (i > 0 && e[i - 1] == e[i]) || (i + 1 < n && e[i + 1] == e[i]);
        if (dup || !bsearch(&r, e, n, sizeof *e, cmp_u64)) bad++;
    }
    free(e);
    return bad;
}

static void test_objects_and_parts(void **state)
{
    (void)state;
    static const struct { const char *id, *cls; const char *parts[8]; } want[] = {
        {"bed", "bed", {"frame", "legs", "headboard", "mattress", "pillows", "duvet"}},
        {"nightstand_left", "nightstand", {"legs", "body", "drawers", "handles"}},
        {"nightstand_right", "nightstand", {"legs", "body", "drawers", "handles"}},
        {"lamp", "lamp", {"base", "stem", "shade"}},
        {"wardrobe", "wardrobe", {"plinth", "body", "doors", "handles"}},
        {"desk", "desk", {"top", "legs", "drawer", "handle"}},
        {"chair", "chair", {"legs", "seat", "back"}},
        {"bookshelf", "bookshelf", {"uprights", "boards", "back", "book_01", "book_02", "book_03"}},
        {"rug", "rug", {"field", "border"}},
        {"painting", "painting", {"frame", "canvas"}},
    };
    assert_string_equal(demo.name, "demo-bedroom");
    assert_string_equal(demo.scene_text, "a bedroom");
    assert_int_equal(demo.n_objects, sizeof want / sizeof want[0]);
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        const t2s_scene_object *o = obj(want[i].id);
        assert_string_equal(o->cls, want[i].cls);
        assert_non_null(o->text);
        assert_true(strlen(o->text) > 8);
        int np = 0;
        for (int k = 0; k < 8 && want[i].parts[k]; k++, np++)
            if (t2s_scene_object_part(o, want[i].parts[k]) < 0) fail_msg("%s lacks part '%s'", o->id, want[i].parts[k]);
        if (strcmp(o->id, "bookshelf")) assert_int_equal(o->n_parts, np);
        /* every part has faces, and every closed part encloses positive volume */
        for (uint32_t p = 0; p < o->n_parts; p++) {
            uint32_t nf = 0;
            for (uint32_t f = 0; f < o->mesh.nf; f++) nf += o->mesh.face_group[f] == p;
            if (!nf) fail_msg("%s: part %s has no faces", o->id, o->part_names[p]);
            if (!(part_volume6(&o->mesh, (int)p) > 0)) fail_msg("%s: part %s is wound inwards", o->id, o->part_names[p]);
            size_t bad = part_bad_edges(&o->mesh, p);
            if (bad) fail_msg("%s: part %s has %zu open or inconsistently wound edges", o->id, o->part_names[p], bad);
            /* no degenerate triangles (they would break cotangent weights downstream) */
            for (uint32_t f = 0; f < o->mesh.nf; f++) {
                if (o->mesh.face_group[f] != p) continue;
                const float *a = o->mesh.pos + 3 * o->mesh.tri[3 * f], *b = o->mesh.pos + 3 * o->mesh.tri[3 * f + 1],
                            *c = o->mesh.pos + 3 * o->mesh.tri[3 * f + 2];
                float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
                float n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
                if (!(0.5f * sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) > 1e-8f))
                    fail_msg("%s: part %s: triangle %u is degenerate", o->id, o->part_names[p], f);
            }
        }
        /* sensible sizes: a few hundred to a few thousand triangles per object */
        assert_in_range(o->mesh.nf, 200, 20000);
    }
    /* several books of varying size */
    const t2s_scene_object *shelf = obj("bookshelf");
    assert_in_range(shelf->n_parts - 3, 8, 60);
    assert_string_equal(obj("bed")->text, "a bed with white pillows and a wool blanket");
}

static void test_structure(void **state)
{
    (void)state;
    assert_int_equal(demo.n_structure, 6);
    static const struct { const char *name; t2s_structure_class cls; float n[3]; } want[] = {
        {"Floor", T2S_STRUCT_FLOOR, {0, 1, 0}},     {"Ceiling", T2S_STRUCT_CEILING, {0, -1, 0}},
        {"Wall_North", T2S_STRUCT_WALL, {0, 0, 1}}, {"Wall_East", T2S_STRUCT_WALL, {-1, 0, 0}},
        {"Wall_South", T2S_STRUCT_WALL, {0, 0, -1}}, {"Wall_West", T2S_STRUCT_WALL, {1, 0, 0}},
    };
    for (int i = 0; i < 6; i++) {
        const t2s_scene_structure *s = &demo.structure[i];
        assert_string_equal(s->name, want[i].name);
        assert_int_equal(s->cls, want[i].cls);
        /* every triangle faces into the room */
        for (uint32_t f = 0; f < s->mesh.nf; f++) {
            const float *a = s->mesh.pos + 3 * s->mesh.tri[3 * f], *b = s->mesh.pos + 3 * s->mesh.tri[3 * f + 1],
                        *c = s->mesh.pos + 3 * s->mesh.tri[3 * f + 2];
            float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
            float n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
            float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            float d = (n[0] * want[i].n[0] + n[1] * want[i].n[1] + n[2] * want[i].n[2]) / len;
            if (d < 0.999f) fail_msg("%s: triangle %u does not face into the room", s->name, f);
        }
    }
    /* the room: 4.0 × 2.7 × 4.5 m, floor at y = 0 */
    float lo[3], hi[3];
    t2s_scene_bounds(&demo, lo, hi);
    assert_true(fabsf(lo[0] + 2.0f) < 1e-4f && fabsf(hi[0] - 2.0f) < 1e-4f);
    assert_true(fabsf(lo[1]) < 1e-4f && fabsf(hi[1] - 2.7f) < 1e-4f);
    assert_true(fabsf(lo[2] + 2.25f) < 1e-4f && fabsf(hi[2] - 2.25f) < 1e-4f);
}

static void test_placement(void **state)
{
    (void)state;
    float lo[3], hi[3];
    const float eps = 1e-3f;
    for (uint32_t i = 0; i < demo.n_objects; i++) {
        const t2s_scene_object *o = &demo.objects[i];
        bounds(&o->mesh, lo, hi);
        /* inside the room */
        if (lo[0] < -2 - eps || hi[0] > 2 + eps || lo[1] < -eps || hi[1] > 2.7f || lo[2] < -2.25f - eps || hi[2] > 2.25f + eps)
            fail_msg("%s sticks out of the room", o->id);
        /* standing on the floor, except what hangs or stands on something */
        if (strcmp(o->id, "lamp") && strcmp(o->id, "painting") && fabsf(lo[1]) > eps)
            fail_msg("%s does not stand on the floor (min y %g)", o->id, lo[1]);
        float fl = sqrtf(o->front[0] * o->front[0] + o->front[1] * o->front[1] + o->front[2] * o->front[2]);
        assert_true(fabsf(fl - 1) < 1e-5f);
        assert_true(fabsf(o->front[1]) < 1e-5f);
    }
    /* realistic sizes */
    bounds(&obj("bed")->mesh, lo, hi);
    assert_true(hi[0] - lo[0] > 1.5f && hi[0] - lo[0] < 1.8f && hi[2] - lo[2] > 2.0f && hi[2] - lo[2] < 2.3f);
    assert_true(hi[1] > 1.0f && hi[1] < 1.3f);  /* headboard */
    bounds(&obj("wardrobe")->mesh, lo, hi);
    assert_true(hi[1] > 1.9f && hi[1] < 2.1f);
    /* the lamp stands on the right nightstand */
    float nlo[3], nhi[3];
    bounds(&obj("nightstand_right")->mesh, nlo, nhi);
    bounds(&obj("lamp")->mesh, lo, hi);
    assert_true(fabsf(lo[1] - nhi[1]) < eps);
    assert_true(lo[0] > nlo[0] && hi[0] < nhi[0] + 0.1f);
    /* the painting hangs on the north wall above the bed */
    bounds(&obj("painting")->mesh, lo, hi);
    assert_true(fabsf(lo[2] + 2.25f) < eps && lo[1] > 1.15f);
    /* fronts: bed towards the room (+z), wardrobe off the west wall (+x), desk off the east
     * wall (-x), bookshelf off the south wall (-z), chair towards the desk */
    assert_true(obj("bed")->front[2] > 0.999f);
    assert_true(obj("wardrobe")->front[0] > 0.999f);
    assert_true(obj("desk")->front[0] < -0.999f);
    assert_true(obj("bookshelf")->front[2] < -0.999f);
    assert_true(obj("chair")->front[0] > 0.9f);
}

static void test_generator_is_deterministic(void **state)
{
    (void)state;
    const char *bd = getenv("T2S_BUILD_DIR");
    char gen[4096];
    snprintf(gen, sizeof gen, "%s/tools/make_demo_scene", bd && *bd ? bd : ".");
    struct stat st;
    if (!bd || stat(gen, &st) != 0) fail_msg("generator not found at %s (set T2S_BUILD_DIR)", gen);
    char dir[4096];
    tu_tmpdir(dir, sizeof dir);
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "'%s' '%s'", gen, dir);
    assert_int_equal(system(cmd), 0);
    size_t total = 0;
    for (size_t i = 0; i < N_DEMO_FILES; i++) {
        char a[4200], b[4200];
        snprintf(a, sizeof a, "%s/assets/demo/%s", T2S_SOURCE_DIR, DEMO_FILES[i]);
        snprintf(b, sizeof b, "%s/%s", dir, DEMO_FILES[i]);
        char *da, *db;
        size_t na, nb;
        if (t2s_read_file(a, &da, &na) != T2S_OK) fail_msg("%s", t2s_last_error());
        if (t2s_read_file(b, &db, &nb) != T2S_OK) fail_msg("%s", t2s_last_error());
        if (na != nb || memcmp(da, db, na))
            fail_msg("%s differs from what tools/make_demo_scene writes now: rerun it and commit the output", a);
        total += na;
        free(da);
        free(db);
        unlink(b);
    }
    rmdir(dir);
    /* committed assets stay small */
    assert_true(total < 1024 * 1024);
}

static void test_target_image(void **state)
{
    (void)state;
    t2s_image img;
    if (t2s_image_load(T2S_SOURCE_DIR "/assets/demo/target.png", &img) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(img.w, 512);
    assert_int_equal(img.h, 512);
    /* a real palette: many distinct colours, warm on average (red > blue), not flat */
    double mean[3] = {0}, var = 0;
    size_t n = (size_t)img.w * img.h;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) mean[k] += img.px[4 * i + k] / n;
    for (size_t i = 0; i < n; i++) {
        double d = img.px[4 * i] - mean[0];
        var += d * d / n;
    }
    assert_true(mean[0] > mean[2] + 0.05);
    assert_true(sqrt(var) > 0.1);
    t2s_image_free(&img);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_objects_and_parts),
        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_placement),
        cmocka_unit_test(test_generator_is_deterministic),
        cmocka_unit_test(test_target_image),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

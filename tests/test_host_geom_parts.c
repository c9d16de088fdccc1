/* Stage 2 without CLIP: geometric part merging (src/geom/parts_geometry.c).
 * Synthetic shapes with known answers (a box cut through its flat faces becomes one part; a box
 * glued on a slab stays two parts, split exactly along the concave crease; two named groups are
 * never merged; twenty unlike disjoint cubes of one group come down to the budget, copies of one
 * cube become one part), then every object
 * of the demo bedroom and of the third-party lounge, segmented as the fast preset (Katz–Tal,
 * levels 2) and the paper preset (levels 3) do: at most 2× the named groups (16 when ≤ 1),
 * every part inside one named group, at least one part per named group present, the same
 * labels on a second run. Prints a table object → named groups, segments, parts. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "testutil.h"

#include "core/clock.h"
#include "geom/clean.h"
#include "geom/dual.h"
#include "geom/parts_geometry.h"
#include "geom/segment.h"
#include "geom/shapes.h"
#include "io/scene.h"

/* Rectangle grid from p0 along u (nu cells) and v (nv cells), appended to acc. */
static void add_rect(t2s_mesh *acc, const float p0[3], const float u[3], const float v[3], uint32_t nu, uint32_t nv)
{
    t2s_mesh g = {0};
    assert_int_equal(t2s_shape_rect(p0, u, v, nu, nv, &g), T2S_OK);
    assert_int_equal(t2s_shape_append(acc, &g), T2S_OK); /* an empty acc grows from nothing */
    t2s_mesh_free(&g);
}

static void face_centroid(const t2s_mesh *m, uint32_t f, float c[3])
{
    for (int k = 0; k < 3; k++)
        c[k] = (m->pos[3 * m->tri[3 * f] + k] + m->pos[3 * m->tri[3 * f + 1] + k] + m->pos[3 * m->tri[3 * f + 2] + k]) / 3;
}

static void set_groups(t2s_mesh *m, int by_x_half)
{
    free(m->face_group);
    m->face_group = malloc(sizeof(uint32_t) * m->nf);
    for (uint32_t f = 0; f < m->nf; f++) {
        float c[3];
        face_centroid(m, f, c);
        m->face_group[f] = by_x_half ? c[0] > 1.0f : 0;
    }
}

/* A 2×1×1 box cut at x = 1 into two segments (through flat faces and convex edges only): one
 * part. With the two halves named as two groups: two parts, whatever the budget. */
static void test_box_cut_through_flat(void **state)
{
    (void)state;
    float lo[3] = {0, 0, 0}, hi[3] = {2, 1, 1};
    t2s_mesh m;
    assert_int_equal(t2s_shape_box(lo, hi, 8, &m), T2S_OK);
    set_groups(&m, 0);
    t2s_clean cl;
    assert_int_equal(t2s_geom_clean(&m, NULL, &cl), T2S_OK);
    uint32_t *label = malloc(sizeof(uint32_t) * m.nf);
    for (int named = 0; named < 2; named++) {
        set_groups(&m, named);
        for (uint32_t f = 0; f < m.nf; f++) { float c[3]; face_centroid(&m, f, c); label[f] = c[0] > 1.0f; }
        uint32_t n = 2;
        t2s_parts_geo_opts o;
        t2s_parts_geo_opts_default(&o);
        o.budget = 1;
        t2s_parts_geo_stats st;
        assert_int_equal(t2s_parts_merge_geometry(&m, &cl, &o, label, &n, &st), T2S_OK);
        printf("box cut at x=1, %s: %u -> %u parts (weak merges %u)\n", named ? "two groups" : "one group", st.before, n,
               st.merged_weak);
        assert_int_equal(n, named ? 2 : 1);
        if (!named) assert_int_equal(st.merged_weak, 1); /* merged as a weak boundary, not for the budget */
    }
    free(label);
    t2s_clean_free(&cl);
    t2s_mesh_free(&m);
}

/* B = [1,2]² × [1,2] glued on A = [0,3]² × [0,1]: Katz–Tal's segments merge back to exactly two
 * parts, split along the concave crease around B's base (a strong boundary, kept when the budget
 * allows). */
static void test_crease_kept(void **state)
{
    (void)state;
    const uint32_t n = 6;
    t2s_mesh acc = {0};
#define R(x, y, z, ux, uy, uz, vx, vy, vz, cu, cv) do { float p_[3] = { x, y, z }, u_[3] = { ux, uy, uz }, v_[3] = { vx, vy, vz }; \
        add_rect(&acc, p_, u_, v_, (cu) * n, (cv) * n); } while (0)
    R(0, 0, 0, 3, 0, 0, 0, 3, 0, 3, 3);
    R(0, 0, 0, 3, 0, 0, 0, 0, 1, 3, 1);
    R(0, 3, 0, 3, 0, 0, 0, 0, 1, 3, 1);
    R(0, 0, 0, 0, 3, 0, 0, 0, 1, 3, 1);
    R(3, 0, 0, 0, 3, 0, 0, 0, 1, 3, 1);
    R(0, 0, 1, 3, 0, 0, 0, 1, 0, 3, 1);
    R(0, 2, 1, 3, 0, 0, 0, 1, 0, 3, 1);
    R(0, 1, 1, 1, 0, 0, 0, 1, 0, 1, 1);
    R(2, 1, 1, 1, 0, 0, 0, 1, 0, 1, 1);
    R(1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1);
    R(1, 2, 1, 1, 0, 0, 0, 0, 1, 1, 1);
    R(1, 1, 1, 0, 1, 0, 0, 0, 1, 1, 1);
    R(2, 1, 1, 0, 1, 0, 0, 0, 1, 1, 1);
    R(1, 1, 2, 1, 0, 0, 0, 1, 0, 1, 1);
#undef R
    set_groups(&acc, 0);
    t2s_clean cl;
    assert_int_equal(t2s_geom_clean(&acc, NULL, &cl), T2S_OK);
    t2s_seg_opts so;
    t2s_seg_opts_default(&so, T2S_SEG_KATZ);
    so.levels = 3;
    t2s_seg seg;
    assert_int_equal(t2s_segment(&cl.mesh, &so, &seg), T2S_OK);
    uint32_t *label = malloc(sizeof(uint32_t) * acc.nf);
    t2s_clean_labels_to_input(&cl, &acc, seg.label, 0, label);
    /* over-segment further: every segment cut into octants around (1.5, 1.5, 0.5 or 1.5), i.e.
     * through flat faces and across convex edges, never along the crease */
    for (uint32_t f = 0; f < acc.nf; f++) {
        float c[3];
        face_centroid(&acc, f, c);
        label[f] = 8 * label[f] + (c[0] > 1.5f) + 2 * (c[1] > 1.5f) + 4 * (c[2] > (c[2] > 1.0f ? 1.5f : 0.5f));
    }
    uint32_t np = t2s_parts_intersect_groups(acc.nf, label, 8 * seg.nseg, NULL);
    const uint32_t before = np;
    t2s_parts_geo_stats st;
    assert_int_equal(t2s_parts_merge_geometry(&acc, &cl, NULL, label, &np, &st), T2S_OK);
    /* the parts: above z = 1 (B) or not (A) */
    uint32_t wrong = 0;
    for (uint32_t f = 0; f < acc.nf; f++) {
        float c[3];
        face_centroid(&acc, f, c);
        if (label[f] != (c[2] > 1.0f ? label[0] ^ 1u : label[0])) wrong++;
    }
    printf("slab + box: %u Katz-Tal segments, %u cut into octants -> %u parts (tiny %u, weak %u, budget %u merges), "
           "%u faces off\n", seg.nseg, before, np, st.merged_tiny, st.merged_weak, st.merged_budget, wrong);
    assert_true(before >= 12);
    assert_int_equal(np, 2);
    assert_int_equal(wrong, 0);
    t2s_seg_free(&seg);
    free(label);
    t2s_clean_free(&cl);
    t2s_mesh_free(&acc);
}

/* n disjoint cubes in one group, cube i of side size(i), on a 5-wide grid; labels by cube. */
static void cubes(uint32_t n, double (*size)(uint32_t), t2s_mesh *acc, t2s_clean *cl, uint32_t **label, uint32_t *cube_nf)
{
    memset(acc, 0, sizeof *acc);
    for (uint32_t i = 0; i < n; i++) {
        float lo[3] = {(float)(i % 5) * 8.0f, 0, (float)(i / 5) * 8.0f + (i % 5 == 0 ? 0.5f : 0.0f)};
        float sd = (float)size(i), hi[3] = {lo[0] + sd, sd, lo[2] + sd};
        t2s_mesh b;
        assert_int_equal(t2s_shape_box(lo, hi, 2, &b), T2S_OK);
        *cube_nf = b.nf;
        if (!acc->nv) *acc = b;
        else { assert_int_equal(t2s_shape_append(acc, &b), T2S_OK); t2s_mesh_free(&b); }
    }
    set_groups(acc, 0);
    assert_int_equal(t2s_geom_clean(acc, NULL, cl), T2S_OK);
    *label = malloc(sizeof(uint32_t) * acc->nf);
    for (uint32_t f = 0; f < acc->nf; f++) (*label)[f] = f / *cube_nf;
}

static double size_grow(uint32_t i) { return pow(1.1, i); }
static double size_two(uint32_t i) { return i % 2 ? 1.0 : 1.5; }

/* Twenty disjoint cubes of one group, no two alike (sides 1.1^i; nothing tiny): the budget (16)
 * joins the nearest; each cube stays whole. Twelve cubes of two sizes: the copies become one
 * part each, however far apart (2 parts, no budget needed). */
static void test_disjoint_pieces(void **state)
{
    (void)state;
    t2s_mesh acc;
    t2s_clean cl;
    uint32_t *label, cube_nf, np = 20;
    t2s_parts_geo_opts o;
    t2s_parts_geo_opts_default(&o);
    o.tiny_area = 1e-4;
    t2s_parts_geo_stats st;
    cubes(20, size_grow, &acc, &cl, &label, &cube_nf);
    assert_int_equal(t2s_parts_merge_geometry(&acc, &cl, &o, label, &np, &st), T2S_OK);
    printf("20 disjoint unlike cubes, one group: %u parts (budget merges %u)\n", np, st.merged_budget);
    assert_int_equal(np, 16);
    assert_int_equal(st.merged_budget, 4);
    for (uint32_t f = 0; f < acc.nf; f++) assert_int_equal(label[f], label[f - f % cube_nf]);
    free(label);
    t2s_clean_free(&cl);
    t2s_mesh_free(&acc);
    np = 12;
    cubes(12, size_two, &acc, &cl, &label, &cube_nf);
    assert_int_equal(t2s_parts_merge_geometry(&acc, &cl, &o, label, &np, &st), T2S_OK);
    printf("12 disjoint cubes of two sizes, one group: %u parts (weak merges %u)\n", np, st.merged_weak);
    assert_int_equal(np, 2);
    assert_int_equal(st.merged_budget, 0);
    for (uint32_t f = 0; f < acc.nf; f++) assert_int_equal(label[f], label[f % (2 * cube_nf)]);
    free(label);
    t2s_clean_free(&cl);
    t2s_mesh_free(&acc);
}

typedef struct obj_result { uint32_t groups, segments, parts; double seg_s, merge_s; } obj_result;

/* Clean, segment (Katz–Tal, levels), intersect with the groups, merge; as stage 2 without CLIP. */
static void parts_of(const t2s_scene_object *o, uint32_t levels, uint32_t **label_out, obj_result *r)
{
    t2s_clean cl;
    assert_int_equal(t2s_geom_clean(&o->mesh, NULL, &cl), T2S_OK);
    t2s_seg_opts so;
    t2s_seg_opts_default(&so, T2S_SEG_KATZ);
    so.levels = levels;
    t2s_seg seg;
    int cached;
    double t0 = t2s_now_s();
    assert_int_equal(t2s_segment_cached(&cl.mesh, &so, &seg, &cached), T2S_OK);
    r->seg_s = t2s_now_s() - t0;
    uint32_t nf = o->mesh.nf;
    uint32_t *label = malloc(sizeof(uint32_t) * nf);
    t2s_clean_labels_to_input(&cl, &o->mesh, seg.label, 0, label);
    r->segments = t2s_parts_intersect_groups(nf, label, seg.nseg, o->mesh.face_group);
    uint32_t n = r->segments;
    t2s_parts_geo_stats st;
    if (t2s_parts_merge_geometry(&o->mesh, &cl, NULL, label, &n, &st) != T2S_OK) fail_msg("%s: %s", o->id, t2s_last_error());
    r->merge_s = st.seconds;
    r->parts = n;
    t2s_seg_free(&seg);
    t2s_clean_free(&cl);
    *label_out = label;
}

static int check_scene(const char *path, const char *name)
{
    t2s_scene sc;
    if (t2s_scene_load(path, NULL, &sc) != T2S_OK) fail_msg("%s: %s", path, t2s_last_error());
    printf("%-10s %-18s %6s %7s | %8s %6s | %8s %6s | %s\n", name, "object", "faces", "groups", "segs L2", "parts",
           "segs L3", "parts", "merge ms L2/L3");
    int violations = 0;
    for (uint32_t oi = 0; oi < sc.n_objects; oi++) {
        const t2s_scene_object *o = &sc.objects[oi];
        uint32_t nf = o->mesh.nf;
        uint32_t budget = o->n_parts <= 1 ? 16 : 2 * o->n_parts;
        /* named groups present (a part can never hold two) */
        uint8_t *seen = calloc(o->n_parts + 1, 1);
        uint32_t present = 0;
        for (uint32_t f = 0; f < nf; f++)
            if (!seen[o->mesh.face_group[f]]) seen[o->mesh.face_group[f]] = 1, present++;
        free(seen);
        obj_result r[2];
        for (int li = 0; li < 2; li++) {
            uint32_t *a, *b;
            obj_result r2;
            parts_of(o, 2 + li, &a, &r[li]);
            parts_of(o, 2 + li, &b, &r2);
            assert_int_equal(r[li].parts, r2.parts);
            assert_memory_equal(a, b, sizeof(uint32_t) * nf); /* deterministic */
            if (r[li].parts > budget || r[li].parts < present) {
                fprintf(stderr, "%s/%s levels %d: %u parts, budget %u, %u groups present\n", name, o->id, 2 + li,
                        r[li].parts, budget, present);
                violations++;
            }
            /* every part inside one named group; labels dense */
            uint32_t *pg = malloc(sizeof(uint32_t) * r[li].parts);
            for (uint32_t p = 0; p < r[li].parts; p++) pg[p] = UINT32_MAX;
            for (uint32_t f = 0; f < nf; f++) {
                assert_true(a[f] < r[li].parts);
                if (pg[a[f]] == UINT32_MAX) pg[a[f]] = o->mesh.face_group[f];
                if (pg[a[f]] != o->mesh.face_group[f]) fail_msg("%s/%s: part %u crosses named groups", name, o->id, a[f]);
            }
            free(pg);
            free(a);
            free(b);
        }
        printf("%-10s %-18s %6u %7u | %8u %6u | %8u %6u | %.1f / %.1f\n", name, o->id, nf, o->n_parts, r[0].segments,
               r[0].parts, r[1].segments, r[1].parts, 1e3 * r[0].merge_s, 1e3 * r[1].merge_s);
    }
    t2s_scene_free(&sc);
    return violations;
}

static void test_demo_scene(void **state)
{
    (void)state;
    assert_int_equal(check_scene(T2S_SOURCE_DIR "/assets/demo/scene.json", "demo"), 0);
}

static void test_lounge_scene(void **state)
{
    (void)state;
    char buf[1024];
    if (!tu_shared_data("scenes/lounge/scene.json", buf, sizeof buf)) { skip(); return; }
    assert_int_equal(check_scene(buf, "lounge"), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_box_cut_through_flat),
        cmocka_unit_test(test_crease_kept),
        cmocka_unit_test(test_disjoint_pieces),
        cmocka_unit_test(test_demo_scene),
        cmocka_unit_test(test_lounge_scene),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* Segmentation: min-cut against a hand-checked graph, Rand index identities, a small box glued
 * on a big one splits at the concave crease (katz), named groups bound the segments (both
 * methods, and through the cache), and on Princeton benchmark chairs the Katz–Tal
 * over-segmentation reaches a stated accuracy, boundary recall and oracle part recovery, well
 * above one segment, and the graph initialiser beats a trivial labelling. */
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "geom/clean.h"
#include "geom/dual.h"
#include "geom/maxflow.h"
#include "geom/segeval.h"
#include "geom/segment.h"
#include "geom/shapes.h"
#include "io/off.h"

static void test_min_cut(void **state)
{
    (void)state;
    /* s=0, t=3; two paths 0-1-3 (caps 3, 1) and 0-2-3 (caps 2, 5), bridge 1-2 cap 1: max flow 4 */
    t2s_flow_edge e[] = { { 0, 1, 3 }, { 1, 3, 1 }, { 0, 2, 2 }, { 2, 3, 5 }, { 1, 2, 1 } };
    uint8_t side[4];
    double flow;
    assert_int_equal(t2s_min_cut(4, e, 5, 0, 3, side, &flow), T2S_OK);
    assert_float_equal(flow, 4.0, 1e-9);
    assert_int_equal(side[0], 1);
    assert_int_equal(side[3], 0);
}

static void test_rand_index(void **state)
{
    (void)state;
    uint32_t a[6] = { 0, 0, 0, 1, 1, 1 }, b[6] = { 5, 5, 5, 7, 7, 7 }, c[6] = { 0, 0, 0, 0, 0, 0 };
    double e;
    assert_int_equal(t2s_rand_index_error(a, b, 6, NULL, &e), T2S_OK);
    assert_float_equal(e, 0.0, 1e-12); /* relabelled: identical */
    assert_int_equal(t2s_rand_index_error(a, c, 6, NULL, &e), T2S_OK);
    assert_float_equal(e, 9.0 / 15.0, 1e-12); /* 9 of 15 pairs split in a, joined in c */
}

/* Rectangle grid from p0 along u (nu cells) and v (nv cells). */
static void add_rect(t2s_mesh *acc, const float p0[3], const float u[3], const float v[3], uint32_t nu, uint32_t nv)
{
    t2s_mesh g = {0};
    assert_int_equal(t2s_shape_rect(p0, u, v, nu, nv, &g), T2S_OK);
    assert_int_equal(t2s_shape_append(acc, &g), T2S_OK); /* an empty acc grows from nothing */
    t2s_mesh_free(&g);
}

/* A = [0,3]x[0,3]x[0,1], B = [1,2]x[1,2]x[1,2] glued on top (n cells per unit): a concave
 * crease around B */
static void make_boxes(t2s_mesh *out, uint32_t n)
{
    t2s_mesh acc = { 0 };
#define R(x, y, z, ux, uy, uz, vx, vy, vz, cu, cv) do { float p_[3] = { x, y, z }, u_[3] = { ux, uy, uz }, v_[3] = { vx, vy, vz }; \
        add_rect(&acc, p_, u_, v_, (cu) * n, (cv) * n); } while (0)
    R(0, 0, 0, 3, 0, 0, 0, 3, 0, 3, 3);             /* A bottom */
    R(0, 0, 0, 3, 0, 0, 0, 0, 1, 3, 1);             /* A walls */
    R(0, 3, 0, 3, 0, 0, 0, 0, 1, 3, 1);
    R(0, 0, 0, 0, 3, 0, 0, 0, 1, 3, 1);
    R(3, 0, 0, 0, 3, 0, 0, 0, 1, 3, 1);
    R(0, 0, 1, 3, 0, 0, 0, 1, 0, 3, 1);             /* A top around the hole */
    R(0, 2, 1, 3, 0, 0, 0, 1, 0, 3, 1);
    R(0, 1, 1, 1, 0, 0, 0, 1, 0, 1, 1);
    R(2, 1, 1, 1, 0, 0, 0, 1, 0, 1, 1);
    R(1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1);             /* B walls */
    R(1, 2, 1, 1, 0, 0, 0, 0, 1, 1, 1);
    R(1, 1, 1, 0, 1, 0, 0, 0, 1, 1, 1);
    R(2, 1, 1, 0, 1, 0, 0, 0, 1, 1, 1);
    R(1, 1, 2, 1, 0, 0, 0, 1, 0, 1, 1);             /* B top */
#undef R
    *out = acc;
}

static void test_boxes_split_at_crease(void **state)
{
    (void)state;
    const uint32_t n = 8; /* cells per unit */
    t2s_mesh acc;
    make_boxes(&acc, n);
    t2s_clean c;
    assert_int_equal(t2s_geom_clean(&acc, NULL, &c), T2S_OK);
    assert_int_equal(c.stats.boundary_edges, 0);
    assert_int_equal(c.stats.components, 1);
    t2s_seg_opts o;
    t2s_seg_opts_default(&o, T2S_SEG_KATZ);
    o.levels = 2; /* level 1 may split A first (its far corners are the farthest faces) */
    t2s_seg s;
    assert_int_equal(t2s_segment(&c.mesh, &o, &s), T2S_OK);
    /* every concave crease arc (the loop around B's base) separates two segments, and the
     * segment inside B's walls holds no more than a few A faces */
    t2s_dual d;
    assert_int_equal(t2s_dual_build(&c.mesh, &d), T2S_OK);
    uint32_t crease = 0, cut = 0;
    for (uint32_t a = 0; a < d.narc; a++) {
        if (!d.concave[a] || d.omc[a] < 0.5f) continue;
        crease++;
        if (s.label[d.arc_f[2 * a]] != s.label[d.arc_f[2 * a + 1]]) cut++;
    }
    printf("boxes: %u segments; %u of %u concave crease arcs cut\n", s.nseg, cut, crease);
    assert_int_equal(crease, 4 * n); /* 4 sides of n edges each */
    assert_true(cut >= 0.95 * crease);
    t2s_dual_free(&d);
    t2s_seg_free(&s);
    /* the graph initialiser also separates the two at this concave crease */
    t2s_seg_opts_default(&o, T2S_SEG_GRAPH);
    assert_int_equal(t2s_segment(&c.mesh, &o, &s), T2S_OK);
    assert_true(s.nseg >= 2);
    t2s_seg_free(&s);
    t2s_clean_free(&c);
    t2s_mesh_free(&acc);
}

/* labels[f] per face; 1 when some segment holds faces of two groups */
static int crosses_groups(const uint32_t *label, const uint32_t *group, uint32_t nf, uint32_t nseg)
{
    uint32_t *g = malloc(sizeof(uint32_t) * nseg);
    assert_non_null(g);
    for (uint32_t i = 0; i < nseg; i++) g[i] = UINT32_MAX;
    int crosses = 0;
    for (uint32_t f = 0; f < nf; f++) {
        assert_true(label[f] < nseg);
        if (g[label[f]] == UINT32_MAX) g[label[f]] = group[f];
        else if (g[label[f]] != group[f]) crosses = 1;
    }
    free(g);
    return crosses;
}

/* Named groups (materials, primitives, OBJ groups) bound the segments with respect_groups: the boxes split by a
 * slanted plane that follows no crease, as two groups. Without the groups some segment crosses
 * the plane (so the check can fail); with them none does, for both methods and through the
 * cache, whose key changes with the grouping. */
static void test_named_groups_bound_segments(void **state)
{
    (void)state;
    t2s_mesh acc;
    make_boxes(&acc, 6);
    t2s_clean c;
    assert_int_equal(t2s_geom_clean(&acc, NULL, &c), T2S_OK);
    t2s_mesh *m = &c.mesh;
    uint32_t *group = malloc(sizeof(uint32_t) * m->nf), *other = malloc(sizeof(uint32_t) * m->nf);
    assert_non_null(group);
    assert_non_null(other);
    for (uint32_t f = 0; f < m->nf; f++) {
        float x = 0, y = 0, z = 0;
        for (int q = 0; q < 3; q++) {
            const float *p = m->pos + 3 * m->tri[3 * f + q];
            x += p[0] / 3; y += p[1] / 3; z += p[2] / 3;
        }
        group[f] = x + 0.6f * y + 0.3f * z > 1.9f;
        other[f] = 2 + (x - 0.4f * y < 1.3f); /* another slanted plane */
    }
    const t2s_seg_method methods[2] = { T2S_SEG_KATZ, T2S_SEG_GRAPH };
    for (int q = 0; q < 2; q++) {
        t2s_seg_opts o;
        t2s_seg_opts_default(&o, methods[q]);
        o.respect_groups = 1;
        t2s_seg s;
        assert_null(m->face_group);
        assert_int_equal(t2s_segment(m, &o, &s), T2S_OK);
        int before = crosses_groups(s.label, group, m->nf, s.nseg);
        uint32_t ncomp = s.ncomp;
        t2s_seg_free(&s);
        m->face_group = group;
        assert_int_equal(t2s_segment(m, &o, &s), T2S_OK);
        printf("%s: ungrouped %s the plane; grouped %u segments, %u components (ungrouped %u)\n",
               q ? "graph" : "katz", before ? "crosses" : "keeps", s.nseg, s.ncomp, ncomp);
        assert_true(before);
        assert_false(crosses_groups(s.label, group, m->nf, s.nseg));
        assert_true(s.ncomp >= 2 && ncomp == 1);
        t2s_seg_free(&s);
        m->face_group = NULL;
    }
    /* through the cache: a regrouped mesh is a miss, and its labels keep the new groups */
    char dir[1024];
    assert_non_null(tu_tmpdir(dir, sizeof dir));
    assert_int_equal(setenv("XDG_CACHE_HOME", dir, 1), 0);
    t2s_seg_opts o;
    t2s_seg_opts_default(&o, T2S_SEG_KATZ);
    o.respect_groups = 1;
    t2s_seg s;
    int hit = -1;
    m->face_group = group;
    assert_int_equal(t2s_segment_cached(m, &o, &s, &hit), T2S_OK);
    assert_int_equal(hit, 0);
    t2s_seg_free(&s);
    assert_int_equal(t2s_segment_cached(m, &o, &s, &hit), T2S_OK);
    assert_int_equal(hit, 1);
    assert_false(crosses_groups(s.label, group, m->nf, s.nseg));
    t2s_seg_free(&s);
    m->face_group = other;
    assert_int_equal(t2s_segment_cached(m, &o, &s, &hit), T2S_OK);
    assert_int_equal(hit, 0);
    assert_false(crosses_groups(s.label, other, m->nf, s.nseg));
    t2s_seg_free(&s);
    /* groups not respected: the option is part of the key, and the plane is crossed again */
    o.respect_groups = 0;
    assert_int_equal(t2s_segment_cached(m, &o, &s, &hit), T2S_OK);
    assert_int_equal(hit, 0);
    assert_true(crosses_groups(s.label, other, m->nf, s.nseg));
    t2s_seg_free(&s);
    m->face_group = NULL;
    unsetenv("XDG_CACHE_HOME");
    tu_rmtree(dir);
    free(group);
    free(other);
    t2s_clean_free(&c);
    t2s_mesh_free(&acc);
}

static void test_segbench_chairs(void **state)
{
    (void)state;
    char buf[1024];
    if (!tu_shared_data("segbench/off/101.off", buf, sizeof buf)) { skip(); return; }
    const int ids[] = { 101, 105 };
    for (int q = 0; q < 2; q++) {
        char path[1024], dir[1024];
        snprintf(path, sizeof path, "segbench/off/%d.off", ids[q]);
        tu_shared_data(path, buf, sizeof buf);
        t2s_mesh m;
        assert_int_equal(t2s_off_load(buf, &m), T2S_OK);
        snprintf(path, sizeof path, "segbench/seg/%d", ids[q]);
        tu_shared_data(path, dir, sizeof dir);
        t2s_clean c;
        assert_int_equal(t2s_geom_clean(&m, NULL, &c), T2S_OK);
        uint32_t *lab = malloc(sizeof(uint32_t) * m.nf), *one = calloc(m.nf, sizeof(uint32_t));
        t2s_segeval_result trivial, graph;
        t2s_seg_scores katz, single;
        assert_int_equal(t2s_segeval_dir(one, m.nf, NULL, dir, &trivial), T2S_OK);
        assert_int_equal(t2s_seg_score_dir(&m, &c, one, NULL, dir, NULL, &single), T2S_OK);
        t2s_seg_opts o;
        t2s_seg s;
        t2s_seg_opts_default(&o, T2S_SEG_KATZ);
        assert_int_equal(t2s_segment(&c.mesh, &o, &s), T2S_OK);
        t2s_clean_labels_to_input(&c, &m, s.label, 0, lab);
        assert_int_equal(t2s_seg_score_dir(&m, &c, lab, NULL, dir, NULL, &katz), T2S_OK);
        t2s_seg_free(&s);
        t2s_seg_opts_default(&o, T2S_SEG_GRAPH);
        assert_int_equal(t2s_segment(&c.mesh, &o, &s), T2S_OK);
        t2s_clean_labels_to_input(&c, &m, s.label, 0, lab);
        assert_int_equal(t2s_segeval_dir(lab, m.nf, NULL, dir, &graph), T2S_OK);
        printf("chair %d: katz %u segments, accuracy %.3f, boundary recall %.3f, oracle part recovery %.3f "
               "(one segment: %.3f, %.3f, %.3f); graph (%u segs) Rand-index error %.3f, one segment %.3f\n",
               ids[q], katz.segments, katz.asa, katz.boundary_recall, katz.oracle_recovery, single.asa,
               single.boundary_recall, single.oracle_recovery, s.nseg, graph.mean_error, trivial.mean_error);
        /* the over-segmentation crosses few human boundaries at a moderate count (measured at
         * eps 0.25: 101 33 segments, 0.939 / 0.46 / 0.874; 105 70, 0.970 / 0.73 / 0.882); one
         * segment reaches the boundary of nothing */
        assert_true(katz.segments >= 10 && katz.segments <= 96);
        assert_true(katz.asa >= 0.9 && katz.asa > single.asa + 0.2);
        assert_true(katz.boundary_recall >= 0.35 && single.boundary_recall == 0.0);
        assert_true(katz.oracle_recovery >= 0.7 && katz.oracle_recovery > single.oracle_recovery + 0.4);
        assert_int_equal(katz.n_human, trivial.n_human);
        /* the graph initialiser beats the trivial labelling clearly in Rand-index error */
        assert_true(graph.mean_error < 0.35 && graph.mean_error < 0.7 * trivial.mean_error);
        t2s_seg_free(&s);
        free(lab); free(one);
        t2s_clean_free(&c);
        t2s_mesh_free(&m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_min_cut),
        cmocka_unit_test(test_rand_index),
        cmocka_unit_test(test_boxes_split_at_crease),
        cmocka_unit_test(test_named_groups_bound_segments),
        cmocka_unit_test(test_segbench_chairs),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

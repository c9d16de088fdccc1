/* Over-segmentation metrics on a flat strip of 8 x 2 unit cells (two triangles each) with known
 * answers: achievable accuracy, boundary recall within one edge ring, part recovery, the colour
 * merge round and the oracle-colour merge; the distinct colours stay apart. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "core/colour.h"
#include "geom/clean.h"
#include "geom/part_merge.h"
#include "geom/seg_metrics.h"
#include "geom/shapes.h"

typedef struct strip { t2s_mesh m; t2s_clean c; uint32_t *col; } strip; /* col: the face's cell column */

static void strip_make(strip *s)
{
    const float p0[3] = { 0, 0, 0 }, u[3] = { 8, 0, 0 }, v[3] = { 0, 2, 0 };
    memset(s, 0, sizeof *s);
    assert_int_equal(t2s_shape_rect(p0, u, v, 8, 2, &s->m), T2S_OK);
    assert_int_equal(s->m.nf, 32u);
    assert_int_equal(t2s_geom_clean(&s->m, NULL, &s->c), T2S_OK);
    s->col = malloc(sizeof(uint32_t) * s->m.nf);
    for (uint32_t f = 0; f < s->m.nf; f++) {
        float cx = 0;
        for (int k = 0; k < 3; k++) cx += s->m.pos[3 * s->m.tri[3 * f + k]] / 3;
        s->col[f] = (uint32_t)floorf(cx);
    }
}

static void strip_free(strip *s)
{
    free(s->col);
    t2s_clean_free(&s->c);
    t2s_mesh_free(&s->m);
}

/* labels from columns: lab[f] = map[col[f]] */
static void by_column(const strip *s, const uint32_t map[8], uint32_t *lab)
{
    for (uint32_t f = 0; f < s->m.nf; f++) lab[f] = map[s->col[f]];
}

static void test_accuracy_and_recall(void **state)
{
    (void)state;
    strip s;
    strip_make(&s);
    uint32_t h[32], g[32];
    const uint32_t human[8] = { 0, 0, 1, 1, 1, 1, 1, 1 }; /* boundary at x = 2 */
    by_column(&s, human, h);
    double asa, br, rec;
    /* the human labelling itself, renumbered */
    const uint32_t same[8] = { 7, 7, 3, 3, 3, 3, 3, 3 };
    by_column(&s, same, g);
    assert_int_equal(t2s_seg_asa(g, h, 32, NULL, &asa), T2S_OK);
    assert_float_equal(asa, 1.0, 1e-12);
    assert_int_equal(t2s_seg_boundary_recall(&s.c, g, h, &br), T2S_OK);
    assert_float_equal(br, 1.0, 1e-12);
    assert_int_equal(t2s_part_recovery(g, h, 32, &rec), T2S_OK);
    assert_float_equal(rec, 1.0, 1e-12);
    /* one segment: the majority part is 6 of 8 columns; no boundary; the big part has IoU 3/4,
     * the small one 1/4 */
    memset(g, 0, sizeof g);
    assert_int_equal(t2s_seg_asa(g, h, 32, NULL, &asa), T2S_OK);
    assert_float_equal(asa, 0.75, 1e-12);
    assert_int_equal(t2s_seg_boundary_recall(&s.c, g, h, &br), T2S_OK);
    assert_float_equal(br, 0.0, 1e-12);
    assert_int_equal(t2s_part_recovery(g, h, 32, &rec), T2S_OK);
    assert_float_equal(rec, 0.5, 1e-12);
    /* the cut one column off (x = 3): column 2 is wrong; the boundary is one edge ring away */
    const uint32_t off1[8] = { 0, 0, 0, 1, 1, 1, 1, 1 };
    by_column(&s, off1, g);
    assert_int_equal(t2s_seg_asa(g, h, 32, NULL, &asa), T2S_OK);
    assert_float_equal(asa, 7.0 / 8.0, 1e-12);
    assert_int_equal(t2s_seg_boundary_recall(&s.c, g, h, &br), T2S_OK);
    assert_float_equal(br, 1.0, 1e-12);
    /* two columns off (x = 4): too far */
    const uint32_t off2[8] = { 0, 0, 0, 0, 1, 1, 1, 1 };
    by_column(&s, off2, g);
    assert_int_equal(t2s_seg_boundary_recall(&s.c, g, h, &br), T2S_OK);
    assert_float_equal(br, 0.0, 1e-12);
    /* an over-segmentation (every column its own segment) crosses nothing */
    const uint32_t cols[8] = { 0, 1, 2, 3, 4, 5, 6, 7 };
    by_column(&s, cols, g);
    assert_int_equal(t2s_seg_asa(g, h, 32, NULL, &asa), T2S_OK);
    assert_float_equal(asa, 1.0, 1e-12);
    assert_int_equal(t2s_seg_boundary_recall(&s.c, g, h, &br), T2S_OK);
    assert_float_equal(br, 1.0, 1e-12);
    /* per-face weights: the accuracy counts weight, not faces */
    double w[32];
    for (uint32_t f = 0; f < 32; f++) w[f] = s.col[f] < 2 ? 3.0 : 1.0; /* each human part weighs 24 */
    memset(g, 0, sizeof g);
    assert_int_equal(t2s_seg_asa(g, h, 32, w, &asa), T2S_OK);
    assert_float_equal(asa, 0.5, 1e-12);
    strip_free(&s);
}

static void test_merge_round(void **state)
{
    (void)state;
    /* labels 0-1-2 in a chain (pairs repeat, as per shared edge); 0 and 1 within dE 3 */
    uint32_t label[6] = { 0, 0, 1, 1, 2, 2 };
    uint32_t a[] = { 0, 1, 0, 1 }, b[] = { 1, 2, 1, 2 };
    t2s_label_adj adj = { malloc(sizeof a), malloc(sizeof b), 4 };
    memcpy(adj.a, a, sizeof a);
    memcpy(adj.b, b, sizeof b);
    float *c = malloc(sizeof(float) * 9);
    const float c0[3] = { 0.20f, 0.30f, 0.40f }, c1[3] = { 0.21f, 0.30f, 0.40f }, c2[3] = { 0.6f, 0.1f, 0.1f };
    memcpy(c, c0, 12); memcpy(c + 3, c1, 12); memcpy(c + 6, c2, 12);
    assert_true(t2s_delta_e76(c0, c1) < 3.0f && t2s_delta_e76(c1, c2) > 3.0f);
    uint32_t n = 3;
    assert_int_equal(t2s_merge_round(6, label, &n, &adj, &c, 3.0f), T2S_OK);
    assert_int_equal(n, 2);
    const uint32_t want[6] = { 0, 0, 0, 0, 1, 1 };
    assert_memory_equal(label, want, sizeof want);
    assert_float_equal(c[0], 0.205f, 1e-6); /* the plain mean of the merged colours */
    assert_float_equal(c[3], 0.6f, 1e-6);
    assert_int_equal(adj.n, 2); /* the two 1-2 entries, now 0-1; the 0-1 ones are inside */
    assert_int_equal(adj.a[0] + adj.b[0], 1);
    /* nothing closer than dE 3 any more: the count stays */
    assert_int_equal(t2s_merge_round(6, label, &n, &adj, &c, 3.0f), T2S_OK);
    assert_int_equal(n, 2);
    free(c);
    t2s_label_adj_free(&adj);
}

static void test_oracle_merge(void **state)
{
    (void)state;
    strip s;
    strip_make(&s);
    uint32_t h[32], g[32], parts[32], np;
    double rec;
    const uint32_t human[8] = { 4, 4, 4, 4, 9, 9, 9, 9 };
    by_column(&s, human, h);
    /* every column a segment: the oracle colours are the human ones, everything inside a part
     * merges (one round), both parts recovered */
    const uint32_t cols[8] = { 0, 1, 2, 3, 4, 5, 6, 7 };
    by_column(&s, cols, g);
    assert_int_equal(t2s_oracle_merge(&s.m, &s.c, g, h, NULL, parts, &np, &rec), T2S_OK);
    assert_int_equal(np, 2);
    assert_float_equal(rec, 1.0, 1e-12);
    for (uint32_t f = 0; f < 32; f++) assert_int_equal(parts[f] == parts[0], h[f] == h[0]);
    /* a segment over columns 1-6 straddles the boundary: its colour is the mix, closer than
     * dE 3 to neither, so it stays; no human part has IoU >= 0.5 with any part (best 3/7) */
    const uint32_t straddle[8] = { 0, 1, 1, 1, 1, 1, 1, 2 };
    by_column(&s, straddle, g);
    assert_int_equal(t2s_oracle_merge(&s.m, &s.c, g, h, NULL, parts, &np, &rec), T2S_OK);
    assert_int_equal(np, 3);
    assert_float_equal(rec, 0.0, 1e-12);
    double asa;
    assert_int_equal(t2s_seg_asa(g, h, 32, NULL, &asa), T2S_OK);
    assert_float_equal(asa, 5.0 / 8.0, 1e-12);
    /* a straddler over columns 3-4 only: the big pieces merge with nothing across it, each part
     * keeps IoU 3/4 */
    const uint32_t small[8] = { 0, 1, 2, 3, 3, 4, 5, 6 };
    by_column(&s, small, g);
    assert_int_equal(t2s_oracle_merge(&s.m, &s.c, g, h, NULL, parts, &np, &rec), T2S_OK);
    assert_int_equal(np, 3);
    assert_float_equal(rec, 1.0, 1e-12);
    strip_free(&s);
}

static void test_distinct_colours(void **state)
{
    (void)state;
    float a[3], b[3];
    for (unsigned i = 0; i < 32; i++)
        for (unsigned j = 0; j < i; j++) {
            t2s_distinct_colour(i, a);
            t2s_distinct_colour(j, b);
            assert_true(t2s_delta_e76(a, b) > 10.0f);
        }
    /* the reference white is L* = 100, black 0 */
    const float w[3] = { 1, 1, 1 }, k[3] = { 0, 0, 0 };
    float lab[3];
    t2s_linear_to_lab(w, lab);
    assert_float_equal(lab[0], 100.0f, 1e-3);
    assert_float_equal(t2s_delta_e76(w, k), 100.0f, 1e-3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_accuracy_and_recall),
        cmocka_unit_test(test_merge_round),
        cmocka_unit_test(test_oracle_merge),
        cmocka_unit_test(test_distinct_colours),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

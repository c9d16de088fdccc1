/* core/hash, core/hmap, core/heap, core/union_find, core/clock, core/str: the one hash, hash map,
 * heap, union-find, clock and strdup of the project.
 * Cache keys change with the algorithm version and with the kind, and every build has a
 * version per cache; the map agrees with a brute-force lookup over many random fixed-size keys
 * (growth included) and keeps string keys apart by length; the heap pops in the order a sort
 * gives, ties included; the union-find agrees with brute-force set labels and keeps each set's
 * smallest index as its root; the clock never goes back and counts a sleep. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/algo_versions.h"
#include "core/clock.h"
#include "core/fs.h"
#include "core/hash.h"
#include "core/heap.h"
#include "core/hmap.h"
#include "core/rng.h"
#include "core/str.h"
#include "core/union_find.h"
#include "testutil.h"

static void test_cache_key_follows_version_and_kind(void **state)
{
    (void)state;
    uint64_t a = t2s_cache_key("segment", "0123456789abcdef");
    assert_true(a == t2s_cache_key("segment", "0123456789abcdef"));
    assert_true(a != t2s_cache_key("segment", "0123456789abcdee")); /* another algorithm version */
    assert_true(a != t2s_cache_key("eigen", "0123456789abcdef"));   /* another cache */
    assert_true(t2s_cache_key("ab", "c") != t2s_cache_key("a", "bc"));
    /* content chained on the key: same content, other version -> other key */
    float pos[3] = {1, 2, 3};
    assert_true(t2s_hash64(a, pos, sizeof pos) != t2s_hash64(t2s_cache_key("segment", "x"), pos, sizeof pos));
    assert_true(t2s_hash64(a, pos, sizeof pos) == t2s_hash64(a, pos, sizeof pos));
    pos[2] = 4;
    assert_true(t2s_hash64(a, pos, sizeof pos) != t2s_hash64(a, (float[3]){1, 2, 3}, sizeof pos));
}

static int is_version(const char *v)
{
    if (strlen(v) != 16) return 0;
    for (const char *p = v; *p; p++)
        if (!strchr("0123456789abcdef", *p)) return 0;
    return 1;
}

static void test_every_cache_has_a_generated_version(void **state)
{
    (void)state;
    assert_true(is_version(T2S_ALGO_SEGMENT));
    assert_true(is_version(T2S_ALGO_EIGEN));
    assert_true(is_version(T2S_ALGO_PIPELINES));
    /* other sources, other versions */
    assert_string_not_equal(T2S_ALGO_SEGMENT, T2S_ALGO_EIGEN);
    assert_string_not_equal(T2S_ALGO_SEGMENT, T2S_ALGO_PIPELINES);
}

static void test_hmap_fixed_keys_match_brute_force(void **state)
{
    (void)state;
    enum { N = 20000 };
    /* keys from a small range so that many repeat: (a, b) pairs */
    uint32_t (*keys)[2] = malloc(sizeof *keys * N);
    uint32_t *first = malloc(sizeof *first * N); /* brute force: index of the first equal key */
    assert_non_null(keys);
    assert_non_null(first);
    t2s_rng r;
    t2s_rng_init(&r, 7);
    for (int i = 0; i < N; i++) keys[i][0] = t2s_rng_below(&r, 150), keys[i][1] = t2s_rng_below(&r, 150);
    t2s_hmap m;
    assert_int_equal(t2s_hmap_init(&m, sizeof keys[0], 4), T2S_OK); /* grows many times */
    uint32_t distinct = 0;
    for (int i = 0; i < N; i++) {
        uint32_t v;
        int added;
        assert_int_equal(t2s_hmap_get_or_put(&m, keys[i], 0, (uint32_t)i, &v, &added), T2S_OK);
        first[i] = (uint32_t)i;
        for (int j = 0; j < i; j++)
            if (keys[j][0] == keys[i][0] && keys[j][1] == keys[i][1]) { first[i] = (uint32_t)j; break; }
        assert_int_equal(v, first[i]);
        assert_int_equal(added, first[i] == (uint32_t)i);
        distinct += (uint32_t)added;
    }
    assert_int_equal(m.n, distinct);
    assert_true(distinct > 10000 && distinct < N); /* the test had repeats and new keys */
    for (int i = 0; i < N; i++) assert_int_equal(t2s_hmap_get(&m, keys[i], 0), first[i]);
    uint32_t absent[2] = {150, 0};
    assert_int_equal(t2s_hmap_get(&m, absent, 0), T2S_HMAP_NONE);
    /* put replaces */
    assert_int_equal(t2s_hmap_put(&m, keys[0], 0, 12345), T2S_OK);
    assert_int_equal(t2s_hmap_get(&m, keys[0], 0), 12345);
    assert_int_equal(m.n, distinct);
    assert_int_not_equal(t2s_hmap_put(&m, keys[0], 0, T2S_HMAP_NONE), T2S_OK); /* reserved */
    t2s_clear_error();
    t2s_hmap_free(&m);
    free(keys);
    free(first);
}

static void test_hmap_string_keys(void **state)
{
    (void)state;
    t2s_hmap m;
    assert_int_equal(t2s_hmap_init(&m, 0, 0), T2S_OK);
    char buf[32];
    for (uint32_t i = 0; i < 3000; i++) {
        int n = snprintf(buf, sizeof buf, "tok%u</w>", i);
        assert_int_equal(t2s_hmap_put(&m, buf, (size_t)n, i), T2S_OK);
    }
    for (uint32_t i = 0; i < 3000; i++) {
        int n = snprintf(buf, sizeof buf, "tok%u</w>", i);
        assert_int_equal(t2s_hmap_get(&m, buf, (size_t)n), i);
    }
    /* a prefix, an empty string and a string with a NUL are other keys */
    assert_int_equal(t2s_hmap_get(&m, "tok1", 4), T2S_HMAP_NONE);
    assert_int_equal(t2s_hmap_get(&m, "", 0), T2S_HMAP_NONE);
    assert_int_equal(t2s_hmap_put(&m, "", 0, 7), T2S_OK);
    assert_int_equal(t2s_hmap_put(&m, "a\0b", 3, 8), T2S_OK);
    assert_int_equal(t2s_hmap_get(&m, "", 0), 7);
    assert_int_equal(t2s_hmap_get(&m, "a", 1), T2S_HMAP_NONE);
    assert_int_equal(t2s_hmap_get(&m, "a\0b", 3), 8);
    assert_int_equal(m.n, 3002);
    t2s_hmap_free(&m);
}

typedef struct item { double key; uint32_t id, payload; } item;
static int item_before(const item *a, const item *b)
{
    if (a->key != b->key) return a->key < b->key;
    return a->id < b->id;
}
static int item_cmp(const void *x, const void *y)
{
    const item *a = x, *b = y;
    return item_before(a, b) ? -1 : item_before(b, a) ? 1 : 0;
}
T2S_HEAP_DEFINE(item_heap, item, item_before)

static void test_heap_pops_in_sorted_order(void **state)
{
    (void)state;
    enum { N = 5000 };
    item *all = malloc(sizeof *all * N);
    assert_non_null(all);
    t2s_rng r;
    t2s_rng_init(&r, 11);
    item_heap h = {0};
    size_t pushed = 0, popped = 0;
    item *out = malloc(sizeof *out * N);
    assert_non_null(out);
    /* pushes and pops interleaved, many equal keys (ties broken by id) */
    for (uint32_t i = 0; i < N; i++) {
        all[i] = (item){(double)t2s_rng_below(&r, 50), i, t2s_rng_u32(&r)};
        assert_int_equal(item_heap_push(&h, all[i]), 0);
        pushed++;
        if (t2s_rng_below(&r, 3) == 0) {
            item top = item_heap_pop(&h);
            /* nothing still in the heap comes before what was popped */
            for (size_t k = 0; k < h.n; k++) assert_false(item_before(&h.e[k], &top));
            popped++;
        }
    }
    assert_int_equal(h.n, pushed - popped);
    size_t rest = h.n;
    for (size_t k = 0; k < rest; k++) out[k] = item_heap_pop(&h);
    assert_int_equal(h.n, 0);
    for (size_t k = 0; k + 1 < rest; k++) assert_true(item_before(&out[k], &out[k + 1]));
    /* the last pops are the remaining entries sorted */
    item *sorted = malloc(sizeof *sorted * rest);
    assert_non_null(sorted);
    memcpy(sorted, out, sizeof *out * rest);
    qsort(sorted, rest, sizeof *sorted, item_cmp);
    assert_memory_equal(sorted, out, sizeof *out * rest);
    item_heap_free(&h);
    free(all);
    free(out);
    free(sorted);
}

/* Random unions against labels kept by brute force (relabel the whole set on every union). */
static void test_union_find_matches_brute_force(void **state)
{
    (void)state;
    enum { N = 1500 };
    uint32_t *p = malloc(sizeof *p * N), *lab = malloc(sizeof *lab * N);
    assert_non_null(p);
    assert_non_null(lab);
    t2s_uf_init(p, N);
    for (uint32_t i = 0; i < N; i++) assert_int_equal(t2s_uf_find(p, i), i);
    for (uint32_t i = 0; i < N; i++) lab[i] = i;
    t2s_rng r;
    t2s_rng_init(&r, 5);
    for (int step = 0; step < 1300; step++) {
        uint32_t a = t2s_rng_below(&r, N), b = t2s_rng_below(&r, N);
        uint32_t la = lab[a], lb = lab[b], keep = la < lb ? la : lb; /* smallest member: labels are minima */
        for (uint32_t i = 0; i < N; i++)
            if (lab[i] == la || lab[i] == lb) lab[i] = keep;
        assert_int_equal(t2s_uf_union(p, a, b), keep); /* the joined set's root: its smallest index */
        if (step % 100 == 0 || step == 1299)
            for (uint32_t i = 0; i < N; i++) assert_int_equal(t2s_uf_find(p, i), lab[i]);
    }
    /* a union inside one set changes nothing */
    uint32_t before = t2s_uf_find(p, 7);
    assert_int_equal(t2s_uf_union(p, 7, 7), before);
    /* link: the caller's choice of root, also the larger index */
    t2s_uf_init(p, 4);
    t2s_uf_link(p, 3, 0);
    t2s_uf_link(p, 3, 1);
    assert_int_equal(t2s_uf_find(p, 0), 3);
    assert_int_equal(t2s_uf_find(p, 1), 3);
    assert_int_equal(t2s_uf_find(p, 2), 2);
    assert_int_equal(t2s_uf_union(p, 2, 0), 2);
    assert_int_equal(t2s_uf_find(p, 1), 2);
    free(p);
    free(lab);
}

static void test_clock_is_monotonic(void **state)
{
    (void)state;
    double last = t2s_now_ms();
    for (int i = 0; i < 100000; i++) {
        double t = t2s_now_ms();
        assert_true(t >= last);
        last = t;
    }
    double s0 = t2s_now_s(), m0 = t2s_now_ms();
    assert_true(fabs(s0 * 1e3 - m0) < 50.0); /* one clock in two units */
    struct timespec ts = {0, 20 * 1000 * 1000};
    while (nanosleep(&ts, &ts) != 0) {}
    assert_true(t2s_now_ms() - m0 >= 19.9);
    assert_true(t2s_now_s() - s0 >= 0.0199);
}

static void test_strdup_and_stem(void **state)
{
    (void)state;
    assert_null(t2s_strdup(NULL));
    const char *text = "a chair";
    char *d = t2s_strdup(text);
    assert_non_null(d);
    assert_ptr_not_equal(d, text);
    assert_string_equal(d, text);
    free(d);
    static const char *cases[][2] = {{"dir/chair.obj", "chair"}, {"chair", "chair"}, {"a.b/c", "c"},
                                     {"x/scene.tar.gz", "scene.tar"}, {".hidden", ".hidden"}, {"d/", ""}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *s = t2s_path_stem(cases[i][0]);
        assert_non_null(s);
        assert_string_equal(s, cases[i][1]);
        free(s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cache_key_follows_version_and_kind),
        cmocka_unit_test(test_every_cache_has_a_generated_version),
        cmocka_unit_test(test_hmap_fixed_keys_match_brute_force),
        cmocka_unit_test(test_hmap_string_keys),
        cmocka_unit_test(test_heap_pops_in_sorted_order),
        cmocka_unit_test(test_union_find_matches_brute_force),
        cmocka_unit_test(test_clock_is_monotonic),
        cmocka_unit_test(test_strdup_and_stem),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

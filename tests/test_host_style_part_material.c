/* The parts' roughness and metallic table (style/materials/part_material.h, docs/pbr.md):
 * names say materials by their words (case, separators and camelCase split, prefixes such as
 * "wooden"), the first word of a name that says one decides, names come before the class, the
 * class default comes from its last matching word and is never metallic, and only a name saying
 * metal gives metallic 1. */
#include <string.h>

#include "style/materials/part_material.h"
#include "testutil.h"

static void assert_name(const char *name, int want)
{
    int got = t2s_partmat_of_name(name);
    if (got != want)
        fail_msg("'%s': got %s, want %s", name ? name : "(null)", got >= 0 ? t2s_partmat_row(got)->name : "none",
                 want >= 0 ? t2s_partmat_row(want)->name : "none");
}

static void test_names(void **state)
{
    (void)state;
    assert_name("Leather", T2S_PARTMAT_leather);
    assert_name("sofa_leather.001", T2S_PARTMAT_leather);
    assert_name("MetalLegs", T2S_PARTMAT_metal);
    assert_name("legs_chrome", T2S_PARTMAT_metal);
    assert_name("Brushed Aluminium", T2S_PARTMAT_metal);
    assert_name("wooden_top", T2S_PARTMAT_wood);
    assert_name("OakVeneer", T2S_PARTMAT_wood);
    assert_name("upholstered-seat", T2S_PARTMAT_fabric);
    assert_name("VELVET", T2S_PARTMAT_fabric);
    assert_name("glass.002", T2S_PARTMAT_glass);
    assert_name("Porcelain", T2S_PARTMAT_ceramic);
    assert_name("marble_top", T2S_PARTMAT_marble);
    assert_name("Stone", T2S_PARTMAT_stone);
    assert_name("plastic_cap", T2S_PARTMAT_plastic);
    assert_name("wood_metal", T2S_PARTMAT_wood);   /* the first word that says one */
    assert_name("MetalWood", T2S_PARTMAT_metal);
    /* names that say nothing: no material, and no word matched inside another */
    assert_name("part3", -1);
    assert_name("Cube.001", -1);
    assert_name("seat", -1);
    assert_name("", -1);
    assert_name(NULL, -1);
}

static void test_classes(void **state)
{
    (void)state;
    assert_int_equal(t2s_partmat_of_class("sofa"), T2S_PARTMAT_fabric);
    assert_int_equal(t2s_partmat_of_class("armchair"), T2S_PARTMAT_fabric);
    assert_int_equal(t2s_partmat_of_class("side table"), T2S_PARTMAT_wood);
    assert_int_equal(t2s_partmat_of_class("chairs"), T2S_PARTMAT_wood);
    assert_int_equal(t2s_partmat_of_class("Vase"), T2S_PARTMAT_ceramic);
    assert_int_equal(t2s_partmat_of_class("lamp"), T2S_PARTMAT_plastic);
    assert_int_equal(t2s_partmat_of_class("sofa bed"), T2S_PARTMAT_fabric);
    assert_int_equal(t2s_partmat_of_class("spaceship"), -1);
    assert_int_equal(t2s_partmat_of_class(NULL), -1);
    /* no class default is a metal: metallic comes from names alone */
    static const char *classes[] = {"sofa", "chair", "table", "lamp", "vase", "refrigerator", "mirror", "book", "tv"};
    for (size_t i = 0; i < sizeof classes / sizeof classes[0]; i++) {
        t2s_partmat_pick p = t2s_partmat_pick_for(classes[i], NULL, 0);
        assert_int_equal(p.from, T2S_PARTMAT_FROM_CLASS);
        assert_true(p.metallic == 0.0f);
        assert_true(p.material != T2S_PARTMAT_metal);
    }
}

static void test_pick(void **state)
{
    (void)state;
    const char *names[2] = {"Chrome_Mat", "seat"};
    t2s_partmat_pick p = t2s_partmat_pick_for("sofa", names, 2);
    assert_int_equal(p.material, T2S_PARTMAT_metal);
    assert_int_equal(p.from, T2S_PARTMAT_FROM_NAME);
    assert_true(p.metallic == 1.0f && p.roughness == t2s_partmat_row(T2S_PARTMAT_metal)->roughness);
    const char *none[2] = {NULL, "part0"};
    p = t2s_partmat_pick_for("sofa", none, 2); /* found by segmentation alone: the class */
    assert_int_equal(p.material, T2S_PARTMAT_fabric);
    assert_int_equal(p.from, T2S_PARTMAT_FROM_CLASS);
    assert_true(p.roughness == t2s_partmat_row(T2S_PARTMAT_fabric)->roughness && p.metallic == 0.0f);
    p = t2s_partmat_pick_for("spaceship", none, 2);
    assert_int_equal(p.material, -1);
    assert_int_equal(p.from, T2S_PARTMAT_FROM_DEFAULT);
    assert_true(p.roughness == T2S_PART_DEFAULT_ROUGHNESS && p.metallic == 0.0f);
    /* the table's rows: metallic 1 only on metal, every value a valid glTF factor */
    for (int i = 0; i < T2S_PARTMAT_COUNT; i++) {
        const t2s_partmat *r = t2s_partmat_row(i);
        assert_true(r->roughness > 0.0f && r->roughness <= 1.0f);
        assert_true(r->metallic == (i == T2S_PARTMAT_metal ? 1.0f : 0.0f));
        assert_true(strlen(r->words) > 0);
    }
    assert_null(t2s_partmat_row(-1));
    assert_null(t2s_partmat_row(T2S_PARTMAT_COUNT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_classes),
        cmocka_unit_test(test_pick),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* Every op the generic harness knows (tests/op_harness: descriptors in ops_<area>.c), one cmocka
 * case per descriptor, named as the descriptor: forward vs the C reference (nmse <= 1e-7),
 * backward vs 4-point finite differences (nmse <= 1e-6), validation layer on; and matmul's
 * weight-upload checks. The op filter T2S_TEST_OP (same patterns as T2S_TEST_CASE,
 * support/testutil.h) picks the ops: the ctest entries test_nn_ops_matmul (and its _lanes16
 * twin) and test_nn_ops_attention are those ops, test_nn_ops every other one
 * (T2S_TEST_OP='-matmul*,-attention*'). */
#include <stdio.h>
#include <stdlib.h>

#include "nn/ops_internal.h" /* nn_texel_reads */
#include "op_harness/op_harness.h"
#include "testutil.h"

/* Both read paths of the row ops: texel views where the device takes them (llvmpipe) and
 * storage buffers (GPUs, and ranges a texel view cannot cover). */
static void run_desc(void **state)
{
    const oh_desc *d = *state;
    for (int texel = 1; texel >= (d->one_read_path ? 1 : 0); texel--) {
        nn_texel_reads = texel;
        oh_run(d);
    }
    nn_texel_reads = 1;
}

int main(void)
{
    static const oh_desc *const tables[] = {oh_ops_eltwise, oh_ops_norm, oh_ops_reduce, oh_ops_matmul,
                                            oh_ops_attention};
    static const struct CMUnitTest extra[] = {
        {"matmul fp16 range", oh_matmul_f16_range, NULL, NULL, NULL},
        {"matmul slab layout", oh_matmul_slab_layout, NULL, NULL, NULL},
    };
    size_t n = sizeof extra / sizeof extra[0];
    for (size_t t = 0; t < sizeof tables / sizeof tables[0]; t++)
        for (const oh_desc *d = tables[t]; d->name; d++) n++;
    struct CMUnitTest *tests = malloc(n * sizeof *tests);
    size_t k = 0;
    for (size_t t = 0; t < sizeof tables / sizeof tables[0]; t++)
        for (const oh_desc *d = tables[t]; d->name; d++)
            tests[k++] = (struct CMUnitTest){d->name, run_desc, NULL, NULL, (void *)d};
    for (size_t e = 0; e < sizeof extra / sizeof extra[0]; e++) tests[k++] = extra[e];
    /* T2S_TEST_OP: which ops this run covers (tests/CMakeLists.txt splits the ctest entries by it);
     * T2S_TEST_CASE then picks among them, as in every test binary */
    struct CMUnitTest *ops = malloc(n * sizeof *ops);
    size_t n_ops = tu_filter_cases("T2S_TEST_OP", "test_nn_ops", tests, n, ops);
    int failed = n_ops ? tu_run_group("test_nn_ops", ops, n_ops, tu_gpu_setup, tu_gpu_teardown) : 1;
    free(tests), free(ops);
    return tu_exit(failed);
}

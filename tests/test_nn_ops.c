/* Every op the generic harness knows (tests/op_harness: descriptors in ops_<area>.c), one cmocka
 * test per descriptor: forward vs the C reference (nmse <= 1e-7), backward vs 4-point finite
 * differences (nmse <= 1e-6), validation layer on. */
#include <stdio.h>

#include "nn/ops_internal.h" /* nn_texel_reads */
#include "op_harness/op_harness.h"
#include "testutil.h"

/* Both read paths of the row ops: texel views where the device takes them (llvmpipe) and
 * storage buffers (GPUs, and ranges a texel view cannot cover). */
static void run_desc(void **state)
{
    for (int texel = 1; texel >= 0; texel--) {
        nn_texel_reads = texel;
        oh_run(*state);
    }
    nn_texel_reads = 1;
}

int main(void)
{
    static const oh_desc *const tables[] = {oh_ops_eltwise, oh_ops_norm, oh_ops_reduce};
    struct CMUnitTest tests[64];
    size_t n = 0;
    for (size_t t = 0; t < sizeof tables / sizeof tables[0]; t++)
        for (const oh_desc *d = tables[t]; d->name; d++) {
            if (n == sizeof tests / sizeof tests[0]) {
                fprintf(stderr, "test_nn_ops: more than %zu descriptors: enlarge tests[]\n", n);
                return 1;
            }
            tests[n++] = (struct CMUnitTest){d->name, run_desc, NULL, NULL, (void *)d};
        }
    return tu_exit(_cmocka_run_group_tests("test_nn_ops", tests, n, tu_gpu_setup, tu_gpu_teardown));
}

/* One generic harness for the nn ops (as ggml's test-backend-ops): each op is a descriptor (its
 * inputs' shapes and value ranges per case, the C reference of the forward in double, the GPU
 * forward and backward through the op's C wrapper), and one runner checks every case of every
 * descriptor the same way:
 *   forward:  output 0 vs the reference, normalised MSE <= TU_NMSE_TOL (1e-7);
 *   backward: the gradient of L = sum_j w_j y_j (w random, given to the op as dy) with respect to
 *             each input in grad_mask vs 4-point central differences of the reference in double
 *             (h = 1e-3, truncation O(h^4) ~ 1e-12), normalised MSE <= OH_FD_TOL (1e-6);
 * under the validation layer, which must stay silent. Adding an op: its shader, one row in
 * src/gpu/op_table.def, the C wrapper, and one descriptor in the ops_<area>.c table here (a new
 * table also goes into test_nn_ops.c's list). A descriptor's name is its cmocka case name, and
 * the op filter selects by it: T2S_TEST_OP='matmul*' runs only those (docs/testing.md). */
#ifndef T2S_TESTS_OP_HARNESS_H
#define T2S_TESTS_OP_HARNESS_H

#include <stdint.h>

#include "nn/ops.h"

#define OH_MAX_IN 4
#define OH_MAX_OUT 6
#define OH_FD_TOL 1e-6

/* One problem size. rows x cols is the case's main shape; extra, mode and batch mean what the
 * descriptor says (broadcast length, causal window; matmul: rows x cols = M x N, extra = K, mode
 * = transposes, activation, bias; attention: sequence, head dim, heads, causal, batch).
 * fwd_only: the backward is not compared for this case (its exact gradient is zero, e.g.
 * LayerNorm over a single column, where any rounding of the GPU's zero would count as an
 * infinite relative error; or finite differences would take too long at this size). param: the
 * descriptor's param, set by the runner in the copy it hands to the descriptor's functions. */
typedef struct oh_case {
    uint32_t rows, cols, extra;
    int fwd_only;
    uint32_t mode, batch;
    const void *param;
} oh_case;

/* A 2-D shape (a vector is 1 x n). */
typedef struct oh_shape {
    uint32_t rows, cols;
} oh_shape;

typedef struct oh_desc {
    const char *name;
    int n_in;                      /* inputs in[0 .. n_in-1], uniform in [lo[i], hi[i]] */
    float lo[OH_MAX_IN], hi[OH_MAX_IN];
    int n_out;                     /* out[0] is compared; out[1..] are state the backward reads, or scratch */
    uint32_t grad_mask;            /* bit i: bwd writes din[i], compared with finite differences */
    const oh_case *cases;
    int n_cases;
    /* the shapes of in[] and out[] for a case */
    void (*shapes)(const oh_case *c, oh_shape *in, oh_shape *out);
    /* optional: adjust the random inputs (e.g. keep them away from a kink) */
    void (*prepare)(const oh_case *c, float *const *in);
    /* out0 = the op on in[], in double */
    void (*ref)(const oh_case *c, const double *const *in, double *out0);
    void (*fwd)(gpu_seq *s, const oh_case *c, const nn_tensor *in, nn_tensor *out);
    /* din[i] for each i in grad_mask (the others are unset) from dout = dL/dout[0]; NULL when
     * grad_mask is 0 */
    void (*bwd)(gpu_seq *s, const oh_case *c, const nn_tensor *in, const nn_tensor *out, const nn_tensor *dout,
                nn_tensor *din);
    /* Optional, for descriptors that share functions (matmul's kernel variants and weight
     * storages): what the functions read as c->param. */
    const void *param;
    /* optional: put input i (shape s, values x) on the device another way than
     * nn_tensor_from_host (matmul's fp16 and slab-stored B); the runner frees it */
    void (*upload)(const oh_case *c, int i, const float *x, oh_shape s, nn_tensor *t);
    /* optional: why this device cannot run the descriptor (a SKIP line), or NULL */
    const char *(*unsupported)(const void *param);
    /* 1: the op does not read through the row ops' texel-or-storage switch (nn_texel_reads), or
     * only through row ops that have their own descriptors: test_nn_ops runs it once, with
     * texel reads on, instead of once per read path */
    int one_read_path;
} oh_desc;

/* Every case of d, as described above (cmocka assertions). */
void oh_run(const oh_desc *d);

/* The descriptor tables, one per area of ops (ops_<area>.c), each ending with a NULL name. */
extern const oh_desc oh_ops_eltwise[], oh_ops_norm[], oh_ops_reduce[], oh_ops_matmul[], oh_ops_attention[];

/* Checks of matmul's weight uploads that are not an op (ops_matmul.c; cmocka tests) */
void oh_matmul_f16_range(void **state);
void oh_matmul_slab_layout(void **state);

#endif

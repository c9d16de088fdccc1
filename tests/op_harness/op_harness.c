/* The runner of tests/op_harness/op_harness.h. */
#include "op_harness.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

typedef struct harness_case {
    const oh_desc *d;
    const oh_case *c;
    oh_shape in_shape[OH_MAX_IN], out_shape[OH_MAX_OUT];
    size_t n_in[OH_MAX_IN], n_out0;
    double *x[OH_MAX_IN]; /* the inputs in double, one perturbed by the finite differences */
    double *y;
} harness_case;

static size_t numel(oh_shape s) { return (size_t)s.rows * s.cols; }

static void *xmalloc(size_t bytes)
{
    void *p = malloc(bytes ? bytes : 1);
    assert_non_null(p);
    return p;
}

static nn_tensor upload(const float *x, oh_shape s)
{
    nn_tensor t;
    assert_int_equal(nn_tensor_from_host(tu_gpu, 2, (uint32_t[]){s.rows, s.cols}, x, &t), T2S_OK);
    return t;
}

static nn_tensor alloc(oh_shape s)
{
    nn_tensor t;
    assert_int_equal(nn_tensor_alloc_2d(tu_gpu, s.rows, s.cols, &t), T2S_OK);
    return t;
}

static float *download(const nn_tensor *t)
{
    float *x = xmalloc(nn_numel(t) * sizeof *x);
    assert_int_equal(nn_tensor_download(tu_gpu, t, x), T2S_OK);
    return x;
}

/* L = sum_j w_j y_j(x) with the current inputs */
static double loss(harness_case *h, const float *w)
{
    h->d->ref(h->c, (const double *const *)h->x, h->y);
    double s = 0;
    for (size_t j = 0; j < h->n_out0; j++) s += w[j] * h->y[j];
    return s;
}

/* dL/d in[i] by 4-point central differences, h = 1e-3 */
static void fd_grad(harness_case *h, int i, const float *w, float *grad)
{
    const double step = 1e-3, off[4] = {-2 * step, -step, step, 2 * step};
    for (size_t k = 0; k < h->n_in[i]; k++) {
        double x0 = h->x[i][k], l[4];
        for (int q = 0; q < 4; q++) {
            h->x[i][k] = x0 + off[q];
            l[q] = loss(h, w);
        }
        h->x[i][k] = x0;
        grad[k] = (float)((l[0] - 8 * l[1] + 8 * l[2] - l[3]) / (12 * step));
    }
}

static void run_case(const oh_desc *d, int ci)
{
    oh_case c = d->cases[ci];
    c.param = d->param;
    harness_case h = {.d = d, .c = &c};
    d->shapes(h.c, h.in_shape, h.out_shape);
    h.n_out0 = numel(h.out_shape[0]);
    int bwd = d->grad_mask && !h.c->fwd_only;
    float *in[OH_MAX_IN] = {0};
    nn_tensor tin[OH_MAX_IN], tout[OH_MAX_OUT], tdin[OH_MAX_IN], tdout;
    for (int i = 0; i < d->n_in; i++) {
        h.n_in[i] = numel(h.in_shape[i]);
        in[i] = xmalloc(h.n_in[i] * sizeof(float));
        tu_fill_uniform(in[i], h.n_in[i], d->lo[i], d->hi[i], 1000u * (uint64_t)ci + 17u * (uint64_t)i + strlen(d->name));
    }
    if (d->prepare) d->prepare(h.c, in);
    for (int i = 0; i < d->n_in; i++) {
        if (d->upload)
            d->upload(h.c, i, in[i], h.in_shape[i], &tin[i]);
        else
            tin[i] = upload(in[i], h.in_shape[i]);
    }
    for (int o = 0; o < d->n_out; o++) tout[o] = alloc(h.out_shape[o]);
    float *w = xmalloc(h.n_out0 * sizeof *w);
    tu_fill_uniform(w, h.n_out0, -1, 1, 7u + (uint64_t)ci);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    d->fwd(s, h.c, tin, tout);
    if (bwd) {
        tdout = upload(w, h.out_shape[0]);
        for (int i = 0; i < d->n_in; i++)
            if ((d->grad_mask >> i) & 1) tdin[i] = alloc(h.in_shape[i]);
        d->bwd(s, h.c, tin, tout, &tdout, tdin);
    }
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    gpu_seq_destroy(s);
    tu_assert_no_validation_messages();

    for (int i = 0; i < d->n_in; i++) {
        h.x[i] = xmalloc(h.n_in[i] * sizeof(double));
        for (size_t k = 0; k < h.n_in[i]; k++) h.x[i][k] = in[i][k];
    }
    h.y = xmalloc(h.n_out0 * sizeof *h.y);
    d->ref(h.c, (const double *const *)h.x, h.y);
    float *ref = xmalloc(h.n_out0 * sizeof *ref), *got = download(&tout[0]);
    for (size_t j = 0; j < h.n_out0; j++) ref[j] = (float)h.y[j];
    char what[200], shape[80];
    snprintf(shape, sizeof shape, "case %d (%u x %u, %u; mode %#x, batch %u)", ci, h.c->rows, h.c->cols, h.c->extra,
             h.c->mode, h.c->batch);
    snprintf(what, sizeof what, "%s forward, %s", d->name, shape);
    tu_assert_nmse(what, got, ref, h.n_out0, TU_NMSE_TOL);
    free(ref), free(got);
    for (int i = 0; bwd && i < d->n_in; i++) {
        if (!((d->grad_mask >> i) & 1)) continue;
        float *fd = xmalloc(h.n_in[i] * sizeof *fd), *dx = download(&tdin[i]);
        fd_grad(&h, i, w, fd);
        snprintf(what, sizeof what, "%s backward d(input %d) vs finite differences, %s", d->name, i, shape);
        tu_assert_nmse(what, dx, fd, h.n_in[i], OH_FD_TOL);
        free(fd), free(dx);
        nn_tensor_free(tu_gpu, &tdin[i]);
    }
    if (bwd) nn_tensor_free(tu_gpu, &tdout);
    for (int i = 0; i < d->n_in; i++) free(in[i]), free(h.x[i]), nn_tensor_free(tu_gpu, &tin[i]);
    for (int o = 0; o < d->n_out; o++) nn_tensor_free(tu_gpu, &tout[o]);
    free(w), free(h.y);
}

void oh_run(const oh_desc *d)
{
    assert_true(d->n_in >= 1 && d->n_in <= OH_MAX_IN && d->n_out >= 1 && d->n_out <= OH_MAX_OUT && d->n_cases >= 1);
    assert_true((d->grad_mask >> d->n_in) == 0 && (d->grad_mask == 0) == (d->bwd == NULL));
    const char *why = d->unsupported ? d->unsupported(d->param) : NULL;
    if (why) {
        tu_skip_note(0, "%s: %s", d->name, why);
        return;
    }
    for (int ci = 0; ci < d->n_cases; ci++) run_case(d, ci);
}

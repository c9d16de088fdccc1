/* LNSF, the local neural style field of one object (Text2Scene stage 4), on the device.
 *
 * Per surface point n (an object's vertex):
 *   x0 = [cos 2 pi B p | sin 2 pi B p | phi_1..128(n)]   (384 inputs; B in R^{128x3}, B_ij ~ N(0, 5^2),
 *        sampled once from the seed and saved with the weights; p in the object's unit box;
 *        phi = Laplace-Beltrami eigenfunctions scaled to [-1, 1] by the geometry code)
 *   h1 = relu(W1 x0 + b1 + E[part])          E: a learned 256-wide embedding per part id
 *   h2..h4 = relu(W h + b)                   (shared trunk: layers 1-4, 256 wide)
 *   colour head:  h5 = relu(W5 h4 + b5),  F = tanh(W6 h5 + b6)  (3),  colour = clamp(base[part] + 0.3 F, 0, 1)
 *   displacement head (optional): same shape, D = tanh(.) (1), offset along the normal = 0.1 D
 * So five 256-wide ReLU layers per output, heads sharing the first four, tanh at the end; the
 * output layers (W6, b6) are zero-initialised, so training starts exactly at the base colours
 * and zero displacement. Other layers: PyTorch's Linear init, U(+-1/sqrt(fan_in)).
 *
 * Part id: a learned embedding added to layer 1 (not a one-hot input). One-hot input through a
 * linear layer IS such an embedding (its weight columns), so the function class is the same;
 * the embedding just has exactly n_parts rows for this object instead of a fixed maximum that
 * would either cap the part count or waste 1st-layer columns on every point.
 *
 * Training: forward and backward over all N points are recorded into one gpu_seq (features are
 * built once by t2s_lnsf_set_inputs), then the Adam step (style/field/optim.h) on every weight; or
 * over the vertices the step's views see only, with the same gradients: for fixed geometry the
 * whole step (t2s_lnsf_vstep, below), with displacement the backward (t2s_lnsf_dstep).
 * Gradients: t2s_lnsf_record_backward OVERWRITES lnsf->opt.grad. Weights, Adam moments, the
 * schedule and B are saved/loaded through the project's checkpoint container. */
#ifndef T2S_STYLE_FIELD_LNSF_H
#define T2S_STYLE_FIELD_LNSF_H

#include <stdint.h>

#include "nn/tensor.h"
#include "style/field/optim.h"

#define T2S_LNSF_FOURIER 128 /* rows of B: 256 Fourier features */
#define T2S_LNSF_EIG 128
#define T2S_LNSF_IN (2 * T2S_LNSF_FOURIER + T2S_LNSF_EIG)
#define T2S_LNSF_WIDTH 256
#define T2S_LNSF_SIGMA 5.0f
#define T2S_LNSF_ALPHA 0.3f
#define T2S_LNSF_DISP_SCALE 0.1f

typedef struct t2s_lnsf_cfg {
    uint32_t n_points, n_parts;
    int displacement;   /* 1: second head for the offset along the normal */
    uint64_t seed;      /* B and the initial weights */
    t2s_optim_cfg optim; /* T2S_OPTIM_DEFAULT(5e-4f) */
} t2s_lnsf_cfg;

/* Element offsets of every weight in the flat parameter vector (row-major [out, in], rows
 * w_ld / dw_ld floats apart). */
typedef struct t2s_lnsf_layout {
    uint32_t w[7], b[7];   /* layers 1..4 (index 1-4), colour head 5, 6; index 0 unused */
    uint32_t emb;          /* [n_parts x 256] */
    uint32_t dw5, db5, dw6, db6; /* displacement head (when enabled) */
    uint32_t w_ld[7], dw5_ld, dw6_ld; /* row strides */
    uint32_t total;
} t2s_lnsf_layout;
/* The 256-row weights' rows are T2S_LNSF_ROW_PAD floats longer than their inputs (zeros, which
 * get zero gradients and stay zero): the forward's x.W^T reads 64 rows of W at once, and rows
 * 256 or 384 floats apart (1 or 1.5 KiB) fall into a few of the L1 cache's sets and evict each
 * other; 4 floats more spread them (docs/performance.md, "Rows that share cache sets"). */
#define T2S_LNSF_ROW_PAD 4u
void t2s_lnsf_layout_of(uint32_t n_parts, int displacement, t2s_lnsf_layout *out);
/* The same blocks without the row padding: the checkpoint's layout (format version 2). */
void t2s_lnsf_layout_packed(uint32_t n_parts, int displacement, t2s_lnsf_layout *out);
/* Copy a parameter vector from one layout of a model to another (dst's padding zeroed). */
void t2s_lnsf_relayout(const t2s_lnsf_layout *from, const float *src, const t2s_lnsf_layout *to, float *dst);

typedef struct t2s_lnsf {
    gpu_ctx *gpu;
    t2s_lnsf_cfg cfg;
    t2s_lnsf_layout lay;
    t2s_optim opt;              /* parameters, gradients, Adam moments, schedule */
    float bmat[T2S_LNSF_FOURIER * 3];
    nn_tensor part, base;       /* [N] int32, [n_parts x 3] */
    nn_tensor x0;               /* [N x 384] */
    nn_tensor h[5];             /* h[1..4] trunk activations */
    nn_tensor h5c, h5d, f, d;   /* head activations, tanh outputs [N x 3], [N x 1] */
    nn_tensor da, db, dzc, dzd; /* backward scratch (dzc [N x 4], 4th column 0) */
    nn_tensor w6s;              /* [4 x 256] the colour head's weight gradient, 4 rows */
    nn_tensor emb_acc;          /* int64 [n_parts x 256]: deterministic embedding gradient */
    /* visible-set evaluation (t2s_lnsf_visible_alloc; style/field/lnsf_visible.c) */
    nn_tensor x0c;              /* [N x 384] the compact rows' features */
    nn_tensor vis_flag;         /* [N] uint32: seen by the view set */
    nn_tensor vis_idx, vis_part;/* [N] int32: compact row -> vertex, its part; -1 past the count */
    nn_tensor vis_count;        /* [1] uint32 */
    nn_tensor vis_ga, vis_gb;   /* [N x 256] displacement models: the gathered backward's activation rows */
    int have_inputs;
} t2s_lnsf;

t2s_status t2s_lnsf_create(gpu_ctx *gpu, const t2s_lnsf_cfg *cfg, t2s_lnsf *out);
void t2s_lnsf_destroy(t2s_lnsf *l);
/* Host inputs: pos_unit [N x 3] (the object's unit box), eig [N x 128], part [N] in
 * [0, n_parts), base [n_parts x 3] linear RGB in [0,1]. Builds the features on the device. */
t2s_status t2s_lnsf_set_inputs(t2s_lnsf *l, const float *pos_unit, const float *eig, const int32_t *part,
                               const float *base);
/* colour [N x 3] (contiguous), offset [N] or NULL (displacement models only). */
void t2s_lnsf_record_forward(t2s_lnsf *l, gpu_seq *seq, nn_tensor *colour, nn_tensor *offset);
/* From dL/dcolour [N x 3] and dL/doffset [N] (NULL: no displacement loss) to l->opt.grad.
 * Uses the activations of the forward recorded before it in the same sequence. */
void t2s_lnsf_record_backward(t2s_lnsf *l, gpu_seq *seq, const nn_tensor *dcolour, const nn_tensor *doffset);

/* Visible-set evaluation (the detail stage's training step). A step's
 * views see only part of the object: vertices no sample's triangle touches get exactly zero
 * colour gradient, so their rows add exactly zero to every weight gradient, and their colours
 * are never read. The field is evaluated on the compact rows of the visible vertices (ascending,
 * so every sum over rows meets the nonzero terms in the full evaluation's order) and the result
 * scattered back; the gradients equal the full evaluation's. Padding rows (index -1, up to the
 * recorded row count) contribute exact zeros. */
t2s_status t2s_lnsf_visible_alloc(t2s_lnsf *l);
struct t2s_viewset;
struct t2s_render_geom;
/* Mark the vertices the samples of the n_sets view sets vs (their visibility passes run, or
 * recorded before in s) cover and compact them into vis_idx / vis_part / vis_count. */
void t2s_lnsf_record_visible(t2s_lnsf *l, gpu_seq *s, const struct t2s_viewset *const *vs, uint32_t n_sets,
                             const struct t2s_render_geom *geom);
t2s_status t2s_lnsf_visible_count(t2s_lnsf *l, uint32_t *count);
/* Forward on compact rows 0..rows-1 (rows >= the count), colours scattered into colour [N x 3]
 * (the other vertices' entries are left as they were). */
void t2s_lnsf_record_forward_visible(t2s_lnsf *l, gpu_seq *s, uint32_t rows, nn_tensor *colour);
/* Backward from dcolour [N x 3] (read at the compact rows' vertices) to l->opt.grad (overwritten). */
void t2s_lnsf_record_backward_visible(t2s_lnsf *l, gpu_seq *s, uint32_t rows, const nn_tensor *dcolour);
/* The same after a forward over every vertex (t2s_lnsf_record_forward): the compact rows'
 * features and activations are gathered from the per-vertex ones first; doffset [N] or NULL. */
void t2s_lnsf_record_backward_gathered(t2s_lnsf *l, gpu_seq *s, uint32_t rows, const nn_tensor *dcolour,
                                       const nn_tensor *doffset);

/* One training step on the visible set, as the detail stage runs it: the caller's fit sequence
 * (render, losses, dL/dcolour into gcol) runs between t2s_lnsf_vstep_forward and _backward. The
 * forward/backward+Adam sequences are recorded for a row count rounded up to row_step
 * (T2S_LNSF_ROW_STEP after init) and re-recorded only when the rounded count changes. */
#define T2S_LNSF_ROW_STEP 1024u
typedef struct t2s_lnsf_vstep {
    t2s_lnsf *net;
    nn_tensor *col, *gcol, *goff; /* goff: displacement steps (t2s_lnsf_dstep_init) */
    gpu_seq *mark, *fwd, *bwd;
    uint32_t row_step;
    uint32_t rows;    /* rows fwd/bwd are recorded for (0: none yet) */
    uint32_t visible; /* the last step's visible vertices */
} t2s_lnsf_vstep;
t2s_status t2s_lnsf_vstep_init(t2s_lnsf_vstep *st, t2s_lnsf *net, nn_tensor *col, nn_tensor *gcol);
/* vs: the step's view set, its visibility pass already run (stz_fit_set_views). */
t2s_status t2s_lnsf_vstep_forward(t2s_lnsf_vstep *st, const struct t2s_viewset *vs, const struct t2s_render_geom *geom);
t2s_status t2s_lnsf_vstep_backward(t2s_lnsf_vstep *st);
void t2s_lnsf_vstep_destroy(t2s_lnsf_vstep *st);

/* The step of a displacement model. Every vertex's offset moves the mesh before the raster, so
 * the forward runs on every vertex (t2s_lnsf_record_forward, colour and offset); the caller's
 * step sequence then displaces, rasterises, takes the losses and dL/dcolour, dL/doffset, and
 * ends with t2s_lnsf_record_visible over the view sets of that displaced raster. Both gradients
 * are scattered through the samples' triangles only (render.h: visibility held fixed, fixed
 * shading normals), so vertices outside that set have exactly zero gradients, and the backward
 * (+ Adam, t2s_lnsf_dstep_backward) runs on the compact rows of the set, gathering their
 * activations from the full forward: the gradients are the full backward's. */
t2s_status t2s_lnsf_dstep_init(t2s_lnsf_vstep *st, t2s_lnsf *net, nn_tensor *gcol, nn_tensor *goff);
/* After the caller's step sequence ran: reads the count, records the backward for its rows
 * when they changed, runs it. */
t2s_status t2s_lnsf_dstep_backward(t2s_lnsf_vstep *st);

/* Tests: 1 records the generic element-wise ops (the GPU path) instead of the CPU devices'
 * fused row passes, which give the same bits. */
extern int t2s_lnsf_force_generic;
/* Bench/tests: 1 (the default) folds the part embedding's gradient into layer 1's fused row pass
 * where the device has shaderInt64; 0 gives it its own pass (nn_embedding_bwd). The same bits. */
extern int t2s_lnsf_fuse_emb_grad;
/* Bench/tests: 0 has the fused row passes read through storage buffers, not texel views. */
extern int t2s_lnsf_texel_rows;

/* Adam + StepLR on every weight. */
void t2s_lnsf_record_step(t2s_lnsf *l, gpu_seq *seq);

/* Checkpoints: entries of the project's checkpoint container (style/job/checkpoint.h; entry list in
 * src/style/field/lnsf_ckpt.c), under `prefix` (e.g. "obj3/"), so a stage checkpoint can hold every
 * object's field. Loading checks the model shape (parts, heads) against l; the container checks
 * integrity. save/load: a file holding just this field, written atomically. After a load that
 * changed B, call t2s_lnsf_set_inputs again (asserted by the forward). */
struct t2s_ckpt;
t2s_status t2s_lnsf_to_ckpt(t2s_lnsf *l, struct t2s_ckpt *c, const char *prefix);
t2s_status t2s_lnsf_from_ckpt(t2s_lnsf *l, const struct t2s_ckpt *c, const char *prefix, const char *what);
t2s_status t2s_lnsf_save(t2s_lnsf *l, const char *path);
t2s_status t2s_lnsf_load(t2s_lnsf *l, const char *path);

/* Initial parameters and B for a config, on the host (what t2s_lnsf_create uploads). */
void t2s_lnsf_init_host(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *lay, float *params, float *bmat);
/* Plain C reference (tests, bench): forward for N points from host params, and the backward
 * to dparams (total floats, overwritten). offset/doffset may be NULL. */
void t2s_lnsf_ref_forward(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *lay, const float *params, const float *bmat,
                          uint32_t n, const float *pos, const float *eig, const int32_t *part, const float *base,
                          float *colour, float *offset);
void t2s_lnsf_ref_backward(const t2s_lnsf_cfg *cfg, const t2s_lnsf_layout *lay, const float *params,
                           const float *bmat, uint32_t n, const float *pos, const float *eig, const int32_t *part,
                           const float *base, const float *dcolour, const float *doffset, float *dparams);

#endif

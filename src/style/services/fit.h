/* The render → loss → gradient part of one optimisation step, shared by stages 2–4:
 *   vertex colours (nv×3, linear) → shade the fixed view sets → sRGB images
 *   → w_hist·L_hist(images, target) [+ w_clip·L_clip(images, prompt per view)]
 *   → d loss / d images → d loss / d vertex colours (deterministic).
 * Each view set gets its own recorded piece; the caller records parameter → colour before it and
 * colour-gradient → parameter gradient + Adam after it, into the same sequence.
 *
 * Views are data: stz_fit_set_views rewrites a set's cameras, backgrounds and prompts in device
 * buffers before a submit, and the recorded sequences read them, so a new view every step costs
 * no re-recording. For fixed geometry the visibility pass is a sequence of its own that
 * stz_fit_set_views runs (it alone reads the raster chunk lists, so when a view needs more
 * chunks they grow there and the step sequences stay valid). */
#ifndef T2S_STYLE_SERVICES_FIT_H
#define T2S_STYLE_SERVICES_FIT_H

#include "nn/tensor.h"
#include "render/render.h"
#include "style/loss/clip_guide.h"
#include "style/loss/hist.h"
#include "style/loss/terms.h"
#include "style/services/views.h"

typedef struct stz_fit_desc {
    uint32_t n_sets, views_per_set, size;
    const t2s_render_view *views;   /* n_sets*views_per_set views (backgrounds may be re-set per step) */
    int masked;                     /* 1: histogram over covered pixels only (objects on backgrounds) */
    const float *target_hist;       /* T2S_HIST_SIZE floats */
    float hist_weight;
    /* CLIP term (clip NULL: colour terms only). size must be the model's image size. */
    struct t2s_clip_guide *clip;
    float clip_weight;
    const float *texts;             /* n_texts x proj_dim, L2-normalised prompt embeddings */
    uint32_t n_texts;
    const int32_t *view_text;       /* n_sets*views_per_set: the prompt of each view */
    /* CLIP sees each view whole plus `crops` random crops (crop area fraction in [crop_min,
     * crop_max], random perspective), all resized to the model's size; 0: the views as rendered
     * (then size must equal the model's image size, unless warp). */
    uint32_t crops;
    float crop_min, crop_max;
    /* 1: the whole view, too, reaches CLIP through a random perspective warp (new every
     * stz_fit_randomize), as Text2Mesh's augmentations; 0: the whole view as rendered. */
    int warp;
    /* 1: the positions change every step (displacement): the visibility pass is recorded into
     * every step, and the backward also gives d loss / d offset along the normal. */
    int dynamic;
} stz_fit_desc;

typedef struct stz_fit {
    gpu_ctx *g;
    const t2s_render_geom *geom;
    stz_fit_desc d;
    t2s_render_opts ro;
    t2s_viewset *sets;
    gpu_buf img, mask, gimg;        /* one set's images (reused by every set: sets run one per step) */
    t2s_hist_plan *hist;
    gpu_buf target_hist, hist_out, hist_loss;
    t2s_render_grad rg;
    struct clip_gpu_images *clip_ws;
    nn_tensor texts, view_text, clip_loss; /* view_text: one [n_clip] row per set */
    uint32_t n_clip, clip_size;     /* images CLIP sees per step, their size */
    gpu_buf aug_params, aug_out, aug_grad, aug_fixed; /* crops: CLIP inputs and their gradient */
    gpu_seq **vis_seq;              /* per set: its visibility pass (fixed geometry), recorded on first use */
    int32_t *vt_host;               /* one set's prompts per CLIP image (scratch of stz_fit_set_views) */
} stz_fit;

t2s_status stz_fit_create(gpu_ctx *g, const t2s_render_geom *geom, const stz_fit_desc *d, stz_fit *f);
void stz_fit_destroy(stz_fit *f);
/* New views for set `set` (views_per_set of them; backgrounds included) and their prompts
 * (view_text: views_per_set prompt indices, or NULL to keep them); runs the set's visibility
 * pass for fixed geometry (dynamic fits record it into every step instead). */
t2s_status stz_fit_set_views(stz_fit *f, uint32_t set, const t2s_render_view *views, const int32_t *view_text);
/* Draw new crops/perspective warps for the next step (random numbers from key); no-op without them. */
t2s_status stz_fit_randomize(stz_fit *f, uint64_t key);
/* Record: shade set `set` with colours col (nv×3) → losses → gcol (nv×3, written). */
void stz_fit_record(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol);
/* The same with the offset gradient (dynamic fits): goff (nv floats) written. */
void stz_fit_record_disp(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol, gpu_buf goff);
/* 1 when the last run's visibility overflowed its chunk list (dynamic fits): call
 * stz_fit_regrow, then record the sequences again. */
int stz_fit_overflowed(stz_fit *f);
t2s_status stz_fit_regrow(stz_fit *f);
/* Record the losses only (shading, histogram, CLIP): evaluations, which change nothing. */
void stz_fit_record_loss(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col);
/* Record shading only (previews, before/after renders). */
void stz_fit_record_shade(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col);
/* Records the forward of one evaluation on set 0 of fit f (parameters → colours → f's losses;
 * no parameter update) into s. */
typedef void (*stz_eval_record_fn)(void *user, gpu_seq *s);
/* Mean losses of fit f (histogram, and CLIP term or 0) over n views of
 * stream vs: the views of its first training steps (heldout 0: the training draws replayed,
 * crops included) or held-out views (1). prompt_by_view: prompts from the views' labels
 * (front / side / back), else prompt 0. The parameters do not change; set 0's views do. */
t2s_status stz_fit_eval_stream(stz_fit *f, stz_eval_record_fn record, void *user, const stz_view_stream *vs,
                               int heldout, uint32_t n, int prompt_by_view, float *mean_hist, float *mean_clip);
/* The loss a term trains on: its CLIP term when it has one, else the histogram. */
float stz_fit_term_loss(const stz_fit *f, float hist, float clip);
/* Loss terms of the last run: histogram (unweighted) and CLIP (weighted mean 1 - cos; 0 without). */
t2s_status stz_fit_loss(stz_fit *f, float *hist_loss, float *clip_loss);
/* The last run's terms added to a score (loss/terms.h): hist_weight · histogram, then the CLIP
 * term (already weighted); hist_loss / clip_loss (each may be NULL) get the two terms too. */
t2s_status stz_fit_add_losses(stz_fit *f, double hist_weight, t2s_loss_sum *sum, float *hist_loss, float *clip_loss);

#endif

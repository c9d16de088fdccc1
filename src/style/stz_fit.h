/* The render → loss → gradient part of one optimisation step, shared by stages 2–4:
 *   vertex colours (nv×3, linear) → shade the fixed view sets → sRGB images
 *   → w_hist·L_hist(images, target) [+ w_clip·L_clip(images, prompt per view)]
 *   → d loss / d images → d loss / d vertex colours (deterministic).
 * Geometry is fixed, so each view set's visibility pass runs once; a step only re-shades. Each
 * view set gets its own recorded piece; the caller records parameter → colour before it and
 * colour-gradient → parameter gradient + Adam after it, into the same sequence. */
#ifndef T2S_STYLE_STZ_FIT_H
#define T2S_STYLE_STZ_FIT_H

#include "render/render.h"
#include "nn/tensor.h"
#include "style/clip_guide.h"
#include "style/hist.h"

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
     * (then size must equal the model's image size). */
    uint32_t crops;
    float crop_min, crop_max;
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
} stz_fit;

t2s_status stz_fit_create(gpu_ctx *g, const t2s_render_geom *geom, const stz_fit_desc *d, stz_fit *f);
void stz_fit_destroy(stz_fit *f);
/* Draw new crops/perspective warps for the next step (random numbers from key); no-op without crops. */
t2s_status stz_fit_randomize(stz_fit *f, uint64_t key);
/* Record: shade set `set` with colours col (nv×3) → losses → gcol (nv×3, written). */
void stz_fit_record(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol);
/* The same with the offset gradient (dynamic fits): goff (nv floats) written. */
void stz_fit_record_disp(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol, gpu_buf goff);
/* 1 when the last run's visibility overflowed its chunk list (dynamic fits): call
 * stz_fit_regrow, then record the sequences again. */
int stz_fit_overflowed(stz_fit *f);
t2s_status stz_fit_regrow(stz_fit *f);
/* Record shading only (previews, before/after renders). */
void stz_fit_record_shade(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col);
/* Loss terms of the last run: histogram (unweighted) and CLIP (weighted mean 1 - cos; 0 without). */
t2s_status stz_fit_loss(stz_fit *f, float *hist_loss, float *clip_loss);

#endif

#include "style/services/fit.h"

#include "nn/clip_gpu.h"
#include "render/augment.h"

#include <stdlib.h>
#include <string.h>

t2s_status stz_fit_create(gpu_ctx *g, const t2s_render_geom *geom, const stz_fit_desc *d, stz_fit *f)
{
    memset(f, 0, sizeof *f);
    f->g = g;
    f->geom = geom;
    f->d = *d;
    t2s_render_opts_default(&f->ro);
    const uint32_t V = d->views_per_set, S = d->size;
    f->sets = calloc(d->n_sets, sizeof *f->sets);
    if (!f->sets) return T2S_NOMEM("allocation");
    f->vis_seq = calloc(d->n_sets, sizeof *f->vis_seq);
    if (!f->vis_seq) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < d->n_sets; i++) {
        T2S_TRY(t2s_viewset_create(g, V, S, S, 1, &f->sets[i]));
        T2S_TRY(t2s_viewset_set_views(&f->sets[i], d->views + (size_t)i * V));
        T2S_TRY(t2s_render_visibility(&f->sets[i], geom, &f->ro));
    }
    const int augmented = d->crops || d->warp;
    const uint64_t px = (uint64_t)V * S * S;
    T2S_TRY(gpu_alloc(g, px * 3 * 4, &f->img));
    T2S_TRY(gpu_alloc(g, px * 3 * 4, &f->gimg));
    T2S_TRY(gpu_alloc(g, px * 4, &f->mask));
    t2s_hist_desc hd = {.batch = V, .width = S, .height = S, .pooled = 1, .has_mask = d->masked};
    T2S_TRY(t2s_hist_plan_create(g, &hd, &f->hist));
    T2S_TRY(gpu_alloc(g, T2S_HIST_SIZE * 4, &f->target_hist));
    T2S_TRY(gpu_upload(g, f->target_hist, 0, d->target_hist, T2S_HIST_SIZE * 4));
    T2S_TRY(gpu_alloc(g, T2S_HIST_SIZE * 4, &f->hist_out));
    T2S_TRY(gpu_alloc(g, 4, &f->hist_loss));
    T2S_TRY(t2s_render_grad_alloc(g, geom->nv, d->dynamic, &f->rg));
    if (d->clip) {
        f->clip_size = (uint32_t)d->clip->image_size;
        f->n_clip = V * (1 + d->crops);
        if (!augmented && S != f->clip_size)
            return t2s_fail(T2S_E_USAGE, "renders for CLIP must be %ux%u (got %u)", f->clip_size, f->clip_size, S);
        T2S_TRY(clip_gpu_images_create(d->clip->model, f->n_clip, 1, &f->clip_ws));
        T2S_TRY(nn_tensor_from_host(g, 2, (uint32_t[]){d->n_texts, (uint32_t)d->clip->proj_dim}, d->texts, &f->texts));
        /* the prompt of every CLIP image: that of the view it was cut from */
        int32_t *vt;
        T2S_ALLOC_OR_FAIL(vt, malloc(sizeof(int32_t) * d->n_sets * f->n_clip));
        for (uint32_t k = 0; k < d->n_sets; k++)
            for (uint32_t i = 0; i < f->n_clip; i++) vt[k * f->n_clip + i] = d->view_text[k * V + i / (1 + d->crops)];
        t2s_status st = nn_tensor_alloc_2d(g, d->n_sets, f->n_clip, &f->view_text);
        if (st == T2S_OK) st = gpu_upload(g, f->view_text.buf, 0, vt, (uint64_t)d->n_sets * f->n_clip * 4);
        free(vt);
        T2S_TRY(st);
        if (!(f->vt_host = malloc(sizeof(int32_t) * f->n_clip))) return T2S_NOMEM("allocation");
        T2S_TRY(nn_tensor_alloc_2d(g, 1, 1, &f->clip_loss));
        if (augmented) {
            const uint64_t cpx = (uint64_t)f->n_clip * 3 * f->clip_size * f->clip_size;
            T2S_TRY(gpu_alloc(g, (uint64_t)f->n_clip * sizeof(t2s_augment_params), &f->aug_params));
            T2S_TRY(gpu_alloc(g, cpx * 4, &f->aug_out));
            T2S_TRY(gpu_alloc(g, cpx * 4, &f->aug_grad));
            T2S_TRY(gpu_alloc(g, px * 3 * 8, &f->aug_fixed));
            T2S_TRY(stz_fit_randomize(f, 0));
        }
    }
    return T2S_OK;
}

void stz_fit_destroy(stz_fit *f)
{
    if (!f->g) return;
    for (uint32_t i = 0; f->vis_seq && i < f->d.n_sets; i++) gpu_seq_destroy(f->vis_seq[i]);
    free(f->vis_seq);
    free(f->vt_host);
    for (uint32_t i = 0; f->sets && i < f->d.n_sets; i++) t2s_viewset_destroy(&f->sets[i]);
    free(f->sets);
    gpu_free(f->g, &f->img);
    gpu_free(f->g, &f->gimg);
    gpu_free(f->g, &f->mask);
    t2s_hist_plan_destroy(f->hist);
    gpu_free(f->g, &f->target_hist);
    gpu_free(f->g, &f->hist_out);
    gpu_free(f->g, &f->hist_loss);
    t2s_render_grad_free(f->g, &f->rg);
    gpu_free(f->g, &f->aug_params), gpu_free(f->g, &f->aug_out), gpu_free(f->g, &f->aug_grad);
    gpu_free(f->g, &f->aug_fixed);
    if (f->clip_ws) {
        clip_gpu_images_free(f->clip_ws);
        nn_tensor_free(f->g, &f->texts);
        nn_tensor_free(f->g, &f->view_text);
        nn_tensor_free(f->g, &f->clip_loss);
    }
    memset(f, 0, sizeof *f);
}

void stz_fit_record_shade(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col)
{
    if (f->d.dynamic) t2s_render_record_visibility(s, &f->sets[set], f->geom, &f->ro);
    t2s_render_record_shade(s, &f->sets[set], f->geom, col, (gpu_buf){0}, f->img, f->mask, &f->ro);
}

void stz_fit_record(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol)
{
    stz_fit_record_disp(f, s, set, col, gcol, (gpu_buf){0});
}

/* Shading, the histogram forward and CLIP's loss with its pixel gradient (one fused op). */
void stz_fit_record_loss(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col)
{
    stz_fit_record_shade(f, s, set, col);
    gpu_buf mask = f->d.masked ? f->mask : (gpu_buf){0};
    /* grad_scale = hist weight: one pooled histogram, so its loss is the mean already */
    t2s_hist_record_forward(f->hist, s, f->img, mask, f->target_hist, f->hist_out, f->hist_loss, f->d.hist_weight);
    if (f->clip_ws) {
        /* CLIP writes d loss / d pixels; the histogram gradient is added to it */
        nn_tensor vt = nn_view_rows(&f->view_text, set, 1);
        const uint32_t S = f->d.size, V = f->d.views_per_set;
        if (f->aug_params.chunk) {
            t2s_augment_record(s, f->img, f->aug_params, f->n_clip, S, S, f->clip_size, f->aug_out);
            clip_gpu_record_image_fwd(s, f->clip_ws, f->aug_out);
            clip_gpu_record_loss_bwd(s, f->clip_ws, &f->texts, &vt, f->d.clip_weight, &f->clip_loss, f->aug_grad);
            t2s_augment_record_bwd(s, f->aug_grad, f->aug_params, f->n_clip, V, S, S, f->clip_size, f->aug_fixed,
                                   f->gimg, 4294967296.0f);
        } else {
            clip_gpu_record_image_fwd(s, f->clip_ws, f->img);
            clip_gpu_record_loss_bwd(s, f->clip_ws, &f->texts, &vt, f->d.clip_weight, &f->clip_loss, f->gimg);
        }
    }
}

void stz_fit_record_disp(stz_fit *f, gpu_seq *s, uint32_t set, gpu_buf col, gpu_buf gcol, gpu_buf goff)
{
    stz_fit_record_loss(f, s, set, col);
    gpu_buf mask = f->d.masked ? f->mask : (gpu_buf){0};
    t2s_hist_record_backward(f->hist, s, f->img, mask, f->gimg, f->clip_ws != NULL);
    t2s_render_record_backward(s, &f->sets[set], f->geom, col, (gpu_buf){0}, f->gimg, &f->rg, gcol, goff, &f->ro);
}

t2s_status stz_fit_loss(stz_fit *f, float *hist_loss, float *clip_loss)
{
    T2S_TRY(gpu_download(f->g, f->hist_loss, 0, hist_loss, 4));
    *clip_loss = 0;
    if (f->clip_ws) T2S_TRY(nn_tensor_download(f->g, &f->clip_loss, clip_loss));
    return T2S_OK;
}

t2s_status stz_fit_add_losses(stz_fit *f, double hist_weight, t2s_loss_sum *sum, float *hist_loss, float *clip_loss)
{
    float lh, lc;
    T2S_TRY(stz_fit_loss(f, &lh, &lc));
    t2s_loss_add(sum, hist_weight, lh);
    t2s_loss_add(sum, 1.0, lc);
    if (hist_loss) *hist_loss = lh;
    if (clip_loss) *clip_loss = lc;
    return T2S_OK;
}

t2s_status stz_fit_set_views(stz_fit *f, uint32_t set, const t2s_render_view *views, const int32_t *view_text)
{
    GPU_ASSERT(set < f->d.n_sets, "stz_fit: view set %u of %u", set, f->d.n_sets);
    t2s_viewset *vs = &f->sets[set];
    T2S_TRY(t2s_viewset_set_views(vs, views));
    if (view_text && f->clip_ws) {
        const uint32_t per = 1 + f->d.crops;
        for (uint32_t i = 0; i < f->n_clip; i++) f->vt_host[i] = view_text[i / per];
        T2S_TRY(gpu_upload(f->g, f->view_text.buf, (uint64_t)set * f->n_clip * 4, f->vt_host, (uint64_t)f->n_clip * 4));
    }
    if (f->d.dynamic) return T2S_OK; /* every step records its own visibility pass */
    if (!f->vis_seq[set]) {
        T2S_TRY(gpu_seq_create(f->g, &f->vis_seq[set]));
        t2s_render_record_visibility(f->vis_seq[set], vs, f->geom, &f->ro);
        T2S_TRY(gpu_seq_end(f->vis_seq[set]));
    }
    T2S_TRY(gpu_seq_run(f->vis_seq[set]));
    uint32_t needed;
    T2S_TRY(t2s_render_chunk_overflow(vs, &needed));
    if (!needed) return T2S_OK;
    /* this view covers more big-triangle rows than any before: grow the chunk lists (and redo
     * the pass), then re-record this set's visibility, the only sequence that binds them */
    T2S_TRY(t2s_render_visibility(vs, f->geom, &f->ro));
    gpu_seq_destroy(f->vis_seq[set]);
    f->vis_seq[set] = NULL;
    T2S_TRY(gpu_seq_create(f->g, &f->vis_seq[set]));
    t2s_render_record_visibility(f->vis_seq[set], vs, f->geom, &f->ro);
    return gpu_seq_end(f->vis_seq[set]);
}

t2s_status stz_fit_randomize(stz_fit *f, uint64_t key)
{
    if (!f->aug_params.chunk) return T2S_OK;
    const uint32_t V = f->d.views_per_set, per = 1 + f->d.crops, S = f->d.size;
    t2s_augment_params *p = malloc(f->n_clip * sizeof *p);
    if (!p) return T2S_NOMEM("allocation");
    t2s_augment_opts o;
    t2s_augment_opts_default(&o);
    o.crop_min = f->d.crop_min;
    o.crop_max = f->d.crop_max;
    t2s_rng r;
    t2s_rng_init(&r, key);
    t2s_augment_opts whole = o;
    whole.crop_min = whole.crop_max = 1.0f;
    for (uint32_t v = 0; v < V; v++) {
        if (f->d.warp) t2s_augment_random(&r, S, S, f->clip_size, v, &whole, &p[v * per]); /* 1 warped view ... */
        else t2s_augment_identity(S, S, f->clip_size, v, &p[v * per]);                  /* 1 full view ... */
        for (uint32_t k = 1; k < per; k++) t2s_augment_random(&r, S, S, f->clip_size, v, &o, &p[v * per + k]); /* + crops */
    }
    t2s_status s = gpu_upload(f->g, f->aug_params, 0, p, f->n_clip * sizeof *p);
    free(p);
    return s;
}

int stz_fit_overflowed(stz_fit *f)
{
    for (uint32_t i = 0; f->d.dynamic && i < f->d.n_sets; i++) {
        uint32_t needed = 0;
        if (t2s_render_chunk_overflow(&f->sets[i], &needed) != T2S_OK || needed) return 1;
    }
    return 0;
}

t2s_status stz_fit_regrow(stz_fit *f)
{
    /* t2s_render_visibility grows the chunk lists until the current positions fit */
    for (uint32_t i = 0; i < f->d.n_sets; i++) T2S_TRY(t2s_render_visibility(&f->sets[i], f->geom, &f->ro));
    return T2S_OK;
}

t2s_status stz_fit_eval_stream(stz_fit *f, stz_eval_record_fn record, void *user, const stz_view_stream *vs,
                               int heldout, uint32_t n, int prompt_by_view, float *mean_hist, float *mean_clip)
{
    const uint32_t per = vs->per;
    t2s_render_view *views = calloc(per, sizeof *views);
    int *labels = calloc(per, sizeof *labels);
    int32_t *vt = calloc(per, sizeof *vt);
    gpu_seq *seq = NULL;
    t2s_status s = views && labels && vt ? gpu_seq_create(f->g, &seq) : T2S_NOMEM("allocation");
    if (s == T2S_OK) {
        record(user, seq);
        s = gpu_seq_end(seq);
    }
    double sum_h = 0, sum_c = 0;
    uint32_t runs = 0;
    for (uint32_t i = 0; s == T2S_OK && i < n; i += per) {
        uint64_t aug;
        uint32_t set;
        s = heldout ? stz_stream_heldout(vs, i, views, labels, &aug) : stz_stream_step(vs, i / per, views, labels, &set, &aug);
        for (uint32_t v = 0; v < per; v++) vt[v] = prompt_by_view && labels[v] >= 0 && labels[v] < 3 ? labels[v] : 0;
        if (s == T2S_OK) s = stz_fit_set_views(f, 0, views, vt);
        if (s == T2S_OK) s = stz_fit_randomize(f, aug);
        if (s == T2S_OK) s = gpu_seq_run(seq);
        if (s == T2S_OK && stz_fit_overflowed(f)) { /* displaced geometry: grow, re-record, run again */
            s = stz_fit_regrow(f);
            if (s == T2S_OK) s = gpu_seq_reset(seq);
            if (s == T2S_OK) { record(user, seq); s = gpu_seq_end(seq); }
            if (s == T2S_OK) s = gpu_seq_run(seq);
        }
        float lh, lc;
        if (s == T2S_OK) s = stz_fit_loss(f, &lh, &lc);
        if (s != T2S_OK) break;
        sum_h += lh, sum_c += lc;
        runs++;
    }
    gpu_seq_destroy(seq);
    free(views), free(labels), free(vt);
    *mean_hist = runs ? (float)(sum_h / runs) : 0.0f;
    *mean_clip = runs ? (float)(sum_c / runs) : 0.0f;
    return s;
}

float stz_fit_term_loss(const stz_fit *f, float hist, float clip) { return f->clip_ws ? clip : hist; }

/* A recorded CLIP forward + loss + backward that owns its buffers (record once, resubmit per
 * step), and the one-shot host conveniences built on the same recordings. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nn/clip_gpu_internal.h"

struct clip_gpu_step {
    clip_gpu *c;
    uint32_t batch, max_texts;
    clip_gpu_images *w;
    nn_tensor pixels, dpixels, texts, views, loss;
    gpu_seq *seq;
};

static t2s_status step_init(clip_gpu_step *st, float weight)
{
    clip_gpu *c = st->c;
    uint32_t S = (uint32_t)c->cfg.image_size, B = st->batch;
    T2S_TRY(clip_gpu_images_create(c, B, 1, &st->w));
    T2S_TRY(nn_tensor_alloc(c->g, 4, (uint32_t[]){B, 3, S, S}, &st->pixels));
    T2S_TRY(nn_tensor_alloc(c->g, 4, (uint32_t[]){B, 3, S, S}, &st->dpixels));
    T2S_TRY(nn_tensor_alloc_2d(c->g, st->max_texts, (uint32_t)c->cfg.proj_dim, &st->texts));
    T2S_TRY(nn_tensor_alloc(c->g, 1, (uint32_t[]){B}, &st->views));
    T2S_TRY(nn_tensor_alloc(c->g, 1, (uint32_t[]){1}, &st->loss));
    /* defined contents before the first run: zero texts, every view on text 0 */
    T2S_TRY(gpu_fill(c->g, st->texts.buf, 0));
    T2S_TRY(gpu_fill(c->g, st->views.buf, 0));
    T2S_TRY(gpu_fill(c->g, st->pixels.buf, 0));
    T2S_TRY(gpu_seq_create(c->g, &st->seq));
    clip_gpu_record_image_fwd(st->seq, st->w, st->pixels.buf);
    clip_gpu_record_loss_bwd(st->seq, st->w, &st->texts, &st->views, weight, &st->loss, st->dpixels.buf);
    return gpu_seq_end(st->seq);
}

t2s_status clip_gpu_step_create(clip_gpu *c, uint32_t batch, uint32_t max_texts, float weight, clip_gpu_step **out)
{
    *out = NULL;
    if (max_texts < 1) return t2s_fail(T2S_E_USAGE, "clip_gpu: a loss needs at least one text");
    clip_gpu_step *st = calloc(1, sizeof *st);
    if (!st) return t2s_fail(T2S_E_RUNTIME, "clip_gpu: out of memory");
    st->c = c;
    st->batch = batch;
    st->max_texts = max_texts;
    t2s_status s = step_init(st, weight);
    if (s != T2S_OK) {
        clip_gpu_step_free(st);
        return s;
    }
    *out = st;
    return T2S_OK;
}

void clip_gpu_step_free(clip_gpu_step *st)
{
    if (!st) return;
    gpu_ctx *g = st->c->g;
    if (st->seq) gpu_seq_destroy(st->seq);
    clip_gpu_images_free(st->w);
    nn_tensor *all[] = {&st->pixels, &st->dpixels, &st->texts, &st->views, &st->loss};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (all[i]->buf.chunk) nn_tensor_free(g, all[i]);
    free(st);
}

gpu_buf clip_gpu_step_pixels(const clip_gpu_step *st) { return st->pixels.buf; }
gpu_buf clip_gpu_step_dpixels(const clip_gpu_step *st) { return st->dpixels.buf; }
gpu_seq *clip_gpu_step_seq(clip_gpu_step *st) { return st->seq; }

t2s_status clip_gpu_step_set_texts(clip_gpu_step *st, const float *emb, uint32_t n)
{
    if (n < 1 || n > st->max_texts)
        return t2s_fail(T2S_E_USAGE, "clip_gpu: %u text embeddings (this step holds 1..%u)", n, st->max_texts);
    return gpu_upload(st->c->g, st->texts.buf, 0, emb, (uint64_t)n * st->c->cfg.proj_dim * sizeof *emb);
}

t2s_status clip_gpu_step_set_views(clip_gpu_step *st, const int32_t *view_text)
{
    for (uint32_t b = 0; b < st->batch; b++)
        if (view_text[b] < 0 || (uint32_t)view_text[b] >= st->max_texts)
            return t2s_fail(T2S_E_USAGE, "clip_gpu: view %u uses text %d (0..%u)", b, (int)view_text[b],
                            st->max_texts - 1);
    return gpu_upload(st->c->g, st->views.buf, 0, view_text, (uint64_t)st->batch * sizeof *view_text);
}

t2s_status clip_gpu_step_run(clip_gpu_step *st, float *loss)
{
    T2S_TRY(gpu_seq_run(st->seq));
    if (loss) T2S_TRY(gpu_download(st->c->g, st->loss.buf, 0, loss, sizeof *loss));
    return T2S_OK;
}

t2s_status clip_gpu_step_embeddings(const clip_gpu_step *st, float *emb)
{
    return nn_tensor_download(st->c->g, clip_gpu_images_embeddings(st->w), emb);
}

t2s_status clip_gpu_encode_images(clip_gpu *c, const float *pixels, uint32_t n, float *emb)
{
    const uint32_t max_batch = 8;
    uint32_t S = (uint32_t)c->cfg.image_size, proj = (uint32_t)c->cfg.proj_dim;
    uint64_t per = 3ull * S * S;
    uint32_t batch = n < max_batch ? n : max_batch;
    if (n == 0) return T2S_OK;
    clip_gpu_images *w = NULL;
    nn_tensor px = {0};
    gpu_seq *s = NULL;
    t2s_status st = clip_gpu_images_create(c, batch, 0, &w);
    if (st == T2S_OK) st = nn_tensor_alloc(c->g, 1, (uint32_t[]){(uint32_t)(batch * per)}, &px);
    if (st == T2S_OK) st = gpu_seq_create(c->g, &s);
    if (st == T2S_OK) {
        clip_gpu_record_image_fwd(s, w, px.buf);
        st = gpu_seq_end(s);
    }
    for (uint32_t i = 0; st == T2S_OK && i < n; i += batch) {
        uint32_t k = n - i < batch ? n - i : batch; /* a short last batch runs with stale tail images */
        st = gpu_upload(c->g, px.buf, 0, pixels + i * per, k * per * sizeof *pixels);
        if (st == T2S_OK) st = gpu_seq_run(s);
        if (st == T2S_OK) st = gpu_download(c->g, clip_gpu_images_embeddings(w)->buf, 0, emb + (uint64_t)i * proj,
                                            (uint64_t)k * proj * sizeof *emb);
    }
    if (s) gpu_seq_destroy(s);
    if (px.buf.chunk) nn_tensor_free(c->g, &px);
    clip_gpu_images_free(w);
    return st;
}

t2s_status clip_gpu_image_text_grad(clip_gpu *c, const float *pixels, const float *text_emb, float *cos_out,
                                    float *emb, float *d_pixels)
{
    uint32_t S = (uint32_t)c->cfg.image_size;
    clip_gpu_step *st;
    /* weight -1: loss = -(1 - cos) = cos - 1, so d loss / d pixels = d cos / d pixels */
    T2S_TRY(clip_gpu_step_create(c, 1, 1, -1.0f, &st));
    float loss = 0;
    int32_t view = 0;
    t2s_status s = clip_gpu_step_set_texts(st, text_emb, 1);
    if (s == T2S_OK) s = clip_gpu_step_set_views(st, &view);
    if (s == T2S_OK) s = gpu_upload(c->g, st->pixels.buf, 0, pixels, 3ull * S * S * sizeof *pixels);
    if (s == T2S_OK) s = clip_gpu_step_run(st, &loss);
    if (s == T2S_OK && cos_out) *cos_out = loss + 1.0f;
    if (s == T2S_OK && emb) s = clip_gpu_step_embeddings(st, emb);
    if (s == T2S_OK && d_pixels) s = gpu_download(c->g, st->dpixels.buf, 0, d_pixels, 3ull * S * S * sizeof *d_pixels);
    clip_gpu_step_free(st);
    return s;
}

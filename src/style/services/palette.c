#include "style/services/palette.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

t2s_status stz_palette_create(gpu_ctx *g, uint32_t n_opt, const float *init, uint32_t n_fixed, const float *fixed,
                              uint32_t nv, const uint32_t *idx, float lr, stz_palette *pal)
{
    memset(pal, 0, sizeof *pal);
    pal->g = g;
    pal->n_opt = n_opt;
    pal->n_fixed = n_fixed;
    pal->nv = nv;
    const uint32_t rows = n_opt + n_fixed;
    float *p0 = malloc(sizeof(float) * 3 * (n_opt ? n_opt : 1));
    if (!p0) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < 3 * n_opt; i++) {
        float c = init ? init[i] : 0.5f;
        c = c < 0.002f ? 0.002f : c > 0.998f ? 0.998f : c; /* atanh stays finite */
        p0[i] = atanhf(2.0f * c - 1.0f);
    }
    t2s_status s = nn_tensor_from_host(g, 2, (uint32_t[]){n_opt, 3}, p0, &pal->p);
    free(p0);
    T2S_TRY(s);
    T2S_TRY(nn_tensor_alloc_2d(g, n_opt, 3, &pal->th));
    T2S_TRY(nn_tensor_alloc_2d(g, n_opt, 3, &pal->dth));
    T2S_TRY(nn_tensor_alloc_2d(g, rows, 3, &pal->table));
    T2S_TRY(nn_tensor_alloc_2d(g, rows, 3, &pal->dtable));
    T2S_TRY(nn_tensor_alloc_i64(g, 2, (uint32_t[]){rows, 3}, &pal->acc));
    T2S_TRY(nn_tensor_from_host(g, 1, (uint32_t[]){3}, (float[]){0.5f, 0.5f, 0.5f}, &pal->half));
    if (n_fixed) {
        nn_tensor fx = nn_view_rows(&pal->table, n_opt, n_fixed);
        T2S_TRY(nn_tensor_upload(g, &fx, fixed));
    }
    T2S_TRY(stz_gather_create(pal, nv, idx, &pal->main));
    T2S_TRY(nn_tensor_alloc_2d(g, n_opt, 3, &pal->m));
    T2S_TRY(nn_tensor_alloc_2d(g, n_opt, 3, &pal->v));
    T2S_TRY(gpu_fill(g, pal->m.buf, 0));
    T2S_TRY(gpu_fill(g, pal->v.buf, 0));
    /* constant learning rate, step counter from 1 */
    T2S_TRY(nn_tensor_from_host(g, 1, (uint32_t[]){4}, (float[]){lr, 1.0f, 1.0f, 0.0f}, &pal->hyper));
    return T2S_OK;
}

void stz_palette_destroy(stz_palette *pal)
{
    if (!pal->g) return;
    stz_gather_destroy(pal, &pal->main);
    nn_tensor *ts[] = {&pal->p, &pal->th, &pal->table, &pal->half, &pal->dtable, &pal->acc, &pal->dth, &pal->m,
                       &pal->v, &pal->hyper};
    for (size_t i = 0; i < sizeof ts / sizeof ts[0]; i++)
        if (ts[i]->buf.chunk) nn_tensor_free(pal->g, ts[i]);
    memset(pal, 0, sizeof *pal);
}

t2s_status stz_gather_create(stz_palette *pal, uint32_t nv, const uint32_t *idx, stz_gather *gt)
{
    memset(gt, 0, sizeof *gt);
    gt->nv = nv;
    T2S_TRY(nn_tensor_alloc(pal->g, 1, (uint32_t[]){nv}, &gt->idx));
    T2S_TRY(gpu_upload(pal->g, gt->idx.buf, 0, idx, (uint64_t)nv * 4));
    T2S_TRY(nn_tensor_alloc_2d(pal->g, nv, 3, &gt->col));
    return nn_tensor_alloc_2d(pal->g, nv, 3, &gt->gcol);
}

void stz_gather_destroy(stz_palette *pal, stz_gather *gt)
{
    if (gt->idx.buf.chunk) nn_tensor_free(pal->g, &gt->idx);
    if (gt->col.buf.chunk) nn_tensor_free(pal->g, &gt->col);
    if (gt->gcol.buf.chunk) nn_tensor_free(pal->g, &gt->gcol);
    memset(gt, 0, sizeof *gt);
}

void stz_palette_record_table(stz_palette *pal, gpu_seq *s)
{
    nn_tensor opt = nn_view_rows(&pal->table, 0, pal->n_opt);
    nn_act_fwd(s, NN_ACT_TANH, &pal->p, &pal->th);
    nn_scale(s, &pal->th, 0.5f, &opt);
    nn_add(s, &opt, &pal->half, &opt);
}

void stz_gather_record_forward(stz_palette *pal, stz_gather *gt, gpu_seq *s)
{
    nn_embedding_fwd(s, &pal->table, &gt->idx, &gt->col);
}

void stz_gather_record_backward(stz_palette *pal, stz_gather *gt, gpu_seq *s, int accumulate)
{
    /* Only the optimised rows' gradient is ever used: the fixed rows (the structure's baked
     * texels, most of the scene table) are scattered into but not converted, which made the
     * conversion the costliest op of a base step once every object had its own gather. */
    if (!pal->n_opt) return;
    nn_tensor acc_opt = pal->acc; /* the first n_opt rows of the int64 accumulator */
    acc_opt.shape[0] = pal->n_opt;
    nn_tensor d_opt = nn_view_rows(&pal->dtable, 0, pal->n_opt);
    nn_fixed_zero(s, &pal->acc);
    nn_fixed_scatter_add(s, &gt->idx, &gt->gcol, &pal->acc, NN_FIXED_SCALE);
    nn_fixed_to_float(s, &acc_opt, NN_FIXED_SCALE, &d_opt, accumulate ? NN_ACCUMULATE : 0);
}

void stz_palette_record_forward(stz_palette *pal, gpu_seq *s)
{
    stz_palette_record_table(pal, s);
    stz_gather_record_forward(pal, &pal->main, s);
}

void stz_palette_record_step(stz_palette *pal, gpu_seq *s)
{
    stz_gather_record_backward(pal, &pal->main, s, 0);
    stz_palette_record_update(pal, s);
}

void stz_palette_record_update(stz_palette *pal, gpu_seq *s)
{
    nn_tensor dopt = nn_view_rows(&pal->dtable, 0, pal->n_opt);
    nn_scale(s, &dopt, 0.5f, &pal->dth);
    nn_act_bwd(s, NN_ACT_TANH, &pal->th, &pal->dth, &pal->dth, 0);
    nn_adam_cfg cfg = NN_ADAM_DEFAULT;
    nn_adam_step(s, &cfg, &pal->hyper, &pal->p, &pal->dth, &pal->m, &pal->v);
    nn_adam_advance(s, &pal->hyper);
}

t2s_status stz_palette_set_colors(stz_palette *pal, const float *colors)
{
    if (!pal->n_opt) return T2S_OK;
    float *p = malloc(sizeof(float) * 3 * pal->n_opt);
    if (!p) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < 3 * pal->n_opt; i++) {
        float c = colors[i] < 0.002f ? 0.002f : colors[i] > 0.998f ? 0.998f : colors[i]; /* atanh stays finite */
        p[i] = atanhf(2.0f * c - 1.0f);
    }
    t2s_status s = nn_tensor_upload(pal->g, &pal->p, p);
    free(p);
    if (s == T2S_OK) s = gpu_fill(pal->g, pal->m.buf, 0);
    if (s == T2S_OK) s = gpu_fill(pal->g, pal->v.buf, 0);
    return s;
}

t2s_status stz_palette_colors(stz_palette *pal, float *out)
{
    float *p = malloc(sizeof(float) * 3 * (pal->n_opt ? pal->n_opt : 1));
    if (!p) return T2S_NOMEM("allocation");
    t2s_status s = nn_tensor_download(pal->g, &pal->p, p);
    for (uint32_t i = 0; s == T2S_OK && i < 3 * pal->n_opt; i++) out[i] = 0.5f + 0.5f * tanhf(p[i]);
    free(p);
    return s;
}

static t2s_status save_tensor(gpu_ctx *g, t2s_ckpt *c, const char *prefix, const char *name, const nn_tensor *t)
{
    uint64_t n = nn_numel(t);
    float *buf = malloc(n * 4 + 4);
    if (!buf) return T2S_NOMEM("allocation");
    char key[64];
    snprintf(key, sizeof key, "%s.%s", prefix, name);
    t2s_status s = nn_tensor_download(g, t, buf);
    if (s == T2S_OK) s = t2s_ckpt_put(c, key, buf, n * 4);
    free(buf);
    return s;
}

static t2s_status load_tensor(gpu_ctx *g, const t2s_ckpt *c, const char *prefix, const char *name, const nn_tensor *t,
                              const char *what)
{
    uint64_t n = nn_numel(t);
    float *buf = malloc(n * 4 + 4);
    if (!buf) return T2S_NOMEM("allocation");
    char key[64];
    snprintf(key, sizeof key, "%s.%s", prefix, name);
    t2s_status s = t2s_ckpt_read_exact(c, key, buf, n * 4, what);
    if (s == T2S_OK) s = nn_tensor_upload(g, t, buf);
    free(buf);
    return s;
}

t2s_status stz_palette_save(stz_palette *pal, t2s_ckpt *c, const char *prefix)
{
    T2S_TRY(save_tensor(pal->g, c, prefix, "p", &pal->p));
    T2S_TRY(save_tensor(pal->g, c, prefix, "m", &pal->m));
    T2S_TRY(save_tensor(pal->g, c, prefix, "v", &pal->v));
    return save_tensor(pal->g, c, prefix, "hyper", &pal->hyper);
}

t2s_status stz_palette_load(stz_palette *pal, const t2s_ckpt *c, const char *prefix, const char *what)
{
    T2S_TRY(load_tensor(pal->g, c, prefix, "p", &pal->p, what));
    T2S_TRY(load_tensor(pal->g, c, prefix, "m", &pal->m, what));
    T2S_TRY(load_tensor(pal->g, c, prefix, "v", &pal->v, what));
    return load_tensor(pal->g, c, prefix, "hyper", &pal->hyper, what);
}

/* Adam + StepLR over a flat parameter set: see optim.h. */
#include "style/field/optim.h"

#include <math.h>
#include <string.h>

#include "nn/ops.h"

t2s_status t2s_optim_create(gpu_ctx *gpu, uint32_t n, const t2s_optim_cfg *cfg, t2s_optim *o)
{
    memset(o, 0, sizeof *o);
    o->gpu = gpu;
    o->cfg = *cfg;
    o->n = n;
    uint32_t shape[1] = {n}, hs[1] = {4};
    t2s_status s;
    if ((s = nn_tensor_alloc(gpu, 1, shape, &o->param)) != T2S_OK || (s = nn_tensor_alloc(gpu, 1, shape, &o->grad)) != T2S_OK ||
        (s = nn_tensor_alloc(gpu, 1, shape, &o->m)) != T2S_OK || (s = nn_tensor_alloc(gpu, 1, shape, &o->v)) != T2S_OK ||
        (s = nn_tensor_alloc(gpu, 1, hs, &o->hyper)) != T2S_OK) {
        t2s_optim_destroy(o);
        return s;
    }
    float h[4] = {cfg->lr, 1.0f, cfg->decay, (float)cfg->period};
    if ((s = gpu_fill(gpu, o->grad.buf, 0)) != T2S_OK || (s = gpu_fill(gpu, o->m.buf, 0)) != T2S_OK ||
        (s = gpu_fill(gpu, o->v.buf, 0)) != T2S_OK || (s = nn_tensor_upload(gpu, &o->hyper, h)) != T2S_OK) {
        t2s_optim_destroy(o);
        return s;
    }
    return T2S_OK;
}

void t2s_optim_destroy(t2s_optim *o)
{
    if (!o->gpu) return;
    nn_tensor_free(o->gpu, &o->param);
    nn_tensor_free(o->gpu, &o->grad);
    nn_tensor_free(o->gpu, &o->m);
    nn_tensor_free(o->gpu, &o->v);
    nn_tensor_free(o->gpu, &o->hyper);
    o->gpu = NULL;
}

nn_tensor t2s_optim_view(const nn_tensor *flat, uint32_t first, uint32_t rows, uint32_t cols)
{
    GPU_ASSERT((uint64_t)first + (uint64_t)rows * cols <= nn_numel(flat), "optim view [%u + %ux%u] outside %llu", first,
               rows, cols, (unsigned long long)nn_numel(flat));
    nn_tensor t = *flat;
    t.off = flat->off + first;
    t.ld = cols;
    t.ndim = 2;
    t.shape[0] = rows;
    t.shape[1] = cols;
    t.shape[2] = t.shape[3] = 1;
    return t;
}

void t2s_optim_record_step(t2s_optim *o, gpu_seq *seq)
{
    nn_adam_cfg c = {o->cfg.beta1, o->cfg.beta2, o->cfg.eps};
    nn_adam_step(seq, &c, &o->hyper, &o->param, &o->grad, &o->m, &o->v);
    nn_adam_advance(seq, &o->hyper);
}

t2s_status t2s_optim_get_hyper(t2s_optim *o, float hyper[4]) { return nn_tensor_download(o->gpu, &o->hyper, hyper); }
t2s_status t2s_optim_set_hyper(t2s_optim *o, const float hyper[4]) { return nn_tensor_upload(o->gpu, &o->hyper, hyper); }

float t2s_optim_lr_at(const t2s_optim_cfg *cfg, uint32_t t)
{
    if (!cfg->period) return cfg->lr;
    return cfg->lr * powf(cfg->decay, (float)((t - 1) / cfg->period));
}

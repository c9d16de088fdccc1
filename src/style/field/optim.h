/* Adam on a flat parameter set (MLP weights, per-part colours, per-segment colours) with StepLR,
 * using the op library's Adam (nn_adam_step / nn_adam_advance).
 *
 * The learning rate and step count live in a 4-float device buffer, hyper = {base lr, step t
 * (1-based), decay, period}, so one recorded step is resubmitted unchanged for every iteration:
 * the Adam shader computes lr_t = base * decay^floor((t-1)/period) and nn_adam_advance (a
 * one-invocation dispatch recorded after the update) increments t on the device.
 * Default schedule: StepLR x0.9 every 100 steps. Parameters, gradients and moments are each one
 * contiguous tensor, so a whole set is updated by a single dispatch; callers carve their
 * weights out of `param`/`grad` with t2s_optim_view. */
#ifndef T2S_STYLE_FIELD_OPTIM_H
#define T2S_STYLE_FIELD_OPTIM_H

#include <stdint.h>

#include "nn/tensor.h"

typedef struct t2s_optim_cfg {
    float lr;          /* base learning rate (LNSF: 5e-4) */
    float decay;       /* StepLR factor (0.9) */
    uint32_t period;   /* StepLR period in steps (100); 0 = constant */
    float beta1, beta2, eps; /* 0.9, 0.999, 1e-8 */
} t2s_optim_cfg;
#define T2S_OPTIM_DEFAULT(lr_) ((t2s_optim_cfg){(lr_), 0.9f, 100, 0.9f, 0.999f, 1e-8f})

typedef struct t2s_optim {
    gpu_ctx *gpu;
    t2s_optim_cfg cfg;
    uint32_t n;                  /* parameter count */
    nn_tensor param, grad, m, v; /* [n] each */
    nn_tensor hyper;             /* [4] */
} t2s_optim;

/* Allocate n parameters (contents undefined: upload them), zero gradients and moments, t = 1. */
t2s_status t2s_optim_create(gpu_ctx *gpu, uint32_t n, const t2s_optim_cfg *cfg, t2s_optim *out);
void t2s_optim_destroy(t2s_optim *o);
/* A 2-D view [rows x cols] of param (or grad) starting at element `first`. */
nn_tensor t2s_optim_view(const nn_tensor *flat, uint32_t first, uint32_t rows, uint32_t cols);
/* Record one Adam update of every parameter from grad, then t += 1. */
void t2s_optim_record_step(t2s_optim *o, gpu_seq *seq);
/* Host access to the schedule state (checkpoints, --resume): hyper = {lr, t, decay, period}. */
t2s_status t2s_optim_get_hyper(t2s_optim *o, float hyper[4]);
t2s_status t2s_optim_set_hyper(t2s_optim *o, const float hyper[4]);
/* Learning rate that step t (1-based) uses: the C statement of the schedule. */
float t2s_optim_lr_at(const t2s_optim_cfg *cfg, uint32_t t);

#endif

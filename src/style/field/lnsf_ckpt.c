/* LNSF checkpoints in the project's checkpoint container (style/job/checkpoint.h): the entries
 * below, under a caller-chosen prefix so one stage checkpoint can hold many objects' fields.
 *   <prefix>lnsf.shape   u32[8]: format version (1), n_parts, displacement, Fourier rows (128),
 *                        eigenfunctions (128), width (256), parameter count, 0
 *   <prefix>lnsf.seed    u64
 *   <prefix>lnsf.B       f32[128*3]   the Fourier matrix (row-major, B_ij ~ N(0, 5^2))
 *   <prefix>lnsf.params  f32[n]       flat weights, layout of t2s_lnsf_layout_packed (the device's
 *                                     rows without their padding)
 *   <prefix>lnsf.adam_m  f32[n], <prefix>lnsf.adam_v f32[n]   Adam moments
 *   <prefix>lnsf.hyper   f32[4]       {base lr, next step t, decay, period}
 * (docs/checkpoint-format.md describes the container.) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/field/lnsf.h"
#include "style/job/checkpoint.h"

#define LNSF_CKPT_VERSION 2u /* 2: weight blocks padded to multiples of 4 floats */

static const char *key(char *buf, const char *prefix, const char *name)
{
    snprintf(buf, 64, "%slnsf.%s", prefix ? prefix : "", name);
    return buf;
}

t2s_status t2s_lnsf_to_ckpt(t2s_lnsf *l, t2s_ckpt *c, const char *prefix)
{
    t2s_lnsf_layout P;
    t2s_lnsf_layout_packed(l->cfg.n_parts, l->cfg.displacement, &P);
    const uint32_t n = P.total;
    uint32_t shape[8] = {LNSF_CKPT_VERSION, l->cfg.n_parts, (uint32_t)l->cfg.displacement, T2S_LNSF_FOURIER,
                         T2S_LNSF_EIG, T2S_LNSF_WIDTH, n, 0};
    float hyper[4];
    char k[64];
    float *dev = malloc(sizeof(float) * l->lay.total), *buf = malloc(sizeof(float) * n);
    if (!dev || !buf) {
        free(dev), free(buf);
        return T2S_NOMEM("allocation");
    }
    t2s_status s = t2s_ckpt_put(c, key(k, prefix, "shape"), shape, sizeof shape);
    if (s == T2S_OK) s = t2s_ckpt_put_u64(c, key(k, prefix, "seed"), l->cfg.seed);
    if (s == T2S_OK) s = t2s_ckpt_put(c, key(k, prefix, "B"), l->bmat, sizeof l->bmat);
    if (s == T2S_OK) s = t2s_optim_get_hyper(&l->opt, hyper);
    if (s == T2S_OK) s = t2s_ckpt_put(c, key(k, prefix, "hyper"), hyper, sizeof hyper);
    const nn_tensor *t[3] = {&l->opt.param, &l->opt.m, &l->opt.v};
    const char *names[3] = {"params", "adam_m", "adam_v"};
    for (int i = 0; i < 3 && s == T2S_OK; i++) {
        s = nn_tensor_download(l->gpu, t[i], dev);
        if (s == T2S_OK) t2s_lnsf_relayout(&l->lay, dev, &P, buf);
        if (s == T2S_OK) s = t2s_ckpt_put(c, key(k, prefix, names[i]), buf, sizeof(float) * n);
    }
    free(dev), free(buf);
    return s;
}

t2s_status t2s_lnsf_from_ckpt(t2s_lnsf *l, const t2s_ckpt *c, const char *prefix, const char *what)
{
    t2s_lnsf_layout packed;
    t2s_lnsf_layout_packed(l->cfg.n_parts, l->cfg.displacement, &packed);
    const t2s_lnsf_layout *L = &packed;
    uint32_t n = L->total, shape[8];
    char k[64];
    T2S_TRY(t2s_ckpt_read_exact(c, key(k, prefix, "shape"), shape, sizeof shape, what));
    if (shape[0] != LNSF_CKPT_VERSION && shape[0] != 1)
        return t2s_fail(T2S_E_INPUT, "%s: LNSF checkpoint version %u, expected %u", what, shape[0], LNSF_CKPT_VERSION);
    /* version 1: the same blocks without the padding after b6 (1 float) and db6 (3) */
    const int v1 = shape[0] == 1;
    const uint32_t stored = v1 ? n - 1 - (l->cfg.displacement ? 3 : 0) : n;
    if (shape[1] != l->cfg.n_parts || shape[2] != (uint32_t)l->cfg.displacement || shape[3] != T2S_LNSF_FOURIER ||
        shape[4] != T2S_LNSF_EIG || shape[5] != T2S_LNSF_WIDTH || shape[6] != stored)
        return t2s_fail(T2S_E_INPUT, "%s: LNSF checkpoint is for %u parts%s (%u parameters), the model has %u parts%s (%u)",
                        what, shape[1], shape[2] ? " + displacement" : "", shape[6], l->cfg.n_parts,
                        l->cfg.displacement ? " + displacement" : "", stored);
    uint64_t seed;
    float bmat[T2S_LNSF_FOURIER * 3], hyper[4];
    T2S_TRY(t2s_ckpt_get_u64(c, key(k, prefix, "seed"), &seed, what));
    T2S_TRY(t2s_ckpt_read_exact(c, key(k, prefix, "B"), bmat, sizeof bmat, what));
    T2S_TRY(t2s_ckpt_read_exact(c, key(k, prefix, "hyper"), hyper, sizeof hyper, what));
    float *buf = calloc(n, sizeof(float)), *old = v1 ? malloc(sizeof(float) * stored) : NULL;
    float *dev = malloc(sizeof(float) * l->lay.total);
    if (!buf || (v1 && !old) || !dev) {
        free(buf), free(old), free(dev);
        return T2S_NOMEM("allocation");
    }
    const nn_tensor *t[3] = {&l->opt.param, &l->opt.m, &l->opt.v};
    const char *names[3] = {"params", "adam_m", "adam_v"};
    t2s_status s = T2S_OK;
    for (int i = 0; i < 3 && s == T2S_OK; i++) {
        s = t2s_ckpt_read_exact(c, key(k, prefix, names[i]), v1 ? old : buf, sizeof(float) * stored, what);
        if (s == T2S_OK && v1) {
            const uint32_t head = L->b[6] + 3; /* everything up to b6 keeps its place */
            memcpy(buf, old, sizeof(float) * head);
            if (l->cfg.displacement) /* dw5, db5, dw6, db6: one block, moved past b6's padding */
                memcpy(buf + L->dw5, old + head, sizeof(float) * (stored - head));
        }
        if (s == T2S_OK) t2s_lnsf_relayout(L, buf, &l->lay, dev);
        if (s == T2S_OK) s = nn_tensor_upload(l->gpu, t[i], dev);
    }
    free(buf), free(old), free(dev);
    T2S_TRY(s);
    T2S_TRY(t2s_optim_set_hyper(&l->opt, hyper));
    l->cfg.seed = seed;
    if (memcmp(bmat, l->bmat, sizeof bmat)) l->have_inputs = 0; /* features were built with another B */
    memcpy(l->bmat, bmat, sizeof bmat);
    return T2S_OK;
}

t2s_status t2s_lnsf_save(t2s_lnsf *l, const char *path)
{
    t2s_ckpt c;
    t2s_ckpt_init(&c);
    t2s_status s = t2s_lnsf_to_ckpt(l, &c, "");
    if (s == T2S_OK) s = t2s_ckpt_save(&c, path);
    t2s_ckpt_free(&c);
    return s;
}

t2s_status t2s_lnsf_load(t2s_lnsf *l, const char *path)
{
    t2s_ckpt c;
    t2s_ckpt_init(&c);
    t2s_status s = t2s_ckpt_load(&c, path);
    if (s == T2S_OK) s = t2s_lnsf_from_ckpt(l, &c, "", path);
    t2s_ckpt_free(&c);
    return s;
}

/* Per-group colours as optimisation parameters (segments in stage 2, parts in stage 3):
 * colour = 0.5 + 0.5·tanh(p) keeps every colour in [0, 1] (linear) without clamping, and the
 * vertex colour is a gather of its group's row. Groups may be followed by fixed rows (the
 * structure's texture-baked vertex colours in the scene renders) that are not optimised.
 * Everything is recorded: forward (p → vertex colours) and backward + Adam. */
#ifndef T2S_STYLE_SERVICES_PALETTE_H
#define T2S_STYLE_SERVICES_PALETTE_H

#include "nn/ops.h"
#include "style/job/checkpoint.h"

/* A geometry's view of the table: vertex v takes row idx[v]. Several geometries (the scene and
 * each object alone) can share one palette; their gradients add up in the table gradient. */
typedef struct stz_gather {
    uint32_t nv;
    nn_tensor idx, col, gcol;  /* nv int32; nv×3 colours; nv×3 d loss / d colour (renderer) */
} stz_gather;

typedef struct stz_palette {
    gpu_ctx *g;
    uint32_t n_opt, n_fixed, nv;
    nn_tensor p, th, table, half, dtable, acc, dth, m, v, hyper;
    stz_gather main;           /* the gather given at creation */
} stz_palette;

/* Another gather on the same palette (free with stz_gather_destroy). */
t2s_status stz_gather_create(stz_palette *pal, uint32_t nv, const uint32_t *idx, stz_gather *out);
void stz_gather_destroy(stz_palette *pal, stz_gather *gt);
/* col = table[idx] (after stz_palette_record_table). */
void stz_gather_record_forward(stz_palette *pal, stz_gather *gt, gpu_seq *s);
/* dtable (+)= scatter of gcol; accumulate 0 for the first gather of a step, 1 after. */
void stz_gather_record_backward(stz_palette *pal, stz_gather *gt, gpu_seq *s, int accumulate);
/* p → table (the optimised rows). */
void stz_palette_record_table(stz_palette *pal, gpu_seq *s);
/* dtable → d p → one Adam step. */
void stz_palette_record_update(stz_palette *pal, gpu_seq *s);

/* idx: nv group rows (0..n_opt+n_fixed-1); init: n_opt linear colours in [0,1] (NULL: grey
 * 0.5); fixed: n_fixed linear colours (may be NULL when n_fixed is 0); lr: Adam learning rate. */
t2s_status stz_palette_create(gpu_ctx *g, uint32_t n_opt, const float *init, uint32_t n_fixed, const float *fixed,
                              uint32_t nv, const uint32_t *idx, float lr, stz_palette *pal);
void stz_palette_destroy(stz_palette *pal);
/* Record p → vertex colours pal->main.col (nv×3): table + main gather. */
void stz_palette_record_forward(stz_palette *pal, gpu_seq *s);
/* Record pal->main.gcol (d loss / d vertex colour, filled by the renderer) → d p → one Adam step. */
void stz_palette_record_step(stz_palette *pal, gpu_seq *s);
/* Restart the optimised rows at these colours (n_opt×3 linear in [0,1]); Adam state cleared. */
t2s_status stz_palette_set_colors(stz_palette *pal, const float *colors);
/* The current optimised colours (n_opt×3 linear). */
t2s_status stz_palette_colors(stz_palette *pal, float *out);

/* Save/restore the optimiser state (p, Adam m/v, hyper) under names "<prefix>.*", so a resumed
 * stage continues bit-identically. */
t2s_status stz_palette_save(stz_palette *pal, t2s_ckpt *c, const char *prefix);
t2s_status stz_palette_load(stz_palette *pal, const t2s_ckpt *c, const char *prefix, const char *what);
#endif

/* Stage 1, structure materials (Text2Scene §3.1). The walls, floors and ceilings are grouped
 * (one group per class unless the manifest's "group" or structure.per_element says otherwise)
 * and each group gets one texture of the material library: every candidate that suits its
 * surfaces is rendered on all of the group's elements of the bare room from the scene poses
 * and scored L_hist(I_s, I_t) + w·L_region + 0.2·L_clip(I_s, "a structure of a room"),
 * L_region the masked L_hist of the group's own pixels against the target's band where its
 * class appears (floor: bottom, walls: middle, ceiling: top; w = structure.region_weight); the
 * best is kept (stage_structure_search.c). Renders see the texture baked into the vertex
 * colours of a subdivided copy of the element, the exported scene the real texture (both the
 * room service's, services/room.h). Without stage 1, and for a group no scoring pose sees, every
 * element keeps a neutral plaster. The choices (one index per element, -1 for the plaster,
 * with their scores and region losses) are checkpointed, so --resume restores them without
 * searching again. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/services/room.h"
#include "style/stages.h"
#include "style/stages/stage_structure.h"
#include "style/stylize_internal.h"

static t2s_status restore_or_default(stz_ctx *c, int *restored)
{
    *restored = 0;
    const uint32_t n = c->scene.n_structure;
    for (uint32_t j = 0; j < n; j++) {
        c->structure[j].material = -1;
        c->structure[j].score = 0;
        c->structure[j].region_loss = NAN;
        c->structure[j].band_scored = 0;
        snprintf(c->structure[j].name, sizeof c->structure[j].name, "%s", STZ_DEFAULT_MATERIAL);
    }
    if (!t2s_ckpt_get(&c->ckpt, "structure.choice") || n == 0) return T2S_OK;
    int32_t *idx = malloc(sizeof(int32_t) * n);
    float *score = malloc(sizeof(float) * n), *region = malloc(sizeof(float) * n);
    t2s_status s = idx && score && region ? T2S_OK : T2S_NOMEM("allocation");
    if (s == T2S_OK) s = t2s_ckpt_read_exact(&c->ckpt, "structure.choice", idx, sizeof(int32_t) * n, c->ckpt_path);
    if (s == T2S_OK) s = t2s_ckpt_read_exact(&c->ckpt, "structure.score", score, sizeof(float) * n, c->ckpt_path);
    for (uint32_t j = 0; region && j < n; j++) region[j] = NAN;
    if (s == T2S_OK && t2s_ckpt_get(&c->ckpt, "structure.region"))
        s = t2s_ckpt_read_exact(&c->ckpt, "structure.region", region, sizeof(float) * n, c->ckpt_path);
    /* which elements were scored against their band alone (an older checkpoint has none) */
    uint8_t *band = calloc(n, 1);
    if (s == T2S_OK && !band) s = T2S_NOMEM("allocation");
    if (s == T2S_OK && t2s_ckpt_get(&c->ckpt, "structure.band_scored"))
        s = t2s_ckpt_read_exact(&c->ckpt, "structure.band_scored", band, n, c->ckpt_path);
    for (uint32_t j = 0; s == T2S_OK && j < n; j++) {
        c->structure[j].material = idx[j];
        c->structure[j].band_scored = band[j];
        c->structure[j].score = score[j];
        c->structure[j].region_loss = region[j];
        if (idx[j] >= 0) s = stz_material_name(c, idx[j], c->structure[j].name, sizeof c->structure[j].name);
    }
    free(idx), free(score), free(region), free(band);
    if (s == T2S_OK) *restored = 1;
    return s;
}

t2s_status stz_stage_structure(stz_ctx *c)
{
    int restored;
    T2S_TRY(restore_or_default(c, &restored));
    if (restored || !(c->S->stages_mask & T2S_STAGE_STRUCTURE) || c->scene.n_structure == 0) return T2S_OK;
    T2S_TRY(stz_structure_search(c));
    const uint32_t n = c->scene.n_structure;
    int32_t *idx = malloc(sizeof(int32_t) * n);
    float *score = malloc(sizeof(float) * n), *region = malloc(sizeof(float) * n);
    uint8_t *band = malloc(n);
    if (!idx || !score || !region || !band) { free(idx), free(score), free(region), free(band); return T2S_NOMEM("allocation"); }
    for (uint32_t j = 0; j < n; j++) {
        idx[j] = c->structure[j].material, score[j] = c->structure[j].score, region[j] = c->structure[j].region_loss;
        band[j] = (uint8_t)c->structure[j].band_scored;
    }
    t2s_ckpt_remove_prefix(&c->ckpt, "structure.scan"); /* finished: the choices replace the scan state */
    t2s_status s = t2s_ckpt_put(&c->ckpt, "structure.choice", idx, sizeof(int32_t) * n);
    if (s == T2S_OK) s = t2s_ckpt_put(&c->ckpt, "structure.score", score, sizeof(float) * n);
    if (s == T2S_OK) s = t2s_ckpt_put(&c->ckpt, "structure.region", region, sizeof(float) * n);
    if (s == T2S_OK) s = t2s_ckpt_put(&c->ckpt, "structure.band_scored", band, n);
    free(idx), free(score), free(region), free(band);
    return s;
}

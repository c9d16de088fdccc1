/* Stage 1's own pieces, shared by its files (stage_structure*.c) and by no other stage. */
#ifndef T2S_STYLE_STAGES_STAGE_STRUCTURE_H
#define T2S_STYLE_STAGES_STAGE_STRUCTURE_H

#include "core/status.h"

struct stz_ctx;

/* The greedy search over the material library (stage_structure_search.c): fills
 * c->structure[j].material / score / region_loss / name for every element, checkpointing the
 * scan as it goes (entries structure.scan*). */
t2s_status stz_structure_search(struct stz_ctx *c);

#endif

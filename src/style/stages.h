/* The stages' entry points, one per row of stages.def: stz_stage_<name>(c) runs that stage on
 * the job context c, reading what the earlier stages left there (or what a test put there) and
 * leaving its own results there and in c->ckpt. The stages use only the services below them
 * (job.h, services/views.h, services/room.h, services/saved.h, services/fit.h, services/palette.h, ...), never one
 * another (tests/check_stages.py fails the build's tests on a call between two stages). */
#ifndef T2S_STYLE_STAGES_H
#define T2S_STYLE_STAGES_H

#include "core/status.h"

struct stz_ctx;

#define T2S_STAGE(id, name, selectable) t2s_status stz_stage_##name(struct stz_ctx *c);
#include "style/stages.def"
#undef T2S_STAGE

#endif

/* The saved-state service: each stage's finished results as entries of the job checkpoint
 * (c->ckpt; job.h writes it), so a resumed run skips finished work and `edit` (edit.c)
 * restores a finished run and rewrites its checkpoint for the edited scene. A stage's state in
 * progress is its own (saved through stz_maybe_checkpoint); what is here is what another
 * stage, a resume or an edit reads back. A restore with nothing saved sets *found = 0 and
 * changes nothing.
 *  parts.<i>.*   object i's stage-2 parts: labels per face, colours per part, the rounds and
 *                segment counts, the held-out evaluation of its views
 *  base.*        every object's stage-3 colours (the part colours in object order), the
 *                objects' masked L_hist before and after, and base.done
 *  detail.<i>.*  object i's stage-4 mesh (positions, colours, triangles, part per face), its
 *                loss and held-out evaluation */
#ifndef T2S_STYLE_SERVICES_SAVED_H
#define T2S_STYLE_SERVICES_SAVED_H

#include <stdint.h>

#include "core/status.h"

struct stz_ctx;

t2s_status stz_save_parts(struct stz_ctx *c, uint32_t oi);
t2s_status stz_restore_parts(struct stz_ctx *c, uint32_t oi, int *found);

/* The objects' hist_before / hist_after alone (measured before the stage finishes). */
t2s_status stz_save_object_hists(struct stz_ctx *c);
t2s_status stz_restore_object_hists(struct stz_ctx *c);
/* The part colours of every object with the object terms, marked done. */
t2s_status stz_save_base(struct stz_ctx *c);
/* The object terms when saved, and the colours when the stage was done (*found). */
t2s_status stz_restore_base(struct stz_ctx *c, int *found);

/* Object oi's detail mesh (c->objects[oi].detail, when detail_done) and its figures. */
t2s_status stz_save_detail(struct stz_ctx *c, uint32_t oi);
/* Sets detail_done when found. */
t2s_status stz_restore_detail(struct stz_ctx *c, uint32_t oi, int *found);

#endif

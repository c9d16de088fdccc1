/* Roughness and metallic of every part of an object for the textured export (docs/pbr.md,
 * "Objects"): a part takes the material that covers most of its area among the names its faces
 * have in the file (the file group's material name, then its mesh/node/group name: see
 * style/materials/part_material.h); where the largest share is faces the file names nothing we
 * know, the object's class default. */
#ifndef T2S_STYLE_SERVICES_PART_PBR_H
#define T2S_STYLE_SERVICES_PART_PBR_H

#include "style/materials/part_material.h"
#include "style/stylize_internal.h"

/* picks: c->objects[oi].n_parts entries. */
t2s_status stz_part_pbr(const stz_ctx *c, uint32_t oi, t2s_partmat_pick *picks);

#endif

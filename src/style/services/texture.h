/* An object as the textured export writes it: its own topology (the scene's cleaned, welded
 * mesh, not the subdivided copy) with a UV atlas (geom/uv_atlas.h) and a base-colour texture
 * baked from what the stages produced — the part colours, or, after the detail stage, the
 * detail mesh's vertex colours resampled at every texel (the subdivided mesh lies on the
 * original surface, so each of its triangles maps into the uv chart of the face it came from). */
#ifndef T2S_STYLE_SERVICES_TEXTURE_H
#define T2S_STYLE_SERVICES_TEXTURE_H

#include "io/image.h"
#include "io/mesh.h"
#include "style/stylize_internal.h"

/* mesh: pos, nrm, uv (no col), face order of the scene object; tex: linear RGBA,
 * S->texture_size² ; fills c->objects[oi].tex. */
t2s_status stz_object_textured(stz_ctx *c, uint32_t oi, t2s_mesh *mesh, t2s_image *tex);

#endif

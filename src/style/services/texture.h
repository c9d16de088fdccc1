/* An object as the textured export writes it: its own topology (the scene's cleaned, welded
 * mesh, not the subdivided copy, also with --displacement: that becomes a normal map over the
 * same atlas, services/relief.h) with a UV atlas (geom/uv_atlas.h) and a base-colour texture
 * baked from what the stages produced — the part colours, or, after the detail stage, the
 * detail mesh's vertex colours resampled at every texel (the subdivided mesh lies on the
 * original surface, so each of its triangles maps into the uv chart of the face it came from). */
#ifndef T2S_STYLE_SERVICES_TEXTURE_H
#define T2S_STYLE_SERVICES_TEXTURE_H

#include "io/image.h"
#include "io/mesh.h"
#include "style/stylize_internal.h"

/* The PBR maps of an object's textured export (docs/pbr.md, "Objects"), over the same atlas as
 * its base colour. normal: the detail stage's displacement as a tangent-space normal map
 * (services/relief.h), 0.5 + 0.5 n as sRGB-flagged data (written as it is); empty (w = 0) when
 * the object has no displacement. mr: the parts' roughness (g) and metallic (b), r = 1, likewise;
 * empty when every part has the same values, which are then roughness and metallic. */
typedef struct stz_object_pbr {
    t2s_image normal, mr;
    float roughness, metallic;
} stz_object_pbr;
void stz_object_pbr_free(stz_object_pbr *p);

/* mesh: pos, nrm, uv (no col), the scene object's own faces in their order; tex: linear RGBA,
 * S->texture_size²; pbr (NULL: base colour only) its maps. Fills c->objects[oi].tex. */
t2s_status stz_object_textured(stz_ctx *c, uint32_t oi, t2s_mesh *mesh, t2s_image *tex, stz_object_pbr *pbr);

#endif

/* Rearranging a loaded scene: an object's anchor, moving or turning it about the vertical axis,
 * copying and removing objects. `text2scene edit` (src/style/edit.c) uses these on the scene and
 * on the meshes that travel with an object, so every mesh of an object moves the same way.
 *
 * The anchor of an object is the centre of the bottom of its axis-aligned bounding box in scene
 * coordinates (+y up): ((lo.x + hi.x) / 2, lo.y, (lo.z + hi.z) / 2). A placement takes the
 * anchor `from` to `to` and turns the object by `yaw_deg` about the vertical line through the
 * anchor, counter-clockwise seen from above (right-handed about +y: 90 turns +z into +x, as the
 * manifest's rotation_deg [0, 90, 0]). */
#ifndef T2S_IO_SCENE_EDIT_H
#define T2S_IO_SCENE_EDIT_H

#include "io/scene.h"

typedef struct t2s_placement {
    float from[3], to[3];
    float yaw_deg;
} t2s_placement;

void t2s_scene_object_anchor(const t2s_scene_object *o, float anchor[3]);
/* p' = to + R(p - from); without a turn p' = p + (to - from), so a pure move is one float add
 * per coordinate. Normals turn with R. */
void t2s_mesh_place(t2s_mesh *m, const t2s_placement *p);
/* The object's mesh, front and transform (transform' = T(to) R T(-from) transform). */
void t2s_scene_object_place(t2s_scene_object *o, const t2s_placement *p);
/* Append a deep copy of object `index` under new_id (the caller checks the id is free). */
t2s_status t2s_scene_object_duplicate(t2s_scene *s, uint32_t index, const char *new_id);
/* Drop object `index`; the ones after it move up by one. */
void t2s_scene_object_remove(t2s_scene *s, uint32_t index);
/* Replace the object's text (NULL or "": none). */
t2s_status t2s_scene_object_set_text(t2s_scene_object *o, const char *text);
/* Between the frame of the scene's file and the internal frame (+y up): a "+z" manifest's point
 * (x, y, z) is (x, z, -y) inside (docs/scene-format.md, "up"); "+y" files are the same. */
void t2s_scene_point_from_file(const t2s_scene *s, const float file_xyz[3], float out[3]);
void t2s_scene_point_to_file(const t2s_scene *s, const float xyz[3], float out[3]);

#endif

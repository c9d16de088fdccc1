/* Wavefront OBJ through tinyobjloader (src/io/obj_adapter.cpp). Polygons are triangulated by
 * tinyobjloader (a quad along its 1-3 diagonal), polygons in file order, the triangles of one
 * polygon consecutive; every `o`/`g` shape becomes one face_group
 * (numbered in file order). Vertices are split per distinct (position, normal, uv) index
 * triple so attributes stay exact; per-vertex colours (the "v x y z r g b" extension) are
 * taken as sRGB and stored as linear RGBA when present (as the OFF reader does). A file with
 * only positions keeps the file's vertex numbering. (tinyobjloader reads "nan" as 0.) */
#ifndef T2S_IO_OBJ_H
#define T2S_IO_OBJ_H

#include "core/status.h"
#include "io/mesh.h"

t2s_status t2s_obj_load(const char *path, t2s_mesh *out);
/* The same, and the name of each face group (*n_groups = 1 + the largest face_group; names as
 * tinyobjloader gives them: the latest `o` name, or the `g` names joined by one space, "" when
 * the file names none). *group_names: malloc'd array of malloc'd strings. */
t2s_status t2s_obj_load_groups(const char *path, t2s_mesh *out, char ***group_names, uint32_t *n_groups);

#endif

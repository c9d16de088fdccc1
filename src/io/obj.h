/* Wavefront OBJ through tinyobjloader (src/io/obj_adapter.cpp). Faces are triangulated by
 * tinyobjloader's fan triangulation in file order; every `o`/`g` shape becomes one face_group
 * (numbered in file order). Vertices are split per distinct (position, normal, uv) index
 * triple so attributes stay exact; per-vertex colours (the "v x y z r g b" extension) are
 * kept as linear RGBA when present. */
#ifndef T2S_IO_OBJ_H
#define T2S_IO_OBJ_H

#include "core/status.h"
#include "io/mesh.h"

t2s_status t2s_obj_load(const char *path, t2s_mesh *out);

#endif

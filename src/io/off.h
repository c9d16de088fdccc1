/* Object File Format (OFF) meshes: "OFF", "COFF" (per-vertex colours: 0-255 integers or 0-1
 * floats, RGB or RGBA, taken as sRGB and stored linear), "NOFF"/"CNOFF" (normals), "STOFF"
 * (texture coordinates), the counts on the header line or the next; '#' comments anywhere;
 * faces with any number of vertices (fan-triangulated in file order; per-face colours after
 * the indices are ignored). One vertex or face per line. Errors name the file and line.
 * face_group[t] is the OFF face that triangle t came from. */
#ifndef T2S_IO_OFF_H
#define T2S_IO_OFF_H

#include "core/status.h"
#include "io/mesh.h"

t2s_status t2s_off_load(const char *path, t2s_mesh *out);
/* Writes OFF (COFF with sRGB 0-255 RGBA when m->col is set), atomically: on error nothing is
 * left under path. */
t2s_status t2s_off_write(const char *path, const t2s_mesh *m);

#endif

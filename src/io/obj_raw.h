/* Internal to src/io: an OBJ file as tinyobjloader parsed it (src/io/obj_adapter.cpp), as
 * plain arrays; vertex splitting and checks are C (src/io/obj.c). */
#ifndef T2S_IO_OBJ_RAW_H
#define T2S_IO_OBJ_RAW_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct t2s_objraw {
    size_t nv, nn, nt;
    const float *v;          /* nv*3 positions */
    const float *n;          /* nn*3 normals */
    const float *t;          /* nt*2 texcoords */
    const float *c;          /* nv*3 vertex colours as written ("v x y z r g b"), NULL when none */
    size_t ntri;
    const int *corner;       /* ntri*3 corners × (v, n, t) indices, -1 when absent */
    const uint32_t *shape;   /* ntri: index of the o/g shape, in file order */
    uint32_t nshapes;
    const char *const *shape_names; /* nshapes: as tinyobjloader names them (the latest `o`
                                       name, or the `g` names joined by one space; "" if none) */
    const char *warnings;    /* tinyobjloader's warnings or NULL */
    void *impl;
} t2s_objraw;

t2s_status t2s_objraw_parse(const char *path, t2s_objraw **out);
void t2s_objraw_free(t2s_objraw *r);

#ifdef __cplusplus
}
#endif

#endif

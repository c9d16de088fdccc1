/* The scene type's helpers (scene.h): structure classes, freeing, look-ups, bounds. The
 * readers (scene_manifest.c, scene_gltf.c) build on them; scene_load.c dispatches to the
 * readers, so calls point one way: scene_load.c -> readers -> scene.c. */
#define _POSIX_C_SOURCE 200809L
#include "io/scene.h"

#include <cglm/cglm.h>
#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/fs.h"
#include "core/log.h"
#include "core/str.h"
#include "io/gltf.h"
#include "io/obj.h"
#include "io/room_type.h"
#include "io/scene_internal.h"

const char *t2s_structure_class_name(t2s_structure_class c)
{
    switch (c) {
    case T2S_STRUCT_WALL: return "wall";
    case T2S_STRUCT_FLOOR: return "floor";
    case T2S_STRUCT_CEILING: return "ceiling";
    }
    return "?";
}

int t2s_structure_class_parse(const char *name, t2s_structure_class *out)
{
    if (!name) return -1;
    if (!strcasecmp(name, "wall")) *out = T2S_STRUCT_WALL;
    else if (!strcasecmp(name, "floor")) *out = T2S_STRUCT_FLOOR;
    else if (!strcasecmp(name, "ceiling")) *out = T2S_STRUCT_CEILING;
    else return -1;
    return 0;
}

t2s_status t2s_scene_resolve_room(t2s_scene *s, const char *room_key, const char *given_text)
{
    s->room = T2S_ROOM_UNKNOWN, s->room_from = NULL, s->room_key = NULL;
    if (room_key && room_key[0]) {
        if (!(s->room_key = t2s_strdup(room_key))) return T2S_NOMEM("allocation");
        s->room = t2s_room_type_parse(room_key);
        if (s->room != T2S_ROOM_UNKNOWN) s->room_from = "room";
        return T2S_OK; /* a "room" that names no type is not overruled by a word of the text */
    }
    s->room = t2s_room_type_in_text(given_text);
    if (s->room != T2S_ROOM_UNKNOWN) s->room_from = "scene_text";
    return T2S_OK;
}

void t2s_scene_free(t2s_scene *s)
{
    if (!s) return;
    for (uint32_t i = 0; i < s->n_structure; i++) {
        free(s->structure[i].name);
        free(s->structure[i].group);
        free(s->structure[i].source);
        t2s_mesh_free(&s->structure[i].mesh);
    }
    free(s->structure);
    for (uint32_t i = 0; i < s->n_objects; i++) {
        t2s_scene_object *o = &s->objects[i];
        free(o->id);
        free(o->cls);
        free(o->text);
        free(o->source);
        t2s_mesh_free(&o->mesh);
        for (uint32_t k = 0; k < o->n_parts; k++) free(o->part_names[k]), free(o->part_materials ? o->part_materials[k] : NULL);
        free(o->part_names);
        free(o->part_materials);
    }
    free(s->objects);
    free(s->name);
    free(s->scene_text);
    free(s->room_key);
    free(s->path);
    memset(s, 0, sizeof *s);
}

int t2s_scene_find_object(const t2s_scene *s, const char *id)
{
    for (uint32_t i = 0; i < s->n_objects; i++)
        if (!strcmp(s->objects[i].id, id)) return (int)i;
    return -1;
}

int t2s_scene_object_part(const t2s_scene_object *o, const char *part_name)
{
    for (uint32_t k = 0; k < o->n_parts; k++)
        if (!strcmp(o->part_names[k], part_name)) return (int)k;
    return -1;
}

void t2s_scene_bounds(const t2s_scene *s, float lo[3], float hi[3])
{
    for (int k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
    float a[3], b[3];
    for (uint32_t i = 0; i < s->n_structure + s->n_objects; i++) {
        const t2s_mesh *m = i < s->n_structure ? &s->structure[i].mesh : &s->objects[i - s->n_structure].mesh;
        if (!m->nv) continue;
        t2s_mesh_bounds(m, a, b);
        for (int k = 0; k < 3; k++) {
            if (a[k] < lo[k]) lo[k] = a[k];
            if (b[k] > hi[k]) hi[k] = b[k];
        }
    }
}

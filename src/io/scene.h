/* A labeled indoor scene: structure (walls, floor, ceiling) + objects, every mesh in world
 * space with +y up and metres as the file gives them. Two inputs (docs/scene-format.md):
 *  - a JSON manifest (cJSON) naming mesh files relative to itself, with transforms and labels;
 *  - a single labeled .glb/.gltf whose nodes carry extras {t2s_class, t2s_text, t2s_structure}.
 * Everything in a manifest is validated before any mesh is loaded; each problem is one line
 * naming the manifest and the entry, e.g.
 *   scene.json: objects[2] ("lamp"): mesh 'lamp.obj': cannot open: No such file or directory
 * On failure *out is left empty (t2s_scene_free is still safe to call).
 *
 * Front direction: every object has a unit world-space "front" vector, the direction a viewer
 * stands in to see the object's front (camera azimuths are drawn around it). It is the object's
 * local front (default +z in a "+y" scene, -y in a "+z" scene; per object "front": [x,y,z])
 * mapped by the linear part of the transform that places the object (manifest transform, or
 * the node's world matrix in a labeled glb), then by the up-axis conversion, and normalised. */
#ifndef T2S_IO_SCENE_H
#define T2S_IO_SCENE_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef enum t2s_structure_class {
    T2S_STRUCT_WALL = 0,
    T2S_STRUCT_FLOOR,
    T2S_STRUCT_CEILING
} t2s_structure_class;

typedef struct t2s_scene_structure {
    char *name;                /* node/group name, or the entry's "name", or the file stem */
    t2s_structure_class cls;
    char *group;               /* manifest "group": elements with the same group share one
                                  structure material; NULL (absent, labeled glb) = the class */
    char *source;              /* mesh path as resolved (manifest dir joined) */
    t2s_mesh mesh;             /* world space, +y up; face_group as in the file (may be NULL) */
} t2s_scene_structure;

typedef struct t2s_scene_object {
    char *id;                  /* unique within the scene */
    char *cls;                 /* class label, e.g. "bed" (prompt "a bed") */
    char *text;                /* object text, e.g. "a bed with white pillows"; NULL when none */
    char *source;              /* mesh path as resolved */
    t2s_mesh mesh;             /* world space, +y up; face_group always set: part index per face */
    uint32_t n_parts;          /* number of face groups */
    char **part_names;         /* n_parts names from the file (OBJ g/o names, glTF node names;
                                  "<node>.<k>" for the k-th primitive of a multi-primitive node,
                                  "part<k>" where the file has none) */
    char **part_materials;     /* NULL, or n_parts: the material each part has in the file (glTF
                                  material names), NULL where none */
    float front[3];            /* unit, world space (see above) */
    float transform[16];       /* column-major file-space → world (+y up) matrix applied to the
                                  mesh as loaded (includes the up-axis conversion) */
} t2s_scene_object;

typedef struct t2s_scene {
    char *name;                /* manifest "name", else the file stem */
    char *scene_text;          /* "a bedroom" unless given */
    /* The room type (io/room_type.h): the manifest's "room", else the first room word of a
     * scene_text the file or the options gave (not of the "a bedroom" default). room_from says
     * which ("room", "scene_text") and is NULL when none is known (room is then meaningless, and
     * room_key holds a "room" value that names no room type, or NULL). */
    int room;
    const char *room_from;
    char *room_key;            /* the manifest's "room" as written; NULL when absent */
    char *path;                /* the file loaded */
    int up_z;                  /* 1 when the file was "+z" up (already rotated to +y) */
    uint32_t n_structure;
    t2s_scene_structure *structure;
    uint32_t n_objects;
    t2s_scene_object *objects;
} t2s_scene;

typedef struct t2s_scene_opts {
    /* Labeled glb: give unlabeled mesh nodes a label from their names ("Wall_2" → wall,
     * "Floor" → floor, "Nightstand.001" → class "nightstand") instead of skipping them. */
    int label_from_names;
    /* Override scene_text (NULL: keep the file's / the default). */
    const char *scene_text;
} t2s_scene_opts;

/* Load a scene: .json → manifest, .glb/.gltf → labeled glTF scene. opts may be NULL. */
t2s_status t2s_scene_load(const char *path, const t2s_scene_opts *opts, t2s_scene *out);
t2s_status t2s_scene_load_manifest(const char *path, const t2s_scene_opts *opts, t2s_scene *out);
t2s_status t2s_scene_load_labeled_gltf(const char *path, const t2s_scene_opts *opts, t2s_scene *out);
void t2s_scene_free(t2s_scene *s);

/* "wall" | "floor" | "ceiling" */
const char *t2s_structure_class_name(t2s_structure_class c);
/* 0 on success, -1 for an unknown name (case-insensitive). */
int t2s_structure_class_parse(const char *name, t2s_structure_class *out);

/* Index of the object with this id, or -1. */
int t2s_scene_find_object(const t2s_scene *s, const char *id);
/* Index of the part with this name in object o, or -1. */
int t2s_scene_object_part(const t2s_scene_object *o, const char *part_name);
/* Axis-aligned bounds of everything in the scene. */
void t2s_scene_bounds(const t2s_scene *s, float lo[3], float hi[3]);

/* Parse a manifest "transform" value (a cJSON object; NULL or JSON null = identity) into a
 * column-major 4×4 matrix. On error returns T2S_E_INPUT with the message
 * "<what>: transform: <problem>". Exposed for tests and for other manifest-like files. */
struct cJSON;
t2s_status t2s_scene_parse_transform(const struct cJSON *json, const char *what, float m[16]);

#endif

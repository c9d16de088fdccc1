/* Internal to the scene readers (src/io/scene*.c): what the manifest reader
 * (scene_manifest.c) and the labeled glTF reader (scene_gltf.c) share: transforms
 * (scene_transform.c), and mesh sources with their selections (scene_source.c). */
#ifndef T2S_IO_SCENE_INTERNAL_H
#define T2S_IO_SCENE_INTERNAL_H

#include <cglm/cglm.h>
#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "io/gltf.h"
#include "io/mesh.h"
#include "io/scene.h"

struct cJSON;

#define PATH_MAX_T2S 4096
#define MSG_MAX 1024

/* ---- the room type (scene.c) ---- */
/* Set s->room, room_from and room_key from a manifest "room" value (NULL: none) and the scene
 * text the file or the options gave (NULL: none, the default applies). */
t2s_status t2s_scene_resolve_room(t2s_scene *s, const char *room_key, const char *given_text);

/* ---- transforms (scene_transform.c) ---- */
/* Read exactly n finite numbers from a JSON array. Returns NULL or a problem description. */
const char *scene_read_numbers(const struct cJSON *a, int n, float *out);
/* +z up → +y up: rotate -90° about x: (x, y, z) → (x, z, -y). */
void scene_up_matrix(int up_z, mat4 U);
/* Apply an affine matrix to a mesh in place: positions, normals (inverse transpose,
 * renormalised), and reverse the winding when it mirrors so faces keep facing outwards. */
void scene_mesh_apply(t2s_mesh *m, mat4 M);
/* The unit world front of a local front under M's linear part (+z when it collapses). */
void scene_front_apply(const float local_front[3], mat4 M, float out[3]);

/* ---- mesh sources and selections (scene_source.c) ---- */
enum { SRC_PLAIN = 0, SRC_OBJ, SRC_GLTF };

typedef struct source {
    char *path;          /* resolved */
    int kind;
    int loaded;
    t2s_mesh mesh;       /* PLAIN/OBJ */
    uint32_t n_groups;   /* OBJ: shapes (= face groups) */
    char **group_names;
    t2s_gltf_scene gltf; /* GLTF */
} source;

/* A selection from a source: the mesh (file space) and a name per face group. */
typedef struct selection {
    t2s_mesh mesh;
    uint32_t n_names;
    char **names;
    char **materials;    /* n_names: the file's material name of each group, NULL where none */
    /* glTF: the one top node selected (for naming), or -1 */
} selection;

void scene_source_free(source *s);
int scene_source_kind(const char *path); /* SRC_* from the extension */
/* Load once (later calls do nothing): the mesh with its OBJ group names, or the glTF scene. */
t2s_status scene_source_load(source *s);
void scene_selection_free(selection *s);
int scene_push_name(selection *sel, const char *name); /* 0, or -1 when out of memory */
int scene_push_part(selection *sel, const char *name, const char *material); /* material may be NULL */
/* Copy the faces of m whose group is selected (keep[g] != 0), in input order; vertices keep
 * their relative order; groups renumbered consecutively in order. */
t2s_status scene_mesh_subset_groups(const t2s_mesh *m, const uint8_t *keep, uint32_t n_groups, t2s_mesh *out);
/* Is node (or an ancestor of it) in the set? */
int scene_gltf_under(const t2s_gltf_scene *g, uint32_t node, const uint8_t *set);
/* Give a merged mesh one face_group per part and make sure the part list covers it. */
t2s_status scene_finish_parts(selection *sel);
/* Merge the subtrees rooted at the nodes in roots (a set over the nodes) into sel. */
t2s_status scene_gltf_select_subtree(const t2s_gltf_scene *g, const uint8_t *roots, selection *sel);
/* Part names for merged glTF nodes: one per primitive, in merge order. 0, or -1 when out of
 * memory. */
int scene_gltf_part_names(const t2s_gltf_scene *g, const uint32_t *nodes, uint32_t n, selection *sel);
/* Comma-separated list of names (up to a few) for "no match" messages. */
void scene_list_names(char *buf, size_t size, char *const *names, uint32_t n);

#endif

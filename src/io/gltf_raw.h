/* Internal to src/io: the glTF document as tinygltf parsed it, flattened into plain C arrays
 * by src/io/gltf_adapter.cpp (the only C++), so that all interpretation — hierarchy,
 * transforms, accessor decoding, bounds checks, triangulation, materials — is C (src/io/gltf.c).
 * Pointers point into memory owned by the handle; nothing here is validated beyond what
 * tinygltf itself checks (the C side checks every index and range). */
#ifndef T2S_IO_GLTF_RAW_H
#define T2S_IO_GLTF_RAW_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct t2s_graw_buffer { const uint8_t *data; size_t size; } t2s_graw_buffer;

typedef struct t2s_graw_view { int buffer; size_t offset, length, stride; } t2s_graw_view;

typedef struct t2s_graw_accessor {
    int view;                 /* -1: all zeros (only sparse values set) */
    size_t offset;
    size_t count;
    int comp_type;            /* GL enum: 5120 byte .. 5126 float */
    int ncomp;                /* 1,2,3,4 (scalar..vec4), 9/16 for matrices */
    int normalized;
    /* sparse substitution (count 0: none) */
    size_t sparse_count;
    int sparse_idx_view; size_t sparse_idx_offset; int sparse_idx_type;
    int sparse_val_view; size_t sparse_val_offset;
} t2s_graw_accessor;

#define T2S_GRAW_MAX_UV 4
typedef struct t2s_graw_prim {
    int mode;                 /* GL mode 0..6 */
    int indices;              /* accessor or -1 */
    int material;             /* or -1 */
    int position, normal, color0;     /* accessors or -1 */
    int texcoord[T2S_GRAW_MAX_UV];    /* TEXCOORD_n accessors or -1 */
    int n_targets;            /* morph targets (ignored, warned) */
} t2s_graw_prim;

typedef struct t2s_graw_mesh { const char *name; uint32_t n_prims; t2s_graw_prim *prims; } t2s_graw_mesh;

typedef struct t2s_graw_node {
    const char *name;
    int mesh, skin;           /* or -1 */
    uint32_t n_children;
    const int *children;
    int has_matrix;
    double matrix[16];        /* column-major, when has_matrix */
    double t[3], r[4], s[3];  /* TRS (r = quaternion x,y,z,w), defaults when absent */
    const char *extras_json;  /* NULL when absent */
} t2s_graw_node;

typedef struct t2s_graw_material {
    const char *name;
    double base_color[4];
    int base_tex;             /* texture index or -1 */
    int base_texcoord;
    const char *base_tex_ext_json;  /* baseColorTexture.extensions as JSON, NULL when absent */
    int normal_tex, normal_texcoord;   /* normalTexture: texture index or -1, its uv set */
    int mr_tex, mr_texcoord;           /* pbrMetallicRoughness.metallicRoughnessTexture */
    double roughness;                  /* roughnessFactor */
    const char *ext_json;     /* material.extensions as JSON, NULL when absent */
} t2s_graw_material;

typedef struct t2s_graw_texture { int source, sampler; } t2s_graw_texture;
typedef struct t2s_graw_sampler { int wrap_s, wrap_t; } t2s_graw_sampler;
typedef struct t2s_graw_image {
    const char *name, *uri, *mime;
    const uint8_t *bytes;     /* encoded file bytes; NULL when the file could not be read */
    size_t size;
} t2s_graw_image;

typedef struct t2s_graw {
    uint32_t n_buffers, n_views, n_accessors, n_meshes, n_nodes, n_materials, n_textures,
        n_samplers, n_images, n_scene_roots, n_used, n_required;
    t2s_graw_buffer *buffers;
    t2s_graw_view *views;
    t2s_graw_accessor *accessors;
    t2s_graw_mesh *meshes;
    t2s_graw_node *nodes;
    t2s_graw_material *materials;
    t2s_graw_texture *textures;
    t2s_graw_sampler *samplers;
    t2s_graw_image *images;
    int has_scene;            /* 0: no scenes in the file (roots = all parentless nodes) */
    const int *scene_roots;   /* root nodes of the default scene (or scene 0) */
    const char **ext_used, **ext_required;
    const char *warnings;     /* tinygltf's warnings, NULL or "" when none */
    void *impl;               /* the C++ model */
} t2s_graw;

/* Parse .gltf or .glb (by content, not extension). On failure: T2S_E_INPUT with
 * "path: problem" and *out is NULL. */
t2s_status t2s_graw_parse(const char *path, t2s_graw **out);
void t2s_graw_free(t2s_graw *g);

#ifdef __cplusplus
}
#endif

#endif

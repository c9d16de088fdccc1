/* glTF 2.0 binary (.glb) export of a node tree with per-vertex colours, written in C
 * (src/io/export.c, cJSON for the JSON chunk). Every file it writes passes the Khronos glTF
 * Validator with no errors (tests/test_host_io_export.c runs it). The file is written
 * atomically: on any error nothing is left under `path`. */
#ifndef T2S_IO_EXPORT_H
#define T2S_IO_EXPORT_H

#include <stdint.h>

#include "core/status.h"
#include "io/image.h"
#include "io/mesh.h"

typedef enum t2s_export_color {
    T2S_EXPORT_COLOR_FLOAT = 0,  /* COLOR_0 as float (vec3, or vec4 when some alpha < 1) */
    T2S_EXPORT_COLOR_U8,         /* normalized unsigned byte vec4 */
    T2S_EXPORT_COLOR_U16         /* normalized unsigned short vec4 */
} t2s_export_color;

typedef struct t2s_export_material {
    const char *name;            /* may be NULL */
    float base_color[4];         /* linear RGBA factor */
    const t2s_image *texture;    /* NULL, or a base-colour image embedded as 8-bit sRGB PNG
                                    (linear images are encoded, sRGB ones written as they are);
                                    meshes using it need uv */
    const void *png;             /* or NULL: an encoded PNG embedded as it is, in place of texture
                                    (encode once, write into several files) */
    size_t png_size;
    int double_sided;
    /* PBR (all optional): an encoded PNG each, embedded as it is. normal_png: glTF normalTexture
       (tangent space, +y up the image); meshes using it get NORMAL and TANGENT (from their uv,
       per-vertex, orthogonalised, w the handedness: what MikkTSpace gives on planar charts).
       mr_png: metallicRoughnessTexture (g roughness, b metallic). */
    const void *normal_png;
    size_t normal_png_size;
    float normal_scale;          /* normalTexture.scale; 0 is read as 1 */
    const void *mr_png;
    size_t mr_png_size;
    int pbr_factors;             /* 1: metallicFactor / roughnessFactor below; 0: 0 and 1 (matte) */
    float metallic, roughness;
} t2s_export_material;

typedef struct t2s_export_node {
    const char *name;            /* may be NULL */
    int parent;                  /* index of an EARLIER node in the array, or -1 for a root */
    const float *matrix;         /* local transform, 16 floats column-major; NULL = identity */
    const t2s_mesh *mesh;        /* NULL: a group node. Written as one primitive: pos, tri,
                                    COLOR_0 from col (linear), NORMAL/TEXCOORD_0 when present
                                    and enabled. Positions are in the node's local space. */
    int material;                /* index into materials, or -1 (no material) */
    /* extras written as {"t2s_class": ..., "t2s_text": ..., "t2s_structure": ...}; NULL = omit */
    const char *t2s_class;
    const char *t2s_text;
    const char *t2s_structure;
} t2s_export_node;

typedef struct t2s_export_opts {
    t2s_export_color color;      /* default FLOAT */
    int no_normals;              /* 1: do not write NORMAL even when meshes have it */
    int no_uvs;                  /* 1: do not write TEXCOORD_0 (textures then not allowed) */
    const char *generator;       /* asset.generator; NULL = "text2scene <version>" */
    const char *asset_extras;    /* a JSON object written as asset.extras (provenance), or NULL */
} t2s_export_opts;

/* opts may be NULL (defaults). Fails with T2S_E_USAGE on inconsistent arguments (bad parent,
 * bad material index, texture without uv, invalid mesh) and T2S_E_RUNTIME on write errors. */
t2s_status t2s_export_glb(const char *path, const t2s_export_node *nodes, uint32_t n_nodes,
                          const t2s_export_material *materials, uint32_t n_materials,
                          const t2s_export_opts *opts);

/* Convenience: one mesh as one root node named `name`, no material. */
t2s_status t2s_export_mesh_glb(const char *path, const t2s_mesh *mesh, const char *name,
                               const t2s_export_opts *opts);

#endif

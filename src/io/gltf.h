/* glTF 2.0 (.gltf with external or data-URI buffers, .glb) as a flat list of nodes.
 * Parsed by tinygltf in src/io/gltf_adapter.cpp; this header is plain C.
 *
 * What a load gives:
 *  - every node reachable from the default scene (or from all root nodes when the file has no
 *    scene), depth first, children in file order: a parent always comes before its children;
 *  - for each node its world matrix (matrix or TRS, composed down the hierarchy), its name and
 *    the t2s_* strings of its `extras` (for labelling scenes, see docs/scene-format.md);
 *  - for each node with a mesh, one t2s_gltf_prim per primitive in file order, every primitive
 *    triangulated (TRIANGLES as is, strips and fans converted; points and lines skipped with a
 *    warning), geometry ALREADY IN WORLD SPACE (positions by the world matrix, normals by its
 *    inverse transpose and renormalised; winding flipped when the matrix mirrors);
 *  - base-colour factor and the base-colour texture decoded to a linear float image.
 * Bad input (missing file, truncated .glb, out-of-range indices, NaN positions, no triangles at
 * all, a required extension we cannot honour) fails with one line naming the file and the
 * problem, and *out is left empty. */
#ifndef T2S_IO_GLTF_H
#define T2S_IO_GLTF_H

#include <stdint.h>

#include "core/status.h"
#include "io/image.h"
#include "io/mesh.h"

enum { T2S_WRAP_REPEAT = 0, T2S_WRAP_CLAMP = 1, T2S_WRAP_MIRROR = 2 };

typedef struct t2s_gltf_prim {
    /* pos/nrm in world space; uv is the UV set the base-colour texture reads (TEXCOORD_0
     * unless the material says otherwise) with KHR_texture_transform already applied;
     * col is COLOR_0 as linear RGBA (vec3 gets alpha 1); face_group is NULL. */
    t2s_mesh mesh;
    uint32_t mesh_index;     /* glTF mesh index */
    uint32_t prim_index;     /* primitive index within that glTF mesh */
    int material;            /* glTF material index or -1 */
    char *material_name;     /* that material's name; NULL when it has none (or no material) */
    float base_color[4];     /* linear RGBA baseColorFactor (1,1,1,1 when no material) */
    int texture;             /* base-colour image: index into t2s_gltf_scene.images, or -1 */
    uint8_t wrap_s, wrap_t;  /* T2S_WRAP_* of the texture's sampler */
    /* PBR maps read on the same uv as the base colour (a map on another uv set is dropped with a
     * warning): images as stored (not sRGB-decoded), or -1; roughness = roughnessFactor */
    int normal_image, mr_image;
    float roughness;
} t2s_gltf_prim;

typedef struct t2s_gltf_node {
    char *name;              /* node name ("" when unnamed; never NULL) */
    char *mesh_name;         /* name of its glTF mesh, NULL when the node has no mesh */
    int parent;              /* index into t2s_gltf_scene.nodes, -1 for a root */
    uint32_t gltf_index;     /* index of the node in the file */
    float local[16];         /* column-major, as in glTF */
    float world[16];         /* column-major: parent world × local */
    /* extras: strings, NULL when absent or not a string */
    char *t2s_class;
    char *t2s_text;
    char *t2s_structure;     /* "wall" | "floor" | "ceiling" as written in the file */
    char *extras_json;       /* the whole extras value as compact JSON, NULL when absent */
    uint32_t n_prims;
    t2s_gltf_prim *prims;
} t2s_gltf_node;

typedef struct t2s_gltf_scene {
    uint32_t n_nodes;
    t2s_gltf_node *nodes;
    uint32_t n_images;
    t2s_image *images;       /* decoded textures RGBA: base colours linear (srgb = 0), normal
                                and metallic-roughness maps as stored; only the images some
                                primitive uses are decoded, the others are left empty (w = h = 0,
                                px = NULL) */
    uint32_t n_triangles;    /* over all primitives */
    uint32_t n_vertices;
} t2s_gltf_scene;

t2s_status t2s_gltf_load(const char *path, t2s_gltf_scene *out);
void t2s_gltf_free(t2s_gltf_scene *s);

/* Every primitive of the scene in one mesh (world space, node order then primitive order),
 * face_group[f] = running primitive number (0, 1, ... over the whole scene). Attributes that
 * some primitives lack are filled (normal 0, uv 0, colour = 1) when at least one has them. */
t2s_status t2s_gltf_merge(const t2s_gltf_scene *s, t2s_mesh *out);
/* Same for a subset: nodes[i] are indices into s->nodes (order kept); face_group numbers the
 * primitives of the subset. A node without primitives contributes nothing. */
t2s_status t2s_gltf_merge_nodes(const t2s_gltf_scene *s, const uint32_t *nodes, uint32_t n,
                                t2s_mesh *out);

#endif

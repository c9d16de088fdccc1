/* Mesh cleanup before segmentation and eigenfunctions: weld vertices by position (tolerance
 * relative to the bounding-box diagonal), drop degenerate (repeated-vertex or zero-area) and
 * duplicate faces (same three vertices in any order or orientation) and unreferenced vertices,
 * orient faces consistently across manifold edges (outward where a patch encloses volume), and
 * label edge-connected components. Kept faces stay in input order; maps lead back to the input. */
#ifndef T2S_GEOM_CLEAN_H
#define T2S_GEOM_CLEAN_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef struct t2s_clean_opts {
    double weld_tol;   /* relative to the bbox diagonal; default 1e-6; 0 = exact positions only */
    double area_eps;   /* faces with area <= area_eps * diag^2 are dropped; default 1e-14 */
    int no_orient;     /* 1: keep the input orientation */
} t2s_clean_opts;

typedef struct t2s_clean_stats {
    uint32_t input_vertices, input_faces;
    uint32_t welded_vertices;      /* input vertices merged into another */
    uint32_t unreferenced_vertices;
    uint32_t degenerate_faces, duplicate_faces;
    uint32_t flipped_faces;
    uint32_t boundary_edges, nonmanifold_edges;
    uint32_t orientation_conflicts; /* manifold edges still inconsistent (non-orientable parts) */
    uint32_t components;
} t2s_clean_stats;

typedef struct t2s_clean {
    t2s_mesh mesh;            /* the cleaned mesh (uv/col/face_group of the kept data; nrm dropped
                                 when faces were flipped, as they would disagree) */
    uint32_t *face_map;       /* mesh.nf: cleaned face -> input face */
    uint32_t *input_face;     /* input nf: input face -> cleaned face; duplicates map to the kept
                                 copy; degenerate faces T2S_NONE */
    uint32_t *vertex_map;     /* input nv: input vertex -> cleaned vertex, or T2S_NONE */
    uint32_t *component;      /* mesh.nf: edge-connected component, numbered by first face */
    t2s_clean_stats stats;
} t2s_clean;

void t2s_clean_opts_default(t2s_clean_opts *o);
/* opts may be NULL. Fails (T2S_E_INPUT) when no face survives. */
t2s_status t2s_geom_clean(const t2s_mesh *in, const t2s_clean_opts *opts, t2s_clean *out);
void t2s_clean_free(t2s_clean *c);

/* Per-input-face values from per-cleaned-face labels: kept and duplicate faces take their
 * cleaned face's label; degenerate ones the label of a cleaned face sharing a vertex (or, when
 * none, `fallback`). out has in_nf entries. */
void t2s_clean_labels_to_input(const t2s_clean *c, const t2s_mesh *in, const uint32_t *labels,
                               uint32_t fallback, uint32_t *out);

#endif

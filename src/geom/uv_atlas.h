/* UV atlas: give every face of a mesh a place in one square texture, for exporting an object at
 * its own topology with a baked texture. The mesh's own UVs are kept when they already form a
 * valid layout; otherwise charts are cut from the part segmentation (a part, its connected
 * pieces, then by normal direction and halving until each piece is a topological disk that CGAL's
 * LSCM flattens without flips, overlap or strong stretch; single triangles as a last resort),
 * scaled to one texel density and packed with gutters (skyline, largest first). See
 * docs/stylize.md, "UV atlas". Deterministic: the same input gives the same bytes. */
#ifndef T2S_GEOM_UV_ATLAS_H
#define T2S_GEOM_UV_ATLAS_H

#include <stdint.h>

#include "core/status.h"
#include "io/mesh.h"

typedef struct t2s_uv_atlas_opts {
    uint32_t texture_size;   /* texels per side the atlas is packed for (512..4096; 0 = 1024) */
    uint32_t gutter_px;      /* empty texels kept around every chart (0 = 4 at 1024, scaled with size) */
    int ignore_file_uvs;     /* 1: always generate, even when the mesh's own UVs are a valid layout */
} t2s_uv_atlas_opts;

typedef struct t2s_uv_atlas {
    t2s_mesh mesh;           /* the input mesh with vertices split along chart seams: pos (and nrm,
                                col when the input has them) copied, uv set, in [0,1]^2; tri in the
                                SAME face order as the input (face f of mesh = face f of input);
                                face_group copied from the input */
    uint32_t *vertex_of;     /* mesh.nv: the input vertex each atlas vertex copies */
    uint32_t n_charts;
    uint32_t *chart_of_face; /* mesh.nf; with file UVs: the uv-connected pieces within a part */
    int from_file;           /* 1: the input's own UVs were a valid layout and were kept */
    uint32_t texture_size;   /* the size and gutter the atlas was packed for (opts resolved) */
    uint32_t gutter_px;
    float density_spread;    /* texel density (texels per metre, sqrt of uv area / 3D area) per
                                triangle: ratio of the 95th to the 5th percentile, weighted by 3D
                                area (covers both chart scale and distortion inside charts) */
    float wasted_share;      /* share of the texture's area that no triangle covers (gutters included) */
} t2s_uv_atlas;

/* part_of_face: nf entries, charts never cross a part (may be NULL = one part). Errors:
 * T2S_E_USAGE for bad options, T2S_E_INPUT for a mesh that fails t2s_mesh_validate or whose
 * charts cannot fit the texture even at the smallest scale. On failure *out is zeroed. */
t2s_status t2s_uv_atlas_build(const t2s_mesh *in, const uint32_t *part_of_face,
                              const t2s_uv_atlas_opts *opts, t2s_uv_atlas *out);
void t2s_uv_atlas_free(t2s_uv_atlas *a);
/* 1 when m->uv is a usable texture layout: every uv finite and in [0,1], no degenerate (zero uv
 * area) triangle, no two triangles overlapping in uv space (beyond shared edges), tested at the
 * given resolution (every texel centre of a resolution² grid is covered by at most one triangle,
 * shared edges and vertices counted once). 0 otherwise (also when m->uv is NULL). */
int t2s_uv_layout_valid(const t2s_mesh *m, uint32_t resolution);

#endif

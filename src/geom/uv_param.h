/* Internal to src/geom: one chart (a triangulated topological disk) flattened by CGAL's
 * Surface_mesh_parameterization (LSCM, free border), behind a C interface. The only C++ of the
 * atlas is src/geom/uv_param_adapter.cpp; everything it returns is checked by the C side
 * (orientation, degeneracy, overlap, stretch). */
#ifndef T2S_GEOM_UV_PARAM_H
#define T2S_GEOM_UV_PARAM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* pos: nv*3, tri: nf*3 consistently wound indices forming one manifold disk. Writes uv (nv*2).
 * Returns 0 on success, -1 when CGAL refused the mesh or the solver failed (no message is
 * recorded: the caller splits the chart and tries again). */
int t2s_uv_param_lscm(const double *pos, uint32_t nv, const uint32_t *tri, uint32_t nf, double *uv);

#ifdef __cplusplus
}
#endif

#endif

/* CGAL LSCM parameterisation of one disk-shaped chart (see uv_param.h). Only the parameterizer,
 * the surface mesh and the Cartesian kernel are included, to keep this translation unit quick
 * to compile. */
#include "geom/uv_param.h"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>

#include <exception>
#include <vector>

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using VertexIndex = Mesh::Vertex_index;
namespace SMP = CGAL::Surface_mesh_parameterization;

int lscm(const double *pos, uint32_t nv, const uint32_t *tri, uint32_t nf, double *uv)
{
    Mesh mesh;
    std::vector<VertexIndex> vertex(nv);
    for (uint32_t i = 0; i < nv; i++)
        vertex[i] = mesh.add_vertex(Kernel::Point_3(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]));
    for (uint32_t f = 0; f < nf; f++) {
        Mesh::Face_index fi = mesh.add_face(vertex[tri[3 * f]], vertex[tri[3 * f + 1]], vertex[tri[3 * f + 2]]);
        if (fi == Mesh::null_face()) return -1; /* not manifold or not consistently wound */
    }
    Mesh::Halfedge_index border = Mesh::null_halfedge();
    for (Mesh::Halfedge_index h : mesh.halfedges())
        if (mesh.is_border(h)) { border = h; break; }
    if (border == Mesh::null_halfedge()) return -1; /* closed: not a disk */
    auto uvmap = mesh.add_property_map<VertexIndex, Kernel::Point_2>("v:uv").first;
    SMP::LSCM_parameterizer_3<Mesh> parameterizer;
    if (SMP::parameterize(mesh, parameterizer, border, uvmap) != SMP::OK) return -1;
    for (uint32_t i = 0; i < nv; i++) {
        const Kernel::Point_2 &p = uvmap[vertex[i]];
        uv[2 * i] = p.x();
        uv[2 * i + 1] = p.y();
    }
    return 0;
}
} // namespace

extern "C" int t2s_uv_param_lscm(const double *pos, uint32_t nv, const uint32_t *tri, uint32_t nf, double *uv)
{
    try {
        return lscm(pos, nv, tri, nf, uv);
    } catch (const std::exception &) {
        return -1;
    } catch (...) {
        return -1;
    }
}

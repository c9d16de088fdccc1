// The only C++ of OBJ loading: tinyobjloader parses and triangulates (fans, in file order);
// the result is copied into the plain arrays of io/obj_raw.h. Everything else is io/obj.c.
#ifdef T2S_TINYOBJ_IMPLEMENTATION
// no libtinyobjloader to link (none found, or a bundle build, which links no C++ library): the
// header's own implementation, the same code
#define TINYOBJLOADER_IMPLEMENTATION
#endif
#include <tiny_obj_loader.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

extern "C" {
#include "core/status.h"
#include "io/obj_raw.h"
}

namespace {

struct Impl {
    tinyobj::ObjReader reader;
    std::vector<int> corner;
    std::vector<uint32_t> shape;
    std::vector<const char *> shape_names;
    std::string warnings;
    t2s_objraw raw{};
};

std::string first_line(const std::string &s)
{
    size_t b = s.find_first_not_of(" \n\r\t");
    if (b == std::string::npos) return "unknown error";
    size_t e = s.find_first_of("\r\n", b);
    return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

}  // namespace

extern "C" t2s_status t2s_objraw_parse(const char *path, t2s_objraw **out)
{
    *out = nullptr;
    try {
        FILE *f = fopen(path, "rb");
        if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open (%s)", path, strerror(errno));
        fclose(f);
        std::unique_ptr<Impl> I(new Impl);
        tinyobj::ObjReaderConfig cfg;
        cfg.triangulate = true;
        cfg.vertex_color = true;
        if (!I->reader.ParseFromFile(path, cfg))
            return t2s_fail(T2S_E_INPUT, "%s: not a valid OBJ file: %s", path, first_line(I->reader.Error()).c_str());
        const tinyobj::attrib_t &a = I->reader.GetAttrib();
        const auto &shapes = I->reader.GetShapes();
        for (uint32_t s = 0; s < shapes.size(); s++) {
            I->shape_names.push_back(shapes[s].name.c_str());
            const tinyobj::mesh_t &m = shapes[s].mesh;
            size_t k = 0;
            for (size_t f = 0; f < m.num_face_vertices.size(); f++) {
                unsigned nfv = m.num_face_vertices[f];
                if (nfv == 3) {
                    for (unsigned c = 0; c < 3; c++) {
                        const tinyobj::index_t &ix = m.indices[k + c];
                        I->corner.push_back(ix.vertex_index);
                        I->corner.push_back(ix.normal_index);
                        I->corner.push_back(ix.texcoord_index);
                    }
                    I->shape.push_back(s);
                }
                k += nfv;
            }
        }
        // tinyobjloader fills white when the file has no vertex colours: treat all-white as none
        bool has_colour = false;
        for (size_t i = 0; i < a.colors.size() && !has_colour; i++) has_colour = a.colors[i] != 1.0f;
        I->warnings = I->reader.Warning();
        t2s_objraw &r = I->raw;
        r.nv = a.vertices.size() / 3;
        r.nn = a.normals.size() / 3;
        r.nt = a.texcoords.size() / 2;
        r.v = a.vertices.data();
        r.n = a.normals.data();
        r.t = a.texcoords.data();
        r.c = has_colour && a.colors.size() == a.vertices.size() ? a.colors.data() : nullptr;
        r.ntri = I->shape.size();
        r.corner = I->corner.data();
        r.shape = I->shape.data();
        r.nshapes = uint32_t(shapes.size());
        r.shape_names = I->shape_names.data();
        r.warnings = I->warnings.empty() ? nullptr : I->warnings.c_str();
        r.impl = I.get();
        *out = &r;
        I.release();
        return T2S_OK;
    } catch (const std::bad_alloc &) {
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory while parsing", path);
    } catch (const std::exception &e) {
        return t2s_fail(T2S_E_INPUT, "%s: cannot parse: %s", path, e.what());
    }
}

extern "C" void t2s_objraw_free(t2s_objraw *r)
{
    if (r) delete static_cast<Impl *>(r->impl);
}

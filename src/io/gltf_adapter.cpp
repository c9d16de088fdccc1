// The only C++ of glTF loading: tinygltf parses the file, this copies the document into the
// plain C arrays of io/gltf_raw.h. All interpretation happens in C (io/gltf.c).
// Images are not decoded here: a custom loader callback keeps the encoded bytes, and the C
// side decodes (through OpenImageIO) only the images used as base colour.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#include <tiny_gltf.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

extern "C" {
#include "core/status.h"
#include "io/gltf_raw.h"
}

namespace {

struct Impl {
    tinygltf::Model model;
    std::vector<t2s_graw_buffer> buffers;
    std::vector<t2s_graw_view> views;
    std::vector<t2s_graw_accessor> accessors;
    std::vector<t2s_graw_mesh> meshes;
    std::vector<std::vector<t2s_graw_prim>> prims;
    std::vector<t2s_graw_node> nodes;
    std::vector<t2s_graw_material> materials;
    std::vector<t2s_graw_texture> textures;
    std::vector<t2s_graw_sampler> samplers;
    std::vector<t2s_graw_image> images;
    std::vector<const char *> used, required;
    std::string warnings;
    t2s_graw raw{};
};

// Keep the encoded bytes (decoded later in C). tinygltf hands an image stored in a bufferView
// over as that view's offset and length without checking them against its buffer, so a view
// reaching past its buffer is refused here (user: the model being loaded, whose buffers and
// views are read before its images).
bool keep_bytes(tinygltf::Image *image, const int, std::string *err, std::string *, int, int,
                const unsigned char *bytes, int size, void *user)
{
    const tinygltf::Model *model = static_cast<const tinygltf::Model *>(user);
    const size_t n = size > 0 ? (size_t)size : 0;
    if (image->bufferView >= 0) {
        const size_t v = (size_t)image->bufferView;
        bool inside = v < model->bufferViews.size();
        if (inside) {
            const tinygltf::BufferView &view = model->bufferViews[v];
            inside = view.buffer >= 0 && (size_t)view.buffer < model->buffers.size() &&
                     view.byteOffset <= model->buffers[(size_t)view.buffer].data.size() &&
                     n <= model->buffers[(size_t)view.buffer].data.size() - view.byteOffset;
        }
        if (!inside) {
            if (err) *err += "an image's bufferView (" + std::to_string(v) + ") reaches past the end of its buffer\n";
            return false;
        }
    }
    image->image.assign(bytes, bytes + n);
    image->as_is = true;
    return true;
}

const char *opt(const std::string &s) { return s.empty() ? nullptr : s.c_str(); }

std::string first_line(const std::string &s)
{
    size_t b = s.find_first_not_of(" \n\r\t");
    if (b == std::string::npos) return "unknown error";
    size_t e = s.find_first_of("\r\n", b);
    return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

int attr(const tinygltf::Primitive &p, const char *name)
{
    auto it = p.attributes.find(name);
    return it == p.attributes.end() ? -1 : it->second;
}

void fill(Impl &I)
{
    const tinygltf::Model &m = I.model;
    for (const auto &b : m.buffers) I.buffers.push_back({b.data.data(), b.data.size()});
    for (const auto &v : m.bufferViews)
        I.views.push_back({v.buffer, v.byteOffset, v.byteLength, v.byteStride});
    for (const auto &a : m.accessors) {
        t2s_graw_accessor r{};
        r.view = a.bufferView;
        r.offset = a.byteOffset;
        r.count = a.count;
        r.comp_type = a.componentType;
        r.ncomp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
        r.normalized = a.normalized;
        if (a.sparse.isSparse) {
            r.sparse_count = a.sparse.count > 0 ? size_t(a.sparse.count) : 0;
            r.sparse_idx_view = a.sparse.indices.bufferView;
            r.sparse_idx_offset = a.sparse.indices.byteOffset > 0 ? size_t(a.sparse.indices.byteOffset) : 0;
            r.sparse_idx_type = a.sparse.indices.componentType;
            r.sparse_val_view = a.sparse.values.bufferView;
            r.sparse_val_offset = a.sparse.values.byteOffset > 0 ? size_t(a.sparse.values.byteOffset) : 0;
        }
        I.accessors.push_back(r);
    }
    I.prims.resize(m.meshes.size());
    for (size_t i = 0; i < m.meshes.size(); i++) {
        for (const auto &p : m.meshes[i].primitives) {
            t2s_graw_prim r{};
            r.mode = p.mode;
            r.indices = p.indices;
            r.material = p.material;
            r.position = attr(p, "POSITION");
            r.normal = attr(p, "NORMAL");
            r.color0 = attr(p, "COLOR_0");
            for (int k = 0; k < T2S_GRAW_MAX_UV; k++)
                r.texcoord[k] = attr(p, ("TEXCOORD_" + std::to_string(k)).c_str());
            r.n_targets = int(p.targets.size());
            I.prims[i].push_back(r);
        }
    }
    for (size_t i = 0; i < m.meshes.size(); i++)
        I.meshes.push_back({opt(m.meshes[i].name), uint32_t(I.prims[i].size()), I.prims[i].data()});
    for (const auto &n : m.nodes) {
        t2s_graw_node r{};
        r.name = n.name.c_str();
        r.mesh = n.mesh;
        r.skin = n.skin;
        r.n_children = uint32_t(n.children.size());
        r.children = n.children.data();
        r.has_matrix = n.matrix.size() == 16;
        for (size_t k = 0; k < 16 && r.has_matrix; k++) r.matrix[k] = n.matrix[k];
        r.s[0] = r.s[1] = r.s[2] = 1.0;
        r.r[3] = 1.0;
        for (size_t k = 0; k < 3 && n.translation.size() == 3; k++) r.t[k] = n.translation[k];
        for (size_t k = 0; k < 4 && n.rotation.size() == 4; k++) r.r[k] = n.rotation[k];
        for (size_t k = 0; k < 3 && n.scale.size() == 3; k++) r.s[k] = n.scale[k];
        r.extras_json = opt(n.extras_json_string);
        I.nodes.push_back(r);
    }
    for (const auto &mt : m.materials) {
        t2s_graw_material r{};
        r.name = opt(mt.name);
        for (size_t k = 0; k < 4; k++)
            r.base_color[k] = k < mt.pbrMetallicRoughness.baseColorFactor.size()
                                  ? mt.pbrMetallicRoughness.baseColorFactor[k] : 1.0;
        r.base_tex = mt.pbrMetallicRoughness.baseColorTexture.index;
        r.base_texcoord = mt.pbrMetallicRoughness.baseColorTexture.texCoord;
        r.base_tex_ext_json = opt(mt.pbrMetallicRoughness.baseColorTexture.extensions_json_string);
        r.normal_tex = mt.normalTexture.index;
        r.normal_texcoord = mt.normalTexture.texCoord;
        r.mr_tex = mt.pbrMetallicRoughness.metallicRoughnessTexture.index;
        r.mr_texcoord = mt.pbrMetallicRoughness.metallicRoughnessTexture.texCoord;
        r.roughness = mt.pbrMetallicRoughness.roughnessFactor;
        r.ext_json = opt(mt.extensions_json_string);
        I.materials.push_back(r);
    }
    for (const auto &t : m.textures) I.textures.push_back({t.source, t.sampler});
    for (const auto &s : m.samplers) I.samplers.push_back({s.wrapS, s.wrapT});
    for (const auto &im : m.images) {
        t2s_graw_image r{};
        r.name = opt(im.name);
        r.uri = opt(im.uri);
        r.mime = opt(im.mimeType);
        r.bytes = im.image.empty() ? nullptr : im.image.data();
        r.size = im.image.size();
        I.images.push_back(r);
    }
    for (const auto &s : m.extensionsUsed) I.used.push_back(s.c_str());
    for (const auto &s : m.extensionsRequired) I.required.push_back(s.c_str());

    t2s_graw &g = I.raw;
    g.n_buffers = uint32_t(I.buffers.size());       g.buffers = I.buffers.data();
    g.n_views = uint32_t(I.views.size());           g.views = I.views.data();
    g.n_accessors = uint32_t(I.accessors.size());   g.accessors = I.accessors.data();
    g.n_meshes = uint32_t(I.meshes.size());         g.meshes = I.meshes.data();
    g.n_nodes = uint32_t(I.nodes.size());           g.nodes = I.nodes.data();
    g.n_materials = uint32_t(I.materials.size());   g.materials = I.materials.data();
    g.n_textures = uint32_t(I.textures.size());     g.textures = I.textures.data();
    g.n_samplers = uint32_t(I.samplers.size());     g.samplers = I.samplers.data();
    g.n_images = uint32_t(I.images.size());         g.images = I.images.data();
    g.n_used = uint32_t(I.used.size());             g.ext_used = I.used.data();
    g.n_required = uint32_t(I.required.size());     g.ext_required = I.required.data();
    g.has_scene = !m.scenes.empty();
    if (g.has_scene) {
        size_t s = m.defaultScene >= 0 && size_t(m.defaultScene) < m.scenes.size() ? size_t(m.defaultScene) : 0;
        g.n_scene_roots = uint32_t(m.scenes[s].nodes.size());
        g.scene_roots = m.scenes[s].nodes.data();
    }
    g.warnings = opt(I.warnings);
    g.impl = &I;
}

}  // namespace

extern "C" t2s_status t2s_graw_parse(const char *path, t2s_graw **out)
{
    *out = nullptr;
    try {
        FILE *f = fopen(path, "rb");
        if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open (%s)", path, strerror(errno));
        unsigned char magic[4] = {0};
        size_t got = fread(magic, 1, 4, f);
        fclose(f);
        if (got == 0) return t2s_fail(T2S_E_INPUT, "%s: file is empty", path);
        bool binary = got == 4 && memcmp(magic, "glTF", 4) == 0;

        std::unique_ptr<Impl> I(new Impl);
        tinygltf::TinyGLTF loader;
        loader.SetImageLoader(keep_bytes, &I->model);
        loader.SetStoreOriginalJSONForExtrasAndExtensions(true);
        std::string err, warn;
        bool ok = binary ? loader.LoadBinaryFromFile(&I->model, &err, &warn, path)
                         : loader.LoadASCIIFromFile(&I->model, &err, &warn, path);
        if (!ok)
            return t2s_fail(T2S_E_INPUT, "%s: not a valid %s: %s", path, binary ? "glb" : "glTF file",
                            first_line(err).c_str());
        I->warnings = warn;
        fill(*I);
        *out = &I->raw;
        I.release();
        return T2S_OK;
    } catch (const std::bad_alloc &) {
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory while parsing", path);
    } catch (const std::exception &e) {
        return t2s_fail(T2S_E_INPUT, "%s: cannot parse: %s", path, e.what());
    }
}

extern "C" void t2s_graw_free(t2s_graw *g)
{
    if (g) delete static_cast<Impl *>(g->impl);
}

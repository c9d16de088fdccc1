/* .glb writer: JSON chunk built with cJSON, one BIN chunk, one buffer view per attribute.
 * Every choice here is made so the Khronos validator reports no errors: 4-byte aligned views,
 * exact float min/max on POSITION, unit-length normals, u16 indices only below the primitive
 * restart value, identity matrices omitted, PNG images with their mime type. */
#include "io/export.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "core/json_alloc.h"

typedef struct bin { uint8_t *p; size_t n, cap; int oom; } bin;

static size_t bin_put(bin *b, const void *data, size_t size)
{
    size_t need = ((b->n + 3) & ~(size_t)3) + size;
    if (need > b->cap) {
        size_t cap = b->cap ? b->cap : 1 << 16;
        while (cap < need) cap *= 2;
        uint8_t *p = realloc(b->p, cap);
        if (!p) { b->oom = 1; return 0; }
        b->p = p; b->cap = cap;
    }
    while (b->n & 3) b->p[b->n++] = 0;
    size_t at = b->n;
    memcpy(b->p + at, data, size);
    b->n += size;
    return at;
}

typedef struct doc {
    bin b;
    cJSON *root, *views, *accessors;
} doc;

/* Append data as a new buffer view; returns its index. */
static int add_view(doc *d, const void *data, size_t size, int target)
{
    size_t at = bin_put(&d->b, data, size);
    cJSON *v = cJSON_CreateObject();
    cJSON_AddNumberToObject(v, "buffer", 0);
    cJSON_AddNumberToObject(v, "byteOffset", (double)at);
    cJSON_AddNumberToObject(v, "byteLength", (double)size);
    if (target) cJSON_AddNumberToObject(v, "target", target);
    t2s_json_append(d->views, v);
    return cJSON_GetArraySize(d->views) - 1;
}

static int add_accessor(doc *d, const void *data, size_t size, int target, int comp, int normalized, size_t count,
                        const char *type, const float *mn, const float *mx, int ncomp)
{
    int view = add_view(d, data, size, target);
    cJSON *a = cJSON_CreateObject();
    cJSON_AddNumberToObject(a, "bufferView", view);
    cJSON_AddNumberToObject(a, "componentType", comp);
    if (normalized) cJSON_AddBoolToObject(a, "normalized", 1);
    cJSON_AddNumberToObject(a, "count", (double)count);
    cJSON_AddStringToObject(a, "type", type);
    if (mn && mx) {
        cJSON *jmin = cJSON_AddArrayToObject(a, "min"), *jmax = cJSON_AddArrayToObject(a, "max");
        for (int k = 0; k < ncomp; k++) {
            t2s_json_append(jmin, cJSON_CreateNumber(mn[k]));
            t2s_json_append(jmax, cJSON_CreateNumber(mx[k]));
        }
    }
    t2s_json_append(d->accessors, a);
    return cJSON_GetArraySize(d->accessors) - 1;
}

static float clamp01(float v) { return v > 0 ? (v < 1 ? v : 1) : 0; }  /* NaN -> 0 */

static t2s_status add_mesh(doc *d, const t2s_export_node *nd, const t2s_export_opts *o, int material, cJSON *meshes,
                           const char *path, int tangents)
{
    const t2s_mesh *m = nd->mesh;
    cJSON *prim = cJSON_CreateObject(), *attrs = cJSON_AddObjectToObject(prim, "attributes");
    float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) {
            float v = m->pos[3 * i + k];
            if (v < mn[k]) mn[k] = v;
            if (v > mx[k]) mx[k] = v;
        }
    cJSON_AddNumberToObject(attrs, "POSITION",
                            add_accessor(d, m->pos, sizeof(float) * 3 * m->nv, 34962, 5126, 0, m->nv, "VEC3", mn, mx, 3));
    if ((m->nrm && !o->no_normals) || tangents) {
        float *n = t2s_mesh_unit_normals(m), *t = n && tangents ? t2s_mesh_unit_tangents(m, n) : NULL;
        if (!n || (tangents && !t)) { free(n); cJSON_Delete(prim); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
        cJSON_AddNumberToObject(attrs, "NORMAL", add_accessor(d, n, sizeof(float) * 3 * m->nv, 34962, 5126, 0, m->nv, "VEC3", NULL, NULL, 0));
        if (t) cJSON_AddNumberToObject(attrs, "TANGENT", add_accessor(d, t, sizeof(float) * 4 * m->nv, 34962, 5126, 0, m->nv, "VEC4", NULL, NULL, 0));
        free(n), free(t);
    }
    if (m->uv && !o->no_uvs)
        cJSON_AddNumberToObject(attrs, "TEXCOORD_0", add_accessor(d, m->uv, sizeof(float) * 2 * m->nv, 34962, 5126, 0, m->nv, "VEC2", NULL, NULL, 0));
    if (m->col) {
        int alpha = 0;
        for (uint32_t i = 0; i < m->nv && !alpha; i++) alpha = clamp01(m->col[4 * i + 3]) < 1.0f;
        size_t n = m->nv;
        if (o->color == T2S_EXPORT_COLOR_FLOAT) {
            int nc = alpha ? 4 : 3;
            float *c = malloc(sizeof(float) * nc * n);
            if (!c) { cJSON_Delete(prim); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
            for (size_t i = 0; i < n; i++)
                for (int k = 0; k < nc; k++) c[nc * i + k] = clamp01(m->col[4 * i + k]);
            cJSON_AddNumberToObject(attrs, "COLOR_0", add_accessor(d, c, sizeof(float) * nc * n, 34962, 5126, 0, n, alpha ? "VEC4" : "VEC3", NULL, NULL, 0));
            free(c);
        } else {
            /* vec4 always: vec3 of u8/u16 would break the 4-byte element alignment */
            int u16 = o->color == T2S_EXPORT_COLOR_U16;
            size_t cs = u16 ? 2 : 1;
            uint8_t *c = malloc(cs * 4 * n);
            if (!c) { cJSON_Delete(prim); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
            for (size_t i = 0; i < 4 * n; i++) {
                double v = clamp01(m->col[i]);
                if (u16) { uint16_t q = (uint16_t)lround(v * 65535.0); memcpy(c + 2 * i, &q, 2); }
                else c[i] = (uint8_t)lround(v * 255.0);
            }
            cJSON_AddNumberToObject(attrs, "COLOR_0", add_accessor(d, c, cs * 4 * n, 34962, u16 ? 5123 : 5121, 1, n, "VEC4", NULL, NULL, 0));
            free(c);
        }
    }
    size_t ni = 3 * (size_t)m->nf;
    if (m->nv < 65535) {
        uint16_t *ix = malloc(2 * ni);
        if (!ix) { cJSON_Delete(prim); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
        for (size_t i = 0; i < ni; i++) ix[i] = (uint16_t)m->tri[i];
        cJSON_AddNumberToObject(prim, "indices", add_accessor(d, ix, 2 * ni, 34963, 5123, 0, ni, "SCALAR", NULL, NULL, 0));
        free(ix);
    } else {
        cJSON_AddNumberToObject(prim, "indices", add_accessor(d, m->tri, 4 * ni, 34963, 5125, 0, ni, "SCALAR", NULL, NULL, 0));
    }
    if (material >= 0) cJSON_AddNumberToObject(prim, "material", material);
    cJSON_AddNumberToObject(prim, "mode", 4);
    cJSON *mesh = cJSON_CreateObject();
    if (nd->name) cJSON_AddStringToObject(mesh, "name", nd->name);
    t2s_json_append(cJSON_AddArrayToObject(mesh, "primitives"), prim);
    t2s_json_append(meshes, mesh);
    return T2S_OK;
}

static int is_identity(const float *m)
{
    for (int i = 0; i < 16; i++)
        if (m[i] != ((i % 5) == 0 ? 1.0f : 0.0f)) return 0;
    return 1;
}

static t2s_status check_args(const char *path, const t2s_export_node *nodes, uint32_t n_nodes,
                             const t2s_export_material *mats, uint32_t n_mats, const t2s_export_opts *o)
{
    if (n_nodes == 0) return t2s_fail(T2S_E_USAGE, "%s: nothing to export (no nodes)", path);
    for (uint32_t i = 0; i < n_nodes; i++) {
        const t2s_export_node *nd = &nodes[i];
        if (nd->parent < -1 || nd->parent >= (int)i)
            return t2s_fail(T2S_E_USAGE, "%s: node %u: parent %d must be -1 or an earlier node", path, i, nd->parent);
        if (nd->material < -1 || nd->material >= (int)n_mats)
            return t2s_fail(T2S_E_USAGE, "%s: node %u: material %d out of range (%u materials)", path, i, nd->material, n_mats);
        if (nd->matrix)
            for (int k = 0; k < 16; k++)
                if (!isfinite(nd->matrix[k])) return t2s_fail(T2S_E_USAGE, "%s: node %u: non-finite matrix", path, i);
        if (!nd->mesh) continue;
        char what[300];
        snprintf(what, sizeof what, "%s: node %u (%s)", path, i, nd->name ? nd->name : "unnamed");
        T2S_TRY(t2s_mesh_validate(nd->mesh, what));
        const t2s_export_material *nm = nd->material >= 0 ? &mats[nd->material] : NULL;
        if (nm && (nm->texture || nm->png || nm->normal_png || nm->mr_png) && (!nd->mesh->uv || o->no_uvs))
            return t2s_fail(T2S_E_USAGE, "%s: textured material %d but the mesh has no texture coordinates", what, nd->material);
        if (nd->mesh->uv)
            for (size_t k = 0; k < 2 * (size_t)nd->mesh->nv; k++)
                if (!isfinite(nd->mesh->uv[k])) return t2s_fail(T2S_E_USAGE, "%s: non-finite texture coordinate", what);
    }
    for (uint32_t i = 0; i < n_mats; i++) {
        if (mats[i].texture && (!mats[i].texture->px || !mats[i].texture->w))
            return t2s_fail(T2S_E_USAGE, "%s: material %u: empty texture image", path, i);
        if (mats[i].png && (mats[i].texture || mats[i].png_size < 8 || memcmp(mats[i].png, "\x89PNG\r\n\x1a\n", 8)))
            return t2s_fail(T2S_E_USAGE, "%s: material %u: png must be an encoded PNG, given instead of texture", path, i);
        const void *maps[2] = { mats[i].normal_png, mats[i].mr_png };
        const size_t sizes[2] = { mats[i].normal_png_size, mats[i].mr_png_size };
        for (int k = 0; k < 2; k++)
            if (maps[k] && (sizes[k] < 8 || memcmp(maps[k], "\x89PNG\r\n\x1a\n", 8)))
                return t2s_fail(T2S_E_USAGE, "%s: material %u: %s must be an encoded PNG", path, i, k ? "mr_png" : "normal_png");
    }
    return T2S_OK;
}

/* The texture of one image (an image per distinct key: a t2s_image or PNG bytes); returns its
 * index, or -1 with *s set. */
static int add_texture(doc *d, cJSON *images, cJSON *textures, const void **seen, uint32_t *n_tex, const void *key,
                       const t2s_image *img, const void *png_in, size_t png_size, t2s_status *s)
{
    uint32_t t = 0;
    while (t < *n_tex && seen[t] != key) t++;
    if (t < *n_tex) return (int)t;
    void *png = (void *)png_in;
    size_t size = png_size;
    if (img && (*s = t2s_image_encode_png(img, 1, &png, &size)) != T2S_OK) return -1;
    int view = add_view(d, png, size, 0);
    if (img) free(png);
    cJSON *im = cJSON_CreateObject();
    cJSON_AddNumberToObject(im, "bufferView", view);
    cJSON_AddStringToObject(im, "mimeType", "image/png");
    t2s_json_append(images, im);
    cJSON *tx = cJSON_CreateObject();
    cJSON_AddNumberToObject(tx, "sampler", 0);
    cJSON_AddNumberToObject(tx, "source", *n_tex);
    t2s_json_append(textures, tx);
    seen[(*n_tex)++] = key;
    return (int)t;
}

static t2s_status build_doc(doc *d, const char *path, const t2s_export_node *nodes, uint32_t n_nodes,
                            const t2s_export_material *mats, uint32_t n_mats, const t2s_export_opts *o)
{
    cJSON *root = d->root;
    cJSON *asset = cJSON_AddObjectToObject(root, "asset");
    cJSON_AddStringToObject(asset, "version", "2.0");
    char gen[64];
    snprintf(gen, sizeof gen, "text2scene %s", T2S_VERSION);
    cJSON_AddStringToObject(asset, "generator", o->generator ? o->generator : gen);
    if (o->asset_extras) {
        cJSON *ex = cJSON_Parse(o->asset_extras);
        if (!cJSON_IsObject(ex)) {
            cJSON_Delete(ex);
            return t2s_fail(T2S_E_USAGE, "%s: asset extras must be a JSON object", path);
        }
        cJSON_AddItemToObject(asset, "extras", ex);
    }
    cJSON_AddNumberToObject(root, "scene", 0);
    cJSON *scene = t2s_json_append(cJSON_AddArrayToObject(root, "scenes"), cJSON_CreateObject());
    cJSON *roots = cJSON_AddArrayToObject(scene, "nodes");
    cJSON *jnodes = cJSON_AddArrayToObject(root, "nodes");
    cJSON *meshes = cJSON_CreateArray();
    d->accessors = cJSON_CreateArray();
    d->views = cJSON_CreateArray();

    /* materials, with one image/texture per distinct t2s_image */
    cJSON *jmats = cJSON_CreateArray(), *images = cJSON_CreateArray(), *textures = cJSON_CreateArray();
    const void **seen = calloc(3 * n_mats + 1, sizeof *seen);
    if (!seen) {
        cJSON_Delete(meshes), cJSON_Delete(jmats), cJSON_Delete(images), cJSON_Delete(textures);
        return T2S_NOMEM("calloc(exported materials)");
    }
    uint32_t n_tex = 0;
    t2s_status s = T2S_OK;
    for (uint32_t i = 0; i < n_mats && !s; i++) {
        const t2s_export_material *mt = &mats[i];
        cJSON *jm = cJSON_CreateObject();
        if (mt->name) cJSON_AddStringToObject(jm, "name", mt->name);
        cJSON *pbr = cJSON_AddObjectToObject(jm, "pbrMetallicRoughness");
        cJSON *f = cJSON_AddArrayToObject(pbr, "baseColorFactor");
        for (int k = 0; k < 4; k++) t2s_json_append(f, cJSON_CreateNumber(clamp01(mt->base_color[k])));
        const void *key = mt->texture ? (const void *)mt->texture : mt->png;
        int t;
        if (key) {
            if ((t = add_texture(d, images, textures, seen, &n_tex, key, mt->texture, mt->png, mt->png_size, &s)) < 0) break;
            cJSON_AddNumberToObject(cJSON_AddObjectToObject(pbr, "baseColorTexture"), "index", t);
        }
        /* without PBR maps: non-metallic, matte (what vertex colours and a base colour mean) */
        cJSON_AddNumberToObject(pbr, "metallicFactor", mt->pbr_factors ? clamp01(mt->metallic) : 0);
        cJSON_AddNumberToObject(pbr, "roughnessFactor", mt->pbr_factors ? clamp01(mt->roughness) : 1);
        if (mt->mr_png) {
            if ((t = add_texture(d, images, textures, seen, &n_tex, mt->mr_png, NULL, mt->mr_png, mt->mr_png_size, &s)) < 0) break;
            cJSON_AddNumberToObject(cJSON_AddObjectToObject(pbr, "metallicRoughnessTexture"), "index", t);
        }
        if (mt->normal_png) {
            if ((t = add_texture(d, images, textures, seen, &n_tex, mt->normal_png, NULL, mt->normal_png, mt->normal_png_size, &s)) < 0)
                break;
            cJSON *nt = cJSON_AddObjectToObject(jm, "normalTexture");
            cJSON_AddNumberToObject(nt, "index", t);
            if (mt->normal_scale != 0 && mt->normal_scale != 1) cJSON_AddNumberToObject(nt, "scale", mt->normal_scale);
        }
        if (mt->double_sided) cJSON_AddBoolToObject(jm, "doubleSided", 1);
        t2s_json_append(jmats, jm);
    }
    free(seen);

    for (uint32_t i = 0; i < n_nodes && !s; i++) {
        const t2s_export_node *nd = &nodes[i];
        cJSON *jn = cJSON_CreateObject();
        jn = t2s_json_append(jnodes, jn); /* filled below; NULL when out of memory */
        if (nd->name) cJSON_AddStringToObject(jn, "name", nd->name);
        if (nd->matrix && !is_identity(nd->matrix)) {
            cJSON *mm = cJSON_AddArrayToObject(jn, "matrix");
            for (int k = 0; k < 16; k++) t2s_json_append(mm, cJSON_CreateNumber(nd->matrix[k]));
        }
        if (nd->mesh) {
            cJSON_AddNumberToObject(jn, "mesh", cJSON_GetArraySize(meshes));
            s = add_mesh(d, nd, o, nd->material, meshes, path, nd->material >= 0 && mats[nd->material].normal_png != NULL);
        }
        if (nd->t2s_class || nd->t2s_text || nd->t2s_structure) {
            cJSON *ex = cJSON_AddObjectToObject(jn, "extras");
            if (nd->t2s_class) cJSON_AddStringToObject(ex, "t2s_class", nd->t2s_class);
            if (nd->t2s_text) cJSON_AddStringToObject(ex, "t2s_text", nd->t2s_text);
            if (nd->t2s_structure) cJSON_AddStringToObject(ex, "t2s_structure", nd->t2s_structure);
        }
        if (nd->parent < 0) t2s_json_append(roots, cJSON_CreateNumber(i));
        else {
            cJSON *pn = cJSON_GetArrayItem(jnodes, nd->parent), *ch = cJSON_GetObjectItem(pn, "children");
            if (!ch) ch = cJSON_AddArrayToObject(pn, "children");
            t2s_json_append(ch, cJSON_CreateNumber(i));
        }
    }
    /* glTF forbids empty top-level arrays: add only what is used */
    if (cJSON_GetArraySize(meshes)) t2s_json_set(root, "meshes", meshes); else cJSON_Delete(meshes);
    if (n_mats) t2s_json_set(root, "materials", jmats); else cJSON_Delete(jmats);
    if (n_tex) {
        t2s_json_set(root, "images", images);
        t2s_json_set(root, "textures", textures);
        cJSON *smp = cJSON_CreateObject();
        cJSON_AddNumberToObject(smp, "magFilter", 9729);
        cJSON_AddNumberToObject(smp, "minFilter", 9987);
        t2s_json_append(cJSON_AddArrayToObject(root, "samplers"), smp);
    } else {
        cJSON_Delete(images);
        cJSON_Delete(textures);
    }
    if (cJSON_GetArraySize(d->accessors)) t2s_json_set(root, "accessors", d->accessors); else cJSON_Delete(d->accessors);
    if (cJSON_GetArraySize(d->views)) t2s_json_set(root, "bufferViews", d->views); else cJSON_Delete(d->views);
    d->accessors = d->views = NULL;
    if (d->b.n) {
        bin_put(&d->b, "", 0);  /* pads the chunk to 4 bytes */
        cJSON *buf = cJSON_CreateObject();
        cJSON_AddNumberToObject(buf, "byteLength", (double)d->b.n);
        t2s_json_append(cJSON_AddArrayToObject(root, "buffers"), buf);
    }
    if (!s && d->b.oom) s = t2s_fail(T2S_E_RUNTIME, "%s: out of memory building the binary chunk", path);
    return s;
}

static void put_u32(uint8_t *p, uint32_t v) { memcpy(p, &v, 4); }

t2s_status t2s_export_glb(const char *path, const t2s_export_node *nodes, uint32_t n_nodes,
                          const t2s_export_material *materials, uint32_t n_materials, const t2s_export_opts *opts)
{
    t2s_export_opts o = {0};
    if (opts) o = *opts;
    T2S_TRY(check_args(path, nodes, n_nodes, materials, n_materials, &o));
    const unsigned long mark = t2s_json_mark();
    doc d = {{0}, cJSON_CreateObject(), NULL, NULL};
    if (!d.root) return T2S_NOMEM("cJSON_CreateObject(glTF root)");
    t2s_status s = build_doc(&d, path, nodes, n_nodes, materials, n_materials, &o);
    cJSON_Delete(d.accessors);
    cJSON_Delete(d.views);
    if (!s) s = t2s_json_check(mark, "cJSON (glTF JSON of an export)"); /* a builder dropped a node */
    char *json = s ? NULL : cJSON_PrintUnformatted(d.root);
    cJSON_Delete(d.root);
    if (!s && !json) s = T2S_NOMEM("cJSON_PrintUnformatted(glTF JSON)");
    if (s) { free(d.b.p); return s; }
    size_t jn = strlen(json), jpad = (jn + 3) & ~(size_t)3, bn = d.b.n;  /* bn is 4-aligned */
    size_t total = 12 + 8 + jpad + (bn ? 8 + bn : 0);
    if (total > UINT32_MAX) { free(json); free(d.b.p); return t2s_fail(T2S_E_USAGE, "%s: more than 4 GiB, too large for .glb", path); }
    uint8_t *out = malloc(total);
    if (!out) { free(json); free(d.b.p); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
    memcpy(out, "glTF", 4);
    put_u32(out + 4, 2);
    put_u32(out + 8, (uint32_t)total);
    put_u32(out + 12, (uint32_t)jpad);
    memcpy(out + 16, "JSON", 4);
    memcpy(out + 20, json, jn);
    memset(out + 20 + jn, ' ', jpad - jn);
    if (bn) {
        put_u32(out + 20 + jpad, (uint32_t)bn);
        memcpy(out + 24 + jpad, "BIN\0", 4);
        memcpy(out + 28 + jpad, d.b.p, bn);
    }
    free(json);
    free(d.b.p);
    s = t2s_write_file_atomic(path, out, total);
    free(out);
    return s;
}

t2s_status t2s_export_mesh_glb(const char *path, const t2s_mesh *mesh, const char *name, const t2s_export_opts *opts)
{
    t2s_export_node n = {0};
    n.name = name;
    n.parent = -1;
    n.mesh = mesh;
    n.material = -1;
    return t2s_export_glb(path, &n, 1, NULL, 0, opts);
}

/* glTF interpretation in C: hierarchy, transforms, accessor decoding with bounds checks,
 * triangulation, materials and textures. tinygltf only parses (io/gltf_adapter.cpp). */
#include "io/gltf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/json_alloc.h"
#include "core/log.h"
#include "core/str.h"
#include "io/gltf_raw.h"

enum { GL_BYTE = 5120, GL_UBYTE = 5121, GL_SHORT = 5122, GL_USHORT = 5123, GL_UINT = 5125, GL_FLOAT = 5126 };

typedef struct ctx {
    const char *path;
    const t2s_graw *g;
    t2s_gltf_scene *out;
    uint8_t *image_used;  /* per image: bit 1 some primitive uses it as base colour, bit 2 as a PBR map (data) */
} ctx;

/* ---------------------------------------------------------------- accessors */

static size_t comp_size(int type)
{
    switch (type) {
    case GL_BYTE: case GL_UBYTE: return 1;
    case GL_SHORT: case GL_USHORT: return 2;
    case GL_UINT: case GL_FLOAT: return 4;
    default: return 0;
    }
}

static float comp_to_float(const uint8_t *p, int type, int normalized)
{
    switch (type) {
    case GL_FLOAT: { float f; memcpy(&f, p, 4); return f; }
    case GL_BYTE: { int8_t v = (int8_t)p[0]; return normalized ? fmaxf(v / 127.0f, -1.0f) : v; }
    case GL_UBYTE: return normalized ? p[0] / 255.0f : p[0];
    case GL_SHORT: { int16_t v; memcpy(&v, p, 2); return normalized ? fmaxf(v / 32767.0f, -1.0f) : v; }
    case GL_USHORT: { uint16_t v; memcpy(&v, p, 2); return normalized ? v / 65535.0f : v; }
    case GL_UINT: { uint32_t v; memcpy(&v, p, 4); return normalized ? (float)(v / 4294967295.0) : (float)v; }
    default: return 0.0f;
    }
}

static uint32_t comp_to_u32(const uint8_t *p, int type)
{
    switch (type) {
    case GL_UBYTE: return p[0];
    case GL_USHORT: { uint16_t v; memcpy(&v, p, 2); return v; }
    case GL_UINT: { uint32_t v; memcpy(&v, p, 4); return v; }
    default: return UINT32_MAX;
    }
}

/* Locate `count` elements of `elem` bytes in buffer view `view` at `offset`: checks every range. */
static t2s_status locate(const ctx *c, int view, size_t offset, size_t count, size_t elem, size_t *stride_out,
                         const uint8_t **base, const char *what)
{
    const t2s_graw *g = c->g;
    if (view < 0 || (uint32_t)view >= g->n_views)
        return t2s_fail(T2S_E_INPUT, "%s: %s refers to buffer view %d, which does not exist", c->path, what, view);
    const t2s_graw_view *v = &g->views[view];
    if (v->buffer < 0 || (uint32_t)v->buffer >= g->n_buffers)
        return t2s_fail(T2S_E_INPUT, "%s: buffer view %d refers to buffer %d, which does not exist", c->path, view,
                        v->buffer);
    const t2s_graw_buffer *b = &g->buffers[v->buffer];
    if (v->offset > b->size || v->length > b->size - v->offset)
        return t2s_fail(T2S_E_INPUT, "%s: buffer view %d (bytes %zu..%zu) lies outside its buffer of %zu bytes (truncated file?)",
                        c->path, view, v->offset, v->offset + v->length, b->size);
    size_t stride = v->stride ? v->stride : elem;
    if (count > 0) {
        size_t need = offset + stride * (count - 1) + elem;
        if (stride < elem || need > v->length || need < offset)
            return t2s_fail(T2S_E_INPUT, "%s: %s needs %zu bytes of buffer view %d, which has %zu", c->path, what, need,
                            view, v->length);
    }
    *stride_out = stride;
    *base = b->data + v->offset + offset;
    return T2S_OK;
}

/* Accessor as floats, `ncomp` per element (the accessor must have exactly that many). */
static t2s_status read_floats(const ctx *c, int acc, int ncomp_min, int ncomp_max, float **out, int *ncomp_out,
                              size_t *count_out, const char *what)
{
    const t2s_graw *g = c->g;
    *out = NULL;
    if (acc < 0 || (uint32_t)acc >= g->n_accessors)
        return t2s_fail(T2S_E_INPUT, "%s: %s refers to accessor %d, which does not exist", c->path, what, acc);
    const t2s_graw_accessor *a = &g->accessors[acc];
    size_t cs = comp_size(a->comp_type);
    if (!cs || a->ncomp < ncomp_min || a->ncomp > ncomp_max)
        return t2s_fail(T2S_E_INPUT, "%s: %s (accessor %d) has an unsupported type (%d components of type %d)", c->path,
                        what, acc, a->ncomp, a->comp_type);
    size_t n = a->count, k = (size_t)a->ncomp, elem = cs * k;
    float *f = calloc(n * k + 1, sizeof *f);
    if (!f) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory reading %s", c->path, what);
    if (a->view >= 0) {
        size_t stride; const uint8_t *base;
        t2s_status s = locate(c, a->view, a->offset, n, elem, &stride, &base, what);
        if (s) { free(f); return s; }
        for (size_t i = 0; i < n; i++)
            for (size_t j = 0; j < k; j++) f[i * k + j] = comp_to_float(base + i * stride + j * cs, a->comp_type, a->normalized);
    }
    if (a->sparse_count) {
        size_t is, vs; const uint8_t *ib, *vb;
        size_t ics = comp_size(a->sparse_idx_type);
        t2s_status s = ics ? locate(c, a->sparse_idx_view, a->sparse_idx_offset, a->sparse_count, ics, &is, &ib, what)
                           : t2s_fail(T2S_E_INPUT, "%s: %s has sparse indices of bad type", c->path, what);
        if (!s) s = locate(c, a->sparse_val_view, a->sparse_val_offset, a->sparse_count, elem, &vs, &vb, what);
        if (s) { free(f); return s; }
        is = ics; vs = elem;  /* sparse data is tightly packed */
        for (size_t i = 0; i < a->sparse_count; i++) {
            uint32_t idx = comp_to_u32(ib + i * is, a->sparse_idx_type);
            if (idx >= n) { free(f); return t2s_fail(T2S_E_INPUT, "%s: %s: sparse index %u out of range (count %zu)", c->path, what, idx, n); }
            for (size_t j = 0; j < k; j++) f[idx * k + j] = comp_to_float(vb + i * vs + j * cs, a->comp_type, a->normalized);
        }
    }
    *out = f;
    *ncomp_out = a->ncomp;
    *count_out = n;
    return T2S_OK;
}

static t2s_status read_indices(const ctx *c, int acc, uint32_t **out, size_t *count_out, const char *what)
{
    const t2s_graw *g = c->g;
    *out = NULL;
    if (acc < 0 || (uint32_t)acc >= g->n_accessors)
        return t2s_fail(T2S_E_INPUT, "%s: %s refers to accessor %d, which does not exist", c->path, what, acc);
    const t2s_graw_accessor *a = &g->accessors[acc];
    if (a->ncomp != 1 || (a->comp_type != GL_UBYTE && a->comp_type != GL_USHORT && a->comp_type != GL_UINT))
        return t2s_fail(T2S_E_INPUT, "%s: %s must be unsigned byte/short/int scalars", c->path, what);
    if (a->view < 0 || a->sparse_count)
        return t2s_fail(T2S_E_INPUT, "%s: %s: sparse or view-less index accessors are not allowed", c->path, what);
    size_t cs = comp_size(a->comp_type), stride; const uint8_t *base;
    T2S_TRY(locate(c, a->view, a->offset, a->count, cs, &stride, &base, what));
    uint32_t *ix = malloc((a->count + 1) * sizeof *ix);
    if (!ix) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory reading %s", c->path, what);
    for (size_t i = 0; i < a->count; i++) ix[i] = comp_to_u32(base + i * stride, a->comp_type);
    *out = ix;
    *count_out = a->count;
    return T2S_OK;
}

/* ---------------------------------------------------------------- transforms */

static void mat_identity(double m[16]) { memset(m, 0, 16 * sizeof *m); m[0] = m[5] = m[10] = m[15] = 1.0; }

static void mat_mul(const double a[16], const double b[16], double o[16])
{
    double r[16];
    for (int col = 0; col < 4; col++)
        for (int row = 0; row < 4; row++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a[k * 4 + row] * b[col * 4 + k];
            r[col * 4 + row] = s;
        }
    memcpy(o, r, sizeof r);
}

static void node_local(const t2s_graw_node *n, double m[16])
{
    if (n->has_matrix) { memcpy(m, n->matrix, 16 * sizeof *m); return; }
    double x = n->r[0], y = n->r[1], z = n->r[2], w = n->r[3];
    double len = sqrt(x * x + y * y + z * z + w * w);
    if (len > 0) { x /= len; y /= len; z /= len; w /= len; } else { w = 1; }
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
                   2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                   2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)}; /* column-major 3x3 */
    mat_identity(m);
    for (int col = 0; col < 3; col++)
        for (int row = 0; row < 3; row++) m[col * 4 + row] = R[col * 3 + row] * n->s[col];
    m[12] = n->t[0]; m[13] = n->t[1]; m[14] = n->t[2];
}

/* ---------------------------------------------------------------- extensions */

static int starts_with(const char *s, const char *p) { return strncmp(s, p, strlen(p)) == 0; }

static t2s_status check_extensions(const ctx *c)
{
    const t2s_graw *g = c->g;
    for (uint32_t i = 0; i < g->n_required; i++) {
        const char *e = g->ext_required[i];
        if (!strcmp(e, "KHR_texture_transform") || !strcmp(e, "KHR_mesh_quantization")) continue;
        if (starts_with(e, "KHR_materials_") || !strcmp(e, "KHR_lights_punctual")) {
            T2S_WARN("%s: required extension %s only changes shading; loading geometry and base colour without it",
                     c->path, e);
            continue;
        }
        return t2s_fail(T2S_E_INPUT, "%s: requires extension %s, which text2scene does not support", c->path, e);
    }
    for (uint32_t i = 0; i < g->n_used; i++) {
        const char *e = g->ext_used[i];
        int required = 0;
        for (uint32_t j = 0; j < g->n_required; j++) required |= !strcmp(g->ext_required[j], e);
        if (required || !strcmp(e, "KHR_texture_transform") || !strcmp(e, "KHR_mesh_quantization")) continue;
        T2S_WARN("%s: extension %s is not supported and is ignored", c->path, e);
    }
    return T2S_OK;
}

/* KHR_texture_transform of a textureInfo: uv' = T * R * S * uv (spec order). */
typedef struct uv_xform { int active; double off[2], scale[2], rot; int texcoord; } uv_xform;

static void parse_uv_xform(const char *ext_json, uv_xform *x)
{
    x->active = 0; x->off[0] = x->off[1] = 0; x->scale[0] = x->scale[1] = 1; x->rot = 0; x->texcoord = -1;
    if (!ext_json) return;
    cJSON *root = cJSON_Parse(ext_json);
    cJSON *t = cJSON_GetObjectItemCaseSensitive(root, "KHR_texture_transform");
    if (cJSON_IsObject(t)) {
        x->active = 1;
        cJSON *o = cJSON_GetObjectItemCaseSensitive(t, "offset"), *s = cJSON_GetObjectItemCaseSensitive(t, "scale");
        cJSON *r = cJSON_GetObjectItemCaseSensitive(t, "rotation"), *tc = cJSON_GetObjectItemCaseSensitive(t, "texCoord");
        for (int k = 0; k < 2; k++) {
            cJSON *ok = cJSON_GetArrayItem(o, k), *sk = cJSON_GetArrayItem(s, k);
            if (cJSON_IsNumber(ok)) x->off[k] = ok->valuedouble;
            if (cJSON_IsNumber(sk)) x->scale[k] = sk->valuedouble;
        }
        if (cJSON_IsNumber(r)) x->rot = r->valuedouble;
        if (cJSON_IsNumber(tc)) x->texcoord = tc->valueint;
    }
    cJSON_Delete(root);
}

/* ---------------------------------------------------------------- primitives */

static t2s_status triangulate(const ctx *c, int mode, const uint32_t *ix, size_t n, uint32_t **tri, uint32_t *nf,
                              const char *what)
{
    size_t cap = mode == 4 ? n / 3 : (n >= 3 ? n - 2 : 0);
    uint32_t *t = malloc((cap * 3 + 1) * sizeof *t);
    if (!t) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory triangulating %s", c->path, what);
    size_t f = 0;
    if (mode == 4) {
        if (n % 3) T2S_WARN("%s: %s has %zu indices, not a multiple of 3; the last %zu are ignored", c->path, what, n, n % 3);
        for (size_t i = 0; i + 2 < n; i += 3, f++) { t[3 * f] = ix[i]; t[3 * f + 1] = ix[i + 1]; t[3 * f + 2] = ix[i + 2]; }
    } else {
        for (size_t i = 0; i + 2 < n; i++) {
            uint32_t a, b, d;
            if (mode == 5) { a = ix[i]; b = ix[i + 1 + (i % 2)]; d = ix[i + 2 - (i % 2)]; }
            else { a = ix[i + 1]; b = ix[i + 2]; d = ix[0]; }
            if (a == b || b == d || a == d) continue; /* strip restarts: degenerate by construction */
            t[3 * f] = a; t[3 * f + 1] = b; t[3 * f + 2] = d; f++;
        }
    }
    *tri = t;
    *nf = (uint32_t)f;
    return T2S_OK;
}

static t2s_status build_prim(ctx *c, const t2s_graw_prim *p, uint32_t mesh_i, uint32_t prim_i, const double W[16],
                             t2s_gltf_prim *out, int *skip)
{
    const t2s_graw *g = c->g;
    const char *mname = g->meshes[mesh_i].name ? g->meshes[mesh_i].name : "";
    char what[256];
    snprintf(what, sizeof what, "mesh %u '%s' primitive %u", mesh_i, mname, prim_i);
    *skip = 0;
    memset(out, 0, sizeof *out);
    out->mesh_index = mesh_i; out->prim_index = prim_i; out->material = -1; out->texture = -1;
    out->normal_image = out->mr_image = -1; out->roughness = 1.0f;
    for (int k = 0; k < 4; k++) out->base_color[k] = 1.0f;

    if (p->mode < 4 || p->mode > 6) {
        if (p->mode < 0 || p->mode > 6) return t2s_fail(T2S_E_INPUT, "%s: %s has invalid mode %d", c->path, what, p->mode);
        T2S_WARN("%s: %s draws points or lines (mode %d); skipped", c->path, what, p->mode);
        *skip = 1;
        return T2S_OK;
    }
    if (p->position < 0) {
        T2S_WARN("%s: %s has no POSITION; skipped", c->path, what);
        *skip = 1;
        return T2S_OK;
    }
    if (p->n_targets) T2S_WARN("%s: %s has morph targets; using the base shape", c->path, what);

    t2s_mesh *m = &out->mesh;
    float *pos = NULL; int nc; size_t nv;
    char w2[300];
    snprintf(w2, sizeof w2, "%s POSITION", what);
    T2S_TRY(read_floats(c, p->position, 3, 3, &pos, &nc, &nv, w2));
    m->pos = pos;
    if (nv > UINT32_MAX / 4) return t2s_fail(T2S_E_INPUT, "%s: %s has too many vertices", c->path, what);
    m->nv = (uint32_t)nv;
    for (size_t i = 0; i < 3 * nv; i++)
        if (!isfinite(pos[i])) return t2s_fail(T2S_E_INPUT, "%s: %s: vertex %zu has a non-finite position", c->path, what, i / 3);

    /* indices */
    uint32_t *ix; size_t ni = 0;
    if (p->indices >= 0) {
        snprintf(w2, sizeof w2, "%s indices", what);
        T2S_TRY(read_indices(c, p->indices, &ix, &ni, w2));
        for (size_t i = 0; i < ni; i++)
            if (ix[i] >= nv) {
                t2s_status s = t2s_fail(T2S_E_INPUT, "%s: %s: index %zu is %u, out of range (%zu vertices)", c->path, what,
                                        i, ix[i], nv);
                free(ix);
                return s;
            }
    } else {
        ni = nv;
        ix = malloc((ni + 1) * sizeof *ix);
        if (!ix) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path);
        for (size_t i = 0; i < ni; i++) ix[i] = (uint32_t)i;
    }
    t2s_status s = triangulate(c, p->mode, ix, ni, &m->tri, &m->nf, what);
    free(ix);
    if (s) return s;

    /* normals */
    if (p->normal >= 0) {
        size_t n; snprintf(w2, sizeof w2, "%s NORMAL", what);
        T2S_TRY(read_floats(c, p->normal, 3, 3, &m->nrm, &nc, &n, w2));
        if (n != nv) return t2s_fail(T2S_E_INPUT, "%s: %s: NORMAL has %zu entries, POSITION %zu", c->path, what, n, nv);
    }
    /* material, texture, uv set */
    uv_xform X = {0};
    int uv_set = 0;
    if (p->material >= 0) {
        if ((uint32_t)p->material >= g->n_materials)
            return t2s_fail(T2S_E_INPUT, "%s: %s uses material %d, which does not exist", c->path, what, p->material);
        const t2s_graw_material *mt = &g->materials[p->material];
        out->material = p->material;
        for (int k = 0; k < 4; k++) out->base_color[k] = (float)mt->base_color[k];
        if (mt->base_tex >= 0) {
            if ((uint32_t)mt->base_tex >= g->n_textures)
                return t2s_fail(T2S_E_INPUT, "%s: material %d uses texture %d, which does not exist", c->path, p->material, mt->base_tex);
            const t2s_graw_texture *tx = &g->textures[mt->base_tex];
            if (tx->source < 0 || (uint32_t)tx->source >= g->n_images) {
                T2S_WARN("%s: texture %d has no image this loader can use; base colour factor only", c->path, mt->base_tex);
            } else {
                out->texture = tx->source;
                if (tx->sampler >= 0 && (uint32_t)tx->sampler < g->n_samplers) {
                    int ws = g->samplers[tx->sampler].wrap_s, wt = g->samplers[tx->sampler].wrap_t;
                    out->wrap_s = ws == 33071 ? T2S_WRAP_CLAMP : ws == 33648 ? T2S_WRAP_MIRROR : T2S_WRAP_REPEAT;
                    out->wrap_t = wt == 33071 ? T2S_WRAP_CLAMP : wt == 33648 ? T2S_WRAP_MIRROR : T2S_WRAP_REPEAT;
                }
            }
            uv_set = mt->base_texcoord;
            parse_uv_xform(mt->base_tex_ext_json, &X);
            if (X.active && X.texcoord >= 0) uv_set = X.texcoord;
        }
    }
    if (uv_set < 0 || uv_set >= T2S_GRAW_MAX_UV) uv_set = 0;
    int uv_acc = p->texcoord[uv_set];
    if (uv_acc < 0 && out->texture >= 0) {
        T2S_WARN("%s: %s has a base-colour texture but no TEXCOORD_%d; texture dropped", c->path, what, uv_set);
        out->texture = -1;
    }
    if (uv_acc >= 0) {
        size_t n; snprintf(w2, sizeof w2, "%s TEXCOORD_%d", what, uv_set);
        T2S_TRY(read_floats(c, uv_acc, 2, 2, &m->uv, &nc, &n, w2));
        if (n != nv) return t2s_fail(T2S_E_INPUT, "%s: %s: TEXCOORD has %zu entries, POSITION %zu", c->path, what, n, nv);
        if (X.active) {
            double cr = cos(X.rot), sr = sin(X.rot);
            for (size_t i = 0; i < nv; i++) {
                double u = m->uv[2 * i] * X.scale[0], v = m->uv[2 * i + 1] * X.scale[1];
                m->uv[2 * i] = (float)(X.off[0] + cr * u + sr * v);
                m->uv[2 * i + 1] = (float)(X.off[1] - sr * u + cr * v);
            }
        }
    }
    if (out->texture >= 0) c->image_used[out->texture] |= 1;
    if (out->texture >= 0) { /* the PBR maps on the base colour's uv */
        const t2s_graw_material *mt = &g->materials[p->material];
        const int tex[2] = {mt->normal_tex, mt->mr_tex}, set[2] = {mt->normal_texcoord, mt->mr_texcoord};
        int *dst[2] = {&out->normal_image, &out->mr_image};
        out->roughness = (float)mt->roughness;
        for (int k = 0; k < 2; k++) {
            if (tex[k] < 0) continue;
            const int src = (uint32_t)tex[k] < g->n_textures ? g->textures[tex[k]].source : -1;
            if (src < 0 || (uint32_t)src >= g->n_images || set[k] != uv_set) {
                T2S_WARN("%s: %s: its %s map has no image or is not on the base colour's uv; dropped", c->path, what,
                         k ? "metallic-roughness" : "normal");
                continue;
            }
            *dst[k] = src;
            c->image_used[src] |= 2;
        }
    }
    /* colours */
    if (p->color0 >= 0) {
        float *col; size_t n; snprintf(w2, sizeof w2, "%s COLOR_0", what);
        T2S_TRY(read_floats(c, p->color0, 3, 4, &col, &nc, &n, w2));
        if (n != nv) { free(col); return t2s_fail(T2S_E_INPUT, "%s: %s: COLOR_0 has %zu entries, POSITION %zu", c->path, what, n, nv); }
        m->col = malloc((nv * 4 + 1) * sizeof *m->col);
        if (!m->col) { free(col); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path); }
        for (size_t i = 0; i < nv; i++)
            for (int k = 0; k < 4; k++) m->col[4 * i + k] = k < nc ? col[i * nc + k] : 1.0f;
        free(col);
    }

    /* to world space */
    for (size_t i = 0; i < nv; i++) {
        double x = pos[3 * i], y = pos[3 * i + 1], z = pos[3 * i + 2];
        for (int k = 0; k < 3; k++) pos[3 * i + k] = (float)(W[k] * x + W[4 + k] * y + W[8 + k] * z + W[12 + k]);
    }
    double det = W[0] * (W[5] * W[10] - W[9] * W[6]) - W[4] * (W[1] * W[10] - W[9] * W[2]) + W[8] * (W[1] * W[6] - W[5] * W[2]);
    if (m->nrm) {
        /* cofactor matrix = det * inverse transpose; the sign of det keeps normals pointing out */
        double C[9] = {W[5] * W[10] - W[6] * W[9], W[6] * W[8] - W[4] * W[10], W[4] * W[9] - W[5] * W[8],
                       W[2] * W[9] - W[1] * W[10], W[0] * W[10] - W[2] * W[8], W[1] * W[8] - W[0] * W[9],
                       W[1] * W[6] - W[2] * W[5], W[2] * W[4] - W[0] * W[6], W[0] * W[5] - W[1] * W[4]};
        /* C[j*3+k] = cofactor (k, j) of the upper 3x3: normal_k = sum_j C[j*3+k] n_j */
        double sg = det < 0 ? -1.0 : 1.0;
        for (size_t i = 0; i < nv; i++) {
            double n[3] = {m->nrm[3 * i], m->nrm[3 * i + 1], m->nrm[3 * i + 2]}, r[3];
            for (int k = 0; k < 3; k++) r[k] = sg * (C[k] * n[0] + C[3 + k] * n[1] + C[6 + k] * n[2]);
            double l = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            for (int k = 0; k < 3; k++) m->nrm[3 * i + k] = l > 0 ? (float)(r[k] / l) : 0.0f;
        }
    }
    if (det < 0)
        for (uint32_t f = 0; f < m->nf; f++) { uint32_t t = m->tri[3 * f + 1]; m->tri[3 * f + 1] = m->tri[3 * f + 2]; m->tri[3 * f + 2] = t; }
    if (m->nf == 0) T2S_WARN("%s: %s has no triangles", c->path, what);
    return T2S_OK;
}

/* ---------------------------------------------------------------- nodes */

static t2s_status parse_extras(const ctx *c, const char *json, t2s_gltf_node *n)
{
    if (!json) return T2S_OK;
    const unsigned long mark = t2s_json_mark();
    cJSON *root = cJSON_Parse(json);
    if (!root) return t2s_json_check(mark, "cJSON_Parse(node extras)"); /* unparsable extras are ignored */
    char *compact = cJSON_PrintUnformatted(root);
    n->extras_json = compact ? t2s_strdup(compact) : NULL;
    cJSON_free(compact);
    t2s_status s = n->extras_json ? T2S_OK : T2S_NOMEM("cJSON_PrintUnformatted(node extras)");
    if (s == T2S_OK && cJSON_IsObject(root)) {
        const char *keys[3] = {"t2s_class", "t2s_text", "t2s_structure"};
        char **dst[3] = {&n->t2s_class, &n->t2s_text, &n->t2s_structure};
        for (int k = 0; k < 3 && s == T2S_OK; k++) {
            cJSON *v = cJSON_GetObjectItemCaseSensitive(root, keys[k]);
            if (cJSON_IsString(v)) {
                if (!(*dst[k] = t2s_strdup(v->valuestring))) s = T2S_NOMEM("t2s_strdup(node extras)");
            } else if (v) T2S_WARN("%s: node '%s': extras.%s is not a string; ignored", c->path, n->name, keys[k]);
        }
    }
    cJSON_Delete(root);
    return s;
}

typedef struct stack_item { int node, parent; double parent_world[16]; } stack_item;

static t2s_status visit(ctx *c, int ni, int parent, const double PW[16], uint8_t *seen, uint32_t depth)
{
    const t2s_graw *g = c->g;
    t2s_gltf_scene *S = c->out;
    if (ni < 0 || (uint32_t)ni >= g->n_nodes)
        return t2s_fail(T2S_E_INPUT, "%s: reference to node %d, which does not exist", c->path, ni);
    if (seen[ni]) return t2s_fail(T2S_E_INPUT, "%s: node %d appears twice in the hierarchy (not a tree)", c->path, ni);
    if (depth > 1000) return t2s_fail(T2S_E_INPUT, "%s: node hierarchy deeper than 1000", c->path);
    seen[ni] = 1;
    const t2s_graw_node *rn = &g->nodes[ni];
    uint32_t me = S->n_nodes++;
    t2s_gltf_node *n = &S->nodes[me];
    memset(n, 0, sizeof *n);
    n->parent = parent;
    n->gltf_index = (uint32_t)ni;
    n->name = t2s_strdup(rn->name ? rn->name : "");
    if (!n->name) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path);
    double L[16], W[16];
    node_local(rn, L);
    mat_mul(PW, L, W);
    for (int k = 0; k < 16; k++) { n->local[k] = (float)L[k]; n->world[k] = (float)W[k]; }
    for (int k = 0; k < 16; k++)
        if (!isfinite(W[k])) return t2s_fail(T2S_E_INPUT, "%s: node %d '%s' has a non-finite transform", c->path, ni, n->name);
    T2S_TRY(parse_extras(c, rn->extras_json, n));
    if (rn->skin >= 0) T2S_WARN("%s: node '%s' is skinned; using its mesh in the bind pose", c->path, n->name);
    if (rn->mesh >= 0) {
        if ((uint32_t)rn->mesh >= g->n_meshes)
            return t2s_fail(T2S_E_INPUT, "%s: node %d uses mesh %d, which does not exist", c->path, ni, rn->mesh);
        const t2s_graw_mesh *gm = &g->meshes[rn->mesh];
        n->mesh_name = t2s_strdup(gm->name ? gm->name : "");
        n->prims = calloc(gm->n_prims + 1, sizeof *n->prims);
        if (!n->prims || !n->mesh_name) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path);
        for (uint32_t p = 0; p < gm->n_prims; p++) {
            int skip;
            t2s_gltf_prim *pr = &n->prims[n->n_prims];
            t2s_status s = build_prim(c, &gm->prims[p], (uint32_t)rn->mesh, p, W, pr, &skip);
            if (s || skip) { t2s_mesh_free(&pr->mesh); if (s) return s; continue; }
            if ((uint64_t)S->n_triangles + pr->mesh.nf > UINT32_MAX / 3 || (uint64_t)S->n_vertices + pr->mesh.nv > UINT32_MAX / 4) {
                t2s_mesh_free(&pr->mesh);
                return t2s_fail(T2S_E_INPUT, "%s: too many triangles", c->path);
            }
            const char *mn = pr->material >= 0 ? g->materials[pr->material].name : NULL;
            if (mn && mn[0] && !(pr->material_name = t2s_strdup(mn))) {
                t2s_mesh_free(&pr->mesh);
                return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path);
            }
            S->n_triangles += pr->mesh.nf;
            S->n_vertices += pr->mesh.nv;
            n->n_prims++;
        }
    }
    for (uint32_t k = 0; k < rn->n_children; k++) T2S_TRY(visit(c, rn->children[k], (int)me, W, seen, depth + 1));
    return T2S_OK;
}

static t2s_status load(ctx *c)
{
    const t2s_graw *g = c->g;
    t2s_gltf_scene *S = c->out;
    T2S_TRY(check_extensions(c));
    if (g->warnings && *g->warnings) {
        const char *nl = strchr(g->warnings, '\n');
        int len = nl ? (int)(nl - g->warnings) : (int)strlen(g->warnings);
        T2S_WARN("%s: %.*s", c->path, len, g->warnings);
    }
    S->nodes = calloc(g->n_nodes + 1, sizeof *S->nodes);
    uint8_t *seen = calloc(g->n_nodes + 1, 1);
    c->image_used = calloc(g->n_images + 1, 1);
    S->images = calloc(g->n_images + 1, sizeof *S->images);
    if (!S->nodes || !seen || !c->image_used || !S->images) { free(seen); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path); }
    S->n_images = g->n_images;
    double I[16];
    mat_identity(I);
    t2s_status s = T2S_OK;
    if (g->has_scene) {
        for (uint32_t r = 0; r < g->n_scene_roots && !s; r++) s = visit(c, g->scene_roots[r], -1, I, seen, 0);
    } else {
        uint8_t *is_child = calloc(g->n_nodes + 1, 1);
        if (!is_child) s = t2s_fail(T2S_E_RUNTIME, "%s: out of memory", c->path);
        for (uint32_t i = 0; i < g->n_nodes && !s; i++)
            for (uint32_t k = 0; k < g->nodes[i].n_children; k++) {
                int ch = g->nodes[i].children[k];
                if (ch >= 0 && (uint32_t)ch < g->n_nodes) is_child[ch] = 1;
            }
        for (uint32_t i = 0; i < g->n_nodes && !s; i++)
            if (!is_child[i]) s = visit(c, (int)i, -1, I, seen, 0);
        free(is_child);
    }
    free(seen);
    if (s) return s;
    if (S->n_triangles == 0) return t2s_fail(T2S_E_INPUT, "%s: the scene has no triangles", c->path);
    for (uint32_t i = 0; i < g->n_images; i++) {
        if (!c->image_used[i]) continue;
        const t2s_graw_image *im = &g->images[i];
        char what[600];
        snprintf(what, sizeof what, "%s: image %u (%s)", c->path, i, im->uri ? im->uri : im->name ? im->name : "embedded");
        if (!im->bytes) {
            T2S_WARN("%s: could not be read; primitives using it get the base colour factor only", what);
            continue;
        }
        T2S_TRY(t2s_image_load_memory(im->bytes, im->size, what, &S->images[i]));
        if (c->image_used[i] & 1) t2s_image_to_linear(&S->images[i]);
    }
    /* primitives whose image could not be read lose the texture */
    for (uint32_t i = 0; i < S->n_nodes; i++)
        for (uint32_t p = 0; p < S->nodes[i].n_prims; p++) {
            t2s_gltf_prim *pr = &S->nodes[i].prims[p];
            if (pr->texture >= 0 && !S->images[pr->texture].px) pr->texture = -1;
            /* a map that is also some base colour was decoded as a colour: not usable as data */
            if (pr->normal_image >= 0 && (pr->texture < 0 || !S->images[pr->normal_image].px ||
                                          (c->image_used[pr->normal_image] & 1))) pr->normal_image = -1;
            if (pr->mr_image >= 0 && (pr->texture < 0 || !S->images[pr->mr_image].px || (c->image_used[pr->mr_image] & 1)))
                pr->mr_image = -1;
        }
    return T2S_OK;
}

t2s_status t2s_gltf_load(const char *path, t2s_gltf_scene *out)
{
    memset(out, 0, sizeof *out);
    t2s_graw *g;
    T2S_TRY(t2s_graw_parse(path, &g));
    ctx c = {path, g, out, NULL};
    t2s_status s = load(&c);
    free(c.image_used);
    t2s_graw_free(g);
    if (s) t2s_gltf_free(out);
    return s;
}

void t2s_gltf_free(t2s_gltf_scene *s)
{
    if (!s) return;
    for (uint32_t i = 0; i < s->n_nodes; i++) {
        t2s_gltf_node *n = &s->nodes[i];
        free(n->name); free(n->mesh_name); free(n->t2s_class); free(n->t2s_text); free(n->t2s_structure);
        free(n->extras_json);
        for (uint32_t p = 0; p < n->n_prims; p++) t2s_mesh_free(&n->prims[p].mesh), free(n->prims[p].material_name);
        free(n->prims);
    }
    free(s->nodes);
    for (uint32_t i = 0; i < s->n_images; i++) t2s_image_free(&s->images[i]);
    free(s->images);
    memset(s, 0, sizeof *s);
}

/* ---------------------------------------------------------------- merge */

t2s_status t2s_gltf_merge_nodes(const t2s_gltf_scene *s, const uint32_t *nodes, uint32_t n, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    uint64_t nv = 0, nf = 0;
    int has_n = 0, has_uv = 0, has_c = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (nodes[i] >= s->n_nodes) return t2s_fail(T2S_E_USAGE, "gltf merge: node %u out of range", nodes[i]);
        const t2s_gltf_node *nd = &s->nodes[nodes[i]];
        for (uint32_t p = 0; p < nd->n_prims; p++) {
            const t2s_mesh *m = &nd->prims[p].mesh;
            nv += m->nv; nf += m->nf;
            has_n |= m->nrm != NULL; has_uv |= m->uv != NULL; has_c |= m->col != NULL;
        }
    }
    if (nv > UINT32_MAX / 4 || nf > UINT32_MAX / 3) return t2s_fail(T2S_E_INPUT, "gltf merge: too many vertices");
    out->nv = (uint32_t)nv; out->nf = (uint32_t)nf;
    out->pos = malloc((nv * 3 + 1) * sizeof(float));
    out->tri = malloc((nf * 3 + 1) * sizeof(uint32_t));
    out->face_group = malloc((nf + 1) * sizeof(uint32_t));
    if (has_n) out->nrm = calloc(nv * 3 + 1, sizeof(float));
    if (has_uv) out->uv = calloc(nv * 2 + 1, sizeof(float));
    if (has_c) out->col = malloc((nv * 4 + 1) * sizeof(float));
    if (!out->pos || !out->tri || !out->face_group || (has_n && !out->nrm) || (has_uv && !out->uv) || (has_c && !out->col)) {
        t2s_mesh_free(out);
        return t2s_fail(T2S_E_RUNTIME, "gltf merge: out of memory for %llu vertices", (unsigned long long)nv);
    }
    uint32_t v0 = 0, f0 = 0, group = 0;
    for (uint32_t i = 0; i < n; i++) {
        const t2s_gltf_node *nd = &s->nodes[nodes[i]];
        for (uint32_t p = 0; p < nd->n_prims; p++, group++) {
            const t2s_mesh *m = &nd->prims[p].mesh;
            memcpy(out->pos + 3 * (size_t)v0, m->pos, sizeof(float) * 3 * m->nv);
            if (m->nrm) memcpy(out->nrm + 3 * (size_t)v0, m->nrm, sizeof(float) * 3 * m->nv);
            if (m->uv) memcpy(out->uv + 2 * (size_t)v0, m->uv, sizeof(float) * 2 * m->nv);
            if (has_c) {
                if (m->col) memcpy(out->col + 4 * (size_t)v0, m->col, sizeof(float) * 4 * m->nv);
                else for (size_t k = 0; k < 4 * (size_t)m->nv; k++) out->col[4 * (size_t)v0 + k] = 1.0f;
            }
            for (uint32_t f = 0; f < m->nf; f++) {
                for (int k = 0; k < 3; k++) out->tri[3 * (size_t)(f0 + f) + k] = m->tri[3 * f + k] + v0;
                out->face_group[f0 + f] = group;
            }
            v0 += m->nv; f0 += m->nf;
        }
    }
    return T2S_OK;
}

t2s_status t2s_gltf_merge(const t2s_gltf_scene *s, t2s_mesh *out)
{
    uint32_t *all = malloc((s->n_nodes + 1) * sizeof *all);
    if (!all) return t2s_fail(T2S_E_RUNTIME, "gltf merge: out of memory");
    for (uint32_t i = 0; i < s->n_nodes; i++) all[i] = i;
    t2s_status st = t2s_gltf_merge_nodes(s, all, s->n_nodes, out);
    free(all);
    return st;
}

/* Scene loading: JSON manifest (cJSON) and labeled glTF. See scene.h and docs/scene-format.md.
 *
 * A manifest is read in two passes: pass 1 checks the whole document (types, classes, ids,
 * transforms, that every mesh file can be opened) and reports every problem it finds, so a
 * user fixes a manifest in one go; pass 2 loads each mesh file once, selects nodes/groups and
 * places the meshes in the world. */
#define _POSIX_C_SOURCE 200809L
#include "io/scene.h"

#include <cglm/cglm.h>
#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/fs.h"
#include "core/log.h"
#include "io/gltf.h"
#include "io/obj.h"

#define PATH_MAX_T2S 4096
#define MSG_MAX 1024

/* ------------------------------------------------------------------------------------------ */
/* small helpers                                                                              */

static char *xstrdup(const char *s)
{
    if (!s) return NULL;
    size_t n = strlen(s);
    char *p = malloc(n + 1);
    if (p) memcpy(p, s, n + 1);
    return p;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* File name without directory and extension. */
static char *file_stem(const char *path)
{
    const char *b = base_name(path);
    const char *dot = strrchr(b, '.');
    size_t n = dot && dot != b ? (size_t)(dot - b) : strlen(b);
    char *p = malloc(n + 1);
    if (!p) return NULL;
    memcpy(p, b, n);
    p[n] = 0;
    return p;
}

const char *t2s_structure_class_name(t2s_structure_class c)
{
    switch (c) {
    case T2S_STRUCT_WALL: return "wall";
    case T2S_STRUCT_FLOOR: return "floor";
    case T2S_STRUCT_CEILING: return "ceiling";
    }
    return "?";
}

int t2s_structure_class_parse(const char *name, t2s_structure_class *out)
{
    if (!name) return -1;
    if (!strcasecmp(name, "wall")) *out = T2S_STRUCT_WALL;
    else if (!strcasecmp(name, "floor")) *out = T2S_STRUCT_FLOOR;
    else if (!strcasecmp(name, "ceiling")) *out = T2S_STRUCT_CEILING;
    else return -1;
    return 0;
}

void t2s_scene_free(t2s_scene *s)
{
    if (!s) return;
    for (uint32_t i = 0; i < s->n_structure; i++) {
        free(s->structure[i].name);
        free(s->structure[i].group);
        free(s->structure[i].source);
        t2s_mesh_free(&s->structure[i].mesh);
    }
    free(s->structure);
    for (uint32_t i = 0; i < s->n_objects; i++) {
        t2s_scene_object *o = &s->objects[i];
        free(o->id);
        free(o->cls);
        free(o->text);
        free(o->source);
        t2s_mesh_free(&o->mesh);
        for (uint32_t k = 0; k < o->n_parts; k++) free(o->part_names[k]);
        free(o->part_names);
    }
    free(s->objects);
    free(s->name);
    free(s->scene_text);
    free(s->path);
    memset(s, 0, sizeof *s);
}

int t2s_scene_find_object(const t2s_scene *s, const char *id)
{
    for (uint32_t i = 0; i < s->n_objects; i++)
        if (!strcmp(s->objects[i].id, id)) return (int)i;
    return -1;
}

int t2s_scene_object_part(const t2s_scene_object *o, const char *part_name)
{
    for (uint32_t k = 0; k < o->n_parts; k++)
        if (!strcmp(o->part_names[k], part_name)) return (int)k;
    return -1;
}

void t2s_scene_bounds(const t2s_scene *s, float lo[3], float hi[3])
{
    for (int k = 0; k < 3; k++) { lo[k] = INFINITY; hi[k] = -INFINITY; }
    float a[3], b[3];
    for (uint32_t i = 0; i < s->n_structure + s->n_objects; i++) {
        const t2s_mesh *m = i < s->n_structure ? &s->structure[i].mesh : &s->objects[i - s->n_structure].mesh;
        if (!m->nv) continue;
        t2s_mesh_bounds(m, a, b);
        for (int k = 0; k < 3; k++) {
            if (a[k] < lo[k]) lo[k] = a[k];
            if (b[k] > hi[k]) hi[k] = b[k];
        }
    }
}

/* ------------------------------------------------------------------------------------------ */
/* transforms                                                                                  */

/* Read exactly n finite numbers from a JSON array. Returns NULL or a problem description. */
static _Thread_local char read_numbers_buf[128];
static const char *read_numbers(const cJSON *a, int n, float *out)
{
    char *buf = read_numbers_buf;
    const size_t bufsize = sizeof read_numbers_buf;
    if (!cJSON_IsArray(a)) {
        snprintf(buf, bufsize, "must be an array of %d numbers", n);
        return buf;
    }
    if (cJSON_GetArraySize(a) != n) {
        snprintf(buf, bufsize, "must have %d numbers, not %d", n, cJSON_GetArraySize(a));
        return buf;
    }
    int i = 0;
    const cJSON *e;
    cJSON_ArrayForEach(e, a) {
        if (!cJSON_IsNumber(e)) {
            snprintf(buf, bufsize, "element %d is not a number", i);
            return buf;
        }
        if (!isfinite(e->valuedouble) || !isfinite((float)e->valuedouble)) {
            snprintf(buf, bufsize, "element %d is not a finite number", i);
            return buf;
        }
        out[i++] = (float)e->valuedouble;
    }
    return NULL;
}

#define TFAIL(...) do { char m_[MSG_MAX]; snprintf(m_, sizeof m_, __VA_ARGS__); \
        return t2s_fail(T2S_E_INPUT, "%s: transform: %s", what, m_); } while (0)

t2s_status t2s_scene_parse_transform(const struct cJSON *json, const char *what, float out[16])
{
    const cJSON *t = json;
    mat4 M;
    glm_mat4_identity(M);
    if (!t || cJSON_IsNull(t)) { memcpy(out, M, sizeof M); return T2S_OK; }
    if (!cJSON_IsObject(t)) TFAIL("must be an object");

    const cJSON *e;
    cJSON_ArrayForEach(e, t) {
        const char *k = e->string;
        if (strcmp(k, "matrix") && strcmp(k, "translation") && strcmp(k, "rotation_deg") &&
            strcmp(k, "rotation_quat") && strcmp(k, "scale"))
            TFAIL("unknown key '%s' (expected matrix, or translation, rotation_deg|rotation_quat, scale)", k);
    }
    const cJSON *jm = cJSON_GetObjectItemCaseSensitive(t, "matrix");
    const cJSON *jt = cJSON_GetObjectItemCaseSensitive(t, "translation");
    const cJSON *jr = cJSON_GetObjectItemCaseSensitive(t, "rotation_deg");
    const cJSON *jq = cJSON_GetObjectItemCaseSensitive(t, "rotation_quat");
    const cJSON *js = cJSON_GetObjectItemCaseSensitive(t, "scale");
    const char *p;
    if (jm) {
        if (jt || jr || jq || js) TFAIL("'matrix' cannot be combined with translation/rotation/scale");
        float v[16];
        if ((p = read_numbers(jm, 16, v))) TFAIL("matrix %s", p);
        memcpy(M, v, sizeof v); /* column-major, as cglm */
        if (fabsf(M[0][3]) > 1e-6f || fabsf(M[1][3]) > 1e-6f || fabsf(M[2][3]) > 1e-6f ||
            fabsf(M[3][3] - 1.0f) > 1e-6f)
            TFAIL("matrix is not affine (its last row must be 0 0 0 1; elements 3, 7, 11, 15 "
                  "in column-major order are %g %g %g %g)", M[0][3], M[1][3], M[2][3], M[3][3]);
        M[0][3] = M[1][3] = M[2][3] = 0.0f;
        M[3][3] = 1.0f;
    } else {
        if (jr && jq) TFAIL("give either rotation_deg or rotation_quat, not both");
        vec3 tr = {0, 0, 0}, sc = {1, 1, 1};
        mat4 R;
        glm_mat4_identity(R);
        if (jt && (p = read_numbers(jt, 3, tr))) TFAIL("translation %s", p);
        if (jr) {
            vec3 deg;
            if ((p = read_numbers(jr, 3, deg))) TFAIL("rotation_deg %s", p);
            /* XYZ Euler: rotate about X first, then Y, then Z (fixed axes): R = Rz·Ry·Rx. */
            mat4 Rx, Ry, Rz;
            glm_rotate_make(Rx, glm_rad(deg[0]), (vec3){1, 0, 0});
            glm_rotate_make(Ry, glm_rad(deg[1]), (vec3){0, 1, 0});
            glm_rotate_make(Rz, glm_rad(deg[2]), (vec3){0, 0, 1});
            glm_mat4_mul(Ry, Rx, R);
            glm_mat4_mul(Rz, R, R);
        }
        if (jq) {
            float q[4];
            if ((p = read_numbers(jq, 4, q))) TFAIL("rotation_quat %s", p);
            double n = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
            if (!(n > 1e-8)) TFAIL("rotation_quat [x, y, z, w] has zero length");
            if (fabs(n - 1.0) > 1e-3)
                T2S_WARN("%s: transform: rotation_quat has length %.4g; normalised", what, n);
            versor v = {(float)(q[0] / n), (float)(q[1] / n), (float)(q[2] / n), (float)(q[3] / n)};
            glm_quat_mat4(v, R);
        }
        if (js) {
            if (cJSON_IsNumber(js)) {
                if (!isfinite(js->valuedouble) || !isfinite((float)js->valuedouble)) TFAIL("scale is not a finite number");
                sc[0] = sc[1] = sc[2] = (float)js->valuedouble;
            } else if ((p = read_numbers(js, 3, sc))) {
                TFAIL("scale must be a number or an array of 3 numbers (%s)", p);
            }
            for (int k = 0; k < 3; k++)
                if (sc[k] == 0.0f) TFAIL("scale has a zero component");
        }
        /* M = T · R · S */
        mat4 S;
        glm_scale_make(S, sc);
        glm_translate_make(M, tr);
        glm_mat4_mul(M, R, M);
        glm_mat4_mul(M, S, M);
    }
    mat3 L;
    glm_mat4_pick3(M, L);
    float det = glm_mat3_det(L);
    if (!isfinite(det) || fabsf(det) < 1e-12f) TFAIL("matrix is singular (determinant %g)", det);
    for (int i = 0; i < 16; i++)
        if (!isfinite(((float *)M)[i])) TFAIL("result is not finite");
    memcpy(out, M, sizeof M);
    return T2S_OK;
}

/* +z up → +y up: rotate -90° about x: (x, y, z) → (x, z, -y). */
static void up_matrix(int up_z, mat4 U)
{
    glm_mat4_identity(U);
    if (up_z) glm_rotate_make(U, glm_rad(-90.0f), (vec3){1, 0, 0});
    /* make it exact (cos(90°) is not 0 in float) */
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) U[c][r] = roundf(U[c][r]);
}

/* Apply an affine matrix to a mesh in place: positions, normals (inverse transpose,
 * renormalised), and reverse the winding when it mirrors so faces keep facing outwards. */
static void mesh_apply(t2s_mesh *m, mat4 M)
{
    int identity = 1;
    mat4 I;
    glm_mat4_identity(I);
    for (int i = 0; i < 16; i++) identity &= ((float *)M)[i] == ((float *)I)[i];
    if (identity) return;
    for (uint32_t i = 0; i < m->nv; i++) {
        vec3 p = {m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]}, q;
        glm_mat4_mulv3(M, p, 1.0f, q);
        memcpy(m->pos + 3 * i, q, sizeof q);
    }
    mat3 L, N;
    glm_mat4_pick3(M, L);
    if (m->nrm) {
        glm_mat3_inv(L, N);
        glm_mat3_transpose(N);
        for (uint32_t i = 0; i < m->nv; i++) {
            vec3 n = {m->nrm[3 * i], m->nrm[3 * i + 1], m->nrm[3 * i + 2]}, q;
            glm_mat3_mulv(N, n, q);
            float len = glm_vec3_norm(q);
            if (len > 0) glm_vec3_scale(q, 1.0f / len, q);
            memcpy(m->nrm + 3 * i, q, sizeof q);
        }
    }
    if (glm_mat3_det(L) < 0) {
        for (uint32_t f = 0; f < m->nf; f++) {
            uint32_t t = m->tri[3 * f + 1];
            m->tri[3 * f + 1] = m->tri[3 * f + 2];
            m->tri[3 * f + 2] = t;
        }
    }
}

static void front_apply(const float local_front[3], mat4 M, float out[3])
{
    mat3 L;
    glm_mat4_pick3(M, L);
    vec3 f = {local_front[0], local_front[1], local_front[2]}, q;
    glm_mat3_mulv(L, f, q);
    float n = glm_vec3_norm(q);
    if (!(n > 0)) { q[0] = 0; q[1] = 0; q[2] = 1; n = 1; }
    for (int k = 0; k < 3; k++) out[k] = q[k] / n;
}

/* ------------------------------------------------------------------------------------------ */
/* mesh sources: a file loaded once, with its selectable names                                 */

enum { SRC_PLAIN = 0, SRC_OBJ, SRC_GLTF };

typedef struct source {
    char *path;          /* resolved */
    int kind;
    int loaded;
    t2s_mesh mesh;       /* PLAIN/OBJ */
    uint32_t n_groups;   /* OBJ: shapes (= face groups) */
    char **group_names;
    t2s_gltf_scene gltf; /* GLTF */
} source;

static void source_free(source *s)
{
    free(s->path);
    t2s_mesh_free(&s->mesh);
    for (uint32_t i = 0; i < s->n_groups; i++) free(s->group_names[i]);
    free(s->group_names);
    if (s->kind == SRC_GLTF) t2s_gltf_free(&s->gltf);
    memset(s, 0, sizeof *s);
}

static int source_kind(const char *path)
{
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "obj")) return SRC_OBJ;
    if (!strcmp(ext, "glb") || !strcmp(ext, "gltf")) return SRC_GLTF;
    return SRC_PLAIN;
}

/* Names of the shapes tinyobjloader makes from an OBJ: a new shape starts at every `g`/`o`
 * line once the current one has faces; a shape is named by the latest g/o line before its
 * faces (several `g` names joined by one space, as tinyobjloader does). */
static t2s_status obj_group_names(const char *path, char ***names_out, uint32_t *n_out)
{
    char *text;
    size_t size;
    *names_out = NULL;
    *n_out = 0;
    T2S_TRY(t2s_read_file(path, &text, &size));
    char **names = NULL;
    uint32_t n = 0, cap = 0;
    char cur[512] = "";
    int open = 0; /* current shape has faces */
    for (char *line = text; line && *line;) {
        char *next = strchr(line, '\n');
        if (next) *next++ = 0;
        while (*line == ' ' || *line == '\t') line++;
        size_t len = strlen(line);
        while (len && (line[len - 1] == '\r' || line[len - 1] == ' ' || line[len - 1] == '\t')) line[--len] = 0;
        if ((line[0] == 'g' || line[0] == 'o') && (line[1] == ' ' || line[1] == '\t' || line[1] == 0)) {
            open = 0;
            char *p = line + 1;
            cur[0] = 0;
            if (line[0] == 'o') {
                while (*p == ' ' || *p == '\t') p++;
                snprintf(cur, sizeof cur, "%s", p);
            } else {
                size_t w = 0;
                while (*p) {
                    while (*p == ' ' || *p == '\t') p++;
                    if (!*p) break;
                    char *q = p;
                    while (*q && *q != ' ' && *q != '\t') q++;
                    int l = (int)(q - p);
                    w += (size_t)snprintf(cur + w, w < sizeof cur ? sizeof cur - w : 0, "%s%.*s", w ? " " : "", l, p);
                    if (w >= sizeof cur) w = sizeof cur - 1;
                    p = q;
                }
            }
        } else if (line[0] == 'f' && (line[1] == ' ' || line[1] == '\t') && !open) {
            open = 1;
            if (n == cap) {
                cap = cap ? 2 * cap : 16;
                char **nn = realloc(names, cap * sizeof *names);
                if (!nn) break;
                names = nn;
            }
            names[n++] = xstrdup(cur);
        }
        line = next;
    }
    free(text);
    *names_out = names;
    *n_out = n;
    return T2S_OK;
}

static t2s_status source_load(source *s)
{
    if (s->loaded) return T2S_OK;
    if (s->kind == SRC_GLTF) {
        T2S_TRY(t2s_gltf_load(s->path, &s->gltf));
    } else if (s->kind == SRC_OBJ) {
        T2S_TRY(t2s_obj_load(s->path, &s->mesh));
        t2s_status st = obj_group_names(s->path, &s->group_names, &s->n_groups);
        if (st != T2S_OK) return st;
        uint32_t ng = 0;
        for (uint32_t f = 0; f < s->mesh.nf; f++)
            if (s->mesh.face_group && s->mesh.face_group[f] + 1 > ng) ng = s->mesh.face_group[f] + 1;
        if (!s->mesh.face_group) ng = 1;
        if (ng != s->n_groups) {
            /* The loader split shapes differently from our reading of the file: keep its
             * grouping, name groups by number. */
            T2S_WARN("%s: found %u named groups but the loader made %u; groups named by number",
                     s->path, s->n_groups, ng);
            for (uint32_t i = 0; i < s->n_groups; i++) free(s->group_names[i]);
            free(s->group_names);
            s->group_names = calloc(ng, sizeof *s->group_names);
            s->n_groups = ng;
            for (uint32_t i = 0; i < ng; i++) {
                char b[32];
                snprintf(b, sizeof b, "part%u", i);
                s->group_names[i] = xstrdup(b);
            }
        }
    } else {
        T2S_TRY(t2s_mesh_load(s->path, &s->mesh));
        /* OFF and other plain formats name no parts: the loader's face_group maps triangles to
         * their source polygons, which would make every polygon a part of its own */
        free(s->mesh.face_group);
        s->mesh.face_group = NULL;
    }
    s->loaded = 1;
    return T2S_OK;
}

/* A selection from a source: the mesh (file space) and a name per face group. */
typedef struct selection {
    t2s_mesh mesh;
    uint32_t n_names;
    char **names;
    /* glTF: the one top node selected (for naming), or -1 */
} selection;

static void selection_free(selection *s)
{
    t2s_mesh_free(&s->mesh);
    for (uint32_t i = 0; i < s->n_names; i++) free(s->names[i]);
    free(s->names);
    memset(s, 0, sizeof *s);
}

static int push_name(selection *sel, const char *name)
{
    char **nn = realloc(sel->names, (sel->n_names + 1) * sizeof *nn);
    if (!nn) return -1;
    sel->names = nn;
    sel->names[sel->n_names] = xstrdup(name ? name : "");
    if (!sel->names[sel->n_names]) return -1;
    sel->n_names++;
    return 0;
}

/* Copy the faces of m whose group is selected (keep[g] != 0), in input order; vertices keep
 * their relative order; groups renumbered consecutively in order. */
static t2s_status mesh_subset_groups(const t2s_mesh *m, const uint8_t *keep, uint32_t n_groups, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    uint32_t *gmap = malloc(sizeof(uint32_t) * (n_groups ? n_groups : 1));
    uint32_t *vmap = malloc(sizeof(uint32_t) * (m->nv ? m->nv : 1));
    if (!gmap || !vmap) { free(gmap); free(vmap); return t2s_fail(T2S_E_RUNTIME, "out of memory"); }
    uint32_t ng = 0;
    for (uint32_t g = 0; g < n_groups; g++) gmap[g] = keep[g] ? ng++ : UINT32_MAX;
    for (uint32_t v = 0; v < m->nv; v++) vmap[v] = UINT32_MAX;
    uint32_t nf = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        uint32_t g = m->face_group ? m->face_group[f] : 0;
        if (g < n_groups && keep[g]) {
            nf++;
            for (int k = 0; k < 3; k++) vmap[m->tri[3 * f + k]] = 0;
        }
    }
    uint32_t nv = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        if (vmap[v] == 0) vmap[v] = nv++;
    out->nv = nv;
    out->nf = nf;
    out->pos = malloc(sizeof(float) * 3 * (nv ? nv : 1));
    out->tri = malloc(sizeof(uint32_t) * 3 * (nf ? nf : 1));
    out->face_group = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    if (m->nrm) out->nrm = malloc(sizeof(float) * 3 * (nv ? nv : 1));
    if (m->uv) out->uv = malloc(sizeof(float) * 2 * (nv ? nv : 1));
    if (m->col) out->col = malloc(sizeof(float) * 4 * (nv ? nv : 1));
    if (!out->pos || !out->tri || !out->face_group || (m->nrm && !out->nrm) || (m->uv && !out->uv) ||
        (m->col && !out->col)) {
        free(gmap);
        free(vmap);
        t2s_mesh_free(out);
        return t2s_fail(T2S_E_RUNTIME, "out of memory");
    }
    for (uint32_t v = 0; v < m->nv; v++) {
        uint32_t w = vmap[v];
        if (w == UINT32_MAX) continue;
        memcpy(out->pos + 3 * w, m->pos + 3 * v, sizeof(float) * 3);
        if (m->nrm) memcpy(out->nrm + 3 * w, m->nrm + 3 * v, sizeof(float) * 3);
        if (m->uv) memcpy(out->uv + 2 * w, m->uv + 2 * v, sizeof(float) * 2);
        if (m->col) memcpy(out->col + 4 * w, m->col + 4 * v, sizeof(float) * 4);
    }
    uint32_t j = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        uint32_t g = m->face_group ? m->face_group[f] : 0;
        if (!(g < n_groups && keep[g])) continue;
        for (int k = 0; k < 3; k++) out->tri[3 * j + k] = vmap[m->tri[3 * f + k]];
        out->face_group[j] = gmap[g];
        j++;
    }
    free(gmap);
    free(vmap);
    return T2S_OK;
}

/* Is node a (or an ancestor of it) in the set? */
static int gltf_under(const t2s_gltf_scene *g, uint32_t node, const uint8_t *set)
{
    for (int n = (int)node; n >= 0; n = g->nodes[n].parent)
        if (set[n]) return 1;
    return 0;
}

/* Part names for merged glTF nodes: one per primitive, in merge order. */
static int gltf_part_names(const t2s_gltf_scene *g, const uint32_t *nodes, uint32_t n, selection *sel)
{
    for (uint32_t i = 0; i < n; i++) {
        const t2s_gltf_node *nd = &g->nodes[nodes[i]];
        for (uint32_t k = 0; k < nd->n_prims; k++) {
            char b[600];
            const char *nm = nd->name[0] ? nd->name : (nd->mesh_name && nd->mesh_name[0] ? nd->mesh_name : "node");
            if (nd->n_prims == 1) snprintf(b, sizeof b, "%s", nm);
            else snprintf(b, sizeof b, "%s.%u", nm, k);
            if (push_name(sel, b)) return -1;
        }
    }
    return 0;
}

/* Select the subtree rooted at `root` (all descendants) of a glTF scene and merge it. */
static t2s_status gltf_select_subtree(const t2s_gltf_scene *g, const uint8_t *roots, selection *sel)
{
    uint32_t *list = malloc(sizeof(uint32_t) * (g->n_nodes ? g->n_nodes : 1));
    if (!list) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    uint32_t n = 0;
    for (uint32_t i = 0; i < g->n_nodes; i++)
        if (gltf_under(g, i, roots)) list[n++] = i;
    t2s_status st = t2s_gltf_merge_nodes(g, list, n, &sel->mesh);
    if (st == T2S_OK && gltf_part_names(g, list, n, sel)) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
    free(list);
    return st;
}

/* Comma-separated list of names (up to a few) for "no match" messages. */
static void list_names(char *buf, size_t size, char *const *names, uint32_t n)
{
    size_t w = 0;
    buf[0] = 0;
    uint32_t shown = 0;
    for (uint32_t i = 0; i < n && w < size; i++) {
        if (!names[i] || !names[i][0]) continue;
        int dup = 0;
        for (uint32_t j = 0; j < i; j++) dup |= names[j] && !strcmp(names[j], names[i]);
        if (dup) continue;
        if (shown == 8) { snprintf(buf + w, size - w, ", ..."); return; }
        w += (size_t)snprintf(buf + w, size - w, "%s'%s'", shown ? ", " : "", names[i]);
        shown++;
    }
    if (!shown) snprintf(buf, size, "none");
}

/* ------------------------------------------------------------------------------------------ */
/* manifest                                                                                    */

typedef struct entry {
    int is_object;
    int index;           /* in its array */
    char what[300];      /* "objects[2] (\"lamp\")" */
    const char *id, *cls, *text, *node, *name, *group;
    t2s_structure_class scls;
    int src;             /* index into sources */
    char *mesh_rel;      /* as written */
    float transform[16];
    float front[3];
} entry;

typedef struct mctx {
    const char *mpath;
    int n_err;
    char first[MSG_MAX + 512];
} mctx;

static void merr(mctx *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void merr(mctx *c, const char *fmt, ...)
{
    char msg[MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->n_err++ == 0) snprintf(c->first, sizeof c->first, "%s: %s", c->mpath, msg);
    else t2s_log(T2S_LOG_ERROR, "%s: %s", c->mpath, msg);
}

static const char *opt_string(mctx *c, const cJSON *obj, const char *key, const char *what, int required)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!v) {
        if (required) merr(c, "%s: missing \"%s\"", what, key);
        return NULL;
    }
    if (!cJSON_IsString(v) || !v->valuestring) {
        merr(c, "%s: \"%s\" must be a string", what, key);
        return NULL;
    }
    if (required && !v->valuestring[0]) {
        merr(c, "%s: \"%s\" is empty", what, key);
        return NULL;
    }
    return v->valuestring;
}

static void warn_unknown_keys(const mctx *c, const cJSON *obj, const char *what, const char *const *known)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, obj) {
        int ok = 0;
        for (const char *const *k = known; *k; k++) ok |= !strcmp(*k, e->string);
        if (!ok) T2S_WARN("%s: %s: unknown key \"%s\" ignored", c->mpath, what, e->string);
    }
}

typedef struct mstate {
    mctx c;
    char dir[PATH_MAX_T2S];
    source *srcs;
    uint32_t n_srcs;
    entry *ents;
    uint32_t n_ents;
    int up_z;
} mstate;

static int find_or_add_source(mstate *m, const char *resolved)
{
    for (uint32_t i = 0; i < m->n_srcs; i++)
        if (!strcmp(m->srcs[i].path, resolved)) return (int)i;
    source *ns = realloc(m->srcs, (m->n_srcs + 1) * sizeof *ns);
    if (!ns) return -1;
    m->srcs = ns;
    memset(&ns[m->n_srcs], 0, sizeof *ns);
    ns[m->n_srcs].path = xstrdup(resolved);
    ns[m->n_srcs].kind = source_kind(resolved);
    return (int)m->n_srcs++;
}

/* Pass 1 for one structure/object entry. */
static void check_entry(mstate *m, const cJSON *j, int is_object, int index)
{
    entry e;
    memset(&e, 0, sizeof e);
    e.is_object = is_object;
    e.index = index;
    e.src = -1;
    const char *arr = is_object ? "objects" : "structure";
    snprintf(e.what, sizeof e.what, "%s[%d]", arr, index);
    if (!cJSON_IsObject(j)) { merr(&m->c, "%s: must be an object", e.what); return; }
    int errs = m->c.n_err;
    if (is_object) {
        e.id = opt_string(&m->c, j, "id", e.what, 1);
        if (e.id) snprintf(e.what, sizeof e.what, "%s[%d] (\"%s\")", arr, index, e.id);
        static const char *const known[] = {"id", "mesh", "class", "text", "node", "transform", "front", NULL};
        warn_unknown_keys(&m->c, j, e.what, known);
    } else {
        e.name = opt_string(&m->c, j, "name", e.what, 0);
        if (e.name) snprintf(e.what, sizeof e.what, "%s[%d] (\"%s\")", arr, index, e.name);
        static const char *const known[] = {"name", "mesh", "class", "node", "group", "transform", NULL};
        warn_unknown_keys(&m->c, j, e.what, known);
        e.group = opt_string(&m->c, j, "group", e.what, 0);
        if (e.group && !e.group[0]) merr(&m->c, "%s: \"group\" is empty", e.what);
    }
    const char *mesh = opt_string(&m->c, j, "mesh", e.what, 1);
    e.cls = opt_string(&m->c, j, "class", e.what, 1);
    e.node = opt_string(&m->c, j, "node", e.what, 0);
    if (e.node && !e.node[0]) merr(&m->c, "%s: \"node\" is empty", e.what);
    if (is_object) e.text = opt_string(&m->c, j, "text", e.what, 0);
    if (!is_object && e.cls && t2s_structure_class_parse(e.cls, &e.scls))
        merr(&m->c, "%s: unknown class '%s' for structure (expected wall, floor or ceiling)", e.what, e.cls);

    char what_full[MSG_MAX];
    snprintf(what_full, sizeof what_full, "%s", e.what);
    if (t2s_scene_parse_transform(cJSON_GetObjectItemCaseSensitive(j, "transform"), what_full, e.transform) != T2S_OK)
        merr(&m->c, "%s", t2s_last_error());

    float f0[3] = {0, m->up_z ? -1.0f : 0.0f, m->up_z ? 0.0f : 1.0f};
    memcpy(e.front, f0, sizeof f0);
    const cJSON *jf = is_object ? cJSON_GetObjectItemCaseSensitive(j, "front") : NULL;
    if (jf) {
        const char *p = read_numbers(jf, 3, e.front);
        if (p) merr(&m->c, "%s: front %s", e.what, p);
        else if (e.front[0] == 0 && e.front[1] == 0 && e.front[2] == 0)
            merr(&m->c, "%s: front must not be the zero vector", e.what);
    }

    if (mesh) {
        char resolved[PATH_MAX_T2S];
        t2s_path_join(resolved, sizeof resolved, m->dir, mesh);
        FILE *f = fopen(resolved, "rb");
        if (!f) {
            merr(&m->c, "%s: mesh '%s': cannot open: %s", e.what, mesh, strerror(errno));
        } else {
            fclose(f);
            e.src = find_or_add_source(m, resolved);
            e.mesh_rel = xstrdup(mesh);
            if (e.node && source_kind(resolved) == SRC_PLAIN)
                merr(&m->c, "%s: mesh '%s' has no named nodes or groups to select \"node\": \"%s\" from "
                     "(only glTF nodes and OBJ g/o groups can be selected)", e.what, mesh, e.node);
        }
    }
    if (m->c.n_err != errs) { free(e.mesh_rel); return; }
    entry *ne = realloc(m->ents, (m->n_ents + 1) * sizeof *ne);
    if (!ne) { merr(&m->c, "out of memory"); free(e.mesh_rel); return; }
    m->ents = ne;
    m->ents[m->n_ents++] = e;
}

static int grow_sels(selection **sels, char ***names, uint32_t n)
{
    selection *ns = realloc(*sels, (n + 1) * sizeof *ns);
    if (ns) *sels = ns;
    char **nn = realloc(*names, (n + 1) * sizeof *nn);
    if (nn) *names = nn;
    if (!ns || !nn) return -1;
    memset(&ns[n], 0, sizeof ns[n]);
    nn[n] = NULL;
    return 0;
}

/* Build the selections an entry makes: one per structure element (a structure entry with a
 * glob gives one element per matched top node/group), exactly one for an object. */
static t2s_status entry_select(mstate *m, const entry *e, selection **sels_out, uint32_t *n_out,
                               char ***sel_names_out)
{
    source *s = &m->srcs[e->src];
    *sels_out = NULL;
    *n_out = 0;
    *sel_names_out = NULL;
    t2s_status st = source_load(s);
    if (st != T2S_OK) {
        char why[MSG_MAX]; /* t2s_fail must not read the buffer it writes */
        snprintf(why, sizeof why, "%s", t2s_last_error());
        return t2s_fail(st, "%s: %s: mesh '%s': %s", m->c.mpath, e->what, e->mesh_rel, why);
    }

    int per_match = !e->is_object && e->node; /* structure globs: one element per match */
    selection *sels = NULL;
    char **names = NULL;
    uint32_t n = 0;

    if (s->kind == SRC_GLTF) {
        const t2s_gltf_scene *g = &s->gltf;
        uint8_t *match = calloc(g->n_nodes ? g->n_nodes : 1, 1);
        uint8_t *one = calloc(g->n_nodes ? g->n_nodes : 1, 1);
        if (!match || !one) { free(match); free(one); return t2s_fail(T2S_E_RUNTIME, "out of memory"); }
        uint32_t n_match = 0;
        for (uint32_t i = 0; i < g->n_nodes; i++) {
            match[i] = !e->node || fnmatch(e->node, g->nodes[i].name, 0) == 0;
            if (match[i] && e->node) {
                /* top-most matches only: a matched node's subtree is already selected */
                int p = g->nodes[i].parent;
                int covered = p >= 0 && gltf_under(g, (uint32_t)p, match);
                if (covered) match[i] = 0;
                else n_match++;
            }
        }
        if (e->node && n_match == 0) {
            char **nm = malloc(sizeof(char *) * (g->n_nodes ? g->n_nodes : 1));
            char list[600] = "none";
            if (nm) {
                for (uint32_t i = 0; i < g->n_nodes; i++) nm[i] = g->nodes[i].name;
                list_names(list, sizeof list, nm, g->n_nodes);
                free(nm);
            }
            free(match);
            free(one);
            return t2s_fail(T2S_E_INPUT, "%s: %s: node '%s' matches no node in '%s' (nodes: %s)", m->c.mpath, e->what,
                            e->node, e->mesh_rel, list);
        }
        if (per_match) {
            for (uint32_t i = 0; i < g->n_nodes; i++) {
                if (!match[i]) continue;
                if (grow_sels(&sels, &names, n)) { st = t2s_fail(T2S_E_RUNTIME, "out of memory"); break; }
                memset(one, 0, g->n_nodes);
                one[i] = 1;
                st = gltf_select_subtree(g, one, &sels[n]);
                names[n] = xstrdup(g->nodes[i].name);
                n++;
                if (st != T2S_OK) break;
                if (sels[n - 1].mesh.nf == 0) {
                    st = t2s_fail(T2S_E_INPUT, "%s: %s: node '%s' in '%s' has no triangles", m->c.mpath, e->what,
                                  g->nodes[i].name, e->mesh_rel);
                    break;
                }
            }
        } else if (grow_sels(&sels, &names, n)) {
            st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        } else {
            if (!e->node) {
                st = t2s_gltf_merge(g, &sels[0].mesh);
                if (st == T2S_OK) {
                    uint32_t *all = malloc(sizeof(uint32_t) * (g->n_nodes ? g->n_nodes : 1));
                    if (!all) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
                    else {
                        for (uint32_t i = 0; i < g->n_nodes; i++) all[i] = i;
                        if (gltf_part_names(g, all, g->n_nodes, &sels[0])) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
                        free(all);
                    }
                }
            } else {
                st = gltf_select_subtree(g, match, &sels[0]);
            }
            n = 1;
            if (st == T2S_OK && sels[0].mesh.nf == 0)
                st = t2s_fail(T2S_E_INPUT, "%s: %s: the nodes selected from '%s' have no triangles", m->c.mpath,
                              e->what, e->mesh_rel);
        }
        free(match);
        free(one);
        if (st != T2S_OK) goto fail;
    } else {
        uint32_t ng = s->kind == SRC_OBJ ? s->n_groups : 1;
        if (s->kind != SRC_OBJ && s->mesh.face_group) /* keep whatever grouping the loader made */
            for (uint32_t f = 0; f < s->mesh.nf; f++)
                if (s->mesh.face_group[f] + 1 > ng) ng = s->mesh.face_group[f] + 1;
        uint8_t *keep = calloc(ng ? ng : 1, 1);
        if (!keep) return t2s_fail(T2S_E_RUNTIME, "out of memory");
        uint32_t n_match = 0;
        for (uint32_t k = 0; k < ng; k++) {
            const char *gn = s->kind == SRC_OBJ ? s->group_names[k] : "";
            if (s->kind != SRC_OBJ && e->node) { keep[k] = 0; continue; }
            keep[k] = !e->node || fnmatch(e->node, gn, 0) == 0;
            n_match += keep[k];
        }
        if (e->node && n_match == 0) {
            char list[600];
            list_names(list, sizeof list, s->group_names, s->n_groups);
            free(keep);
            return t2s_fail(T2S_E_INPUT, "%s: %s: node '%s' matches no group in '%s' (groups: %s)", m->c.mpath, e->what,
                            e->node, e->mesh_rel, list);
        }
        if (per_match) {
            /* Groups with the same name (a name used by several g lines) form one element. */
            uint8_t *done = calloc(ng ? ng : 1, 1), *one = calloc(ng ? ng : 1, 1);
            if (!done || !one) { free(done); free(one); free(keep); st = t2s_fail(T2S_E_RUNTIME, "out of memory"); goto fail; }
            for (uint32_t k = 0; k < ng && st == T2S_OK; k++) {
                if (!keep[k] || done[k]) continue;
                memset(one, 0, ng);
                for (uint32_t q = k; q < ng; q++)
                    if (keep[q] && !strcmp(s->group_names[q], s->group_names[k])) one[q] = done[q] = 1;
                selection *ns_ = realloc(sels, (n + 1) * sizeof *ns_);
                char **nn_ = realloc(names, (n + 1) * sizeof *nn_);
                if (ns_) sels = ns_;
                if (nn_) names = nn_;
                if (!ns_ || !nn_) { st = t2s_fail(T2S_E_RUNTIME, "out of memory"); break; }
                memset(&sels[n], 0, sizeof sels[n]);
                names[n] = xstrdup(s->group_names[k]);
                st = mesh_subset_groups(&s->mesh, one, ng, &sels[n].mesh);
                n++;
                if (st == T2S_OK && push_name(&sels[n - 1], s->group_names[k])) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
            }
            free(done);
            free(one);
        } else {
            selection *ns_ = realloc(sels, sizeof *ns_);
            char **nn_ = realloc(names, sizeof *nn_);
            if (ns_) sels = ns_;
            if (nn_) names = nn_;
            if (!ns_ || !nn_) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
            else {
                memset(&sels[0], 0, sizeof sels[0]);
                names[0] = NULL;
                n = 1;
                st = mesh_subset_groups(&s->mesh, keep, ng, &sels[0].mesh);
                for (uint32_t k = 0; k < ng && st == T2S_OK; k++) {
                    if (!keep[k]) continue;
                    char b[32];
                    const char *nm = s->kind == SRC_OBJ ? s->group_names[k] : NULL;
                    if (!nm || !nm[0]) { snprintf(b, sizeof b, "part%u", sels[0].n_names); nm = b; }
                    if (push_name(&sels[0], nm)) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
                }
            }
        }
        free(keep);
        if (st != T2S_OK) goto fail;
    }
    *sels_out = sels;
    *n_out = n;
    *sel_names_out = names;
    return T2S_OK;
fail:
    for (uint32_t i = 0; i < n; i++) { selection_free(&sels[i]); free(names[i]); }
    free(sels);
    free(names);
    return st;
}

/* Give a merged mesh one face_group per part and make sure the part list covers it. */
static t2s_status finish_parts(selection *sel)
{
    t2s_mesh *mm = &sel->mesh;
    if (!mm->face_group) {
        mm->face_group = calloc(mm->nf ? mm->nf : 1, sizeof(uint32_t));
        if (!mm->face_group) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    }
    uint32_t ng = 0;
    for (uint32_t f = 0; f < mm->nf; f++)
        if (mm->face_group[f] + 1 > ng) ng = mm->face_group[f] + 1;
    while (sel->n_names < ng) {
        char b[32];
        snprintf(b, sizeof b, "part%u", sel->n_names);
        if (push_name(sel, b)) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    }
    return T2S_OK;
}

static t2s_status manifest_build(mstate *m, const t2s_scene_opts *opts, t2s_scene *out)
{
    mat4 U;
    up_matrix(m->up_z, U);
    uint32_t n_obj = 0;
    for (uint32_t i = 0; i < m->n_ents; i++) n_obj += m->ents[i].is_object;
    out->objects = calloc(n_obj ? n_obj : 1, sizeof *out->objects);
    if (!out->objects) return t2s_fail(T2S_E_RUNTIME, "out of memory");
    for (uint32_t i = 0; i < m->n_ents; i++) {
        const entry *e = &m->ents[i];
        selection *sels;
        char **names;
        uint32_t n;
        T2S_TRY(entry_select(m, e, &sels, &n, &names));
        mat4 M, T;
        memcpy(T, e->transform, sizeof T);
        glm_mat4_mul(U, T, M);
        t2s_status st = T2S_OK;
        if (e->is_object) {
            t2s_scene_object *o = &out->objects[out->n_objects++];
            st = finish_parts(&sels[0]);
            o->id = xstrdup(e->id);
            o->cls = xstrdup(e->cls);
            o->text = e->text && e->text[0] ? xstrdup(e->text) : NULL;
            o->source = xstrdup(m->srcs[e->src].path);
            o->mesh = sels[0].mesh;
            memset(&sels[0].mesh, 0, sizeof sels[0].mesh);
            o->n_parts = sels[0].n_names;
            o->part_names = sels[0].names;
            sels[0].names = NULL;
            sels[0].n_names = 0;
            mesh_apply(&o->mesh, M);
            front_apply(e->front, M, o->front);
            memcpy(o->transform, M, sizeof M);
            if (!o->id || !o->cls || !o->source) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        } else {
            t2s_scene_structure *ns = realloc(out->structure, (out->n_structure + n) * sizeof *ns);
            if (!ns) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
            else {
                out->structure = ns;
                for (uint32_t k = 0; k < n; k++) {
                    t2s_scene_structure *el = &out->structure[out->n_structure++];
                    memset(el, 0, sizeof *el);
                    char nb[600];
                    if (e->name && n == 1) snprintf(nb, sizeof nb, "%s", e->name);
                    else if (e->name) snprintf(nb, sizeof nb, "%s/%s", e->name, names[k] ? names[k] : "");
                    else if (names[k] && names[k][0]) snprintf(nb, sizeof nb, "%s", names[k]);
                    else {
                        char *stem = file_stem(m->srcs[e->src].path);
                        snprintf(nb, sizeof nb, "%s", stem ? stem : "structure");
                        free(stem);
                    }
                    el->name = xstrdup(nb);
                    el->cls = e->scls;
                    el->group = e->group ? xstrdup(e->group) : NULL;
                    el->source = xstrdup(m->srcs[e->src].path);
                    el->mesh = sels[k].mesh;
                    memset(&sels[k].mesh, 0, sizeof sels[k].mesh);
                    mesh_apply(&el->mesh, M);
                }
            }
        }
        for (uint32_t k = 0; k < n; k++) { selection_free(&sels[k]); free(names[k]); }
        free(sels);
        free(names);
        if (st != T2S_OK) return st;
    }
    (void)opts;
    return T2S_OK;
}

t2s_status t2s_scene_load_manifest(const char *path, const t2s_scene_opts *opts, t2s_scene *out)
{
    memset(out, 0, sizeof *out);
    char *text;
    size_t size;
    T2S_TRY(t2s_read_file(path, &text, &size));
    const char *err_at = NULL;
    cJSON *root = cJSON_ParseWithOpts(text, &err_at, 1);
    if (!root) {
        /* line number of the parse error */
        int line = 1;
        size_t off = err_at && err_at >= text ? (size_t)(err_at - text) : 0;
        for (size_t i = 0; i < off && i < size; i++) line += text[i] == '\n';
        free(text);
        return t2s_fail(T2S_E_INPUT, "%s: invalid JSON near line %d", path, line);
    }
    free(text);

    mstate m;
    memset(&m, 0, sizeof m);
    m.c.mpath = path;
    t2s_path_dirname(m.dir, sizeof m.dir, path);
    t2s_status st = T2S_OK;
    const char *name = NULL, *scene_text = NULL;

    if (!cJSON_IsObject(root)) {
        merr(&m.c, "the manifest must be a JSON object");
        goto done;
    }
    static const char *const known[] = {"name", "scene_text", "up", "structure", "objects", NULL};
    warn_unknown_keys(&m.c, root, "manifest", known);
    name = opt_string(&m.c, root, "name", "manifest", 0);
    scene_text = opt_string(&m.c, root, "scene_text", "manifest", 0);
    const char *up = opt_string(&m.c, root, "up", "manifest", 0);
    if (up) {
        if (!strcmp(up, "+y") || !strcmp(up, "y")) m.up_z = 0;
        else if (!strcmp(up, "+z") || !strcmp(up, "z")) m.up_z = 1;
        else merr(&m.c, "\"up\" must be \"+y\" or \"+z\", not \"%s\"", up);
    }
    const cJSON *js = cJSON_GetObjectItemCaseSensitive(root, "structure");
    const cJSON *jo = cJSON_GetObjectItemCaseSensitive(root, "objects");
    if (js && !cJSON_IsArray(js)) merr(&m.c, "\"structure\" must be an array");
    if (jo && !cJSON_IsArray(jo)) merr(&m.c, "\"objects\" must be an array");
    int n_s = cJSON_IsArray(js) ? cJSON_GetArraySize(js) : 0;
    int n_o = cJSON_IsArray(jo) ? cJSON_GetArraySize(jo) : 0;
    if (n_s + n_o == 0 && m.c.n_err == 0) merr(&m.c, "the scene has no structure and no objects");
    for (int i = 0; i < n_s; i++) check_entry(&m, cJSON_GetArrayItem(js, i), 0, i);
    for (int i = 0; i < n_o; i++) check_entry(&m, cJSON_GetArrayItem(jo, i), 1, i);
    /* duplicate object ids */
    for (uint32_t i = 0; i < m.n_ents; i++) {
        if (!m.ents[i].is_object) continue;
        for (uint32_t j = 0; j < i; j++)
            if (m.ents[j].is_object && !strcmp(m.ents[i].id, m.ents[j].id)) {
                merr(&m.c, "%s: duplicate object id \"%s\" (first used by objects[%d])", m.ents[i].what, m.ents[i].id,
                     m.ents[j].index);
                break;
            }
    }

done:
    if (m.c.n_err) {
        if (m.c.n_err > 1) st = t2s_fail(T2S_E_INPUT, "%s (and %d more problems, listed above)", m.c.first, m.c.n_err - 1);
        else st = t2s_fail(T2S_E_INPUT, "%s", m.c.first);
    } else {
        out->path = xstrdup(path);
        out->name = name && name[0] ? xstrdup(name) : file_stem(path);
        const char *stx = opts && opts->scene_text ? opts->scene_text : (scene_text && scene_text[0] ? scene_text : "a bedroom");
        out->scene_text = xstrdup(stx);
        out->up_z = m.up_z;
        if (!out->path || !out->name || !out->scene_text) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        else st = manifest_build(&m, opts, out);
    }
    for (uint32_t i = 0; i < m.n_srcs; i++) source_free(&m.srcs[i]);
    free(m.srcs);
    for (uint32_t i = 0; i < m.n_ents; i++) free(m.ents[i].mesh_rel);
    free(m.ents);
    cJSON_Delete(root);
    if (st != T2S_OK) t2s_scene_free(out);
    return st;
}

/* ------------------------------------------------------------------------------------------ */
/* labeled glTF                                                                                */

/* "Nightstand.001" → "nightstand", "Desk_Chair-2" → "desk chair". Returns 0 when nothing is left. */
static int label_from_name(const char *name, char *out, size_t size)
{
    size_t n = strlen(name);
    if (n >= size) n = size - 1;
    memcpy(out, name, n);
    out[n] = 0;
    for (;;) { /* strip trailing numeric suffixes and separators */
        size_t k = strlen(out);
        size_t j = k;
        while (j > 0 && isdigit((unsigned char)out[j - 1])) j--;
        if (j < k && j > 0 && strchr("._- ", out[j - 1])) { out[j - 1] = 0; continue; }
        if (k > 0 && strchr("._- ", out[k - 1])) { out[k - 1] = 0; continue; }
        break;
    }
    size_t w = 0;
    for (size_t i = 0; out[i]; i++) {
        char ch = out[i];
        if (ch == '_' || ch == '-' || ch == '.' || ch == ' ') {
            if (w > 0 && out[w - 1] != ' ') out[w++] = ' ';
        } else {
            out[w++] = (char)tolower((unsigned char)ch);
        }
    }
    while (w > 0 && out[w - 1] == ' ') w--;
    out[w] = 0;
    return w > 0;
}

/* "wall", "walls", "wall b", "wall north", "floor 2" are structure; "floor lamp", "wall shelf"
 * are objects: words after the first must look like an index or a side. */
static int structure_from_label(const char *label, t2s_structure_class *c)
{
    static const struct { const char *p; t2s_structure_class c; } pre[] = {
        {"wall", T2S_STRUCT_WALL}, {"floor", T2S_STRUCT_FLOOR}, {"ceiling", T2S_STRUCT_CEILING}};
    static const char *const sides[] = {"north", "south", "east", "west", "left", "right", "front", "back",
                                        "top", "bottom", "main", "side", "n", "s", "e", "w", NULL};
    for (int i = 0; i < 3; i++) {
        size_t n = strlen(pre[i].p);
        if (strncmp(label, pre[i].p, n)) continue;
        const char *r = label + n;
        if (*r == 's') r++;
        if (*r && *r != ' ') continue;
        while (*r == ' ') {
            r++;
            const char *w = r;
            while (*r && *r != ' ') r++;
            size_t wl = (size_t)(r - w);
            int ok = wl == 1; /* "wall b" */
            if (wl > 1) {
                ok = 0;
                for (const char *const *sd = sides; *sd; sd++) ok |= strlen(*sd) == wl && !strncmp(*sd, w, wl);
                int digits = 1;
                for (size_t k = 0; k < wl; k++) digits &= isdigit((unsigned char)w[k]) != 0;
                ok |= digits;
            }
            if (!ok) return 0;
        }
        *c = pre[i].c;
        return 1;
    }
    return 0;
}

enum { LBL_NONE = 0, LBL_OBJECT, LBL_STRUCT };

t2s_status t2s_scene_load_labeled_gltf(const char *path, const t2s_scene_opts *opts, t2s_scene *out)
{
    memset(out, 0, sizeof *out);
    t2s_gltf_scene g;
    T2S_TRY(t2s_gltf_load(path, &g));
    uint32_t nn = g.n_nodes;
    int *kind = calloc(nn ? nn : 1, sizeof(int));
    int *owner = calloc(nn ? nn : 1, sizeof(int));
    uint8_t *has_mesh_below = calloc(nn ? nn : 1, 1);
    uint8_t *has_label_below = calloc(nn ? nn : 1, 1);
    char (*labels)[256] = calloc(nn ? nn : 1, 256);
    t2s_structure_class *scls = calloc(nn ? nn : 1, sizeof *scls);
    uint32_t *list = calloc(nn ? nn : 1, sizeof(uint32_t));
    t2s_status st = T2S_OK;
    if (!kind || !owner || !has_mesh_below || !has_label_below || !labels || !scls || !list) {
        st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        goto done;
    }
    uint32_t n_mesh_nodes = 0;
    for (uint32_t i = 0; i < nn; i++) {
        const t2s_gltf_node *nd = &g.nodes[i];
        n_mesh_nodes += nd->n_prims > 0;
        if (nd->t2s_class && nd->t2s_structure) {
            st = t2s_fail(T2S_E_INPUT, "%s: node '%s' has both t2s_class and t2s_structure in its extras", path, nd->name);
            goto done;
        }
        if (nd->t2s_structure) {
            if (t2s_structure_class_parse(nd->t2s_structure, &scls[i])) {
                st = t2s_fail(T2S_E_INPUT, "%s: node '%s': unknown t2s_structure '%s' (expected wall, floor or ceiling)",
                              path, nd->name, nd->t2s_structure);
                goto done;
            }
            kind[i] = LBL_STRUCT;
        } else if (nd->t2s_class) {
            if (!nd->t2s_class[0]) {
                st = t2s_fail(T2S_E_INPUT, "%s: node '%s': t2s_class is empty", path, nd->name);
                goto done;
            }
            kind[i] = LBL_OBJECT;
            snprintf(labels[i], 256, "%s", nd->t2s_class);
        }
    }
    /* parents come before children: one forward pass for owners, one backward for "below" */
    for (uint32_t i = 0; i < nn; i++) {
        int p = g.nodes[i].parent;
        owner[i] = kind[i] ? (int)i : (p >= 0 ? owner[p] : -1);
    }
    for (uint32_t i = nn; i-- > 0;) {
        if (g.nodes[i].n_prims) has_mesh_below[i] = 1;
        if (kind[i]) has_label_below[i] = 1;
        int p = g.nodes[i].parent;
        if (p >= 0) {
            has_mesh_below[p] |= has_mesh_below[i];
            has_label_below[p] |= has_label_below[i];
        }
    }
    /* unlabeled mesh nodes */
    uint32_t n_unlabeled = 0;
    char skipped[600] = "";
    size_t sw = 0;
    for (uint32_t i = 0; i < nn; i++) {
        if (owner[i] >= 0 || !g.nodes[i].n_prims) continue;
        if (n_unlabeled < 8 && sw < sizeof skipped)
            sw += (size_t)snprintf(skipped + sw, sizeof skipped - sw, "%s'%s'", n_unlabeled ? ", " : "", g.nodes[i].name);
        n_unlabeled++;
    }
    if (n_unlabeled && opts && opts->label_from_names) {
        /* Entities: maximal unlabeled subtrees with meshes; a node without primitives whose
         * subtree holds every mesh node of the file is a wrapper (e.g. a "Scene" root) and is
         * looked through. */
        for (uint32_t i = 0; i < nn; i++) {
            if (owner[i] >= 0 || has_label_below[i] || !has_mesh_below[i]) continue;
            int p = g.nodes[i].parent;
            if (p < 0 || has_label_below[p]) kind[i] = -1; /* root of a maximal unlabeled subtree */
        }
        /* resolve wrappers: a candidate without prims covering all mesh nodes → its children */
        for (uint32_t i = 0; i < nn; i++) {
            if (kind[i] != -1) continue;
            uint32_t below = 0;
            for (uint32_t j = i; j < nn; j++) {
                if (!g.nodes[j].n_prims) continue;
                int a = (int)j;
                while (a >= 0 && a != (int)i) a = g.nodes[a].parent;
                below += a == (int)i;
            }
            if (!g.nodes[i].n_prims && below == n_mesh_nodes && n_mesh_nodes > 1) {
                kind[i] = 0;
                for (uint32_t j = i + 1; j < nn; j++)
                    if (g.nodes[j].parent == (int)i && has_mesh_below[j]) kind[j] = -1;
            }
        }
        for (uint32_t i = 0; i < nn; i++) {
            if (kind[i] != -1) continue;
            char lb[256];
            if (!label_from_name(g.nodes[i].name, lb, sizeof lb)) {
                T2S_WARN("%s: node %u has no name to label it from; skipped", path, g.nodes[i].gltf_index);
                kind[i] = 0;
                continue;
            }
            if (structure_from_label(lb, &scls[i])) kind[i] = LBL_STRUCT;
            else { kind[i] = LBL_OBJECT; snprintf(labels[i], 256, "%s", lb); }
            T2S_INFO("%s: node '%s' labeled from its name as %s '%s'", path, g.nodes[i].name,
                     kind[i] == LBL_STRUCT ? "structure" : "object",
                     kind[i] == LBL_STRUCT ? t2s_structure_class_name(scls[i]) : labels[i]);
        }
        for (uint32_t i = 0; i < nn; i++) {
            int p = g.nodes[i].parent;
            owner[i] = kind[i] ? (int)i : (p >= 0 ? owner[p] : -1);
        }
        uint32_t left = 0;
        for (uint32_t i = 0; i < nn; i++) left += owner[i] < 0 && g.nodes[i].n_prims;
        if (left) T2S_WARN("%s: %u mesh nodes could not be labeled from their names; skipped", path, left);
    } else if (n_unlabeled) {
        T2S_WARN("%s: %u unlabeled mesh node%s skipped (no t2s_class/t2s_structure in extras; "
                 "label_from_names labels them from their names): %s%s", path, n_unlabeled,
                 n_unlabeled == 1 ? "" : "s", skipped, n_unlabeled > 8 ? ", ..." : "");
    }

    uint32_t n_obj = 0, n_str = 0;
    for (uint32_t i = 0; i < nn; i++) {
        n_obj += kind[i] == LBL_OBJECT;
        n_str += kind[i] == LBL_STRUCT;
    }
    if (n_obj + n_str == 0) {
        st = t2s_fail(T2S_E_INPUT, "%s: no node is labeled (extras t2s_class / t2s_structure)%s", path,
                      opts && opts->label_from_names ? " and none could be labeled from its name" : "");
        goto done;
    }
    out->objects = calloc(n_obj ? n_obj : 1, sizeof *out->objects);
    out->structure = calloc(n_str ? n_str : 1, sizeof *out->structure);
    out->path = xstrdup(path);
    out->name = file_stem(path);
    out->scene_text = xstrdup(opts && opts->scene_text ? opts->scene_text : "a bedroom");
    if (!out->objects || !out->structure || !out->path || !out->name || !out->scene_text) {
        st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        goto done;
    }
    for (uint32_t i = 0; i < nn && st == T2S_OK; i++) {
        if (kind[i] != LBL_OBJECT && kind[i] != LBL_STRUCT) continue;
        const t2s_gltf_node *nd = &g.nodes[i];
        uint32_t n = 0;
        for (uint32_t j = 0; j < nn; j++)
            if (owner[j] == (int)i) list[n++] = j;
        selection sel;
        memset(&sel, 0, sizeof sel);
        st = t2s_gltf_merge_nodes(&g, list, n, &sel.mesh);
        if (st == T2S_OK && sel.mesh.nf == 0) {
            T2S_WARN("%s: labeled node '%s' has no triangles; skipped", path, nd->name);
            selection_free(&sel);
            continue;
        }
        if (st == T2S_OK && gltf_part_names(&g, list, n, &sel)) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        if (st == T2S_OK) st = finish_parts(&sel);
        if (st != T2S_OK) { selection_free(&sel); break; }
        if (kind[i] == LBL_STRUCT) {
            t2s_scene_structure *el = &out->structure[out->n_structure++];
            char nb[64];
            snprintf(nb, sizeof nb, "%s%u", t2s_structure_class_name(scls[i]), out->n_structure - 1);
            el->name = xstrdup(nd->name[0] ? nd->name : nb);
            el->cls = scls[i];
            el->source = xstrdup(path);
            el->mesh = sel.mesh;
            memset(&sel.mesh, 0, sizeof sel.mesh);
        } else {
            char id[300];
            snprintf(id, sizeof id, "%s", nd->name[0] ? nd->name : labels[i]);
            if (t2s_scene_find_object(out, id) >= 0) {
                /* duplicate node names are legal in glTF; ids must be unique */
                char base[300];
                snprintf(base, sizeof base, "%s", id);
                for (int k = 2; t2s_scene_find_object(out, id) >= 0; k++) snprintf(id, sizeof id, "%.280s.%d", base, k);
                T2S_WARN("%s: node name '%s' is used more than once; object id '%s'", path, base, id);
            }
            t2s_scene_object *o = &out->objects[out->n_objects++];
            o->id = xstrdup(id);
            o->cls = xstrdup(labels[i]);
            o->text = nd->t2s_text && nd->t2s_text[0] ? xstrdup(nd->t2s_text) : NULL;
            o->source = xstrdup(path);
            o->mesh = sel.mesh;
            memset(&sel.mesh, 0, sizeof sel.mesh);
            o->part_names = sel.names;
            o->n_parts = sel.n_names;
            sel.names = NULL;
            sel.n_names = 0;
            float f0[3] = {0, 0, 1};
            mat4 W;
            memcpy(W, nd->world, sizeof W);
            front_apply(f0, W, o->front);
            memcpy(o->transform, nd->world, sizeof o->transform);
            if (!o->id || !o->cls || !o->source) st = t2s_fail(T2S_E_RUNTIME, "out of memory");
        }
        selection_free(&sel);
    }
done:
    free(kind);
    free(owner);
    free(has_mesh_below);
    free(has_label_below);
    free(labels);
    free(scls);
    free(list);
    t2s_gltf_free(&g);
    if (st != T2S_OK) t2s_scene_free(out);
    return st;
}

t2s_status t2s_scene_load(const char *path, const t2s_scene_opts *opts, t2s_scene *out)
{
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "glb") || !strcmp(ext, "gltf")) return t2s_scene_load_labeled_gltf(path, opts, out);
    if (!strcmp(ext, "json")) return t2s_scene_load_manifest(path, opts, out);
    memset(out, 0, sizeof *out);
    return t2s_fail(T2S_E_INPUT, "%s: not a scene (expected a .json manifest or a labeled .glb/.gltf)", path);
}

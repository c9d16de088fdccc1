/* The JSON scene manifest (cJSON). See scene.h and docs/scene-format.md.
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
#include "core/str.h"
#include "io/gltf.h"
#include "io/obj.h"
#include "io/scene_internal.h"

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
    char *path = t2s_strdup(resolved);
    source *ns = path ? realloc(m->srcs, (m->n_srcs + 1) * sizeof *ns) : NULL;
    if (!ns) { free(path); return -1; }
    m->srcs = ns;
    memset(&ns[m->n_srcs], 0, sizeof *ns);
    ns[m->n_srcs].path = path;
    ns[m->n_srcs].kind = scene_source_kind(resolved);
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
        const char *p = scene_read_numbers(jf, 3, e.front);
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
            e.mesh_rel = t2s_strdup(mesh);
            if (e.src < 0 || !e.mesh_rel) merr(&m->c, "%s: out of memory", e.what);
            if (e.node && scene_source_kind(resolved) == SRC_PLAIN)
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
    t2s_status st = scene_source_load(s);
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
        if (!match || !one) { free(match); free(one); return T2S_NOMEM("allocation"); }
        uint32_t n_match = 0;
        for (uint32_t i = 0; i < g->n_nodes; i++) {
            match[i] = !e->node || fnmatch(e->node, g->nodes[i].name, 0) == 0;
            if (match[i] && e->node) {
                /* top-most matches only: a matched node's subtree is already selected */
                int p = g->nodes[i].parent;
                int covered = p >= 0 && scene_gltf_under(g, (uint32_t)p, match);
                if (covered) match[i] = 0;
                else n_match++;
            }
        }
        if (e->node && n_match == 0) {
            char **nm = malloc(sizeof(char *) * (g->n_nodes ? g->n_nodes : 1));
            char list[600] = "none";
            if (nm) {
                for (uint32_t i = 0; i < g->n_nodes; i++) nm[i] = g->nodes[i].name;
                scene_list_names(list, sizeof list, nm, g->n_nodes);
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
                if (grow_sels(&sels, &names, n)) { st = T2S_NOMEM("allocation"); break; }
                memset(one, 0, g->n_nodes);
                one[i] = 1;
                st = scene_gltf_select_subtree(g, one, &sels[n]);
                names[n] = t2s_strdup(g->nodes[i].name);
                n++;
                if (st != T2S_OK) break;
                if (sels[n - 1].mesh.nf == 0) {
                    st = t2s_fail(T2S_E_INPUT, "%s: %s: node '%s' in '%s' has no triangles", m->c.mpath, e->what,
                                  g->nodes[i].name, e->mesh_rel);
                    break;
                }
            }
        } else if (grow_sels(&sels, &names, n)) {
            st = T2S_NOMEM("allocation");
        } else {
            if (!e->node) {
                st = t2s_gltf_merge(g, &sels[0].mesh);
                if (st == T2S_OK) {
                    uint32_t *all = malloc(sizeof(uint32_t) * (g->n_nodes ? g->n_nodes : 1));
                    if (!all) st = T2S_NOMEM("allocation");
                    else {
                        for (uint32_t i = 0; i < g->n_nodes; i++) all[i] = i;
                        if (scene_gltf_part_names(g, all, g->n_nodes, &sels[0])) st = T2S_NOMEM("allocation");
                        free(all);
                    }
                }
            } else {
                st = scene_gltf_select_subtree(g, match, &sels[0]);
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
        if (!keep) return T2S_NOMEM("allocation");
        uint32_t n_match = 0;
        for (uint32_t k = 0; k < ng; k++) {
            const char *gn = s->kind == SRC_OBJ ? s->group_names[k] : "";
            if (s->kind != SRC_OBJ && e->node) { keep[k] = 0; continue; }
            keep[k] = !e->node || fnmatch(e->node, gn, 0) == 0;
            n_match += keep[k];
        }
        if (e->node && n_match == 0) {
            char list[600];
            scene_list_names(list, sizeof list, s->group_names, s->n_groups);
            free(keep);
            return t2s_fail(T2S_E_INPUT, "%s: %s: node '%s' matches no group in '%s' (groups: %s)", m->c.mpath, e->what,
                            e->node, e->mesh_rel, list);
        }
        if (per_match) {
            /* Groups with the same name (a name used by several g lines) form one element. */
            uint8_t *done = calloc(ng ? ng : 1, 1), *one = calloc(ng ? ng : 1, 1);
            if (!done || !one) { free(done); free(one); free(keep); st = T2S_NOMEM("allocation"); goto fail; }
            for (uint32_t k = 0; k < ng && st == T2S_OK; k++) {
                if (!keep[k] || done[k]) continue;
                memset(one, 0, ng);
                for (uint32_t q = k; q < ng; q++)
                    if (keep[q] && !strcmp(s->group_names[q], s->group_names[k])) one[q] = done[q] = 1;
                selection *ns_ = realloc(sels, (n + 1) * sizeof *ns_);
                char **nn_ = realloc(names, (n + 1) * sizeof *nn_);
                if (ns_) sels = ns_;
                if (nn_) names = nn_;
                if (!ns_ || !nn_) { st = T2S_NOMEM("allocation"); break; }
                memset(&sels[n], 0, sizeof sels[n]);
                names[n] = t2s_strdup(s->group_names[k]);
                st = scene_mesh_subset_groups(&s->mesh, one, ng, &sels[n].mesh);
                n++;
                if (st == T2S_OK && scene_push_name(&sels[n - 1], s->group_names[k])) st = T2S_NOMEM("allocation");
            }
            free(done);
            free(one);
        } else {
            selection *ns_ = realloc(sels, sizeof *ns_);
            char **nn_ = realloc(names, sizeof *nn_);
            if (ns_) sels = ns_;
            if (nn_) names = nn_;
            if (!ns_ || !nn_) st = T2S_NOMEM("allocation");
            else {
                memset(&sels[0], 0, sizeof sels[0]);
                names[0] = NULL;
                n = 1;
                st = scene_mesh_subset_groups(&s->mesh, keep, ng, &sels[0].mesh);
                for (uint32_t k = 0; k < ng && st == T2S_OK; k++) {
                    if (!keep[k]) continue;
                    char b[32];
                    const char *nm = s->kind == SRC_OBJ ? s->group_names[k] : NULL;
                    if (!nm || !nm[0]) { snprintf(b, sizeof b, "part%u", sels[0].n_names); nm = b; }
                    if (scene_push_name(&sels[0], nm)) st = T2S_NOMEM("allocation");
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
    for (uint32_t i = 0; i < n; i++) { scene_selection_free(&sels[i]); free(names[i]); }
    free(sels);
    free(names);
    return st;
}

static t2s_status manifest_build(mstate *m, const t2s_scene_opts *opts, t2s_scene *out)
{
    mat4 U;
    scene_up_matrix(m->up_z, U);
    uint32_t n_obj = 0;
    for (uint32_t i = 0; i < m->n_ents; i++) n_obj += m->ents[i].is_object;
    out->objects = calloc(n_obj ? n_obj : 1, sizeof *out->objects);
    if (!out->objects) return T2S_NOMEM("allocation");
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
            st = scene_finish_parts(&sels[0]);
            o->id = t2s_strdup(e->id);
            o->cls = t2s_strdup(e->cls);
            o->text = e->text && e->text[0] ? t2s_strdup(e->text) : NULL;
            o->source = t2s_strdup(m->srcs[e->src].path);
            o->mesh = sels[0].mesh;
            memset(&sels[0].mesh, 0, sizeof sels[0].mesh);
            o->n_parts = sels[0].n_names;
            o->part_names = sels[0].names;
            o->part_materials = sels[0].materials;
            sels[0].names = NULL;
            sels[0].materials = NULL;
            sels[0].n_names = 0;
            scene_mesh_apply(&o->mesh, M);
            scene_front_apply(e->front, M, o->front);
            memcpy(o->transform, M, sizeof M);
            if (!o->id || !o->cls || !o->source) st = T2S_NOMEM("allocation");
        } else {
            t2s_scene_structure *ns = realloc(out->structure, (out->n_structure + n) * sizeof *ns);
            if (!ns) st = T2S_NOMEM("allocation");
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
                        char *stem = t2s_path_stem(m->srcs[e->src].path);
                        snprintf(nb, sizeof nb, "%s", stem ? stem : "structure");
                        free(stem);
                    }
                    el->name = t2s_strdup(nb);
                    el->cls = e->scls;
                    el->group = e->group ? t2s_strdup(e->group) : NULL;
                    el->source = t2s_strdup(m->srcs[e->src].path);
                    el->mesh = sels[k].mesh;
                    memset(&sels[k].mesh, 0, sizeof sels[k].mesh);
                    scene_mesh_apply(&el->mesh, M);
                }
            }
        }
        for (uint32_t k = 0; k < n; k++) { scene_selection_free(&sels[k]); free(names[k]); }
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
    const char *name = NULL, *scene_text = NULL, *room = NULL;

    if (!cJSON_IsObject(root)) {
        merr(&m.c, "the manifest must be a JSON object");
        goto done;
    }
    static const char *const known[] = {"name", "scene_text", "room", "up", "structure", "objects", NULL};
    warn_unknown_keys(&m.c, root, "manifest", known);
    name = opt_string(&m.c, root, "name", "manifest", 0);
    scene_text = opt_string(&m.c, root, "scene_text", "manifest", 0);
    room = opt_string(&m.c, root, "room", "manifest", 0);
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
        out->path = t2s_strdup(path);
        out->name = name && name[0] ? t2s_strdup(name) : t2s_path_stem(path);
        const char *stx = opts && opts->scene_text ? opts->scene_text : (scene_text && scene_text[0] ? scene_text : "a bedroom");
        out->scene_text = t2s_strdup(stx);
        out->up_z = m.up_z;
        const char *given = opts && opts->scene_text ? opts->scene_text : (scene_text && scene_text[0] ? scene_text : NULL);
        if (!out->path || !out->name || !out->scene_text || t2s_scene_resolve_room(out, room, given) != T2S_OK)
            st = T2S_NOMEM("allocation");
        else st = manifest_build(&m, opts, out);
    }
    for (uint32_t i = 0; i < m.n_srcs; i++) scene_source_free(&m.srcs[i]);
    free(m.srcs);
    for (uint32_t i = 0; i < m.n_ents; i++) free(m.ents[i].mesh_rel);
    free(m.ents);
    cJSON_Delete(root);
    if (st != T2S_OK) t2s_scene_free(out);
    return st;
}

/* Mesh sources of a scene: each file loaded once (OBJ with its group names from the loader,
 * glTF scene, or a plain mesh), and the selections made from them (groups, node subtrees). */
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
/* mesh sources: a file loaded once, with its selectable names                                 */

void scene_source_free(source *s)
{
    free(s->path);
    t2s_mesh_free(&s->mesh);
    for (uint32_t i = 0; i < s->n_groups; i++) free(s->group_names[i]);
    free(s->group_names);
    if (s->kind == SRC_GLTF) t2s_gltf_free(&s->gltf);
    memset(s, 0, sizeof *s);
}

int scene_source_kind(const char *path)
{
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "obj")) return SRC_OBJ;
    if (!strcmp(ext, "glb") || !strcmp(ext, "gltf")) return SRC_GLTF;
    return SRC_PLAIN;
}

t2s_status scene_source_load(source *s)
{
    if (s->loaded) return T2S_OK;
    if (s->kind == SRC_GLTF) {
        T2S_TRY(t2s_gltf_load(s->path, &s->gltf));
    } else if (s->kind == SRC_OBJ) {
        T2S_TRY(t2s_obj_load_groups(s->path, &s->mesh, &s->group_names, &s->n_groups));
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

void scene_selection_free(selection *s)
{
    t2s_mesh_free(&s->mesh);
    for (uint32_t i = 0; i < s->n_names; i++) free(s->names[i]), free(s->materials ? s->materials[i] : NULL);
    free(s->names);
    free(s->materials);
    memset(s, 0, sizeof *s);
}

int scene_push_part(selection *sel, const char *name, const char *material)
{
    char **nn = realloc(sel->names, (sel->n_names + 1) * sizeof *nn);
    if (nn) sel->names = nn;
    char **mm = nn ? realloc(sel->materials, (sel->n_names + 1) * sizeof *mm) : NULL;
    if (!mm) return -1;
    sel->materials = mm;
    sel->names[sel->n_names] = t2s_strdup(name ? name : "");
    sel->materials[sel->n_names] = material && material[0] ? t2s_strdup(material) : NULL;
    if (!sel->names[sel->n_names] || (material && material[0] && !sel->materials[sel->n_names])) {
        free(sel->names[sel->n_names]), free(sel->materials[sel->n_names]);
        return -1;
    }
    sel->n_names++;
    return 0;
}

int scene_push_name(selection *sel, const char *name) { return scene_push_part(sel, name, NULL); }

/* Copy the faces of m whose group is selected (keep[g] != 0), in input order; vertices keep
 * their relative order; groups renumbered consecutively in order. */
t2s_status scene_mesh_subset_groups(const t2s_mesh *m, const uint8_t *keep, uint32_t n_groups, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    uint32_t *gmap = malloc(sizeof(uint32_t) * (n_groups ? n_groups : 1));
    uint32_t *vmap = malloc(sizeof(uint32_t) * (m->nv ? m->nv : 1));
    if (!gmap || !vmap) { free(gmap); free(vmap); return T2S_NOMEM("allocation"); }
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
        return T2S_NOMEM("allocation");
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
int scene_gltf_under(const t2s_gltf_scene *g, uint32_t node, const uint8_t *set)
{
    for (int n = (int)node; n >= 0; n = g->nodes[n].parent)
        if (set[n]) return 1;
    return 0;
}

/* Part names for merged glTF nodes: one per primitive, in merge order. */
int scene_gltf_part_names(const t2s_gltf_scene *g, const uint32_t *nodes, uint32_t n, selection *sel)
{
    for (uint32_t i = 0; i < n; i++) {
        const t2s_gltf_node *nd = &g->nodes[nodes[i]];
        for (uint32_t k = 0; k < nd->n_prims; k++) {
            char b[600];
            const char *nm = nd->name[0] ? nd->name : (nd->mesh_name && nd->mesh_name[0] ? nd->mesh_name : "node");
            if (nd->n_prims == 1) snprintf(b, sizeof b, "%s", nm);
            else snprintf(b, sizeof b, "%s.%u", nm, k);
            if (scene_push_part(sel, b, nd->prims[k].material_name)) return -1;
        }
    }
    return 0;
}

/* Select the subtree rooted at `root` (all descendants) of a glTF scene and merge it. */
t2s_status scene_gltf_select_subtree(const t2s_gltf_scene *g, const uint8_t *roots, selection *sel)
{
    uint32_t *list = malloc(sizeof(uint32_t) * (g->n_nodes ? g->n_nodes : 1));
    if (!list) return T2S_NOMEM("allocation");
    uint32_t n = 0;
    for (uint32_t i = 0; i < g->n_nodes; i++)
        if (scene_gltf_under(g, i, roots)) list[n++] = i;
    t2s_status st = t2s_gltf_merge_nodes(g, list, n, &sel->mesh);
    if (st == T2S_OK && scene_gltf_part_names(g, list, n, sel)) st = T2S_NOMEM("allocation");
    free(list);
    return st;
}

/* Comma-separated list of names (up to a few) for "no match" messages. */
void scene_list_names(char *buf, size_t size, char *const *names, uint32_t n)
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

/* Give a merged mesh one face_group per part and make sure the part list covers it. */
t2s_status scene_finish_parts(selection *sel)
{
    t2s_mesh *mm = &sel->mesh;
    if (!mm->face_group) {
        mm->face_group = calloc(mm->nf ? mm->nf : 1, sizeof(uint32_t));
        if (!mm->face_group) return T2S_NOMEM("allocation");
    }
    uint32_t ng = 0;
    for (uint32_t f = 0; f < mm->nf; f++)
        if (mm->face_group[f] + 1 > ng) ng = mm->face_group[f] + 1;
    while (sel->n_names < ng) {
        char b[32];
        snprintf(b, sizeof b, "part%u", sel->n_names);
        if (scene_push_name(sel, b)) return T2S_NOMEM("allocation");
    }
    return T2S_OK;
}

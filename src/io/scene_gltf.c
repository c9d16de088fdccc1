/* The labeled glTF scene: nodes with extras {t2s_class, t2s_text, t2s_structure}, or labels
 * from node names (opts->label_from_names). See scene.h and docs/scene-format.md. */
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
        st = T2S_NOMEM("allocation");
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
    out->path = t2s_strdup(path);
    out->name = t2s_path_stem(path);
    out->scene_text = t2s_strdup(opts && opts->scene_text ? opts->scene_text : "a bedroom");
    t2s_scene_resolve_room(out, NULL, opts && opts->scene_text ? opts->scene_text : NULL);
    if (!out->objects || !out->structure || !out->path || !out->name || !out->scene_text) {
        st = T2S_NOMEM("allocation");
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
            scene_selection_free(&sel);
            continue;
        }
        if (st == T2S_OK && scene_gltf_part_names(&g, list, n, &sel)) st = T2S_NOMEM("allocation");
        if (st == T2S_OK) st = scene_finish_parts(&sel);
        if (st != T2S_OK) { scene_selection_free(&sel); break; }
        if (kind[i] == LBL_STRUCT) {
            t2s_scene_structure *el = &out->structure[out->n_structure++];
            char nb[64];
            snprintf(nb, sizeof nb, "%s%u", t2s_structure_class_name(scls[i]), out->n_structure - 1);
            el->name = t2s_strdup(nd->name[0] ? nd->name : nb);
            el->cls = scls[i];
            el->source = t2s_strdup(path);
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
            o->id = t2s_strdup(id);
            o->cls = t2s_strdup(labels[i]);
            o->text = nd->t2s_text && nd->t2s_text[0] ? t2s_strdup(nd->t2s_text) : NULL;
            o->source = t2s_strdup(path);
            o->mesh = sel.mesh;
            memset(&sel.mesh, 0, sizeof sel.mesh);
            o->part_names = sel.names;
            o->part_materials = sel.materials;
            o->n_parts = sel.n_names;
            sel.names = NULL;
            sel.materials = NULL;
            sel.n_names = 0;
            float f0[3] = {0, 0, 1};
            mat4 W;
            memcpy(W, nd->world, sizeof W);
            scene_front_apply(f0, W, o->front);
            memcpy(o->transform, nd->world, sizeof o->transform);
            if (!o->id || !o->cls || !o->source) st = T2S_NOMEM("allocation");
        }
        scene_selection_free(&sel);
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

/* text2scene segment: super-segments of a mesh (Katz–Tal or graph), labels per input face. */
#include <math.h>
#include <stdio.h>

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "core/json_alloc.h"
#include "core/colour.h"
#include "core/log.h"
#include "geom/clean.h"
#include "geom/edges.h"
#include "geom/segeval.h"
#include "geom/segment.h"
#include "io/export.h"
#include "io/mesh.h"

static const char *usage_text =
    "usage: text2scene segment MESH [--method katz|graph] [--levels N] [--out seg.glb]\n"
    "                          [--faces-out labels.txt] [--no-cache] [--json]\n"
    "  Over-segments MESH (OFF, OBJ, glTF/GLB) into super-segments for part discovery.\n"
    "  The mesh is welded and cleaned first; labels refer to the INPUT faces, in input order.\n"
    "  --method katz   Katz & Tal 2003 hierarchical fuzzy clustering and cuts (default)\n"
    "  --method graph  Felzenszwalb-Huttenlocher on the face dual graph (fast, for huge meshes)\n"
    "  --levels N      hierarchy depth (katz) or coarseness (graph): 1 coarse .. 3 default .. finer\n"
    "  --faces-out F   write one segment id per input face, one per line\n"
    "  --out F.glb     write the mesh with each segment in a distinct colour\n"
    "  --no-cache      recompute even when a cached result exists\n"
    "  --json          print {\"faces\", \"segments\", \"components\", \"seconds\", ...} on stdout\n";

static t2s_status write_glb(const char *path, const t2s_mesh *in, const uint32_t *labels)
{
    /* faces unshared so every face carries its segment's colour */
    t2s_mesh v = { 0 };
    v.nv = 3 * in->nf;
    v.nf = in->nf;
    v.pos = malloc(sizeof(float) * 3 * v.nv);
    v.col = malloc(sizeof(float) * 4 * v.nv);
    v.tri = malloc(sizeof(uint32_t) * 3 * v.nf);
    if (!v.pos || !v.col || !v.tri) { t2s_mesh_free(&v); return T2S_NOMEM("allocation"); }
    for (uint32_t f = 0; f < in->nf; f++) {
        float rgb[3];
        t2s_distinct_colour(labels[f], rgb);
        for (int k = 0; k < 3; k++) {
            uint32_t o = 3 * f + k;
            memcpy(v.pos + 3 * o, in->pos + 3 * in->tri[3 * f + k], sizeof(float) * 3);
            v.col[4 * o] = rgb[0]; v.col[4 * o + 1] = rgb[1]; v.col[4 * o + 2] = rgb[2]; v.col[4 * o + 3] = 1;
            v.tri[o] = o;
        }
    }
    t2s_export_opts eo = { 0 };
    eo.color = T2S_EXPORT_COLOR_U8;
    eo.no_normals = 1;
    eo.no_uvs = 1;
    t2s_status st = t2s_export_mesh_glb(path, &v, "segments", &eo);
    t2s_mesh_free(&v);
    return st;
}

int cmd_segment(int argc, char **argv)
{
    const char *method = "katz", *levels_s = NULL, *out = NULL, *faces_out = NULL;
    int json = 0, no_cache = 0;
    app_opt opts[] = { { "method", 1, &method, NULL }, { "levels", 1, &levels_s, NULL }, { "out", 1, &out, NULL },
                       { "faces-out", 1, &faces_out, NULL }, { "json", 0, NULL, &json },
                       { "no-cache", 0, NULL, &no_cache } };
    const char *pos[2];
    int npos;
    int rc = app_parse("segment", argc, argv, opts, 6, pos, &npos, 2, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (npos != 1) return app_usage_error("segment", "expected one MESH");
    t2s_seg_opts so;
    if (!strcmp(method, "katz")) t2s_seg_opts_default(&so, T2S_SEG_KATZ);
    else if (!strcmp(method, "graph")) t2s_seg_opts_default(&so, T2S_SEG_GRAPH);
    else return app_usage_error("segment", "unknown --method '%s' (katz or graph)", method);
    if (levels_s) {
        if (!app_parse_u32_range(levels_s, 1, 8, &so.levels))
            return app_usage_error("segment", "--levels must be 1..8, got '%s'", levels_s);
    }
    if (out) {
        size_t l = strlen(out);
        if (l < 4 || strcmp(out + l - 4, ".glb")) return app_usage_error("segment", "--out must name a .glb file");
    }
    t2s_mesh m;
    t2s_status s = t2s_mesh_load(pos[0], &m);
    if (s != T2S_OK) return app_fail("segment", s);
    t2s_clean c;
    s = t2s_geom_clean(&m, NULL, &c);
    if (s != T2S_OK) { t2s_mesh_free(&m); return app_fail("segment", s); }
    t2s_seg seg;
    int cached = 0;
    s = no_cache ? t2s_segment(&c.mesh, &so, &seg) : t2s_segment_cached(&c.mesh, &so, &seg, &cached);
    uint32_t *labels = NULL;
    if (s == T2S_OK) {
        labels = malloc(sizeof(uint32_t) * m.nf);
        if (!labels) s = T2S_NOMEM("allocation");
        else t2s_clean_labels_to_input(&c, &m, seg.label, 0, labels);
    }
    if (s == T2S_OK && faces_out) s = t2s_write_labels(faces_out, labels, m.nf);
    if (s == T2S_OK && out) s = write_glb(out, &m, labels);
    if (s == T2S_OK) {
        const t2s_clean_stats *S = &c.stats;
        if (json) {
            cJSON *root = cJSON_CreateObject();
            cJSON_AddStringToObject(root, "mesh", pos[0]);
            cJSON_AddStringToObject(root, "method", method);
            cJSON_AddNumberToObject(root, "levels", so.levels);
            cJSON_AddNumberToObject(root, "faces", m.nf);
            cJSON_AddNumberToObject(root, "vertices", m.nv);
            cJSON_AddNumberToObject(root, "segments", seg.nseg);
            cJSON_AddNumberToObject(root, "components", seg.ncomp);
            cJSON_AddNumberToObject(root, "seconds", seg.seconds);
            cJSON_AddBoolToObject(root, "cached", cached);
            cJSON *cl = cJSON_AddObjectToObject(root, "cleanup");
            cJSON_AddNumberToObject(cl, "welded_vertices", S->welded_vertices);
            cJSON_AddNumberToObject(cl, "degenerate_faces", S->degenerate_faces);
            cJSON_AddNumberToObject(cl, "duplicate_faces", S->duplicate_faces);
            cJSON_AddNumberToObject(cl, "unreferenced_vertices", S->unreferenced_vertices);
            cJSON_AddNumberToObject(cl, "flipped_faces", S->flipped_faces);
            cJSON_AddNumberToObject(cl, "boundary_edges", S->boundary_edges);
            cJSON_AddNumberToObject(cl, "nonmanifold_edges", S->nonmanifold_edges);
            s = app_json_print(root);
        } else
            printf("%s: %u faces -> %u segments (%s, levels %u, %u components)%s in %.2f s\n", pos[0], m.nf, seg.nseg,
                   method, so.levels, seg.ncomp, cached ? " from cache" : "", seg.seconds);
    }
    free(labels);
    if (seg.label) t2s_seg_free(&seg);
    t2s_clean_free(&c);
    t2s_mesh_free(&m);
    return s == T2S_OK ? EXIT_OK : app_fail("segment", s);
}

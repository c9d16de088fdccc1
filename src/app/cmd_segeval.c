/* text2scene segeval: scores of a segmentation against human segmentations, for one labelling
 * or over a whole benchmark folder. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "app/app.h"
#include "core/json_alloc.h"
#include "geom/clean.h"
#include "geom/segbench.h"
#include "geom/segeval.h"
#include "io/mesh.h"

static const char *usage_text =
    "usage: text2scene segeval --mesh M --labels labels.txt --human DIR [--area] [--json]\n"
    "       text2scene segeval --benchmark DIR [--method katz|graph] [--levels N] [--humans] [--json]\n"
    "  Scores labels.txt (one segment id per face of M, in face order) against every DIR/*.seg\n"
    "  human segmentation, each the mean over them (see docs/segmentation.md):\n"
    "    rand     Rand-index error (1 - RI over all pairs of faces; Chen et al. 2009), lower is better\n"
    "    asa      achievable segmentation accuracy: share of faces right if every segment took its\n"
    "             majority human label (1 = no segment crosses a human boundary)\n"
    "    brecall  share of the human boundary (by length) within one edge ring of a segment boundary\n"
    "    oracle   part recovery (human parts matched by one part with IoU >= 0.5) after part\n"
    "             discovery's colour merge (dE < 3, rounds) with each segment given the mean colour\n"
    "             of a colour-coded human segmentation instead of a CLIP-optimised one\n"
    "  --benchmark DIR  over-segment every DIR/off/<id>.off (no cache) and score it against\n"
    "                   DIR/seg/<id>/*.seg; prints one row per mesh, the means and the seconds\n"
    "  --method, --levels  the segmenter's settings, as for `text2scene segment`\n"
    "  --humans         also score every human segmentation against the others (the reference)\n"
    "  --area  weight faces by area for rand and asa instead of counting each face once\n"
    "  --json  print the scores as JSON on stdout\n";

/* One mesh's scores as a JSON object (NaN or infinite scores: null, counted in *non_finite). */
static cJSON *scores_json(const char *mesh, const t2s_seg_scores *r, int with_seconds, double seconds, uint32_t faces,
                          int *non_finite)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "mesh", mesh);
    cJSON_AddNumberToObject(o, "humans", r->n_human);
    cJSON_AddNumberToObject(o, "segments", r->segments);
    app_json_number(o, "rand_index_error", r->rand_error, non_finite);
    app_json_number(o, "min", r->rand_min, non_finite);
    app_json_number(o, "max", r->rand_max, non_finite);
    app_json_number(o, "asa", r->asa, non_finite);
    app_json_number(o, "boundary_recall", r->boundary_recall, non_finite);
    app_json_number(o, "oracle_part_recovery", r->oracle_recovery, non_finite);
    app_json_number(o, "oracle_parts", r->oracle_parts, non_finite);
    if (with_seconds) {
        cJSON_AddNumberToObject(o, "faces", faces);
        app_json_number(o, "seconds", seconds, non_finite);
    }
    return o;
}

static void warn_non_finite(int non_finite)
{
    if (non_finite)
        fprintf(stderr, "text2scene segeval: warning: %d scores are not finite (NaN or infinite), written as null\n",
                non_finite);
}

/* one table (rows of which = 0: the segmenter, 1: the humans' reference) with its mean row */
static void print_table(const t2s_segbench_row *rows, uint32_t n, int which)
{
    double mean[8] = { 0 };
    printf("%-6s %7s %5s %7s %6s %7s %7s %6s %7s\n", which ? "humans" : "mesh", "faces", "segs", "rand", "asa",
           "brecall", "oracle", "parts", which ? "" : "seconds");
    for (uint32_t i = 0; i < n; i++) {
        const t2s_segbench_row *r = &rows[i];
        const t2s_seg_scores *x = which ? &r->humans : &r->s;
        printf("%-6s %7u %5u %7.3f %6.3f %7.3f %7.3f %6.1f", r->id, r->faces, x->segments, x->rand_error, x->asa,
               x->boundary_recall, x->oracle_recovery, x->oracle_parts);
        if (!which) printf(" %7.2f", r->seconds);
        printf("\n");
        mean[0] += x->segments; mean[1] += x->rand_error; mean[2] += x->asa; mean[3] += x->boundary_recall;
        mean[4] += x->oracle_recovery; mean[5] += x->oracle_parts; mean[6] += r->faces; mean[7] += r->seconds;
    }
    for (int k = 0; k < 8; k++) mean[k] /= n ? n : 1;
    printf("%-6s %7.0f %5.1f %7.3f %6.3f %7.3f %7.3f %6.1f", "mean", mean[6], mean[0], mean[1], mean[2], mean[3],
           mean[4], mean[5]);
    if (!which) printf(" %7.2f", mean[7]);
    printf("\n");
}

static t2s_status print_json(const char *dir, const char *method, uint32_t levels, const t2s_segbench_row *rows,
                             uint32_t n, int with_humans)
{
    double mean[7] = { 0 };
    int non_finite = 0;
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "benchmark", dir);
    cJSON_AddStringToObject(root, "method", method);
    cJSON_AddNumberToObject(root, "levels", levels);
    cJSON *meshes = cJSON_AddArrayToObject(root, "meshes");
    for (uint32_t i = 0; i < n; i++) {
        const t2s_segbench_row *r = &rows[i];
        t2s_json_append(meshes, scores_json(r->id, &r->s, 1, r->seconds, r->faces, &non_finite));
        if (with_humans) {
            char id[80];
            snprintf(id, sizeof id, "%s humans", r->id);
            t2s_json_append(meshes, scores_json(id, &r->humans, 0, 0, 0, &non_finite));
        }
        mean[0] += r->s.segments; mean[1] += r->s.rand_error; mean[2] += r->s.asa; mean[3] += r->s.boundary_recall;
        mean[4] += r->s.oracle_recovery; mean[5] += r->s.oracle_parts; mean[6] += r->seconds;
    }
    for (int k = 0; k < 7; k++) mean[k] /= n ? n : 1;
    cJSON *m = cJSON_AddObjectToObject(root, "mean");
    static const char *keys[7] = {"segments", "rand_index_error", "asa", "boundary_recall", "oracle_part_recovery",
                                  "oracle_parts", "seconds"};
    for (int k = 0; k < 7; k++) app_json_number(m, keys[k], mean[k], &non_finite);
    warn_non_finite(non_finite);
    return app_json_print(root);
}

static int run_benchmark(const char *dir, const char *method, const char *levels_s, int with_humans, int json)
{
    t2s_seg_opts so;
    if (!strcmp(method, "katz")) t2s_seg_opts_default(&so, T2S_SEG_KATZ);
    else if (!strcmp(method, "graph")) t2s_seg_opts_default(&so, T2S_SEG_GRAPH);
    else return app_usage_error("segeval", "unknown --method '%s' (katz or graph)", method);
    if (levels_s) {
        if (!app_parse_u32_range(levels_s, 1, 8, &so.levels))
            return app_usage_error("segeval", "--levels must be 1..8, got '%s'", levels_s);
    }
    t2s_oracle_opts oo;
    t2s_oracle_opts_default(&oo);
    t2s_segbench_row *rows;
    uint32_t n;
    t2s_status s = t2s_segbench_run(dir, &so, &oo, with_humans, &rows, &n);
    if (s != T2S_OK) return app_fail("segeval", s);
    if (json) s = print_json(dir, method, so.levels, rows, n, with_humans);
    else {
        printf("%s, %s levels %u\n", dir, method, so.levels);
        print_table(rows, n, 0);
        if (with_humans) {
            printf("each human segmentation against the others, for reference:\n");
            print_table(rows, n, 1);
        }
    }
    free(rows);
    return s == T2S_OK ? EXIT_OK : app_fail("segeval", s);
}

int cmd_segeval(int argc, char **argv)
{
    const char *mesh = NULL, *labels = NULL, *human = NULL, *bench = NULL, *method = NULL, *levels = NULL;
    int json = 0, area = 0, humans = 0;
    app_opt opts[] = { { "mesh", 1, &mesh, NULL },        { "labels", 1, &labels, NULL }, { "human", 1, &human, NULL },
                       { "benchmark", 1, &bench, NULL },  { "method", 1, &method, NULL }, { "levels", 1, &levels, NULL },
                       { "area", 0, NULL, &area },        { "json", 0, NULL, &json },     { "humans", 0, NULL, &humans } };
    const char *pos[1];
    int npos;
    int rc = app_parse("segeval", argc, argv, opts, 9, pos, &npos, 0, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (bench) {
        if (mesh || labels || human || area)
            return app_usage_error("segeval", "--benchmark takes no --mesh, --labels, --human or --area");
        return run_benchmark(bench, method ? method : "katz", levels, humans, json);
    }
    if (method || levels || humans) return app_usage_error("segeval", "--method, --levels and --humans go with --benchmark");
    if (!mesh || !labels || !human) return app_usage_error("segeval", "--mesh, --labels and --human are required");
    t2s_mesh m;
    t2s_status s = t2s_mesh_load(mesh, &m);
    if (s != T2S_OK) return app_fail("segeval", s);
    t2s_clean c;
    s = t2s_geom_clean(&m, NULL, &c);
    if (s != T2S_OK) { t2s_mesh_free(&m); return app_fail("segeval", s); }
    uint32_t *l = NULL;
    double *w = NULL;
    t2s_seg_scores r;
    s = t2s_read_labels(labels, m.nf, &l);
    if (s == T2S_OK && area) {
        w = malloc(sizeof(double) * m.nf);
        if (!w) s = T2S_NOMEM("allocation");
        for (uint32_t f = 0; w && f < m.nf; f++) {
            const float *a = m.pos + 3 * m.tri[3 * f], *b = m.pos + 3 * m.tri[3 * f + 1], *cc = m.pos + 3 * m.tri[3 * f + 2];
            double u[3], v[3];
            for (int k = 0; k < 3; k++) { u[k] = (double)b[k] - a[k]; v[k] = (double)cc[k] - a[k]; }
            double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
            w[f] = 0.5 * sqrt(x * x + y * y + z * z);
        }
    }
    if (s == T2S_OK) s = t2s_seg_score_dir(&m, &c, l, w, human, NULL, &r);
    if (s == T2S_OK) {
        if (json) {
            int non_finite = 0;
            cJSON *o = scores_json(mesh, &r, 0, 0, 0, &non_finite);
            warn_non_finite(non_finite);
            s = app_json_print(o);
        } else
            printf("%s: %u segments; Rand-index error %.4f (mean over %u human segmentations; min %.4f, max %.4f); "
                   "accuracy %.4f; boundary recall %.4f; oracle part recovery %.4f (%.1f parts)\n",
                   mesh, r.segments, r.rand_error, r.n_human, r.rand_min, r.rand_max, r.asa, r.boundary_recall,
                   r.oracle_recovery, r.oracle_parts);
    }
    free(l);
    free(w);
    t2s_clean_free(&c);
    t2s_mesh_free(&m);
    return s == T2S_OK ? EXIT_OK : app_fail("segeval", s);
}

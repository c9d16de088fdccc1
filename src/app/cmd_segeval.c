/* text2scene segeval: Rand-index error of a segmentation against human segmentations. */
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "geom/segeval.h"
#include "io/mesh.h"

static const char *usage_text =
    "usage: text2scene segeval --mesh M --labels labels.txt --human DIR [--area] [--json]\n"
    "  Rand-index error (1 - RI, over all pairs of faces) of labels.txt (one segment id per face\n"
    "  of M, in face order) against every DIR/*.seg human segmentation, averaged over them as in\n"
    "  Chen et al. 2009 (Princeton segmentation benchmark). 0 = identical, lower is better.\n"
    "  --area  weight faces by area instead of counting each face once\n"
    "  --json  print {\"humans\", \"rand_index_error\", \"min\", \"max\"} on stdout\n";

int cmd_segeval(int argc, char **argv)
{
    const char *mesh = NULL, *labels = NULL, *human = NULL;
    int json = 0, area = 0;
    app_opt opts[] = { { "mesh", 1, &mesh, NULL }, { "labels", 1, &labels, NULL }, { "human", 1, &human, NULL },
                       { "area", 0, NULL, &area }, { "json", 0, NULL, &json } };
    const char *pos[1];
    int npos;
    int rc = app_parse("segeval", argc, argv, opts, 5, pos, &npos, 0, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (!mesh || !labels || !human) return app_usage_error("segeval", "--mesh, --labels and --human are required");
    t2s_mesh m;
    t2s_status s = t2s_mesh_load(mesh, &m);
    if (s != T2S_OK) return app_fail("segeval", s);
    uint32_t *l = NULL;
    double *w = NULL;
    t2s_segeval_result r;
    s = t2s_read_labels(labels, m.nf, &l);
    if (s == T2S_OK && area) {
        w = malloc(sizeof(double) * m.nf);
        if (!w) s = t2s_fail(T2S_E_RUNTIME, "out of memory");
        for (uint32_t f = 0; w && f < m.nf; f++) {
            const float *a = m.pos + 3 * m.tri[3 * f], *b = m.pos + 3 * m.tri[3 * f + 1], *c = m.pos + 3 * m.tri[3 * f + 2];
            double u[3], v[3];
            for (int k = 0; k < 3; k++) { u[k] = (double)b[k] - a[k]; v[k] = (double)c[k] - a[k]; }
            double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
            w[f] = 0.5 * sqrt(x * x + y * y + z * z);
        }
    }
    if (s == T2S_OK) s = t2s_segeval_dir(l, m.nf, w, human, &r);
    if (s == T2S_OK) {
        if (json)
            printf("{\"mesh\": \"%s\", \"humans\": %u, \"rand_index_error\": %.6f, \"min\": %.6f, \"max\": %.6f}\n", mesh,
                   r.n_human, r.mean_error, r.min_error, r.max_error);
        else
            printf("%s: Rand-index error %.4f (mean over %u human segmentations; min %.4f, max %.4f)\n", mesh,
                   r.mean_error, r.n_human, r.min_error, r.max_error);
    }
    free(l);
    free(w);
    t2s_mesh_free(&m);
    return s == T2S_OK ? EXIT_OK : app_fail("segeval", s);
}

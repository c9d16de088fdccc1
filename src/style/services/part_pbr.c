#include "style/services/part_pbr.h"

#include <math.h>
#include <stdlib.h>

static double face_area(const t2s_mesh *m, uint32_t f)
{
    const float *a = m->pos + 3 * m->tri[3 * f], *b = m->pos + 3 * m->tri[3 * f + 1], *c = m->pos + 3 * m->tri[3 * f + 2];
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) e1[k] = (double)b[k] - a[k], e2[k] = (double)c[k] - a[k];
    double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2], z = e1[0] * e2[1] - e1[1] * e2[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

t2s_status stz_part_pbr(const stz_ctx *c, uint32_t oi, t2s_partmat_pick *picks)
{
    const t2s_scene_object *o = &c->scene.objects[oi];
    const stz_object *so = &c->objects[oi];
    const uint32_t np = so->n_parts ? so->n_parts : 1, nb = T2S_PARTMAT_COUNT + 1; /* last bucket: no name */
    int *group_mat = malloc(sizeof(int) * (o->n_parts ? o->n_parts : 1));
    double *area = calloc((size_t)np * nb, sizeof(double));
    if (!group_mat || !area) { free(group_mat), free(area); return T2S_NOMEM("part materials"); }
    for (uint32_t g = 0; g < o->n_parts; g++) {
        const char *names[2] = {o->part_materials ? o->part_materials[g] : NULL, o->part_names ? o->part_names[g] : NULL};
        t2s_partmat_pick p = t2s_partmat_pick_for(NULL, names, 2);
        group_mat[g] = p.from == T2S_PARTMAT_FROM_NAME ? p.material : -1;
    }
    for (uint32_t f = 0; f < o->mesh.nf; f++) {
        const uint32_t g = o->mesh.face_group ? o->mesh.face_group[f] : 0, p = so->part_of_face ? so->part_of_face[f] : 0;
        const int m = g < o->n_parts ? group_mat[g] : -1;
        if (p < np) area[(size_t)p * nb + (m >= 0 ? (uint32_t)m : nb - 1)] += face_area(&o->mesh, f);
    }
    const t2s_partmat_pick fallback = t2s_partmat_pick_for(o->cls, NULL, 0);
    for (uint32_t p = 0; p < np; p++) {
        uint32_t best = nb - 1; /* ties go to the unnamed share: a name must cover more */
        for (uint32_t b = 0; b + 1 < nb; b++)
            if (area[(size_t)p * nb + b] > area[(size_t)p * nb + best]) best = b;
        const t2s_partmat *r = best + 1 < nb ? t2s_partmat_row((int)best) : NULL;
        picks[p] = r ? (t2s_partmat_pick){(int)best, r->roughness, r->metallic, T2S_PARTMAT_FROM_NAME} : fallback;
    }
    free(group_mat), free(area);
    return T2S_OK;
}

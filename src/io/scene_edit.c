#define _POSIX_C_SOURCE 200809L
#include "io/scene_edit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/str.h"

void t2s_scene_object_anchor(const t2s_scene_object *o, float anchor[3])
{
    float lo[3], hi[3];
    t2s_mesh_bounds(&o->mesh, lo, hi);
    anchor[0] = 0.5f * (lo[0] + hi[0]);
    anchor[1] = lo[1];
    anchor[2] = 0.5f * (lo[2] + hi[2]);
}

/* cos and sin of the yaw, exact for multiples of 90° (so a quarter turn keeps axis-aligned
 * boxes axis-aligned to the bit). */
static void yaw_cs(float deg, float *c, float *s)
{
    double r = fmod((double)deg, 360.0);
    if (r < 0) r += 360.0;
    if (r == 0.0) *c = 1, *s = 0;
    else if (r == 90.0) *c = 0, *s = 1;
    else if (r == 180.0) *c = -1, *s = 0;
    else if (r == 270.0) *c = 0, *s = -1;
    else *c = (float)cos(r * (3.14159265358979323846 / 180.0)), *s = (float)sin(r * (3.14159265358979323846 / 180.0));
}

/* About +y, counter-clockwise from above: +z turns toward +x. */
static void turn(float c, float s, const float v[3], float out[3])
{
    const float x = v[0], z = v[2];
    out[0] = c * x + s * z;
    out[1] = v[1];
    out[2] = -s * x + c * z;
}

void t2s_mesh_place(t2s_mesh *m, const t2s_placement *p)
{
    float c, s;
    yaw_cs(p->yaw_deg, &c, &s);
    const int turned = !(c == 1 && s == 0);
    const float d[3] = {p->to[0] - p->from[0], p->to[1] - p->from[1], p->to[2] - p->from[2]};
    for (uint32_t v = 0; v < m->nv; v++) {
        float *q = m->pos + 3 * v;
        if (!turned) {
            for (int k = 0; k < 3; k++) q[k] += d[k];
            continue;
        }
        const float rel[3] = {q[0] - p->from[0], q[1] - p->from[1], q[2] - p->from[2]};
        float r[3];
        turn(c, s, rel, r);
        for (int k = 0; k < 3; k++) q[k] = p->to[k] + r[k];
    }
    if (turned && m->nrm)
        for (uint32_t v = 0; v < m->nv; v++) {
            float r[3];
            turn(c, s, m->nrm + 3 * v, r);
            memcpy(m->nrm + 3 * v, r, sizeof r);
        }
}

void t2s_scene_object_place(t2s_scene_object *o, const t2s_placement *p)
{
    t2s_mesh_place(&o->mesh, p);
    float c, s;
    yaw_cs(p->yaw_deg, &c, &s);
    float f[3];
    turn(c, s, o->front, f);
    memcpy(o->front, f, sizeof f);
    /* transform' = T(to) R T(-from) transform, column by column (column-major 4×4) */
    float *M = o->transform;
    for (int col = 0; col < 4; col++) {
        float v[3] = {M[4 * col], M[4 * col + 1], M[4 * col + 2]};
        const float w = M[4 * col + 3];
        for (int k = 0; k < 3; k++) v[k] -= w * p->from[k];
        float r[3];
        turn(c, s, v, r);
        for (int k = 0; k < 3; k++) M[4 * col + k] = r[k] + w * p->to[k];
    }
}

t2s_status t2s_scene_object_duplicate(t2s_scene *s, uint32_t index, const char *new_id)
{
    t2s_scene_object *grown = realloc(s->objects, sizeof *s->objects * (s->n_objects + 1));
    if (!grown) return T2S_NOMEM("allocation");
    s->objects = grown;
    const t2s_scene_object *o = &s->objects[index];
    t2s_scene_object *d = &s->objects[s->n_objects];
    memset(d, 0, sizeof *d);
    d->id = strdup(new_id);
    d->cls = t2s_strdup(o->cls);
    d->text = t2s_strdup(o->text);
    d->source = t2s_strdup(o->source);
    d->n_parts = o->n_parts;
    memcpy(d->front, o->front, sizeof d->front);
    memcpy(d->transform, o->transform, sizeof d->transform);
    d->part_names = calloc(o->n_parts ? o->n_parts : 1, sizeof *d->part_names);
    if (!d->part_names) d->n_parts = 0; /* t2s_scene_free walks part_names[0..n_parts) */
    int ok = d->id && (!o->cls || d->cls) && (!o->text || d->text) && (!o->source || d->source) && d->part_names;
    for (uint32_t k = 0; ok && k < o->n_parts; k++) ok = (d->part_names[k] = strdup(o->part_names[k])) != NULL;
    if (ok && o->part_materials) {
        d->part_materials = calloc(o->n_parts ? o->n_parts : 1, sizeof *d->part_materials);
        ok = d->part_materials != NULL;
        for (uint32_t k = 0; ok && k < o->n_parts; k++)
            ok = !o->part_materials[k] || (d->part_materials[k] = strdup(o->part_materials[k])) != NULL;
    }
    t2s_status st = ok ? t2s_mesh_copy(&o->mesh, &d->mesh) : T2S_NOMEM("allocation");
    s->n_objects++; /* counted even on failure, so t2s_scene_free releases what was copied */
    return st;
}

void t2s_scene_object_remove(t2s_scene *s, uint32_t index)
{
    t2s_scene_object *o = &s->objects[index];
    free(o->id), free(o->cls), free(o->text), free(o->source);
    t2s_mesh_free(&o->mesh);
    for (uint32_t k = 0; k < o->n_parts; k++) free(o->part_names[k]), free(o->part_materials ? o->part_materials[k] : NULL);
    free(o->part_names);
    free(o->part_materials);
    memmove(o, o + 1, sizeof *o * (s->n_objects - index - 1));
    s->n_objects--;
}

t2s_status t2s_scene_object_set_text(t2s_scene_object *o, const char *text)
{
    char *t = text && *text ? strdup(text) : NULL;
    if (text && *text && !t) return T2S_NOMEM("allocation");
    free(o->text);
    o->text = t;
    return T2S_OK;
}

void t2s_scene_point_from_file(const t2s_scene *s, const float f[3], float out[3])
{
    const float x = f[0], y = f[1], z = f[2];
    if (s->up_z) out[0] = x, out[1] = z, out[2] = -y;
    else out[0] = x, out[1] = y, out[2] = z;
}

void t2s_scene_point_to_file(const t2s_scene *s, const float p[3], float out[3])
{
    const float x = p[0], y = p[1], z = p[2];
    if (s->up_z) out[0] = x, out[1] = -z, out[2] = y;
    else out[0] = x, out[1] = y, out[2] = z;
}

/* The saved-state service (services/saved.h): the finished results of the parts, base and detail
 * stages as job checkpoint entries, and back. */
#include "style/services/saved.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "style/stylize_internal.h"

static void parts_key(char *k, size_t n, uint32_t oi, const char *what) { snprintf(k, n, "parts.%u.%s", oi, what); }

t2s_status stz_save_parts(stz_ctx *c, uint32_t oi)
{
    const stz_object *so = &c->objects[oi];
    char k[64];
    parts_key(k, sizeof k, oi, "labels");
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, so->part_of_face, sizeof(uint32_t) * c->scene.objects[oi].mesh.nf));
    parts_key(k, sizeof k, oi, "colors");
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, so->part_color, sizeof(float) * 3 * so->n_parts));
    parts_key(k, sizeof k, oi, "rounds");
    uint32_t r[STZ_MAX_ROUNDS + 2] = {so->n_parts, (uint32_t)so->rounds};
    memcpy(r + 2, so->round_counts, sizeof so->round_counts);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, r, sizeof r));
    parts_key(k, sizeof k, oi, "gen");
    const stz_generalisation *g = &so->parts_gen;
    float gen[5] = {(float)g->done, g->train_before, g->train_after, g->heldout_before, g->heldout_after};
    return t2s_ckpt_put(&c->ckpt, k, gen, sizeof gen);
}

t2s_status stz_restore_parts(stz_ctx *c, uint32_t oi, int *found)
{
    stz_object *so = &c->objects[oi];
    char k[64];
    parts_key(k, sizeof k, oi, "rounds");
    *found = 0;
    uint32_t r[STZ_MAX_ROUNDS + 2];
    if (!t2s_ckpt_get(&c->ckpt, k)) return T2S_OK;
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, r, sizeof r, c->ckpt_path));
    so->n_parts = r[0];
    so->rounds = (int)r[1];
    memcpy(so->round_counts, r + 2, sizeof so->round_counts);
    uint32_t nf = c->scene.objects[oi].mesh.nf;
    so->part_of_face = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    so->part_color = malloc(sizeof(float) * 3 * (so->n_parts ? so->n_parts : 1));
    if (!so->part_of_face || !so->part_color) return T2S_NOMEM("malloc(parts)");
    parts_key(k, sizeof k, oi, "labels");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, so->part_of_face, sizeof(uint32_t) * nf, c->ckpt_path));
    parts_key(k, sizeof k, oi, "colors");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, so->part_color, sizeof(float) * 3 * so->n_parts, c->ckpt_path));
    float gen[5];
    parts_key(k, sizeof k, oi, "gen");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, gen, sizeof gen, c->ckpt_path));
    so->parts_gen = (stz_generalisation){(int)gen[0], gen[1], gen[2], gen[3], gen[4]};
    *found = 1;
    return T2S_OK;
}

t2s_status stz_save_object_hists(stz_ctx *c)
{
    const uint32_t n = c->scene.n_objects;
    float *h = malloc(sizeof(float) * 2 * n);
    if (!h) return T2S_NOMEM("allocation");
    for (uint32_t i = 0; i < n; i++) h[2 * i] = c->objects[i].hist_before, h[2 * i + 1] = c->objects[i].hist_after;
    t2s_status s = t2s_ckpt_put(&c->ckpt, "base.object_hist", h, sizeof(float) * 2 * n);
    free(h);
    return s;
}

t2s_status stz_restore_object_hists(stz_ctx *c)
{
    const uint32_t n = c->scene.n_objects;
    if (!t2s_ckpt_get(&c->ckpt, "base.object_hist")) return T2S_OK;
    float *h = malloc(sizeof(float) * 2 * n);
    if (!h) return T2S_NOMEM("allocation");
    t2s_status s = t2s_ckpt_read_exact(&c->ckpt, "base.object_hist", h, sizeof(float) * 2 * n, c->ckpt_path);
    for (uint32_t i = 0; s == T2S_OK && i < n; i++) c->objects[i].hist_before = h[2 * i], c->objects[i].hist_after = h[2 * i + 1];
    free(h);
    return s;
}

t2s_status stz_save_base(stz_ctx *c)
{
    uint32_t n = 0;
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) n += c->objects[oi].n_parts;
    float *colors = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!colors) return T2S_NOMEM("allocation");
    for (uint32_t oi = 0, b = 0; oi < c->scene.n_objects; b += c->objects[oi].n_parts, oi++)
        memcpy(colors + 3 * b, c->objects[oi].part_color, sizeof(float) * 3 * c->objects[oi].n_parts);
    t2s_status s = t2s_ckpt_put(&c->ckpt, "base.colors", colors, sizeof(float) * 3 * n);
    free(colors);
    if (s == T2S_OK) s = stz_save_object_hists(c);
    if (s == T2S_OK) s = t2s_ckpt_put_u64(&c->ckpt, "base.done", 1);
    return s;
}

t2s_status stz_restore_base(stz_ctx *c, int *found)
{
    *found = 0;
    T2S_TRY(stz_restore_object_hists(c));
    if (!t2s_ckpt_get(&c->ckpt, "base.done")) return T2S_OK;
    uint32_t n = 0;
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) n += c->objects[oi].n_parts;
    float *all = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!all) return T2S_NOMEM("malloc(base colours)");
    t2s_status s = t2s_ckpt_read_exact(&c->ckpt, "base.colors", all, sizeof(float) * 3 * n, c->ckpt_path);
    for (uint32_t oi = 0, b = 0; s == T2S_OK && oi < c->scene.n_objects; b += c->objects[oi].n_parts, oi++)
        memcpy(c->objects[oi].part_color, all + 3 * b, sizeof(float) * 3 * c->objects[oi].n_parts);
    free(all);
    if (s == T2S_OK) *found = 1;
    return s;
}

t2s_status stz_save_detail(stz_ctx *c, uint32_t oi)
{
    const t2s_mesh *m = &c->objects[oi].detail;
    char k[64];
    uint32_t hdr[2] = {m->nv, m->nf};
    snprintf(k, sizeof k, "detail.%u.size", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, hdr, sizeof hdr));
    snprintf(k, sizeof k, "detail.%u.pos", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->pos, sizeof(float) * 3 * m->nv));
    snprintf(k, sizeof k, "detail.%u.col", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->col, sizeof(float) * 4 * m->nv));
    snprintf(k, sizeof k, "detail.%u.tri", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->tri, sizeof(uint32_t) * 3 * m->nf));
    snprintf(k, sizeof k, "detail.%u.group", oi);
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, m->face_group, sizeof(uint32_t) * m->nf));
    snprintf(k, sizeof k, "detail.%u.gen", oi);
    const stz_generalisation *g = &c->objects[oi].detail_gen;
    float gen[5] = {(float)g->done, g->train_before, g->train_after, g->heldout_before, g->heldout_after};
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, gen, sizeof gen));
    snprintf(k, sizeof k, "detail.%u.loss", oi);
    return t2s_ckpt_put(&c->ckpt, k, &c->objects[oi].detail_loss, sizeof(float));
}

t2s_status stz_restore_detail(stz_ctx *c, uint32_t oi, int *found)
{
    char k[64];
    uint32_t hdr[2];
    snprintf(k, sizeof k, "detail.%u.size", oi);
    *found = 0;
    if (!t2s_ckpt_get(&c->ckpt, k)) return T2S_OK;
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, hdr, sizeof hdr, c->ckpt_path));
    t2s_mesh *m = &c->objects[oi].detail;
    t2s_mesh_free(m);
    m->nv = hdr[0], m->nf = hdr[1];
    m->pos = malloc(sizeof(float) * 3 * m->nv);
    m->col = malloc(sizeof(float) * 4 * m->nv);
    m->tri = malloc(sizeof(uint32_t) * 3 * m->nf);
    m->face_group = malloc(sizeof(uint32_t) * m->nf);
    if (!m->pos || !m->col || !m->tri || !m->face_group) return T2S_NOMEM("allocation");
    snprintf(k, sizeof k, "detail.%u.pos", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->pos, sizeof(float) * 3 * m->nv, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.col", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->col, sizeof(float) * 4 * m->nv, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.tri", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->tri, sizeof(uint32_t) * 3 * m->nf, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.group", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, m->face_group, sizeof(uint32_t) * m->nf, c->ckpt_path));
    snprintf(k, sizeof k, "detail.%u.loss", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, &c->objects[oi].detail_loss, sizeof(float), c->ckpt_path));
    float gen[5];
    snprintf(k, sizeof k, "detail.%u.gen", oi);
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, gen, sizeof gen, c->ckpt_path));
    stz_generalisation *g = &c->objects[oi].detail_gen;
    *g = (stz_generalisation){(int)gen[0], gen[1], gen[2], gen[3], gen[4]};
    c->objects[oi].detail_done = 1;
    *found = 1;
    return T2S_OK;
}

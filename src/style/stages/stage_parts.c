/* Stage 2, part discovery per object (Text2Scene §3.2): over-segment (Katz–Tal or the graph
 * initialiser), intersected with the parts the file already names (so no super-segment crosses
 * a designer's part boundary); give every segment one colour optimised from grey against
 * L_clip(object renders, "a <class>") — or, without CLIP weights, against the colour histogram
 * of the target over the object's pixels; merge neighbours whose colours are within CIE76 ΔE of
 * merge_delta_e; repeat from grey until the count stops falling. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "core/rng.h"
#include "geom/clean.h"
#include "geom/part_merge.h"
#include "geom/parts_geometry.h"
#include "geom/segment.h"
#include "render/camera.h"
#include "style/services/fit.h"
#include "style/services/palette.h"
#include "style/services/saved.h"
#include "style/services/util.h"
#include "style/services/views.h"
#include "style/stages.h"
#include "style/stylize_internal.h"

/* The evaluation forward of a round: palette → colours → the fit's losses (no update). */
typedef struct parts_eval_ctx { stz_palette *pal; stz_fit *fit; } parts_eval_ctx;

static void record_parts_eval(void *user, gpu_seq *s)
{
    parts_eval_ctx *e = user;
    stz_palette_record_forward(e->pal, s);
    stz_fit_record_loss(e->fit, s, 0, e->pal->main.col.buf);
}

static t2s_status parts_eval(stz_fit *f, parts_eval_ctx *ev, const stz_view_stream *vs, int heldout, uint32_t n, float *loss)
{
    float h, cl;
    T2S_TRY(stz_fit_eval_stream(f, record_parts_eval, ev, vs, heldout, n, 0, &h, &cl));
    *loss = stz_fit_term_loss(f, h, cl);
    return T2S_OK;
}

static void key_of(char *k, size_t n, uint32_t oi, const char *what) { snprintf(k, n, "parts.%u.%s", oi, what); }

/* The object's discovery in progress, checkpointed inside a round (entries parts.<oi>.cur.*):
 * the labels and their adjacency as the round started, the round and how many of its steps
 * are done, the counts of the rounds before, the losses of the last finished round and this
 * round's before-training losses, and the round's palette with its optimiser moments. The
 * round's views come from (seed, object, round, step), so nothing else is carried. */
typedef struct parts_progress {
    uint32_t oi;
    int round;
    uint32_t n;
    const uint32_t *label;
    const t2s_label_adj *adj;
    stz_palette *pal;
    uint64_t next;
    const stz_generalisation *gen; /* this round's (before-training losses) */
} parts_progress;

enum { CUR_ROUND, CUR_N, CUR_NEXT, CUR_ROUNDS, CUR_COUNTS, CUR_WORDS = CUR_COUNTS + STZ_MAX_ROUNDS };

static t2s_status save_parts_progress(stz_ctx *c, void *user)
{
    const parts_progress *p = user;
    const stz_object *so = &c->objects[p->oi];
    char k[64];
    uint32_t st[CUR_WORDS] = {[CUR_ROUND] = (uint32_t)p->round, [CUR_N] = p->n, [CUR_NEXT] = (uint32_t)p->next,
                              [CUR_ROUNDS] = (uint32_t)so->rounds};
    memcpy(st + CUR_COUNTS, so->round_counts, sizeof so->round_counts);
    key_of(k, sizeof k, p->oi, "cur.state");
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, st, sizeof st));
    key_of(k, sizeof k, p->oi, "cur.labels");
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, p->label, sizeof(uint32_t) * c->scene.objects[p->oi].mesh.nf));
    uint32_t *ab = malloc(sizeof(uint32_t) * 2 * (p->adj->n ? p->adj->n : 1));
    if (!ab) return T2S_NOMEM("malloc(adjacency)");
    memcpy(ab, p->adj->a, sizeof(uint32_t) * p->adj->n);
    memcpy(ab + p->adj->n, p->adj->b, sizeof(uint32_t) * p->adj->n);
    key_of(k, sizeof k, p->oi, "cur.adj");
    t2s_status s = t2s_ckpt_put(&c->ckpt, k, ab, sizeof(uint32_t) * 2 * p->adj->n);
    free(ab);
    T2S_TRY(s);
    const stz_generalisation *g = &so->parts_gen;
    float gen[7] = {(float)g->done, g->train_before, g->train_after, g->heldout_before, g->heldout_after,
                    p->gen->train_before, p->gen->heldout_before};
    key_of(k, sizeof k, p->oi, "cur.gen");
    T2S_TRY(t2s_ckpt_put(&c->ckpt, k, gen, sizeof gen));
    key_of(k, sizeof k, p->oi, "cur.pal");
    return stz_palette_save(p->pal, &c->ckpt, k);
}

/* The discovery state of object oi saved inside a round, when there is one: *round >= 1 then,
 * with the labels (malloc'd), their count and adjacency, the object's round counts and last
 * losses restored, and *next the steps of the round already done. */
static t2s_status restore_parts_progress(stz_ctx *c, uint32_t oi, int *round, uint64_t *next, uint32_t **label,
                                         uint32_t *n, t2s_label_adj *adj)
{
    stz_object *so = &c->objects[oi];
    const uint32_t nf = c->scene.objects[oi].mesh.nf;
    char k[64];
    *round = 0;
    key_of(k, sizeof k, oi, "cur.state");
    if (!t2s_ckpt_get(&c->ckpt, k)) return T2S_OK;
    uint32_t st[CUR_WORDS];
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, st, sizeof st, c->ckpt_path));
    key_of(k, sizeof k, oi, "cur.adj");
    const t2s_ckpt_entry *e = t2s_ckpt_get(&c->ckpt, k);
    if (!e || e->size % (2 * sizeof(uint32_t)))
        return t2s_fail(T2S_E_INPUT, "%s: checkpoint entry '%s' is missing or malformed", c->ckpt_path, k);
    adj->n = (uint32_t)(e->size / (2 * sizeof(uint32_t)));
    adj->a = malloc(sizeof(uint32_t) * (adj->n ? adj->n : 1));
    adj->b = malloc(sizeof(uint32_t) * (adj->n ? adj->n : 1));
    *label = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    if (!adj->a || !adj->b || !*label) return T2S_NOMEM("malloc(parts progress)");
    memcpy(adj->a, e->data, sizeof(uint32_t) * adj->n);
    memcpy(adj->b, e->data + sizeof(uint32_t) * adj->n, sizeof(uint32_t) * adj->n);
    key_of(k, sizeof k, oi, "cur.labels");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, *label, sizeof(uint32_t) * nf, c->ckpt_path));
    float gen[7];
    key_of(k, sizeof k, oi, "cur.gen");
    T2S_TRY(t2s_ckpt_read_exact(&c->ckpt, k, gen, sizeof gen, c->ckpt_path));
    so->parts_gen = (stz_generalisation){(int)gen[0], gen[1], gen[2], gen[3], gen[4]};
    so->rounds = (int)st[CUR_ROUNDS];
    memcpy(so->round_counts, st + CUR_COUNTS, sizeof so->round_counts);
    *round = (int)st[CUR_ROUND];
    *n = st[CUR_N];
    *next = st[CUR_NEXT];
    return T2S_OK;
}

/* One round: optimise one colour per label from grey, on new views every step; returns the
 * colours (n×3) and leaves the round's train/held-out losses in the object's parts_gen. With
 * start > 0 the round continues from its checkpointed state after `start` steps. */
static t2s_status optimise_round(stz_ctx *c, uint32_t oi, int round, const uint32_t *label, uint32_t n,
                                 const t2s_label_adj *adj, uint64_t start, float *colors)
{
    const t2s_settings *S = c->S;
    const t2s_scene_object *o = &c->scene.objects[oi];
    t2s_clip_guide *clip = c->clip;
    const uint32_t size = clip ? (uint32_t)clip->image_size : (uint32_t)S->parts.size;
    const uint32_t per = (uint32_t)S->parts.views;
    const stz_view_stream stream = {.o = o, .key = t2s_rng_key(S->seed, 2, ((uint64_t)oi << 8) | (uint64_t)round),
                                    .per = per, .fresh = S->fresh_views};
    const uint32_t n_sets = stz_stream_sets(&stream);
    t2s_mesh sm;
    uint32_t *gov;
    T2S_TRY(stz_split_by_group(&o->mesh, label, &sm, &gov));
    t2s_render_geom geom;
    t2s_status s = t2s_render_geom_upload(c->gpu, &sm, &geom);
    t2s_render_view *views = calloc((size_t)n_sets * per, sizeof *views);
    int *labels = calloc((size_t)n_sets * per, sizeof *labels);
    stz_fit fit = {0};
    stz_palette pal = {0};
    gpu_seq *seq[STZ_FIXED_SETS] = {0};
    float *text = NULL;
    int32_t *view_text = calloc((size_t)n_sets * per, sizeof *view_text); /* one prompt: "a <class>" */
    stz_generalisation gen = {0};
    if (s != T2S_OK) goto out;
    if (!views || !labels || !view_text) { s = T2S_NOMEM("allocation"); goto out; }
    if ((s = stz_stream_initial(&stream, views, labels)) != T2S_OK) goto out;
    stz_fit_desc fd = {.n_sets = n_sets, .views_per_set = per, .size = size, .views = views, .masked = 1,
                       .target_hist = c->target_hist, .hist_weight = clip ? 0.0f : 1.0f};
    if (clip) {
        char prompt[2048]; /* longer than any 77-token prompt: CLIP, not snprintf, cuts (and says so) */
        stz_prompt_class(o, prompt, sizeof prompt);
        text = malloc(sizeof(float) * clip->proj_dim);
        if (!text) { s = T2S_NOMEM("malloc(text)"); goto out; }
        if ((s = t2s_clip_guide_text(clip, prompt, text)) != T2S_OK) goto out;
        fd.clip = clip, fd.clip_weight = 1.0f, fd.texts = text, fd.n_texts = 1, fd.view_text = view_text, fd.warp = 1;
    }
    if ((s = stz_fit_create(c->gpu, &geom, &fd, &fit)) != T2S_OK) goto out;
    if ((s = stz_palette_create(c->gpu, n, NULL, 0, NULL, sm.nv, gov, S->parts.lr, &pal)) != T2S_OK) goto out;
    for (uint32_t k = 0; k < n_sets; k++) {
        if ((s = gpu_seq_create(c->gpu, &seq[k])) != T2S_OK) goto out;
        stz_palette_record_forward(&pal, seq[k]);
        stz_fit_record(&fit, seq[k], k, pal.main.col.buf, pal.main.gcol.buf);
        stz_palette_record_step(&pal, seq[k]);
        if ((s = gpu_seq_end(seq[k])) != T2S_OK) goto out;
    }
    parts_eval_ctx ev = {&pal, &fit};
    const uint32_t n_held = (uint32_t)S->heldout_views;
    const uint32_t n_train = n_held < (uint32_t)S->parts.iterations * per ? n_held : (uint32_t)S->parts.iterations * per;
    char pk[64];
    key_of(pk, sizeof pk, oi, "cur.pal");
    if (start > 0) { /* the round's palette and before-training losses as checkpointed */
        float g[7];
        char gk[64];
        key_of(gk, sizeof gk, oi, "cur.gen");
        if ((s = t2s_ckpt_read_exact(&c->ckpt, gk, g, sizeof g, c->ckpt_path)) != T2S_OK) goto out;
        gen.train_before = g[5], gen.heldout_before = g[6];
        if ((s = stz_palette_load(&pal, &c->ckpt, pk, c->ckpt_path)) != T2S_OK) goto out;
    } else if (n_held) {
        if ((s = parts_eval(&fit, &ev, &stream, 0, n_train, &gen.train_before)) != T2S_OK) goto out;
        if ((s = parts_eval(&fit, &ev, &stream, 1, n_held, &gen.heldout_before)) != T2S_OK) goto out;
    }
    char item[80], curve[128];
    snprintf(item, sizeof item, "%s r%d", o->id, round);
    snprintf(curve, sizeof curve, "parts/%s/round%d", o->id, round);
    for (int it = (int)start; it < S->parts.iterations; it++) {
        /* new cameras, backgrounds and warps every step, from (seed, object, round, step) */
        uint32_t set;
        uint64_t aug;
        if ((s = stz_stream_step(&stream, (uint64_t)it, views, labels, &set, &aug)) != T2S_OK) goto out;
        if ((s = stz_fit_set_views(&fit, set, views, view_text)) != T2S_OK) goto out;
        if ((s = stz_fit_randomize(&fit, aug)) != T2S_OK) goto out;
        if ((s = gpu_seq_run(seq[set])) != T2S_OK) goto out;
        float lh, lc;
        if ((s = stz_fit_loss(&fit, &lh, &lc)) != T2S_OK) goto out;
        float loss = clip ? lc : lh;
        t2s_runlog_curve(&c->log, curve, it, loss);
        t2s_runlog_progress(&c->log, "parts", item, it + 1, S->parts.iterations, loss);
        if (it + 1 < S->parts.iterations) {
            parts_progress pp = {oi, round, n, label, adj, &pal, (uint64_t)it + 1, &gen};
            if ((s = stz_maybe_checkpoint(c, "parts", it + 1, S->checkpoint_every, save_parts_progress, &pp)) != T2S_OK) goto out;
        }
    }
    if (n_held) {
        if ((s = parts_eval(&fit, &ev, &stream, 0, n_train, &gen.train_after)) != T2S_OK) goto out;
        if ((s = parts_eval(&fit, &ev, &stream, 1, n_held, &gen.heldout_after)) != T2S_OK) goto out;
        gen.done = 1;
        stz_log_generalisation(c, "parts", oi, round, &gen);
        c->objects[oi].parts_gen = gen;
    }
    s = stz_palette_colors(&pal, colors);
out:
    for (int k = 0; k < STZ_FIXED_SETS; k++) gpu_seq_destroy(seq[k]);
    stz_palette_destroy(&pal);
    stz_fit_destroy(&fit);
    t2s_render_geom_free(c->gpu, &geom);
    free(views);
    free(labels);
    free(text);
    free(view_text);
    free(gov);
    t2s_mesh_free(&sm);
    return s;
}

static t2s_status parts_for_object(stz_ctx *c, uint32_t oi)
{
    const t2s_settings *S = c->S;
    const t2s_scene_object *o = &c->scene.objects[oi];
    stz_object *so = &c->objects[oi];
    const uint32_t nf = o->mesh.nf;
    uint32_t *label = NULL, n = 0;
    float *colors = NULL;
    t2s_label_adj adj = {0};
    int round = 1;
    uint64_t start = 0;
    t2s_status s;
    if (c->clip) { /* inside the colour rounds before: continue there */
        int saved_round;
        s = restore_parts_progress(c, oi, &saved_round, &start, &label, &n, &adj);
        if (s != T2S_OK) { free(label); t2s_label_adj_free(&adj); return s; }
        if (saved_round > 0) { round = saved_round; goto rounds; }
    }
    t2s_clean cl;
    T2S_TRY(t2s_geom_clean(&o->mesh, NULL, &cl));
    t2s_seg_opts sopt;
    t2s_seg_opts_default(&sopt, strcmp(S->segment_method, "graph") ? T2S_SEG_KATZ : T2S_SEG_GRAPH);
    sopt.levels = (uint32_t)S->segment_levels;
    t2s_seg seg;
    int cached = 0;
    s = t2s_segment_cached(&cl.mesh, &sopt, &seg, &cached);
    if (s != T2S_OK) { t2s_clean_free(&cl); return s; }
    label = malloc(sizeof(uint32_t) * (nf ? nf : 1));
    if (!label) { t2s_seg_free(&seg); t2s_clean_free(&cl); return T2S_NOMEM("malloc(labels)"); }
    t2s_clean_labels_to_input(&cl, &o->mesh, seg.label, 0, label);
    n = t2s_parts_intersect_groups(nf, label, seg.nseg, o->mesh.face_group);
    t2s_seg_free(&seg);
    so->rounds = 0;
    so->round_counts[0] = n;
    {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "object", o->id);
        cJSON_AddNumberToObject(e, "segments", n);
        cJSON_AddBoolToObject(e, "from_cache", cached);
        t2s_runlog_event(&c->log, "segments", e);
    }
    if (!c->clip) {
        /* Without CLIP the colours come from the histogram term, which does not separate parts
         * (ΔE merging left hundreds of fragments), so skip the colour rounds and merge by
         * geometry and by the file's named groups; stage 3 colours the parts from grey. */
        t2s_parts_geo_stats st;
        s = t2s_parts_merge_geometry(&o->mesh, &cl, NULL, label, &n, &st);
        t2s_clean_free(&cl);
        colors = s == T2S_OK ? malloc(sizeof(float) * 3 * (n ? n : 1)) : NULL;
        if (s == T2S_OK && !colors) s = T2S_NOMEM("allocation");
        if (s != T2S_OK) { free(label); return s; }
        for (uint32_t i = 0; i < 3 * n; i++) colors[i] = 0.5f;
        so->rounds = 1;
        so->round_counts[1] = n;
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "object", o->id);
        cJSON_AddNumberToObject(e, "round", 1);
        cJSON_AddNumberToObject(e, "before", st.before);
        cJSON_AddNumberToObject(e, "after", n);
        cJSON_AddStringToObject(e, "by", "geometry");
        cJSON_AddNumberToObject(e, "budget", st.budget);
        cJSON_AddNumberToObject(e, "groups", st.groups);
        cJSON_AddNumberToObject(e, "merged_tiny", st.merged_tiny);
        cJSON_AddNumberToObject(e, "merged_weak", st.merged_weak);
        cJSON_AddNumberToObject(e, "merged_budget", st.merged_budget);
        cJSON_AddNumberToObject(e, "ms", 1e3 * st.seconds);
        t2s_runlog_event(&c->log, "merge", e);
        so->n_parts = n;
        free(so->part_of_face);
        so->part_of_face = label;
        free(so->part_color);
        so->part_color = colors;
        return T2S_OK;
    }
    s = t2s_label_adjacency(&cl, label, &adj);
    t2s_clean_free(&cl);
rounds:
    for (; s == T2S_OK && round <= S->parts_max_rounds && round < STZ_MAX_ROUNDS; round++, start = 0) {
        free(colors);
        colors = malloc(sizeof(float) * 3 * (n ? n : 1));
        if (!colors) { s = T2S_NOMEM("malloc(colors)"); break; }
        if ((s = optimise_round(c, oi, round, label, n, &adj, start, colors)) != T2S_OK) break;
        uint32_t m = n;
        if ((s = t2s_merge_round(nf, label, &m, &adj, &colors, S->merge_delta_e)) != T2S_OK) break;
        so->rounds = round;
        so->round_counts[round] = m;
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "object", o->id);
        cJSON_AddNumberToObject(e, "round", round);
        cJSON_AddNumberToObject(e, "before", n);
        cJSON_AddNumberToObject(e, "after", m);
        t2s_runlog_event(&c->log, "merge", e);
        int stop = m >= n;
        n = m;
        if (stop) break; /* the count stopped falling */
    }
    t2s_label_adj_free(&adj);
    if (s != T2S_OK) { free(label); free(colors); return s; }
    so->n_parts = n;
    so->part_of_face = label;
    free(so->part_color);
    so->part_color = colors; /* the starting point of stage 3 */
    return T2S_OK;
}

/* Without stage 2 the parts are the file's own groups, from grey. */
static t2s_status file_parts(stz_ctx *c, uint32_t oi)
{
    const t2s_scene_object *o = &c->scene.objects[oi];
    stz_object *so = &c->objects[oi];
    so->n_parts = o->n_parts ? o->n_parts : 1;
    so->part_of_face = malloc(sizeof(uint32_t) * (o->mesh.nf ? o->mesh.nf : 1));
    so->part_color = malloc(sizeof(float) * 3 * so->n_parts);
    if (!so->part_of_face || !so->part_color) return T2S_NOMEM("malloc(file parts)");
    for (uint32_t f = 0; f < o->mesh.nf; f++) so->part_of_face[f] = o->mesh.face_group ? o->mesh.face_group[f] : 0;
    for (uint32_t i = 0; i < 3 * so->n_parts; i++) so->part_color[i] = 0.5f;
    so->rounds = 0;
    so->round_counts[0] = so->n_parts;
    return T2S_OK;
}

t2s_status stz_stage_parts(stz_ctx *c)
{
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        int found;
        T2S_TRY(stz_restore_parts(c, oi, &found));
        if (found) continue;
        if (!(c->S->stages_mask & T2S_STAGE_PARTS)) {
            T2S_TRY(file_parts(c, oi));
            continue;
        }
        T2S_TRY(parts_for_object(c, oi));
        char prefix[32];
        snprintf(prefix, sizeof prefix, "parts.%u.cur.", oi);
        t2s_ckpt_remove_prefix(&c->ckpt, prefix); /* finished: its parts replace the state in progress */
        T2S_TRY(stz_save_parts(c, oi));
        T2S_TRY(stz_checkpoint(c));
        T2S_TRY(stz_check_stop(c, "parts"));
    }
    return T2S_OK;
}

/* Every stylize stage alone, through its entry point (style/stages.h), on a two-object scene
 * made here (one wall, one floor, a table whose file names two parts, a stool; the project's
 * box and rectangle shapes), the tiny preset made smaller still and no CLIP (the detail stage
 * on its colour terms). Each test prepares the context the earlier stages would leave —
 * running their entry points with their bits off (the neutral stand-ins: plaster on the
 * structure, the file's parts in grey) or setting the fields — runs one stage and checks that
 * stage's own effect:
 *  - structure: every element gets a library material, a name and a finite score, and the
 *    choices are in the checkpoint;
 *  - parts: part ids for every face of both objects, and no part crosses the file's own parts;
 *  - base: the colours leave the grey start and each object's masked L_hist falls;
 *  - detail: the field's output layer starts at zero, so the colours are the base colours
 *    until training moves them: afterwards they differ, within the field's 0.3 range;
 *  - output: nothing final before publishing (temporaries), then scene.glb (valid glTF),
 *    report.html, the renders and the per-object files.
 * And the stage table (stages.def) drives --stages: selectable names parse to their bits, the
 * output stage is not selectable. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "geom/shapes.h"
#include "style/services/room.h"
#include "style/stages.h"
#include "style/stylize_internal.h"
#include "testutil.h"

static char tmp[512], scene_path[700];

/* OBJ with one "g" block per mesh (groups: the file's own parts). */
static void write_obj(const char *path, const t2s_mesh *const *parts, const char *const *names, int n)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    uint32_t base = 1;
    for (int p = 0; p < n; p++)
        for (uint32_t v = 0; v < parts[p]->nv; v++)
            fprintf(f, "v %.6f %.6f %.6f\n", parts[p]->pos[3 * v], parts[p]->pos[3 * v + 1], parts[p]->pos[3 * v + 2]);
    for (int p = 0; p < n; p++) {
        if (names) fprintf(f, "g %s\n", names[p]);
        for (uint32_t t = 0; t < parts[p]->nf; t++)
            fprintf(f, "f %u %u %u\n", base + parts[p]->tri[3 * t], base + parts[p]->tri[3 * t + 1], base + parts[p]->tri[3 * t + 2]);
        base += parts[p]->nv;
    }
    fclose(f);
}

static void write_rect(const char *name, const float p0[3], const float u[3], const float v[3])
{
    t2s_mesh m;
    char path[800];
    assert_int_equal(t2s_shape_rect(p0, u, v, 4, 4, &m), T2S_OK);
    snprintf(path, sizeof path, "%s/%s", tmp, name);
    const t2s_mesh *parts[1] = {&m};
    write_obj(path, parts, NULL, 1);
    t2s_mesh_free(&m);
}

static int setup(void **state)
{
    if (tu_gpu_setup(state) != 0) return -1;
    tu_tmpdir(tmp, sizeof tmp);
    /* the room (+y up): a wall at z = -2 facing the room, a 4 x 4 m floor facing up */
    write_rect("wall.obj", (float[]){-2, 0, -2}, (float[]){4, 0, 0}, (float[]){0, 2.5f, 0});
    write_rect("floor.obj", (float[]){-2, 0, -2}, (float[]){0, 0, 4}, (float[]){4, 0, 0});
    t2s_mesh top, leg, stool;
    assert_int_equal(t2s_shape_box((float[]){-0.5f, 0.6f, -0.4f}, (float[]){0.5f, 0.7f, 0.4f}, 2, &top), T2S_OK);
    assert_int_equal(t2s_shape_box((float[]){-0.1f, 0.0f, -0.1f}, (float[]){0.1f, 0.6f, 0.1f}, 2, &leg), T2S_OK);
    assert_int_equal(t2s_shape_box((float[]){0.8f, 0.0f, 0.5f}, (float[]){1.2f, 0.45f, 0.9f}, 3, &stool), T2S_OK);
    char path[800];
    snprintf(path, sizeof path, "%s/table.obj", tmp);
    write_obj(path, (const t2s_mesh *const[]){&top, &leg}, (const char *const[]){"top", "leg"}, 2);
    snprintf(path, sizeof path, "%s/stool.obj", tmp);
    write_obj(path, (const t2s_mesh *const[]){&stool}, NULL, 1);
    t2s_mesh_free(&top), t2s_mesh_free(&leg), t2s_mesh_free(&stool);
    snprintf(scene_path, sizeof scene_path, "%s/two.json", tmp);
    tu_write_text(scene_path,
                  "{\"name\": \"two\", \"scene_text\": \"a room\", \"up\": \"+y\",\n"
                  " \"structure\": [{\"mesh\": \"wall.obj\", \"class\": \"wall\"}, {\"mesh\": \"floor.obj\", \"class\": \"floor\"}],\n"
                  " \"objects\": [{\"id\": \"table\", \"mesh\": \"table.obj\", \"class\": \"table\"},\n"
                  "             {\"id\": \"stool\", \"mesh\": \"stool.obj\", \"class\": \"stool\", \"text\": \"a small wooden stool\"}]}\n");
    return 0;
}

static int teardown(void **state)
{
    tu_rmtree(tmp);
    return tu_gpu_teardown(state);
}

/* One job's context, as t2s_stylize prepares it before the first stage. */
typedef struct fixture {
    t2s_shared shared;
    t2s_job job;
    t2s_job_result result;
    stz_ctx c;
} fixture;

static void open_job(fixture *F, const char *name, int stages_mask)
{
    memset(F, 0, sizeof *F);
    F->shared.gpu = tu_gpu;
    char target[800], out[800];
    snprintf(target, sizeof target, "%s/assets/demo/target.png", T2S_SOURCE_DIR);
    snprintf(out, sizeof out, "%s/%s", tmp, name);
    F->job = (t2s_job){.scene = scene_path, .target = strdup(target), .style = "mid-century", .out_dir = strdup(out)};
    t2s_settings *S = &F->job.settings;
    assert_int_equal(t2s_settings_preset(S, "tiny"), T2S_OK);
    S->structure_candidates = 2;
    S->parts.iterations = 3;
    S->base.iterations = 6;
    S->detail.iterations = 2;
    S->subdivide_faces = 600;
    S->eigen_count = 4;
    S->detail_without_clip = 1;
    S->stages_mask = stages_mask;
    F->result.base_loss = -1;
    stz_ctx *c = &F->c;
    *c = (stz_ctx){.shared = &F->shared, .job = &F->job, .S = S, .gpu = tu_gpu, .result = &F->result};
    t2s_ckpt_init(&c->ckpt);
    snprintf(c->out, sizeof c->out, "%s", out);
    assert_int_equal(t2s_mkdir_p(c->out), T2S_OK);
    t2s_scene_opts so = {0};
    if (t2s_scene_load(scene_path, &so, &c->scene) != T2S_OK) fail_msg("%s", t2s_last_error());
    if (stz_ctx_inputs(c) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(c->scene.n_objects, 2);
    assert_int_equal(c->scene.n_structure, 2);
    c->inputs_hash = stz_inputs_hash(c, 0, NULL);
    snprintf(c->ckpt_path, sizeof c->ckpt_path, "%s/checkpoint.t2s", c->out);
    char log[1200];
    snprintf(log, sizeof log, "%s/log.jsonl", c->out);
    assert_int_equal(t2s_runlog_open(&c->log, log), T2S_OK);
    stz_job_attach(c, NULL);
}

static void close_job(fixture *F)
{
    stz_ctx_free(&F->c);
    free((char *)F->job.target), free((char *)F->job.out_dir);
    tu_assert_no_validation_messages();
}

static void run_stage(stz_ctx *c, t2s_status (*stage)(stz_ctx *), const char *what)
{
    if (stage(c) != T2S_OK) fail_msg("%s: %s", what, t2s_last_error());
}

/* What stages 1 and 2 leave when they do not run: plaster on every element, the file's parts
 * in grey. */
static void neutral_structure_and_parts(stz_ctx *c)
{
    run_stage(c, stz_stage_structure, "structure (not selected)");
    run_stage(c, stz_stage_parts, "parts (not selected)");
    for (uint32_t j = 0; j < c->scene.n_structure; j++) assert_int_equal(c->structure[j].material, -1);
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++)
        for (uint32_t i = 0; i < 3 * c->objects[oi].n_parts; i++) assert_true(c->objects[oi].part_color[i] == 0.5f);
}

static void test_structure(void **state)
{
    (void)state;
    fixture F;
    open_job(&F, "structure", T2S_STAGE_STRUCTURE);
    stz_ctx *c = &F.c;
    run_stage(c, stz_stage_structure, "structure");
    for (uint32_t j = 0; j < c->scene.n_structure; j++) {
        const stz_structure_choice *ch = &c->structure[j];
        if (ch->material < 0) fail_msg("element %u (%s) kept the default plaster", j, c->scene.structure[j].name);
        assert_true(isfinite(ch->score) && ch->score > 0);
        assert_true(ch->name[0] && strcmp(ch->name, STZ_DEFAULT_MATERIAL) != 0);
        assert_string_not_equal(stz_material_family(c, ch->material), "?");
    }
    /* one group per class: the wall and the floor each choose */
    assert_string_equal(stz_structure_group(c, 0), "wall");
    assert_string_equal(stz_structure_group(c, 1), "floor");
    assert_non_null(t2s_ckpt_get(&c->ckpt, "structure.choice"));
    assert_null(t2s_ckpt_get(&c->ckpt, "structure.scan")); /* finished: the choices replace the scan */
    close_job(&F);
}

static void test_parts(void **state)
{
    (void)state;
    fixture F;
    open_job(&F, "parts", T2S_STAGE_PARTS);
    stz_ctx *c = &F.c;
    run_stage(c, stz_stage_parts, "parts");
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        const stz_object *so = &c->objects[oi];
        const t2s_mesh *m = &c->scene.objects[oi].mesh;
        assert_true(so->n_parts >= 1);
        assert_non_null(so->part_of_face);
        assert_non_null(so->part_color);
        assert_true(so->rounds >= 1 && so->round_counts[0] >= so->n_parts);
        for (uint32_t f = 0; f < m->nf; f++) assert_true(so->part_of_face[f] < so->n_parts);
        char key[64];
        snprintf(key, sizeof key, "parts.%u.labels", oi);
        assert_non_null(t2s_ckpt_get(&c->ckpt, key));
        /* the file's own parts bound every discovered part */
        if (m->face_group) {
            uint32_t *first = malloc(sizeof(uint32_t) * so->n_parts);
            assert_non_null(first);
            for (uint32_t p = 0; p < so->n_parts; p++) first[p] = UINT32_MAX;
            for (uint32_t f = 0; f < m->nf; f++) {
                uint32_t p = so->part_of_face[f];
                if (first[p] == UINT32_MAX) first[p] = m->face_group[f];
                else if (first[p] != m->face_group[f]) fail_msg("%s: part %u crosses the file's parts", c->scene.objects[oi].id, p);
            }
            free(first);
        }
    }
    assert_true(c->objects[0].n_parts >= 2); /* the table's top and leg at least */
    close_job(&F);
}

static void test_base(void **state)
{
    (void)state;
    fixture F;
    open_job(&F, "base", 0);
    stz_ctx *c = &F.c;
    neutral_structure_and_parts(c);
    F.job.settings.stages_mask = T2S_STAGE_BASE;
    run_stage(c, stz_stage_base, "base");
    assert_true(F.result.base_loss >= 0);
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        const stz_object *so = &c->objects[oi];
        float moved = 0;
        for (uint32_t i = 0; i < 3 * so->n_parts; i++) moved = fmaxf(moved, fabsf(so->part_color[i] - 0.5f));
        if (moved < 1e-3f) fail_msg("%s: colours still grey", c->scene.objects[oi].id);
        if (!(so->hist_after >= 0 && so->hist_after < so->hist_before))
            fail_msg("%s: masked L_hist %g -> %g, not lower", c->scene.objects[oi].id, so->hist_before, so->hist_after);
    }
    assert_non_null(t2s_ckpt_get(&c->ckpt, "base.done"));
    close_job(&F);
}

static void test_detail(void **state)
{
    (void)state;
    fixture F;
    open_job(&F, "detail", 0);
    stz_ctx *c = &F.c;
    neutral_structure_and_parts(c);
    /* what stage 3 would leave: a colour per part, away from the clamp at 0 and 1 */
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++)
        for (uint32_t p = 0; p < c->objects[oi].n_parts; p++)
            for (int k = 0; k < 3; k++) c->objects[oi].part_color[3 * p + k] = 0.3f + 0.1f * (float)k + 0.05f * (float)(p + oi);
    F.job.settings.stages_mask = T2S_STAGE_DETAIL;
    run_stage(c, stz_stage_detail, "detail");
    for (uint32_t oi = 0; oi < c->scene.n_objects; oi++) {
        const stz_object *so = &c->objects[oi];
        const t2s_mesh *d = &so->detail;
        assert_true(so->detail_done);
        assert_true(d->nv > 0 && d->col && d->face_group);
        assert_true(d->nf >= c->scene.objects[oi].mesh.nf); /* subdivided */
        float moved = 0;
        for (uint32_t f = 0; f < d->nf; f++) {
            const uint32_t p = d->face_group[f];
            assert_true(p < so->n_parts);
            for (int k = 0; k < 3; k++) {
                const float *col = d->col + 4 * d->tri[3 * f + k];
                for (int ch = 0; ch < 3; ch++) {
                    float diff = fabsf(col[ch] - so->part_color[3 * p + ch]);
                    assert_true(diff <= 0.3f + 1e-5f); /* base + 0.3·F, |F| <= 1 */
                    moved = fmaxf(moved, diff);
                }
            }
        }
        if (!(moved > 1e-6f)) fail_msg("%s: the detail colours are the base colours (the field did not train)", c->scene.objects[oi].id);
        char key[64];
        snprintf(key, sizeof key, "detail.%u.size", oi);
        assert_non_null(t2s_ckpt_get(&c->ckpt, key));
    }
    close_job(&F);
}

static int exists(const char *dir, const char *rel)
{
    char p[1400];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0 && st.st_size > 0;
}

static void test_output(void **state)
{
    (void)state;
    fixture F;
    open_job(&F, "output", 0);
    stz_ctx *c = &F.c;
    neutral_structure_and_parts(c);
    snprintf(F.job.settings.export_mode, sizeof F.job.settings.export_mode, "vertex");
    run_stage(c, stz_stage_output, "output");
    /* written under temporary names until the job publishes them */
    assert_false(exists(c->out, "scene.glb"));
    assert_true(exists(c->out, "scene.glb.tmp"));
    assert_int_equal(stz_outputs_publish(c), T2S_OK);
    static const char *files[] = {"scene.glb", "report.html", "renders/scene_00_before.png", "renders/scene_00_after.png",
                                  "renders/overview.png", "objects/table.glb", "objects/stool.glb"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        if (!exists(c->out, files[i])) fail_msg("output: %s/%s missing", c->out, files[i]);
    assert_false(exists(c->out, "scene.glb.tmp"));
    char glb[1200];
    snprintf(glb, sizeof glb, "%s/scene.glb", c->out);
    tu_validate_gltf(glb);
    close_job(&F);
}

static void test_stage_table(void **state)
{
    (void)state;
    int mask = 0;
    assert_int_equal(t2s_settings_parse_stages("parts,detail", &mask), T2S_OK);
    assert_int_equal(mask, T2S_STAGE_PARTS | T2S_STAGE_DETAIL);
    assert_int_equal(t2s_settings_parse_stages("structure,parts,base,detail", &mask), T2S_OK);
    assert_int_equal(mask, T2S_STAGE_ALL);
    assert_int_not_equal(t2s_settings_parse_stages("output", &mask), T2S_OK); /* always runs */
    t2s_clear_error();
    assert_int_equal(T2S_N_STAGES, 5);
    assert_string_equal(t2s_stage_name(T2S_STAGE_I_STRUCTURE), "structure");
    assert_string_equal(t2s_stage_name(T2S_STAGE_I_OUTPUT), "output");
    char list[128];
    t2s_stage_list(list, sizeof list, ",");
    assert_string_equal(list, "structure,parts,base,detail");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stage_table), cmocka_unit_test(test_structure), cmocka_unit_test(test_parts),
        cmocka_unit_test(test_base),        cmocka_unit_test(test_detail),    cmocka_unit_test(test_output),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

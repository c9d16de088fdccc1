/* `text2scene edit` end to end on a small scene of three demo objects (tiny preset): a moved or
 * turned object keeps its exact colours and its mesh is the original's moved; remove takes the
 * object out of scene.glb and the renders; a duplicate looks the same; an edited run can be
 * edited again (and replays its edits to the bit); bad edits change nothing and leave no folder;
 * with a tiny random CLIP model, --restyle changes only that object, and restyling it with its
 * own text gives back the run's bytes (the run's settings and seed). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "io/gltf.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512], run[700], scene[700];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

static int exists(const char *dir, const char *rel)
{
    char p[1400];
    struct stat st;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return stat(p, &st) == 0;
}

static void write_scene(const char *path)
{
    char json[4096];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\",\n"
             "               \"transform\": {\"translation\": [1, 0, -1]}},\n"
             "              {\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\", \"text\": \"a wooden chair\"},\n"
             "              {\"id\": \"rug\", \"mesh\": \"%s/assets/demo/rug.obj\", \"class\": \"rug\",\n"
             "               \"transform\": {\"translation\": [-0.5, 0, 0.8]}}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(path, json);
}

/* 1 when dir/name contains text. */
static int file_has(const char *dir, const char *name, const char *text)
{
    char path[1400], *data;
    size_t n;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (t2s_read_file(path, &data, &n) != T2S_OK) fail_msg("cannot read %s", path);
    int has = strstr(data, text) != NULL;
    free(data);
    return has;
}

static void edit_ok(const char *env, const char *args)
{
    char a[4096], err[4096];
    snprintf(a, sizeof a, "edit %s", args);
    int rc = tu_run_tool(env, a, err, sizeof err);
    if (rc != 0) fail_msg("edit %s failed (%d): %s", args, rc, err);
}

/* A node's primitives from a glb. */
typedef struct node_mesh {
    t2s_gltf_scene g;
    int node;
} node_mesh;

static int load_node(const char *dir, const char *name, node_mesh *nm)
{
    char p[1400];
    snprintf(p, sizeof p, "%s/scene.glb", dir);
    assert_int_equal(t2s_gltf_load(p, &nm->g), T2S_OK);
    nm->node = -1;
    for (uint32_t i = 0; i < nm->g.n_nodes; i++)
        if (!strcmp(nm->g.nodes[i].name, name)) nm->node = (int)i;
    return nm->node >= 0;
}

static void anchor_of(const t2s_gltf_node *n, float a[3])
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t p = 0; p < n->n_prims; p++)
        for (uint32_t v = 0; v < n->prims[p].mesh.nv; v++)
            for (int k = 0; k < 3; k++) {
                float x = n->prims[p].mesh.pos[3 * v + k];
                lo[k] = x < lo[k] ? x : lo[k], hi[k] = x > hi[k] ? x : hi[k];
            }
    a[0] = 0.5f * (lo[0] + hi[0]), a[1] = lo[1], a[2] = 0.5f * (lo[2] + hi[2]);
}

static int same_bytes(const void *a, const void *b, size_t n) { return (!a && !b) || (a && b && !memcmp(a, b, n)); }

/* Node `name` of dir_b is node `name_a` of dir_a placed by (anchor to `to`, yaw about the
 * vertical): positions to within 1e-5 m, everything else (triangles, colours, texture
 * coordinates and texture images) byte for byte. */
static void assert_placed(const char *dir_a, const char *name_a, const char *dir_b, const char *name_b, const float to[3],
                          float yaw_deg)
{
    node_mesh A, B;
    if (!load_node(dir_a, name_a, &A)) fail_msg("%s/scene.glb has no node '%s'", dir_a, name_a);
    if (!load_node(dir_b, name_b, &B)) fail_msg("%s/scene.glb has no node '%s'", dir_b, name_b);
    const t2s_gltf_node *na = &A.g.nodes[A.node], *nb = &B.g.nodes[B.node];
    assert_int_equal(na->n_prims, nb->n_prims);
    float from[3];
    anchor_of(na, from);
    const double r = yaw_deg * 3.14159265358979323846 / 180.0, c = cos(r), s = sin(r);
    double worst = 0;
    for (uint32_t p = 0; p < na->n_prims; p++) {
        const t2s_mesh *ma = &na->prims[p].mesh, *mb = &nb->prims[p].mesh;
        assert_int_equal(ma->nv, mb->nv);
        assert_int_equal(ma->nf, mb->nf);
        if (!same_bytes(ma->tri, mb->tri, sizeof(uint32_t) * 3 * ma->nf)) fail_msg("%s: triangles differ", name_b);
        if (!same_bytes(ma->col, mb->col, sizeof(float) * 4 * ma->nv)) fail_msg("%s: vertex colours differ from %s's", name_b, name_a);
        if (!same_bytes(ma->uv, mb->uv, sizeof(float) * 2 * ma->nv)) fail_msg("%s: texture coordinates differ", name_b);
        assert_int_equal(na->prims[p].texture >= 0, nb->prims[p].texture >= 0);
        if (na->prims[p].texture >= 0) {
            const t2s_image *ia = &A.g.images[na->prims[p].texture], *ib = &B.g.images[nb->prims[p].texture];
            assert_int_equal(ia->w, ib->w);
            assert_int_equal(ia->h, ib->h);
            if (!same_bytes(ia->px, ib->px, sizeof(float) * 4 * ia->w * ia->h)) fail_msg("%s: texture differs", name_b);
        }
        for (uint32_t v = 0; v < ma->nv; v++) {
            const float *q = ma->pos + 3 * v, *w = mb->pos + 3 * v;
            const double x = q[0] - from[0], z = q[2] - from[2];
            const double want[3] = {to[0] + c * x + s * z, to[1] + (q[1] - from[1]), to[2] - s * x + c * z};
            for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(w[k] - want[k]));
        }
    }
    if (worst > 1e-5) fail_msg("%s: positions are off the placed %s by up to %.2e m", name_b, name_a, worst);
    t2s_gltf_free(&A.g), t2s_gltf_free(&B.g);
}

static void assert_same_file(const char *dir_a, const char *dir_b, const char *rel)
{
    char a[1400], b[1400];
    snprintf(a, sizeof a, "%s/%s", dir_a, rel);
    snprintf(b, sizeof b, "%s/%s", dir_b, rel);
    char *x, *y;
    size_t nx, ny;
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    assert_int_equal(t2s_read_file(b, &y, &ny), T2S_OK);
    if (nx != ny || memcmp(x, y, nx)) fail_msg("%s differs between %s and %s", rel, dir_a, dir_b);
    free(x), free(y);
}

/* The object alone, seen by the same camera relative to it: the same picture but for a few
 * edge pixels (the camera is placed from the moved bounds in float). */
static void assert_similar_render(const char *dir_a, const char *dir_b, const char *rel)
{
    char a[1400], b[1400];
    snprintf(a, sizeof a, "%s/%s", dir_a, rel);
    snprintf(b, sizeof b, "%s/%s", dir_b, rel);
    t2s_image x, y;
    assert_int_equal(t2s_image_load(a, &x), T2S_OK);
    assert_int_equal(t2s_image_load(b, &y), T2S_OK);
    assert_int_equal(x.w, y.w);
    double sum = 0;
    for (size_t i = 0; i < (size_t)4 * x.w * x.h; i++) sum += fabs(x.px[i] - y.px[i]);
    const double mean = sum / (4.0 * x.w * x.h);
    printf("%s: mean |difference| %.5f\n", rel, mean);
    if (mean > 0.01) fail_msg("%s: the moved object's render differs (mean %.4f)", rel, mean);
    t2s_image_free(&x), t2s_image_free(&y);
}

static cJSON *summary_edit(const char *dir)
{
    cJSON *sum = tu_read_json(dir, "summary.json");
    cJSON *e = cJSON_DetachItemFromObject(sum, "edit");
    cJSON_Delete(sum);
    if (!e) fail_msg("%s/summary.json has no \"edit\"", dir);
    return e;
}

static int count_events(const char *dir, const char *event)
{
    char p[1400], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/log.jsonl", dir);
    assert_int_equal(t2s_read_file(p, &text, &n), T2S_OK);
    char want[64];
    snprintf(want, sizeof want, "\"event\":\"%s\"", event);
    int k = 0;
    for (const char *q = text; (q = strstr(q, want)); q++) k++;
    free(text);
    return k;
}

static int group_setup(void **state)
{
    (void)state;
    tu_tmpdir(tmp, sizeof tmp);
    snprintf(scene, sizeof scene, "%s/small.json", tmp);
    write_scene(scene);
    snprintf(run, sizeof run, "%s/run", tmp);
    char args[2048], err[4096];
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --seed 3 --out %s", scene, target, run);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) { fprintf(stderr, "stylize failed (%d): %s\n", rc, err); return -1; }
    return 0;
}

static void test_move_and_rotate_keep_the_look(void **state)
{
    (void)state;
    char out[800], args[2048];
    snprintf(out, sizeof out, "%s/moved", tmp);
    snprintf(args, sizeof args, "%s --move chair 0.25 0 0.5 --out %s", run, out);
    edit_ok(NULL, args);
    const float to[3] = {0.25f, 0, 0.5f};
    assert_placed(run, "chair", out, "chair", to, 0);
    /* the others are untouched, to the byte, and so are their own renders */
    assert_same_file(run, out, "objects/lamp.glb");
    assert_same_file(run, out, "objects/rug.glb");
    assert_same_file(run, out, "renders/lamp_after.png");
    assert_similar_render(run, out, "renders/chair_after.png");
    assert_int_equal(count_events(out, "edit"), 1);
    char report[900], *html;
    size_t n_html;
    snprintf(report, sizeof report, "%s/report.html", out);
    assert_int_equal(t2s_read_file(report, &html, &n_html), T2S_OK);
    if (!strstr(html, "move chair to (0.25, 0, 0.5). Trained again: nothing.")) fail_msg("report.html does not say what the edit did");
    free(html);
    cJSON *e = summary_edit(out);
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(e, "edits"), 0), "op")->valuestring, "move");
    assert_non_null(strstr(cJSON_GetObjectItem(e, "of")->valuestring, "/run"));
    cJSON_Delete(e);
    char glb[900];
    snprintf(glb, sizeof glb, "%s/scene.glb", out);
    tu_validate_gltf(glb);

    /* a turn about the anchor, then a move: both in one call, in order */
    snprintf(out, sizeof out, "%s/turned", tmp);
    snprintf(args, sizeof args, "%s --rotate chair 90 --move chair -0.5 0 0.25 --rotate chair 30 --out %s", run, out);
    edit_ok(NULL, args);
    const float to2[3] = {-0.5f, 0, 0.25f};
    assert_placed(run, "chair", out, "chair", to2, 120);
    assert_int_equal(count_events(out, "edit"), 3);
}

static void test_remove_duplicate_and_edit_again(void **state)
{
    (void)state;
    char out[800], again[800], args[2048];
    snprintf(out, sizeof out, "%s/rearranged", tmp);
    snprintf(args, sizeof args, "%s --remove rug --duplicate lamp lamp2 --at -1 0 0.5 --out %s", run, out);
    edit_ok(NULL, args);
    node_mesh nm;
    if (load_node(out, "rug", &nm)) fail_msg("the removed rug is still in scene.glb");
    t2s_gltf_free(&nm.g);
    assert_false(exists(out, "renders/rug_after.png"));
    assert_false(exists(out, "objects/rug.glb"));
    assert_true(exists(out, "renders/lamp2_after.png"));
    const float at[3] = {-1, 0, 0.5f};
    assert_placed(run, "lamp", out, "lamp2", at, 0);
    assert_same_file(run, out, "objects/lamp.glb");
    /* the scene renders change: the rug is gone from them */
    char a[1400], b[1400];
    snprintf(a, sizeof a, "%s/renders/overview.png", run);
    snprintf(b, sizeof b, "%s/renders/overview.png", out);
    char *x, *y;
    size_t nx, ny;
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    assert_int_equal(t2s_read_file(b, &y, &ny), T2S_OK);
    assert_false(nx == ny && !memcmp(x, y, nx));
    free(x), free(y);

    /* the report says nothing of devices when the edit runs where the run was made; an edit on
     * another device (llvmpipe at 512 bits: another name and subgroup size) says so */
    assert_false(file_has(out, "report.html", "was made on"));
    char wide[800];
    snprintf(wide, sizeof wide, "%s/wide", tmp);
    snprintf(args, sizeof args, "%s --remove rug --out %s", run, wide);
    edit_ok("LP_NATIVE_VECTOR_WIDTH=512", args);
    if (file_has(wide, "log.jsonl", "512 bits")) {
        if (!file_has(wide, "report.html", "was made on")) fail_msg("an edit on another device does not say so in its report");
        assert_true(file_has(wide, "log.jsonl", "\"the run was made on "));
    } else {
        tu_skip_note(0, "llvmpipe ignored LP_NATIVE_VECTOR_WIDTH=512 (no AVX-512): the other-device note is not checked");
    }

    /* the edited run is a finished run: edit it again */
    snprintf(again, sizeof again, "%s/again", tmp);
    snprintf(args, sizeof args, "%s --move lamp2 -1.25 0 0.75 --out %s", out, again);
    edit_ok(NULL, args);
    const float at2[3] = {-1.25f, 0, 0.75f};
    assert_placed(run, "lamp", again, "lamp2", at2, 0);
    if (load_node(again, "rug", &nm)) fail_msg("the rug came back after a second edit");
    t2s_gltf_free(&nm.g);
    cJSON *e = summary_edit(again);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(e, "all_edits")), 3);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(e, "edits")), 1);
    cJSON_Delete(e);

    /* replaying the recorded edits gives the same scene to the bit: moving lamp2 to where it is
     * writes the same scene.glb */
    char same[800];
    snprintf(same, sizeof same, "%s/same", tmp);
    snprintf(args, sizeof args, "%s --move lamp2 -1.25 0 0.75 --out %s", again, same);
    edit_ok(NULL, args);
    assert_same_file(again, same, "scene.glb");

    /* --refit-base: stage 3 runs again on the edited scene */
    char refit[800];
    snprintf(refit, sizeof refit, "%s/refit", tmp);
    snprintf(args, sizeof args, "%s --move chair 0.5 0 0 --refit-base --out %s", out, refit);
    edit_ok(NULL, args);
    e = summary_edit(refit);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(e, "refit_base")));
    cJSON_Delete(e);
    assert_true(count_events(refit, "stage_begin") > count_events(out, "stage_begin"));
}

/* nothing named like out, nor a leftover temporary folder beside it */
static void assert_no_output(const char *out)
{
    struct stat st;
    if (stat(out, &st) == 0) fail_msg("%s was written by a failed edit", out);
    DIR *d = opendir(tmp);
    const char *base = strrchr(out, '/') + 1;
    for (struct dirent *de; (de = readdir(d));)
        if (!strncmp(de->d_name, base, strlen(base))) fail_msg("a failed edit left %s/%s", tmp, de->d_name);
    closedir(d);
}

static void test_bad_edits_change_nothing(void **state)
{
    (void)state;
    char unfinished[800], cmd[4096], other[800], out[800];
    snprintf(unfinished, sizeof unfinished, "%s/unfinished", tmp);
    snprintf(cmd, sizeof cmd, "mkdir -p %s && cp %s/log.jsonl %s/checkpoint.t2s %s/", unfinished, run, run, unfinished);
    assert_int_equal(system(cmd), 0);
    /* a run whose log names another style than its checkpoint was made for */
    snprintf(other, sizeof other, "%s/otherstyle", tmp);
    snprintf(cmd, sizeof cmd, "cp -r %s %s && sed -i 's/\"style\":\"mid-century\"/\"style\":\"baroque\"/' %s/log.jsonl", run, other,
             other);
    assert_int_equal(system(cmd), 0);
    snprintf(out, sizeof out, "%s/bad", tmp);
    struct {
        const char *env, *dir, *args, *says;
    } cases[] = {
        {NULL, run, "--move sofa 0 0 0", "no object 'sofa'"},
        {NULL, run, "--remove rug --move rug 0 0 0", "no object 'rug'"},
        {NULL, run, "--duplicate lamp chair --at 0 0 0", "already taken"},
        {NULL, run, "--duplicate lamp ../x --at 0 0 0", "new id"},
        {NULL, run, "--move lamp 1 zero 0", "not a finite number"},
        {NULL, run, "--move lamp 1 2", "not a finite number"},
        {NULL, run, "--rotate lamp inf", "not a finite number"},
        {NULL, run, "--remove lamp --remove chair --remove rug", "every object"},
        {"T2S_CLIP=", run, "--restyle chair --text 'a red chair'", "needs CLIP"},
        {NULL, unfinished, "--remove lamp", "not a finished run"},
        {NULL, other, "--remove lamp", "made for other inputs"},
        {NULL, run, "", "no edits"},
    };
    char before[2][1400];
    snprintf(before[0], sizeof before[0], "%s/checkpoint.t2s", run);
    snprintf(before[1], sizeof before[1], "%s/log.jsonl", run);
    char *orig[2];
    size_t n_orig[2];
    for (int k = 0; k < 2; k++) assert_int_equal(t2s_read_file(before[k], &orig[k], &n_orig[k]), T2S_OK);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char args[2400], err[4096];
        snprintf(args, sizeof args, "edit %s %s --out %s", cases[i].dir, cases[i].args, out);
        int rc = tu_run_tool(cases[i].env, args, err, sizeof err);
        printf("%-45s -> %d: %s", cases[i].args, rc, err);
        if (rc == 0) fail_msg("edit %s succeeded", cases[i].args);
        if (!strstr(err, cases[i].says)) fail_msg("edit %s: the message does not say '%s': %s", cases[i].args, cases[i].says, err);
        int lines = 0;
        for (const char *q = err; *q; q++) lines += *q == '\n';
        if (lines != 1) fail_msg("edit %s: %d lines on stderr, expected one: %s", cases[i].args, lines, err);
        assert_no_output(out);
    }
    /* an existing folder is never written over */
    char args[2400], err[4096];
    snprintf(args, sizeof args, "edit %s --remove lamp --out %s", run, unfinished);
    assert_int_not_equal(tu_run_tool(NULL, args, err, sizeof err), 0);
    assert_non_null(strstr(err, "already exists"));
    assert_false(exists(unfinished, "summary.json"));
    for (int k = 0; k < 2; k++) {
        char *now;
        size_t n;
        assert_int_equal(t2s_read_file(before[k], &now, &n), T2S_OK);
        if (n != n_orig[k] || memcmp(now, orig[k], n)) fail_msg("%s changed", before[k]);
        free(now), free(orig[k]);
    }
}

static void test_restyle_with_tiny_clip(void **state)
{
    (void)state;
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char crun[800], args[2400], err[4096];
    snprintf(crun, sizeof crun, "%s/clip_run", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny --clip %s --out %s", scene, target, model,
             crun);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize with CLIP failed (%d): %s", rc, err);

    /* turning and moving need no CLIP, even on a run made with it; the detail mesh travels */
    char out[800];
    snprintf(out, sizeof out, "%s/clip_moved", tmp);
    snprintf(args, sizeof args, "%s --rotate lamp 90 --move lamp 1.5 0 -1 --out %s", crun, out);
    edit_ok("T2S_CLIP=", args);
    const float to[3] = {1.5f, 0, -1};
    assert_placed(crun, "lamp", out, "lamp", to, 90);

    /* a new text: the chair's detail changes, the others keep their bytes */
    snprintf(out, sizeof out, "%s/restyled", tmp);
    snprintf(args, sizeof args, "%s --restyle chair --text 'a bright red plastic chair' --clip %s --out %s", crun, model, out);
    edit_ok(NULL, args);
    assert_same_file(crun, out, "objects/lamp.glb");
    assert_same_file(crun, out, "objects/rug.glb");
    char a[1400], b[1400];
    snprintf(a, sizeof a, "%s/objects/chair.glb", crun);
    snprintf(b, sizeof b, "%s/objects/chair.glb", out);
    char *x, *y;
    size_t nx, ny;
    assert_int_equal(t2s_read_file(a, &x, &nx), T2S_OK);
    assert_int_equal(t2s_read_file(b, &y, &ny), T2S_OK);
    if (nx == ny && !memcmp(x, y, nx)) fail_msg("the restyled chair is byte-identical to the original");
    free(x), free(y);
    cJSON *e = summary_edit(out);
    const cJSON *re = cJSON_GetObjectItem(e, "retrained_detail");
    assert_int_equal(cJSON_GetArraySize(re), 1);
    assert_string_equal(cJSON_GetArrayItem(re, 0)->valuestring, "chair");
    cJSON_Delete(e);

    /* its own text again: the run's settings and seed give the run's chair back */
    snprintf(out, sizeof out, "%s/restyled_same", tmp);
    snprintf(args, sizeof args, "%s --restyle chair --text 'a wooden chair' --clip %s --out %s", crun, model, out);
    edit_ok(NULL, args);
    assert_same_file(crun, out, "objects/chair.glb");
    assert_same_file(crun, out, "scene.glb");
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_move_and_rotate_keep_the_look),
        cmocka_unit_test(test_remove_duplicate_and_edit_again),
        cmocka_unit_test(test_bad_edits_change_nothing),
        cmocka_unit_test(test_restyle_with_tiny_clip),
    };
    int failed = tu_run_tests(tests, group_setup, NULL);
    if (!failed) tu_rmtree(tmp); /* kept for a look when something failed */
    return tu_exit(failed);
}

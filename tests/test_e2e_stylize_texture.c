/* The textured export (`--export texture`, the default) against the vertex-colour export of the
 * same trained run: every object is written at its own topology with a baked base-colour
 * texture, passes the glTF validator, and looks the same as the vertex-colour result when both
 * are rendered with the project's own rasterizer (mean colour per object within 0.01 in sRGB
 * units, mean absolute pixel difference within 0.03); with CLIP (detail stage) and without. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "io/gltf.h"
#include "io/image.h"
#include "io/scene.h"
#include "render/camera.h"
#include "render/render_simple.h"
#include "testutil.h"

static char tmp[512];
static const char *target = T2S_SOURCE_DIR "/assets/demo/target.png";

enum { VIEWS = 4, SIZE = 160 };

static const t2s_gltf_node *find_node(const t2s_gltf_scene *s, const char *name)
{
    for (uint32_t i = 0; i < s->n_nodes; i++)
        if (!strcmp(s->nodes[i].name, name) && s->nodes[i].n_prims) return &s->nodes[i];
    fail_msg("no node '%s' with a mesh", name);
    return NULL;
}

/* Renders of one object from VIEWS ring cameras around the bounds of `frame` (linear colours
 * col3 or a texture). */
static void render_object(const t2s_mesh *m, const float *col3, const t2s_image *tex, const t2s_mesh *frame, float *img,
                          float *mask)
{
    float lo[3], hi[3], c[3], sc;
    t2s_mesh_bounds(frame, lo, hi);
    t2s_unit_box_transform(lo, hi, c, &sc);
    t2s_mesh u = *m;
    u.pos = malloc(sizeof(float) * 3 * m->nv);
    for (uint32_t v = 0; v < m->nv; v++)
        for (int a = 0; a < 3; a++) u.pos[3 * v + a] = (m->pos[3 * v + a] - c[a]) * sc;
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    t2s_camera cams[VIEWS];
    t2s_cameras_object_ring(VIEWS, 25.0f * 3.14159265f / 180, &vo, cams);
    t2s_render_view rv[VIEWS];
    for (int i = 0; i < VIEWS; i++) t2s_render_view_from_camera(&cams[i], 1.0f, 0.01f, 100.0f, &rv[i]);
    t2s_render_look look = {.col3 = col3, .textures = tex ? &tex : NULL, .n_textures = tex ? 1 : 0};
    assert_int_equal(t2s_render_mesh_images(tu_gpu, &u, &look, rv, VIEWS, SIZE, 1, img, mask), T2S_OK);
    free(u.pos);
}

/* out_t: a finished run exported with textures; out_v: the same run's output stage again with
 * --export vertex. Compares every object's renders. */
static void compare_exports(const char *out_t, const char *out_v, const char *scene_path)
{
    char p[1200];
    snprintf(p, sizeof p, "%s/scene.glb", out_t);
    tu_validate_gltf(p);
    t2s_gltf_scene gt, gv;
    assert_int_equal(t2s_gltf_load(p, &gt), T2S_OK);
    snprintf(p, sizeof p, "%s/scene.glb", out_v);
    assert_int_equal(t2s_gltf_load(p, &gv), T2S_OK);
    t2s_scene sc;
    assert_int_equal(t2s_scene_load(scene_path, NULL, &sc), T2S_OK);
    const size_t n = (size_t)VIEWS * 3 * SIZE * SIZE, np = (size_t)VIEWS * SIZE * SIZE;
    float *it = malloc(sizeof(float) * n), *iv = malloc(sizeof(float) * n), *mt = malloc(sizeof(float) * np),
          *mv = malloc(sizeof(float) * np);
    for (uint32_t oi = 0; oi < sc.n_objects; oi++) {
        const t2s_gltf_node *nt = find_node(&gt, sc.objects[oi].id), *nv = find_node(&gv, sc.objects[oi].id);
        assert_int_equal(nt->n_prims, 1);
        const t2s_gltf_prim *pt = &nt->prims[0], *pv = &nv->prims[0];
        /* own topology: the scene object's faces, not the subdivided copy */
        assert_int_equal(pt->mesh.nf, sc.objects[oi].mesh.nf);
        assert_true(pt->texture >= 0 && pt->mesh.uv && !pt->mesh.col);
        assert_non_null(pv->mesh.col);
        const t2s_image *tex = &gt.images[pt->texture];
        float *col3 = malloc(sizeof(float) * 3 * pv->mesh.nv);
        for (uint32_t v = 0; v < pv->mesh.nv; v++)
            for (int k = 0; k < 3; k++) col3[3 * v + k] = pv->mesh.col[4 * v + k];
        render_object(&pt->mesh, NULL, tex, &pv->mesh, it, mt);
        render_object(&pv->mesh, col3, NULL, &pv->mesh, iv, mv);
        free(col3);
        double mean_t[3] = {0}, mean_v[3] = {0}, absdiff = 0, covered = 0;
        for (size_t i = 0; i < np; i++) {
            if (mt[i] < 1.0f || mv[i] < 1.0f) continue; /* fully covered pixels in both */
            const size_t b = i / ((size_t)SIZE * SIZE), q = i % ((size_t)SIZE * SIZE);
            for (int k = 0; k < 3; k++) {
                const float a = it[(b * 3 + k) * SIZE * SIZE + q], v = iv[(b * 3 + k) * SIZE * SIZE + q];
                mean_t[k] += a, mean_v[k] += v, absdiff += fabsf(a - v) / 3;
            }
            covered++;
        }
        assert_true(covered > 200);
        double worst = 0;
        for (int k = 0; k < 3; k++) worst = fmax(worst, fabs(mean_t[k] - mean_v[k]) / covered);
        printf("%-18s %6u faces (vertex export %6u)  texture %ux%u  mean colour diff %.4f  mean |diff| %.4f\n",
               sc.objects[oi].id, pt->mesh.nf, pv->mesh.nf, tex->w, tex->h, worst, absdiff / covered);
        if (worst > 0.01 || absdiff / covered > 0.03)
            fail_msg("%s: the textured export looks different from the vertex colours (mean %.4f, |diff| %.4f)",
                     sc.objects[oi].id, worst, absdiff / covered);
    }
    free(it), free(iv), free(mt), free(mv);
    t2s_scene_free(&sc);
    t2s_gltf_free(&gt);
    t2s_gltf_free(&gv);
}

static void run_and_compare(const char *name, const char *scene, const char *extra)
{
    char args[4096], err[4096], out_t[700], out_v[700];
    snprintf(out_t, sizeof out_t, "%s/%s_texture", tmp, name);
    snprintf(out_v, sizeof out_v, "%s/%s_vertex", tmp, name);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny %s --out %s", scene, target,
             extra, out_t);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc) fail_msg("stylize failed (%d): %s", rc, err);
    snprintf(args, sizeof args, "cp -r %s %s", out_t, out_v);
    assert_int_equal(system(args), 0);
    snprintf(args, sizeof args, "stylize %s --target %s --style mid-century --preset tiny %s --resume --export vertex --out %s",
             scene, target, extra, out_v);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc) fail_msg("stylize --resume --export vertex failed (%d): %s", rc, err);
    cJSON *sum = tu_read_json(out_t, "summary.json");
    const cJSON *ex = cJSON_GetObjectItem(sum, "export");
    assert_non_null(ex);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(ex, "mode")), "texture");
    assert_true(cJSON_GetNumberValue(cJSON_GetObjectItem(ex, "scene_mb")) > 0);
    cJSON_Delete(sum);
    compare_exports(out_t, out_v, scene);
    /* `render` shows the textured scene from inside the room */
    snprintf(args, sizeof args, "render %s/scene.glb --scene --views 2 --size 64 --out %s/views", out_t, out_t);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc) fail_msg("render of the textured scene.glb failed (%d): %s", rc, err);
    snprintf(args, sizeof args, "%s/views/view_01.png", out_t);
    t2s_image im;
    assert_int_equal(t2s_image_load(args, &im), T2S_OK);
    assert_int_equal(im.w, 64);
    /* the structure's normal and roughness maps change the shaded pixels; --pbr off ignores them */
    snprintf(args, sizeof args, "render %s/scene.glb --scene --views 2 --size 64 --pbr off --out %s/flat", out_t, out_t);
    rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc) fail_msg("render --pbr off of the textured scene.glb failed (%d): %s", rc, err);
    snprintf(args, sizeof args, "%s/flat/view_01.png", out_t);
    t2s_image flat;
    assert_int_equal(t2s_image_load(args, &flat), T2S_OK);
    size_t changed = 0;
    for (size_t i = 0; i < (size_t)64 * 64; i++)
        for (int k = 0; k < 3; k++) changed += fabsf(im.px[4 * i + k] - flat.px[4 * i + k]) > 1.5f / 255;
    printf("render --pbr on vs off: %zu of %d channel values differ\n", changed, 3 * 64 * 64);
    assert_true(changed > 3 * 64 * 64 / 20);
    t2s_image_free(&flat);
    t2s_image_free(&im);
}

static void small_scene(char *path, size_t size)
{
    snprintf(path, size, "%s/small.json", tmp);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"},\n"
             "              {\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(path, json);
}

static void test_colour_only_texture_matches_vertex_colours(void **state)
{
    (void)state;
    char scene[600];
    small_scene(scene, sizeof scene);
    run_and_compare("colour", scene, "");
}

static void test_detail_texture_matches_vertex_colours(void **state)
{
    (void)state;
    char model[700];
    if (!tu_tiny_clip(tmp, model, sizeof model)) skip();
    char scene[600], extra[800];
    small_scene(scene, sizeof scene);
    snprintf(extra, sizeof extra, "--clip %s", model);
    run_and_compare("detail", scene, extra);
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_colour_only_texture_matches_vertex_colours),
        cmocka_unit_test(test_detail_texture_matches_vertex_colours),
    };
    int failed = tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown);
    if (!failed) tu_rmtree(tmp);
    return tu_exit(failed);
}

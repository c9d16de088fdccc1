/* A user texture's own maps end to end (`stylize --stages structure --preset tiny --materials DIR`,
 * CLIP off, the demo's floor and walls and its lamp): the walls pick the user texture (the
 * target is its colour, colour matching off, 12 candidates), the glb's wall materials reference its normal map
 * and a metallic-roughness map with its roughness and metallic, the walls (one material, several
 * elements) share their images, the glTF Validator passes, and a bad materials.json is exit 1
 * with one line naming the file, leaving no output. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512];

static void write_solid(const char *path, uint32_t n, float r, float g, float b)
{
    t2s_image img;
    assert_int_equal(t2s_image_alloc(&img, n, n, 1), T2S_OK);
    for (size_t p = 0; p < (size_t)n * n; p++)
        img.px[4 * p] = r, img.px[4 * p + 1] = g, img.px[4 * p + 2] = b, img.px[4 * p + 3] = 1;
    assert_int_equal(t2s_image_write_png(path, &img, 0), T2S_OK);
    t2s_image_free(&img);
}

/* A normal map of bumps: n from the gradient of sin(x) sin(y), glTF convention. */
static void write_bumps(const char *path, uint32_t n)
{
    t2s_image img;
    assert_int_equal(t2s_image_alloc(&img, n, n, 1), T2S_OK);
    for (uint32_t y = 0; y < n; y++)
        for (uint32_t x = 0; x < n; x++) {
            double a = 6.2831853 * 4 * x / n, b = 6.2831853 * 4 * y / n;
            double v[3] = { -0.6 * cos(a) * sin(b), 0.6 * sin(a) * cos(b), 1 }, l = sqrt(v[0] * v[0] + v[1] * v[1] + 1);
            float *p = img.px + 4 * ((size_t)y * n + x);
            for (int c = 0; c < 3; c++) p[c] = (float)(0.5 + 0.5 * v[c] / l);
            p[3] = 1;
        }
    assert_int_equal(t2s_image_write_png(path, &img, 0), T2S_OK);
    t2s_image_free(&img);
}

/* The JSON chunk of a .glb. */
static cJSON *glb_json(const char *path)
{
    char *data;
    size_t n;
    if (t2s_read_file(path, &data, &n) != T2S_OK) fail_msg("%s", t2s_last_error());
    uint32_t len;
    assert_true(n > 20);
    memcpy(&len, data + 12, 4);
    assert_true(20 + (size_t)len <= n);
    cJSON *j = cJSON_ParseWithLength(data + 20, len);
    free(data);
    if (!j) fail_msg("%s: the JSON chunk does not parse", path);
    return j;
}

static int tex_index(const cJSON *o, const char *key)
{
    const cJSON *t = cJSON_GetObjectItem(o, key);
    return t ? cJSON_GetObjectItem(t, "index")->valueint : -1;
}

/* tmp/walls.json (the demo's floor and walls, its lamp) and tmp/magenta.png, the target. */
static void write_inputs(void)
{
    char scene[600], target[600], path[700];
    snprintf(scene, sizeof scene, "%s/walls.json", tmp);
    snprintf(path, sizeof path,
             "{\"name\": \"walls\", \"scene_text\": \"a bedroom\", \"up\": \"+y\",\n"
             " \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},\n"
             "               {\"mesh\": \"%s/assets/demo/room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"}]}\n",
             T2S_SOURCE_DIR, T2S_SOURCE_DIR, T2S_SOURCE_DIR);
    tu_write_text(scene, path);
    snprintf(target, sizeof target, "%s/magenta.png", tmp);
    write_solid(target, 64, 0.75f, 0.1f, 0.6f);
}

static void test_user_maps_in_glb(void **state)
{
    (void)state;
    char scene[600], target[600], mats[600], path[700], out[600], args[4096], err[4096];
    snprintf(scene, sizeof scene, "%s/walls.json", tmp);
    snprintf(target, sizeof target, "%s/magenta.png", tmp);
    snprintf(mats, sizeof mats, "%s/textures", tmp);
    assert_int_equal(t2s_mkdir_p(mats), T2S_OK);
    /* the tiny preset scores a seeded subset of the library: with 16 copies of the texture (one
     * normal map between them) two thirds of the walls' candidates are the user's, so the subset
     * holds some whatever the procedural families become */
    char sidecar[8192];
    size_t at = (size_t)snprintf(sidecar, sizeof sidecar, "{");
    for (int k = 0; k < 16; k++) {
        snprintf(path, sizeof path, "%s/magenta_%02d.png", mats, k);
        write_solid(path, 64, 0.75f, 0.1f, 0.6f);
        at += (size_t)snprintf(sidecar + at, sizeof sidecar - at,
                               "%s\"magenta_%02d.png\": {\"surfaces\": [\"wall\"], \"normal\": \"bumps.png\", \"roughness\": 0.25, "
                               "\"metallic\": 0}", k ? ",\n " : "", k);
    }
    snprintf(sidecar + at, sizeof sidecar - at, "}\n");
    snprintf(path, sizeof path, "%s/bumps.png", mats);
    write_bumps(path, 128); /* twice the colour's resolution: resampled to it */
    snprintf(path, sizeof path, "%s/materials.json", mats);
    tu_write_text(path, sidecar);
    char cfg[700];
    snprintf(cfg, sizeof cfg, "%s/config.json", tmp);
    tu_write_text(cfg, "{\"structure.match_colours\": false, \"structure.candidates\": 12}");
    snprintf(out, sizeof out, "%s/run", tmp);
    snprintf(args, sizeof args, "stylize %s --target %s --style plain --preset tiny --stages structure --config %s "
             "--materials %s --out %s", scene, target, cfg, mats, out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize failed (%d): %s", rc, err);

    /* the walls picked the user texture */
    cJSON *sum = tu_read_json(out, "summary.json");
    const cJSON *e;
    int walls = 0;
    cJSON_ArrayForEach(e, cJSON_GetObjectItem(sum, "structure")) {
        if (strcmp(cJSON_GetObjectItem(e, "class")->valuestring, "wall")) continue;
        walls++;
        if (strcmp(cJSON_GetObjectItem(e, "family")->valuestring, "user"))
            fail_msg("wall %s got %s, not the user texture", cJSON_GetObjectItem(e, "element")->valuestring,
                     cJSON_GetObjectItem(e, "material")->valuestring);
    }
    cJSON_Delete(sum);
    assert_true(walls >= 2);

    char glb[700];
    snprintf(glb, sizeof glb, "%s/scene.glb", out);
    cJSON *j = glb_json(glb);
    const cJSON *nodes = cJSON_GetObjectItem(j, "nodes"), *meshes = cJSON_GetObjectItem(j, "meshes");
    const cJSON *jm = cJSON_GetObjectItem(j, "materials");
    int wall_mats = 0, base = -1, normal = -1, mr = -1, used[64], n_used = 0, n_structure = 0;
    cJSON_ArrayForEach(e, nodes) {
        const cJSON *ex = cJSON_GetObjectItem(e, "extras"), *st = ex ? cJSON_GetObjectItem(ex, "t2s_structure") : NULL;
        if (!cJSON_IsString(st)) continue;
        n_structure++;
        const cJSON *mesh = cJSON_GetArrayItem(meshes, cJSON_GetObjectItem(e, "mesh")->valueint);
        const cJSON *prim = cJSON_GetArrayItem(cJSON_GetObjectItem(mesh, "primitives"), 0);
        assert_non_null(cJSON_GetObjectItem(cJSON_GetObjectItem(prim, "attributes"), "TANGENT"));
        const cJSON *m = cJSON_GetArrayItem(jm, cJSON_GetObjectItem(prim, "material")->valueint);
        const cJSON *pbr = cJSON_GetObjectItem(m, "pbrMetallicRoughness");
        int b = tex_index(pbr, "baseColorTexture"), n = tex_index(m, "normalTexture");
        int r = tex_index(pbr, "metallicRoughnessTexture");
        if (b < 0 || n < 0 || r < 0) fail_msg("structure material %d lacks a map", n_structure);
        const int t3[3] = { b, n, r };
        for (int k = 0; k < 3; k++) {
            int seen = 0;
            for (int u = 0; u < n_used; u++) seen |= used[u] == t3[k];
            if (!seen && n_used < 64) used[n_used++] = t3[k];
        }
        if (strcmp(st->valuestring, "wall")) continue;
        if (wall_mats && (b != base || n != normal || r != mr))
            fail_msg("walls of one material use textures %d/%d/%d and %d/%d/%d: not shared", b, n, r, base, normal, mr);
        base = b, normal = n, mr = r, wall_mats++;
        assert_true(cJSON_GetObjectItem(pbr, "metallicFactor")->valuedouble == 0);
    }
    assert_int_equal(wall_mats, walls);
    /* floor and walls: two materials' images, not one set per element */
    assert_true(n_structure > walls);
    assert_int_equal(n_used, 6);
    cJSON_Delete(j);

    /* the maps are the user's: the normal map is not flat, the roughness 0.25 throughout */
    tu_validate_gltf(glb);
    char *data;
    size_t size;
    assert_int_equal(t2s_read_file(glb, &data, &size), T2S_OK);
    j = glb_json(glb);
    const cJSON *views = cJSON_GetObjectItem(j, "bufferViews"), *images = cJSON_GetObjectItem(j, "images");
    uint32_t json_len;
    memcpy(&json_len, data + 12, 4);
    const char *bin = data + 20 + json_len + 8;
    const int want[2] = { normal, mr };
    for (int k = 0; k < 2; k++) {
        const cJSON *tex = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "textures"), want[k]);
        const cJSON *im = cJSON_GetArrayItem(images, cJSON_GetObjectItem(tex, "source")->valueint);
        const cJSON *v = cJSON_GetArrayItem(views, cJSON_GetObjectItem(im, "bufferView")->valueint);
        const cJSON *off = cJSON_GetObjectItem(v, "byteOffset");
        t2s_image img;
        assert_int_equal(t2s_image_load_memory(bin + (off ? off->valueint : 0), cJSON_GetObjectItem(v, "byteLength")->valueint,
                                               "map", &img), T2S_OK);
        double lo = 1, hi = 0;
        for (size_t p = 0; p < (size_t)img.w * img.h; p++) {
            double c = img.px[4 * p + (k ? 1 : 0)];
            lo = fmin(lo, c), hi = fmax(hi, c);
        }
        if (k == 0 && hi - lo < 0.3) fail_msg("the wall normal map is flat (red %.3f..%.3f)", lo, hi);
        if (k == 1 && (fabs(lo - 0.25) > 0.01 || fabs(hi - 0.25) > 0.01))
            fail_msg("wall roughness %.3f..%.3f, want 0.25", lo, hi);
        t2s_image_free(&img);
    }
    cJSON_Delete(j);
    free(data);
}

/* A bad entry: exit 1, one line naming materials.json, nothing written as if complete. */
static void test_bad_sidecar_exit_1(void **state)
{
    (void)state;
    char mats[600], path[700], out[600], args[4096], err[4096];
    snprintf(mats, sizeof mats, "%s/bad", tmp);
    assert_int_equal(t2s_mkdir_p(mats), T2S_OK);
    snprintf(path, sizeof path, "%s/wall_a.png", mats);
    write_solid(path, 16, 0.5f, 0.5f, 0.5f);
    snprintf(path, sizeof path, "%s/materials.json", mats);
    tu_write_text(path, "{\"wall_a.png\": {\"normal\": \"wall_a_normal.png\"}}");
    snprintf(out, sizeof out, "%s/bad_run", tmp);
    snprintf(args, sizeof args, "stylize %s/walls.json --target %s/magenta.png --style x --preset tiny --stages structure "
             "--materials %s --out %s", tmp, tmp, mats, out);
    assert_int_equal(tu_run_tool(NULL, args, err, sizeof err), 1);
    /* the error is one line, the last (a note that CLIP is off comes before it), the only one naming the file */
    const char *line = strstr(err, path), *nl = line ? strchr(line, '\n') : NULL;
    if (!line || !strstr(line, "no such file \"wall_a_normal.png\"") || (nl && nl[1]) || strstr(line + 1, path))
        fail_msg("message: %s", err);

    struct stat st;
    snprintf(path, sizeof path, "%s/summary.json", out);
    assert_true(stat(path, &st) != 0);
    snprintf(path, sizeof path, "%s/scene.glb", out);
    assert_true(stat(path, &st) != 0);
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    write_inputs();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_user_maps_in_glb),
        cmocka_unit_test(test_bad_sidecar_exit_1),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* The stylized demo in Blender (tools/blender-render.py): stylize the demo bedroom (tiny preset,
 * structure stage only: the structure materials are what carry the PBR maps; the objects keep
 * their part colours), import its scene.glb headless and check what Blender made of it: one
 * mesh object per glb mesh, every mesh with UVs, images, and every structure material's normal
 * map and roughness map connected to the Principled BSDF; then one small Cycles render (one
 * sample) of a scene pose must come out as a non-blank PNG. Blender absent: skipped with 77
 * and a SKIP line, also under CI (Blender is not in tools/deps.txt); Blender without numpy in
 * its Python (Debian only recommends python3-numpy) fails, naming the import. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/gltf.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512];

/* Run tools/blender-render.py with args; its T2S-BLENDER line (or the last lines) into line. */
static int run_blender_script(const char *args, char *line, size_t size)
{
    char cmd[2048], log[700];
    snprintf(log, sizeof log, "%s/blender.log", tmp);
    snprintf(cmd, sizeof cmd, "timeout 300 python3 %s/tools/blender-render.py %s >%s 2>&1", T2S_SOURCE_DIR, args, log);
    int rc = system(cmd);
    FILE *f = fopen(log, "r");
    line[0] = 0;
    char buf[65536];
    while (f && fgets(buf, sizeof buf, f))
        if (!strncmp(buf, "T2S-BLENDER {", 13) || !line[0] || strstr(buf, "Error")) snprintf(line, size, "%s", buf);
    if (f) fclose(f);
    return rc;
}

static void test_demo_in_blender(void **state)
{
    char out[700], args[2048], err[4096], line[65536];
    snprintf(out, sizeof out, "%s/demo", tmp);
    snprintf(args, sizeof args,
             "stylize %s/assets/demo/scene.json --target %s/assets/demo/target.png --style 'mid-century style' "
             "--preset tiny --seed 3 --stages structure --out %s", T2S_SOURCE_DIR, T2S_SOURCE_DIR, out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize failed (%d): %s", rc, err);
    /* what the glb holds, to compare with what Blender imported */
    char glb[800];
    snprintf(glb, sizeof glb, "%s/scene.glb", out);
    t2s_gltf_scene s;
    if (t2s_gltf_load(glb, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    uint32_t n_mesh_nodes = 0, n_structure = 0, n_structure_materials = 0;
    for (uint32_t i = 0; i < s.n_nodes; i++) {
        n_mesh_nodes += s.nodes[i].n_prims > 0;
        n_structure += s.nodes[i].t2s_structure != NULL;
        if (!s.nodes[i].t2s_structure || !s.nodes[i].n_prims) continue;
        int first = 1; /* a base-colour image no earlier structure element uses: another material */
        for (uint32_t k = 0; k < i; k++)
            if (s.nodes[k].t2s_structure && s.nodes[k].n_prims && s.nodes[k].prims[0].texture == s.nodes[i].prims[0].texture)
                first = 0;
        n_structure_materials += first;
    }
    t2s_gltf_free(&s);

    snprintf(args, sizeof args, "'%s' --check", out);
    rc = run_blender_script(args, line, sizeof line);
    printf("blender: %.600s", line);
    if (rc != 0) fail_msg("tools/blender-render.py --check failed (%d): %s", rc, line);
    cJSON *r = cJSON_Parse(line + 12);
    if (!r) fail_msg("no T2S-BLENDER report: %s", line);
    int meshes = cJSON_GetObjectItem(r, "meshes")->valueint, images = cJSON_GetObjectItem(r, "images")->valueint;
    if ((uint32_t)meshes != n_mesh_nodes) fail_msg("Blender has %d mesh objects, the glb %u meshes", meshes, n_mesh_nodes);
    /* elements of one material share its images: three per distinct structure material */
    if (cJSON_GetObjectItem(r, "materials")->valueint < 1 || images < 3 * (int)n_structure_materials)
        fail_msg("Blender has %d images for %u structure materials (base colour, normal and roughness each)", images,
                 n_structure_materials);
    if (cJSON_GetArraySize(cJSON_GetObjectItem(r, "without_uv"))) fail_msg("meshes without UVs: %s", line);
    const cJSON *structure = cJSON_GetObjectItem(r, "structure");
    if ((uint32_t)cJSON_GetArraySize(structure) != n_structure) fail_msg("Blender lost structure extras: %s", line);
    const cJSON *nm = cJSON_GetObjectItem(r, "normal_mapped"), *rm = cJSON_GetObjectItem(r, "roughness_mapped");
    if ((uint32_t)cJSON_GetArraySize(nm) < n_structure || (uint32_t)cJSON_GetArraySize(rm) < n_structure)
        fail_msg("%d normal-mapped and %d roughness-mapped materials for %u structure elements",
                 cJSON_GetArraySize(nm), cJSON_GetArraySize(rm), n_structure);
    cJSON_Delete(r);

    snprintf(args, sizeof args, "'%s' --samples 1 --size 48 --poses 0", out);
    rc = run_blender_script(args, line, sizeof line);
    if (rc != 0) fail_msg("tools/blender-render.py render failed (%d): %s", rc, line);
    char png[800];
    snprintf(png, sizeof png, "%s/renders/blender_00.png", out);
    t2s_image im;
    if (t2s_image_load(png, &im) != T2S_OK) fail_msg("%s", t2s_last_error());
    double lo = 1, hi = 0;
    for (size_t p = 0; p < (size_t)im.w * im.h; p++) {
        double v = im.px[4 * p + 1];
        lo = v < lo ? v : lo, hi = v > hi ? v : hi;
    }
    t2s_image_free(&im);
    if (hi - lo < 0.05) fail_msg("%s is blank (green %.3f..%.3f)", png, lo, hi);
}

int main(void)
{
    const char *tool = getenv("T2S_TOOL");
    if (!tool || !*tool) { printf("SKIP: T2S_TOOL not set (run through ctest or tools/run-test.sh NAME)\n"); return 77; }
    if (system("command -v blender >/dev/null 2>&1") != 0) {
        printf("SKIP: blender is not installed (apt-get install blender python3-numpy)\n");
        return 77;
    }
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = { cmocka_unit_test(test_demo_in_blender) };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

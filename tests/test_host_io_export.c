/* .glb export: every file written here goes through the Khronos glTF Validator
 * (tools/validate-gltf.js; that part skips with a clear SKIP line when node or the npm module
 * is absent) and is loaded back and compared. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "io/export.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh.h"

static char g_dir[512];

static int setup(void **state) { tu_tmpdir(g_dir, sizeof g_dir); return 0; }
static int teardown(void **state)
{
    tu_rmtree(g_dir);
    return 0;
}

static int exists(const char *p) { struct stat st; return stat(p, &st) == 0; }

/* A unit cube-ish mesh: 8 vertices, 12 triangles, with normals, uvs and colours. */
static void make_mesh(t2s_mesh *m, int with_alpha)
{
    static const float P[24] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
    static const uint32_t T[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                   2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};
    memset(m, 0, sizeof *m);
    m->nv = 8; m->nf = 12;
    m->pos = malloc(sizeof P); memcpy(m->pos, P, sizeof P);
    m->tri = malloc(sizeof T); memcpy(m->tri, T, sizeof T);
    m->nrm = malloc(sizeof(float) * 24);
    m->uv = malloc(sizeof(float) * 16);
    m->col = malloc(sizeof(float) * 32);
    for (int i = 0; i < 8; i++) {
        for (int k = 0; k < 3; k++) m->nrm[3 * i + k] = P[3 * i + k] - 0.5f; /* not unit: exporter normalises */
        m->uv[2 * i] = P[3 * i]; m->uv[2 * i + 1] = P[3 * i + 1];
        m->col[4 * i] = i / 7.0f; m->col[4 * i + 1] = 1 - i / 7.0f; m->col[4 * i + 2] = 0.25f;
        m->col[4 * i + 3] = with_alpha ? 0.5f : 1.0f;
    }
    m->nrm[0] = m->nrm[1] = m->nrm[2] = 0; /* a zero normal: replaced by the face normal */
}

static void test_color_formats_roundtrip(void **state)
{
    t2s_mesh m;
    const t2s_export_color fmts[3] = {T2S_EXPORT_COLOR_FLOAT, T2S_EXPORT_COLOR_U8, T2S_EXPORT_COLOR_U16};
    const double tol[3] = {0, 0.5 / 255, 0.5 / 65535};
    for (int alpha = 0; alpha < 2; alpha++) {
        make_mesh(&m, alpha);
        for (int f = 0; f < 3; f++) {
            char path[1024];
            snprintf(path, sizeof path, "%s/cube_%d_%d.glb", g_dir, f, alpha);
            t2s_export_opts o = {fmts[f]};
            if (t2s_export_mesh_glb(path, &m, "cube", &o) != T2S_OK) fail_msg("%s", t2s_last_error());
            tu_validate_gltf(path);
            t2s_gltf_scene s;
            if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
            assert_int_equal(s.n_nodes, 1);
            assert_string_equal(s.nodes[0].name, "cube");
            const t2s_mesh *b = &s.nodes[0].prims[0].mesh;
            assert_int_equal(b->nv, 8);
            assert_int_equal(b->nf, 12);
            assert_memory_equal(b->tri, m.tri, sizeof(uint32_t) * 36);
            assert_memory_equal(b->pos, m.pos, sizeof(float) * 24);
            assert_non_null(b->col);
            for (int i = 0; i < 32; i++)
                if (fabs(b->col[i] - m.col[i]) > tol[f] + 1e-7)
                    fail_msg("format %d colour %d: %g vs %g", f, i, b->col[i], m.col[i]);
            for (int i = 0; i < 8; i++) {
                const float *n = b->nrm + 3 * i;
                assert_true(fabs(sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1) < 1e-6);
            }
            assert_memory_equal(b->uv, m.uv, sizeof(float) * 16);
            t2s_gltf_free(&s);
        }
        t2s_mesh_free(&m);
    }
}

static void test_tree_extras_texture(void **state)
{
    t2s_mesh a, b;
    make_mesh(&a, 0);
    make_mesh(&b, 0);
    t2s_image tex;
    assert_int_equal(t2s_image_alloc(&tex, 4, 2, 0), T2S_OK);
    for (int i = 0; i < 8; i++) { tex.px[4 * i] = i / 7.0f; tex.px[4 * i + 1] = 0.5f; tex.px[4 * i + 2] = 0; tex.px[4 * i + 3] = 1; }
    const float M[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, 0, -1, 1};
    t2s_export_material mats[2] = {{.name = "painted", .base_color = {1, 1, 1, 1}, .texture = &tex},
                                   {.name = "plain", .base_color = {0.2f, 0.3f, 0.4f, 1}, .double_sided = 1}};
    t2s_export_node nodes[4] = {
        {"room", -1, NULL, NULL, -1, NULL, NULL, NULL},
        {"Wall_1", 0, NULL, &a, 1, "wall", NULL, "wall"},
        {"bed", 0, M, NULL, -1, "bed", "a bed with white pillows", NULL},
        {"mattress", 2, NULL, &b, 0, "bed", NULL, NULL},
    };
    char path[1024];
    snprintf(path, sizeof path, "%s/scene.glb", g_dir);
    if (t2s_export_glb(path, nodes, 4, mats, 2, NULL) != T2S_OK) fail_msg("%s", t2s_last_error());
    tu_validate_gltf(path);
    t2s_gltf_scene s;
    if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(s.n_nodes, 4);
    for (int i = 0; i < 4; i++) {
        assert_string_equal(s.nodes[i].name, nodes[i].name);
        assert_int_equal(s.nodes[i].parent, nodes[i].parent);
    }
    assert_string_equal(s.nodes[1].t2s_structure, "wall");
    assert_string_equal(s.nodes[2].t2s_text, "a bed with white pillows");
    assert_null(s.nodes[3].t2s_text);
    /* the mattress sits under bed's matrix: world = translate(2,0,-1) */
    const t2s_mesh *mm = &s.nodes[3].prims[0].mesh;
    assert_true(fabs(mm->pos[3 * 6] - 3) < 1e-6 && fabs(mm->pos[3 * 6 + 2] - 0) < 1e-6);
    assert_true(fabs(s.nodes[1].prims[0].base_color[2] - 0.4f) < 1e-7);
    int ti = s.nodes[3].prims[0].texture;
    assert_true(ti >= 0);
    /* texture went through 8-bit sRGB: back in linear within one sRGB step */
    for (int i = 0; i < 8; i++) {
        double want = tex.px[4 * i], got = s.images[ti].px[4 * i];
        double step = t2s_srgb_to_linear(fminf(1, t2s_linear_to_srgb((float)want) + 1 / 255.0f)) - want;
        if (fabs(got - want) > fabs(step) + 1e-6) fail_msg("texel %d: %g vs %g", i, got, want);
    }
    t2s_gltf_free(&s);
    t2s_image_free(&tex);
    t2s_mesh_free(&a);
    t2s_mesh_free(&b);
}

static void test_shared_model_roundtrip(void **state)
{
    const char *rels[] = {"models/SheenChair/glTF/SheenChair.gltf", "models/GlamVelvetSofa/glTF-Binary/GlamVelvetSofa.glb",
                          "models/Box/glTF-Embedded/Box.gltf"};
    int done = 0;
    for (int r = 0; r < 3; r++) {
        char buf[1024], path[1024];
        const char *p = tu_shared_data(rels[r], buf, sizeof buf);
        if (!p) continue;
        t2s_mesh m;
        if (t2s_mesh_load(p, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
        /* colour every vertex by its part so COLOR_0 carries something */
        m.col = malloc(sizeof(float) * 4 * m.nv);
        for (uint32_t f = 0; f < m.nf; f++)
            for (int k = 0; k < 3; k++) {
                float *c = m.col + 4 * m.tri[3 * f + k];
                c[0] = (m.face_group[f] % 3) / 2.0f; c[1] = 0.5f; c[2] = 1 - c[0]; c[3] = 1;
            }
        snprintf(path, sizeof path, "%s/roundtrip_%d.glb", g_dir, r);
        t2s_export_opts o = {T2S_EXPORT_COLOR_U8};
        if (t2s_export_mesh_glb(path, &m, "object", &o) != T2S_OK) fail_msg("%s", t2s_last_error());
        tu_validate_gltf(path);
        t2s_mesh b;
        if (t2s_mesh_load(path, &b) != T2S_OK) fail_msg("%s", t2s_last_error());
        assert_int_equal(b.nv, m.nv);
        assert_int_equal(b.nf, m.nf);
        assert_memory_equal(b.tri, m.tri, sizeof(uint32_t) * 3 * m.nf);
        assert_memory_equal(b.pos, m.pos, sizeof(float) * 3 * m.nv);
        for (size_t i = 0; i < 4 * (size_t)m.nv; i++) assert_true(fabs(b.col[i] - m.col[i]) <= 0.5 / 255 + 1e-7);
        t2s_mesh_free(&b);
        t2s_mesh_free(&m);
        done++;
    }
    if (!done) skip();
}

static void test_bad_arguments_leave_nothing(void **state)
{
    t2s_mesh m;
    make_mesh(&m, 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/bad.glb", g_dir);
    t2s_export_node n = {"x", 0, NULL, &m, -1, NULL, NULL, NULL}; /* parent 0 is itself */
    assert_int_equal(t2s_export_glb(path, &n, 1, NULL, 0, NULL), T2S_E_USAGE);
    assert_non_null(strstr(t2s_last_error(), path));
    assert_false(exists(path));
    n.parent = -1;
    n.material = 3;
    assert_int_equal(t2s_export_glb(path, &n, 1, NULL, 0, NULL), T2S_E_USAGE);
    m.tri[5] = 99;  /* index out of range */
    n.material = -1;
    assert_int_equal(t2s_export_glb(path, &n, 1, NULL, 0, NULL), T2S_E_INPUT);
    assert_false(exists(path));
    m.tri[5] = 2;
    free(m.uv); m.uv = NULL;
    t2s_image tex;
    assert_int_equal(t2s_image_alloc(&tex, 1, 1, 1), T2S_OK);
    t2s_export_material mt = {"t", {1, 1, 1, 1}, &tex, 0};
    n.material = 0;
    assert_int_equal(t2s_export_glb(path, &n, 1, &mt, 1, NULL), T2S_E_USAGE);
    assert_false(exists(path));
    t2s_image_free(&tex);
    t2s_mesh_free(&m);
}

/* The JSON and BIN chunks of a .glb written by the exporter (4-byte aligned, JSON then BIN). */
static cJSON *read_glb(const char *path, uint8_t **bin)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)n);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    uint32_t jn;
    memcpy(&jn, b + 12, 4);
    char *json = malloc(jn + 1);
    memcpy(json, b + 20, jn);
    json[jn] = 0;
    cJSON *root = cJSON_Parse(json);
    free(json);
    assert_non_null(root);
    *bin = malloc((size_t)n - 28 - jn);
    memcpy(*bin, b + 28 + jn, (size_t)n - 28 - jn);
    free(b);
    return root;
}

static const float *accessor_floats(const cJSON *root, const uint8_t *bin, int accessor)
{
    const cJSON *a = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "accessors"), accessor);
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "bufferViews"), cJSON_GetObjectItem(a, "bufferView")->valueint);
    return (const float *)(bin + cJSON_GetObjectItem(v, "byteOffset")->valueint);
}

/* PBR maps: normalTexture, metallicRoughnessTexture and the factors are written; a mesh using a
 * normal map gets NORMAL and TANGENT (unit, perpendicular to the normal, w the handedness: the
 * bitangent cross(n, t) w runs against v, up the image, as glTF's normal maps have it; a chart
 * mirrored in v flips w); a material without maps keeps the matte factors. */
static void test_pbr_maps(void **state)
{
    t2s_mesh quads[2];
    for (int q = 0; q < 2; q++) {
        t2s_mesh *m = &quads[q];
        static const float P[12] = {0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0};
        static const uint32_t T[6] = {0, 1, 2, 0, 2, 3};
        memset(m, 0, sizeof *m);
        m->nv = 4, m->nf = 2;
        m->pos = malloc(sizeof P), memcpy(m->pos, P, sizeof P);
        m->tri = malloc(sizeof T), memcpy(m->tri, T, sizeof T);
        m->uv = malloc(sizeof(float) * 8);
        for (int i = 0; i < 4; i++) m->uv[2 * i] = P[3 * i] * 0.5f, m->uv[2 * i + 1] = q ? -P[3 * i + 1] : P[3 * i + 1];
    }
    t2s_image base, nrm, mr;
    assert_int_equal(t2s_image_alloc(&base, 4, 4, 0), T2S_OK);
    assert_int_equal(t2s_image_alloc(&nrm, 4, 4, 1), T2S_OK);
    assert_int_equal(t2s_image_alloc(&mr, 4, 4, 1), T2S_OK);
    for (int i = 0; i < 16; i++) {
        for (int k = 0; k < 4; k++) base.px[4 * i + k] = 0.5f, mr.px[4 * i + k] = k == 1 ? 0.25f : k == 3;
        nrm.px[4 * i] = 0.5f, nrm.px[4 * i + 1] = 0.5f, nrm.px[4 * i + 2] = 1, nrm.px[4 * i + 3] = 1;
    }
    void *npng, *mpng;
    size_t nn, mn;
    assert_int_equal(t2s_image_encode_png(&nrm, 0, &npng, &nn), T2S_OK);
    assert_int_equal(t2s_image_encode_png(&mr, 0, &mpng, &mn), T2S_OK);
    t2s_export_material mats[2] = {{.name = "brick", .base_color = {1, 1, 1, 1}, .texture = &base, .normal_png = npng,
                                    .normal_png_size = nn, .normal_scale = 0.5f, .mr_png = mpng, .mr_png_size = mn,
                                    .pbr_factors = 1, .metallic = 0, .roughness = 1},
                                   {.name = "matte", .base_color = {0.2f, 0.3f, 0.4f, 1}}};
    t2s_export_node nodes[3] = {{"room", -1, NULL, NULL, -1, NULL, NULL, NULL},
                                {"wall", 0, NULL, &quads[0], 0, NULL, NULL, "wall"},
                                {"mirrored", 0, NULL, &quads[1], 1, NULL, NULL, NULL}};
    char path[1024];
    snprintf(path, sizeof path, "%s/pbr.glb", g_dir);
    for (int pass = 0; pass < 2; pass++) {
        nodes[2].material = 1 - pass; /* pass 1: the mirrored quad also uses the normal map */
        if (t2s_export_glb(path, nodes, 3, mats, 2, NULL) != T2S_OK) fail_msg("%s", t2s_last_error());
        tu_validate_gltf(path);
        uint8_t *bin;
        cJSON *root = read_glb(path, &bin);
        const cJSON *jm = cJSON_GetObjectItem(root, "materials");
        const cJSON *m0 = cJSON_GetArrayItem(jm, 0), *m1 = cJSON_GetArrayItem(jm, 1);
        const cJSON *pbr0 = cJSON_GetObjectItem(m0, "pbrMetallicRoughness");
        assert_non_null(cJSON_GetObjectItem(pbr0, "metallicRoughnessTexture"));
        assert_non_null(cJSON_GetObjectItem(pbr0, "baseColorTexture"));
        const cJSON *nt = cJSON_GetObjectItem(m0, "normalTexture");
        assert_non_null(nt);
        assert_true(fabs(cJSON_GetObjectItem(nt, "scale")->valuedouble - 0.5) < 1e-7);
        assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(root, "images")), 3);
        assert_null(cJSON_GetObjectItem(m1, "normalTexture"));
        assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(m1, "pbrMetallicRoughness"), "roughnessFactor")->valuedouble, 1);
        for (int q = 0; q < 2; q++) {
            const cJSON *prim = cJSON_GetArrayItem(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(root, "meshes"), q), "primitives"), 0);
            const cJSON *attrs = cJSON_GetObjectItem(prim, "attributes"), *ta = cJSON_GetObjectItem(attrs, "TANGENT");
            if (q == 1 && pass == 0) { assert_null(ta); continue; }
            assert_non_null(ta);
            assert_non_null(cJSON_GetObjectItem(attrs, "NORMAL"));
            const float *t = accessor_floats(root, bin, ta->valueint);
            const float *n = accessor_floats(root, bin, cJSON_GetObjectItem(attrs, "NORMAL")->valueint);
            for (int i = 0; i < 4; i++) {
                const float *ti = t + 4 * i, *ni = n + 3 * i;
                assert_true(fabs(ti[0] - 1) < 1e-6 && fabs(ti[1]) < 1e-6 && fabs(ti[2]) < 1e-6);
                assert_true(fabs(ni[2] - 1) < 1e-6);
                /* cross(n, t) = +y; v runs along +y on quad 0 (bitangent against it: w = -1),
                   along -y on the mirrored quad 1 (w = +1) */
                assert_true(ti[3] == (q == 0 ? -1.0f : 1.0f));
            }
        }
        cJSON_Delete(root);
        free(bin);
    }
    free(npng), free(mpng);
    t2s_image_free(&base), t2s_image_free(&nrm), t2s_image_free(&mr);
    t2s_mesh_free(&quads[0]), t2s_mesh_free(&quads[1]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_color_formats_roundtrip),
        cmocka_unit_test(test_tree_extras_texture),
        cmocka_unit_test(test_shared_model_roundtrip),
        cmocka_unit_test(test_bad_arguments_leave_nothing),
        cmocka_unit_test(test_pbr_maps),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

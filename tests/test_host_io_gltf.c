/* glTF loading: the shared sample models (counts as the data README states them), and small
 * .glb files generated here for hierarchy/TRS, strips/fans/points, u8/u16/u32 indices,
 * COLOR_0, KHR_texture_transform, extras, mirroring, and every kind of bad input. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh.h"

/* ---- a shared binary chunk that every generated case refers to ---- */
enum { OFF_POS = 0, OFF_NRM = 48, OFF_UV = 96, OFF_COL = 128, OFF_I8 = 144, OFF_I16 = 148, OFF_I32 = 156,
       OFF_BAD = 172, OFF_NAN = 176, OFF_PNG = 212 };

static uint8_t *g_bin;
static size_t g_bin_len, g_png_len;

static void build_bin(void)
{
    t2s_image img;
    assert_int_equal(t2s_image_alloc(&img, 2, 2, 1), T2S_OK);
    const float px[16] = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1, 0.5f, 0.5f, 0.5f, 1};
    memcpy(img.px, px, sizeof px);
    void *png;
    assert_int_equal(t2s_image_encode_png(&img, 1, &png, &g_png_len), T2S_OK);
    t2s_image_free(&img);
    g_bin_len = OFF_PNG + ((g_png_len + 3) & ~(size_t)3);
    g_bin = calloc(1, g_bin_len);
    float pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    float nrm[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    float uv[8] = {0.25f, 0.25f, 1, 0, 0, 1, 1, 1};
    uint8_t col[16] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128};
    uint8_t i8[3] = {0, 1, 2}, bad[3] = {0, 1, 5};
    uint16_t i16[4] = {0, 1, 2, 3};
    uint32_t i32[4] = {0, 1, 2, 3};
    float nan3[9] = {0, 0, 0, NAN, 0, 0, 0, 1, 0};
    memcpy(g_bin + OFF_POS, pos, sizeof pos);
    memcpy(g_bin + OFF_NRM, nrm, sizeof nrm);
    memcpy(g_bin + OFF_UV, uv, sizeof uv);
    memcpy(g_bin + OFF_COL, col, sizeof col);
    memcpy(g_bin + OFF_I8, i8, sizeof i8);
    memcpy(g_bin + OFF_I16, i16, sizeof i16);
    memcpy(g_bin + OFF_I32, i32, sizeof i32);
    memcpy(g_bin + OFF_BAD, bad, sizeof bad);
    memcpy(g_bin + OFF_NAN, nan3, sizeof nan3);
    memcpy(g_bin + OFF_PNG, png, g_png_len);
    free(png);
}

/* accessors: 0 pos, 1 nrm, 2 uv, 3 col(u8n vec4), 4 idx u8(3), 5 idx u16(4), 6 idx u32(4),
 * 7 bad idx u8(3), 8 pos with NaN(3), 9 pos reading past its view */
static const char *COMMON =
    "\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":%zu}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":48},"
    "{\"buffer\":0,\"byteOffset\":96,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":128,\"byteLength\":16},"
    "{\"buffer\":0,\"byteOffset\":144,\"byteLength\":3},{\"buffer\":0,\"byteOffset\":148,\"byteLength\":8},"
    "{\"buffer\":0,\"byteOffset\":156,\"byteLength\":16},{\"buffer\":0,\"byteOffset\":172,\"byteLength\":3},"
    "{\"buffer\":0,\"byteOffset\":176,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":212,\"byteLength\":%zu}],"
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
    "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
    "{\"bufferView\":2,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
    "{\"bufferView\":3,\"componentType\":5121,\"normalized\":true,\"count\":4,\"type\":\"VEC4\"},"
    "{\"bufferView\":4,\"componentType\":5121,\"count\":3,\"type\":\"SCALAR\"},"
    "{\"bufferView\":5,\"componentType\":5123,\"count\":4,\"type\":\"SCALAR\"},"
    "{\"bufferView\":6,\"componentType\":5125,\"count\":4,\"type\":\"SCALAR\"},"
    "{\"bufferView\":7,\"componentType\":5121,\"count\":3,\"type\":\"SCALAR\"},"
    "{\"bufferView\":8,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
    "{\"bufferView\":0,\"componentType\":5126,\"count\":1000,\"type\":\"VEC3\"}],";

static void put32(FILE *f, uint32_t v) { fwrite(&v, 4, 1, f); }

/* Write dir/name.glb with the common chunk plus `members` (JSON object members). Returns path. */
static const char *make_glb(char *path, size_t size, const char *dir, const char *name, const char *members)
{
    char json[16384];
    int n = snprintf(json, sizeof json, "{");
    n += snprintf(json + n, sizeof json - n, COMMON, g_bin_len, g_png_len);
    n += snprintf(json + n, sizeof json - n, "%s}", members);
    while (n % 4) json[n++] = ' ';
    snprintf(path, size, "%s/%s.glb", dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite("glTF", 1, 4, f);
    put32(f, 2);
    put32(f, (uint32_t)(12 + 8 + n + 8 + g_bin_len));
    put32(f, (uint32_t)n);
    fwrite("JSON", 1, 4, f);
    fwrite(json, 1, (size_t)n, f);
    put32(f, (uint32_t)g_bin_len);
    fwrite("BIN\0", 1, 4, f);
    fwrite(g_bin, 1, g_bin_len, f);
    fclose(f);
    return path;
}

static char g_dir[512];

static int setup(void **state)
{
    build_bin();
    tu_tmpdir(g_dir, sizeof g_dir);
    return 0;
}

static int teardown(void **state)
{
    free(g_bin);
    tu_rmtree(g_dir);
    return 0;
}

static void assert_near(double a, double b, double tol, const char *what)
{
    if (!(fabs(a - b) <= tol)) fail_msg("%s: got %.9g, expected %.9g (tol %g)", what, a, b, tol);
}

/* ------------------------------------------------------------ shared models */

typedef struct model_fact { const char *rel; uint32_t nv, nf, min_prims; } model_fact;

static void test_shared_models(void **state)
{
    /* vertex/triangle counts from ../shared/data/README.md (Box: 24 v / 12 t, GlassVaseFlowers
     * not stated there: what this loader gives, kept as a regression value) */
    const model_fact facts[] = {
        {"models/Box/glTF-Binary/Box.glb", 24, 12, 1},
        {"models/Box/glTF-Embedded/Box.gltf", 24, 12, 1},
        {"models/SheenChair/glTF/SheenChair.gltf", 22459, 39936, 4},
        {"models/GlamVelvetSofa/glTF-Binary/GlamVelvetSofa.glb", 3118, 4196, 3},
        {"models/WickerChair/glTF-Binary/WickerChair.glb", 12300, 18320, 3},
        {"models/GlassVaseFlowers/glTF-Binary/GlassVaseFlowers.glb", 8550, 14036, 4},
    };
    int loaded = 0;
    for (size_t i = 0; i < sizeof facts / sizeof *facts; i++) {
        char buf[1024];
        const char *p = tu_shared_data(facts[i].rel, buf, sizeof buf);
        if (!p) continue;
        t2s_gltf_scene s;
        if (t2s_gltf_load(p, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
        assert_int_equal(s.n_vertices, facts[i].nv);
        assert_int_equal(s.n_triangles, facts[i].nf);
        uint32_t np = 0;
        for (uint32_t k = 0; k < s.n_nodes; k++) {
            np += s.nodes[k].n_prims;
            if (s.nodes[k].parent >= 0) assert_true(s.nodes[k].parent < (int)k);
            for (uint32_t j = 0; j < s.nodes[k].n_prims; j++) {
                const t2s_gltf_prim *pr = &s.nodes[k].prims[j];
                assert_int_equal(t2s_mesh_validate(&pr->mesh, facts[i].rel), T2S_OK);
                if (pr->texture >= 0) {
                    const t2s_image *im = &s.images[pr->texture];
                    assert_non_null(im->px);
                    assert_int_equal(im->srgb, 0);
                    assert_non_null(pr->mesh.uv);
                }
            }
        }
        assert_true(np >= facts[i].min_prims);
        /* t2s_mesh_load merges in node/primitive order with face_group = primitive number */
        t2s_mesh m;
        if (t2s_mesh_load(p, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
        assert_int_equal(m.nv, facts[i].nv);
        assert_int_equal(m.nf, facts[i].nf);
        assert_non_null(m.face_group);
        assert_int_equal(m.face_group[0], 0);
        assert_int_equal(m.face_group[m.nf - 1], np - 1);
        for (uint32_t f = 1; f < m.nf; f++) assert_true(m.face_group[f] >= m.face_group[f - 1]);
        t2s_mesh_free(&m);
        t2s_gltf_free(&s);
        loaded++;
    }
    if (!loaded) skip();
}

static void test_sheenchair_details(void **state)
{
    char buf[1024];
    const char *p = tu_shared_data("models/SheenChair/glTF/SheenChair.gltf", buf, sizeof buf);
    if (!p) skip();
    t2s_gltf_scene s;
    if (t2s_gltf_load(p, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    /* mesh names give the coarse parts */
    const char *want[] = {"SheenChair_fabric", "SheenChair_wood", "SheenChair_metal", "SheenChair_label"};
    for (int i = 0; i < 4; i++) {
        int found = 0;
        for (uint32_t k = 0; k < s.n_nodes; k++) found |= s.nodes[k].mesh_name && !strcmp(s.nodes[k].mesh_name, want[i]);
        if (!found) fail_msg("mesh %s not found", want[i]);
    }
    /* the fabric's albedo is decoded, linear, with the file's size */
    int textured = 0;
    for (uint32_t k = 0; k < s.n_nodes; k++)
        for (uint32_t j = 0; j < s.nodes[k].n_prims; j++)
            if (s.nodes[k].prims[j].texture >= 0) {
                const t2s_image *im = &s.images[s.nodes[k].prims[j].texture];
                assert_true(im->w > 0 && im->h > 0);
                textured++;
            }
    assert_true(textured >= 2);
    t2s_gltf_free(&s);
}

/* ------------------------------------------------------------ generated files */

static void test_hierarchy_trs_extras(void **state)
{
    char path[1024];
    /* parent: T(1,2,3) R_y(90°) S(2); child: matrix T(0,0,1); triangle (0,1,2) of the quad */
    make_glb(path, sizeof path, g_dir, "tree",
             "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
             "\"nodes\":[{\"name\":\"parent\",\"translation\":[1,2,3],\"rotation\":[0,0.70710678118654757,0,0.70710678118654757],"
             "\"scale\":[2,2,2],\"children\":[1]},"
             "{\"name\":\"child\",\"mesh\":0,\"matrix\":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1],"
             "\"extras\":{\"t2s_class\":\"bed\",\"t2s_text\":\"a red bed\",\"t2s_structure\":\"floor\",\"n\":[1,2]}}],"
             "\"meshes\":[{\"name\":\"tri\",\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1},\"indices\":4}]}]");
    t2s_gltf_scene s;
    if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(s.n_nodes, 2);
    assert_string_equal(s.nodes[0].name, "parent");
    assert_int_equal(s.nodes[0].parent, -1);
    assert_null(s.nodes[0].mesh_name);
    const t2s_gltf_node *c = &s.nodes[1];
    assert_string_equal(c->name, "child");
    assert_int_equal(c->parent, 0);
    assert_string_equal(c->mesh_name, "tri");
    assert_string_equal(c->t2s_class, "bed");
    assert_string_equal(c->t2s_text, "a red bed");
    assert_string_equal(c->t2s_structure, "floor");
    assert_non_null(strstr(c->extras_json, "\"n\":[1,2]"));
    assert_int_equal(c->n_prims, 1);
    const t2s_mesh *m = &c->prims[0].mesh;
    assert_int_equal(m->nv, 4);
    assert_int_equal(m->nf, 1);
    /* p -> T(1,2,3) R_y(90) S(2) (p + (0,0,1)); R_y(90): (x,y,z) -> (z,y,-x) */
    const double want[3][3] = {{3, 2, 3}, {3, 2, 1}, {3, 4, 3}};
    for (int v = 0; v < 3; v++)
        for (int k = 0; k < 3; k++) assert_near(m->pos[3 * v + k], want[v][k], 1e-5, "world position");
    /* normal (0,0,1) rotated: (1,0,0) */
    assert_near(m->nrm[0], 1, 1e-6, "nx"); assert_near(m->nrm[1], 0, 1e-6, "ny"); assert_near(m->nrm[2], 0, 1e-6, "nz");
    /* world matrix column 3 = translation of vertex origin */
    assert_near(c->world[12], 3, 1e-5, "world tx"); assert_near(c->world[13], 2, 1e-5, "world ty");
    assert_near(c->world[14], 3, 1e-5, "world tz");
    t2s_gltf_free(&s);
}

static void test_modes_and_index_types(void **state)
{
    char path[1024];
    make_glb(path, sizeof path, g_dir, "modes",
             "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
             "\"meshes\":[{\"primitives\":["
             "{\"attributes\":{\"POSITION\":0,\"COLOR_0\":3},\"indices\":5,\"mode\":5},"
             "{\"attributes\":{\"POSITION\":0},\"indices\":6,\"mode\":6},"
             "{\"attributes\":{\"POSITION\":0},\"mode\":0},"
             "{\"attributes\":{\"POSITION\":0},\"indices\":4}]}]");
    t2s_gltf_scene s;
    if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    assert_int_equal(s.n_nodes, 1);
    assert_int_equal(s.nodes[0].n_prims, 3); /* points skipped */
    const t2s_gltf_prim *p = s.nodes[0].prims;
    /* strip 0,1,2,3 -> (0,1,2), (1,3,2) as the glTF spec orders them */
    const uint32_t strip[6] = {0, 1, 2, 1, 3, 2}, fan[6] = {1, 2, 0, 2, 3, 0};
    assert_int_equal(p[0].mesh.nf, 2);
    assert_memory_equal(p[0].mesh.tri, strip, sizeof strip);
    assert_int_equal(p[1].mesh.nf, 2);
    assert_memory_equal(p[1].mesh.tri, fan, sizeof fan);
    assert_int_equal(p[1].prim_index, 1);
    assert_int_equal(p[2].prim_index, 3);
    assert_int_equal(p[2].mesh.nf, 1);
    /* COLOR_0 u8 normalized */
    assert_non_null(p[0].mesh.col);
    assert_near(p[0].mesh.col[0], 1, 0, "r0");
    assert_near(p[0].mesh.col[5], 1, 0, "g1");
    assert_near(p[0].mesh.col[15], 128 / 255.0, 1e-7, "a3");
    assert_null(p[1].mesh.col);
    /* merge: face_group = running primitive number; colours filled with 1 where absent */
    t2s_mesh m;
    assert_int_equal(t2s_gltf_merge(&s, &m), T2S_OK);
    assert_int_equal(m.nf, 5);
    assert_int_equal(m.nv, 12);
    const uint32_t groups[5] = {0, 0, 1, 1, 2};
    assert_memory_equal(m.face_group, groups, sizeof groups);
    assert_int_equal(m.tri[3 * 2], 4 + 1);
    assert_near(m.col[4 * 5 + 0], 1, 0, "filled colour");
    t2s_mesh_free(&m);
    t2s_gltf_free(&s);
}

static void test_texture_transform(void **state)
{
    char path[1024];
    make_glb(path, sizeof path, g_dir, "texxform",
             "\"extensionsUsed\":[\"KHR_texture_transform\",\"EXT_made_up\"],\"extensionsRequired\":[\"KHR_texture_transform\"],"
             "\"scenes\":[{\"nodes\":[0,1]}],\"nodes\":[{\"mesh\":0},{\"mesh\":1}],"
             "\"images\":[{\"bufferView\":9,\"mimeType\":\"image/png\"}],\"samplers\":[{\"wrapS\":33071,\"wrapT\":33648}],"
             "\"textures\":[{\"source\":0,\"sampler\":0}],"
             "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.25,1,1],\"baseColorTexture\":{\"index\":0,"
             "\"extensions\":{\"KHR_texture_transform\":{\"offset\":[0.5,0],\"scale\":[2,2]}}}}},"
             "{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,"
             "\"extensions\":{\"KHR_texture_transform\":{\"rotation\":1.5707963267948966}}}}}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":2},\"indices\":4,\"material\":0}]},"
             "{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":2},\"indices\":4,\"material\":1}]}]");
    t2s_gltf_scene s;
    if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    const t2s_gltf_prim *a = &s.nodes[0].prims[0], *b = &s.nodes[1].prims[0];
    assert_int_equal(a->texture, 0);
    assert_int_equal(a->wrap_s, T2S_WRAP_CLAMP);
    assert_int_equal(a->wrap_t, T2S_WRAP_MIRROR);
    assert_near(a->base_color[1], 0.25, 0, "factor");
    /* uv' = offset + scale * uv: (0.25,0.25) -> (1.0,0.5); (1,0) -> (2.5,0) */
    assert_near(a->mesh.uv[0], 1.0, 1e-6, "u0"); assert_near(a->mesh.uv[1], 0.5, 1e-6, "v0");
    assert_near(a->mesh.uv[2], 2.5, 1e-6, "u1"); assert_near(a->mesh.uv[3], 0.0, 1e-6, "v1");
    /* rotation r: u' = cos r u + sin r v, v' = -sin r u + cos r v: (1,0) -> (0,-1), (0,1) -> (1,0) */
    assert_near(b->mesh.uv[2], 0, 1e-6, "ru1"); assert_near(b->mesh.uv[3], -1, 1e-6, "rv1");
    assert_near(b->mesh.uv[4], 1, 1e-6, "ru2"); assert_near(b->mesh.uv[5], 0, 1e-6, "rv2");
    /* the texture is decoded and linear: sRGB 128/255 -> 0.2158605 */
    const t2s_image *im = &s.images[0];
    assert_int_equal(im->w, 2);
    assert_int_equal(im->srgb, 0);
    assert_near(im->px[0], 1, 1e-6, "red");
    assert_near(im->px[4 * 3], t2s_srgb_to_linear(128 / 255.0f), 1e-6, "grey linear");
    assert_near(im->px[4 * 3], 0.2158605, 1e-6, "grey linear value");
    t2s_gltf_free(&s);
}

static void test_mirror_flips_winding(void **state)
{
    char path[1024];
    make_glb(path, sizeof path, g_dir, "mirror",
             "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"scale\":[-1,1,1]}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1},\"indices\":4}]}]");
    t2s_gltf_scene s;
    if (t2s_gltf_load(path, &s) != T2S_OK) fail_msg("%s", t2s_last_error());
    const t2s_mesh *m = &s.nodes[0].prims[0].mesh;
    const uint32_t tri[3] = {0, 2, 1};
    assert_memory_equal(m->tri, tri, sizeof tri);
    assert_near(m->pos[3], -1, 0, "mirrored x");
    assert_near(m->nrm[2], 1, 1e-7, "normal kept");
    t2s_gltf_free(&s);
}

static void expect_error(const char *path, const char *needle)
{
    t2s_gltf_scene s;
    memset(&s, 0x5a, sizeof s);
    t2s_status st = t2s_gltf_load(path, &s);
    if (st == T2S_OK) fail_msg("%s loaded but should fail (%s)", path, needle);
    assert_int_equal(st, T2S_E_INPUT);
    const char *e = t2s_last_error();
    if (!strstr(e, path)) fail_msg("error does not name the file: %s", e);
    if (!strstr(e, needle)) fail_msg("error '%s' does not mention '%s'", e, needle);
    if (strchr(e, '\n')) fail_msg("error is not one line: %s", e);
    assert_int_equal(s.n_nodes, 0);
    assert_null(s.nodes);
    assert_null(s.images);
    t2s_mesh m;
    assert_int_not_equal(t2s_mesh_load(path, &m), T2S_OK);
    assert_null(m.pos);
}

static void test_bad_input(void **state)
{
    char path[1024], p2[1024];
    snprintf(path, sizeof path, "%s/missing.glb", g_dir);
    expect_error(path, "cannot open");
    expect_error(make_glb(path, sizeof path, g_dir, "badidx",
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":7}]}]"),
                 "out of range");
    expect_error(make_glb(path, sizeof path, g_dir, "nan",
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":8}}]}]"),
                 "non-finite");
    expect_error(make_glb(path, sizeof path, g_dir, "points",
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"mode\":0}]}]"),
                 "no triangles");
    expect_error(make_glb(path, sizeof path, g_dir, "overrun",
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":9}}]}]"),
                 "needs");
    expect_error(make_glb(path, sizeof path, g_dir, "draco",
                          "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],"
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":4}]}]"),
                 "KHR_draco_mesh_compression");
    expect_error(make_glb(path, sizeof path, g_dir, "cycle",
                          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[1]}],"
                          "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":4}]}]"),
                 "not a tree");
    /* truncated .glb: a good file cut short */
    make_glb(path, sizeof path, g_dir, "good",
             "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":4}]}]");
    t2s_gltf_scene ok;
    if (t2s_gltf_load(path, &ok) != T2S_OK) fail_msg("%s", t2s_last_error());
    t2s_gltf_free(&ok);
    char *data; size_t size;
    assert_int_equal(t2s_read_file(path, &data, &size), T2S_OK);
    snprintf(p2, sizeof p2, "%s/truncated.glb", g_dir);
    assert_int_equal(t2s_write_file_atomic(p2, data, size - 100), T2S_OK);
    expect_error(p2, "glb");
    snprintf(p2, sizeof p2, "%s/header-only.glb", g_dir);
    assert_int_equal(t2s_write_file_atomic(p2, data, 10), T2S_OK);
    expect_error(p2, "glb");
    free(data);
    snprintf(p2, sizeof p2, "%s/garbage.gltf", g_dir);
    assert_int_equal(t2s_write_file_atomic(p2, "{\"asset\": ", 10), T2S_OK);
    expect_error(p2, "glTF");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shared_models),
        cmocka_unit_test(test_sheenchair_details),
        cmocka_unit_test(test_hierarchy_trs_extras),
        cmocka_unit_test(test_modes_and_index_types),
        cmocka_unit_test(test_texture_transform),
        cmocka_unit_test(test_mirror_flips_winding),
        cmocka_unit_test(test_bad_input),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

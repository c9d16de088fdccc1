/* Writes the seed corpus of every fuzz harness into OUT/<harness>/ (usage: make_fuzz_seeds OUT).
 * Seeds are valid files made with the project's own writers (OFF, GLB export, CLIP config and
 * safetensors, checkpoints, settings JSON, PNG) and from its assets (demo OBJs, the demo
 * manifest, the target image scaled down, and that image in the other formats the image reader
 * takes, written by OpenImageIO: seed_images.cpp), plus a few small hand-written files in formats
 * the project reads but does not write (checkpoints no writer makes, refused settings). Nothing comes from ../shared/data. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "core/fs.h"
#include "core/hash.h"
#include "harness_fixtures.h"
#include "io/export.h"
#include "io/image.h"
#include "seed_images.h"
#include "style/job/checkpoint.h"
#include "style/settings.h"

static const char *out_root;

static void die(const char *what)
{
    fprintf(stderr, "make_fuzz_seeds: %s: %s\n", what, t2s_last_error());
    exit(1);
}

static void put(const char *harness, const char *name, const void *data, size_t size)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", out_root, harness);
    if (t2s_mkdir_p(path)) die(path);
    snprintf(path, sizeof path, "%s/%s/%s", out_root, harness, name);
    if (t2s_write_file_atomic(path, data, size)) die(path);
}

static void put_text(const char *harness, const char *name, const char *text) { put(harness, name, text, strlen(text)); }

/* Copy a file (a project asset or one written into the scratch folder) as a seed. */
static void put_file(const char *harness, const char *name, const char *src)
{
    char *data;
    size_t size;
    if (t2s_read_file(src, &data, &size)) die(src);
    put(harness, name, data, size);
    free(data);
}

/* The tokenizer-files harness reads a mode byte, then the file(s). */
static void put_tokenizer_files(const char *name, char mode, const char *a, size_t na, const char *b, size_t nb)
{
    size_t n = 1 + na + (b ? 1 + nb : 0);
    char *buf = malloc(n);
    if (!buf) die("out of memory");
    buf[0] = mode;
    memcpy(buf + 1, a, na);
    if (b) { buf[1 + na] = 0; memcpy(buf + 2 + na, b, nb); }
    put("tokenizer_files", name, buf, n);
    free(buf);
}

static void mesh_seeds(const char *scratch)
{
    char path[4200];
    if (fuzz_write_meshes(scratch)) die("meshes");
    snprintf(path, sizeof path, "%s/cube.obj", scratch);
    put_file("obj", "cube.obj", path);
    put_file("obj", "chair.obj", T2S_SOURCE_DIR "/assets/demo/chair.obj");
    put_file("obj", "painting.obj", T2S_SOURCE_DIR "/assets/demo/painting.obj");
    put_text("obj", "quads_uv_normals.obj",
             "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
             "usemtl red\ng quad\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf -4//1 -3//1 -2//1\n");
    snprintf(path, sizeof path, "%s/cube.off", scratch);
    put_file("off", "cube.off", path);
    put_text("off", "colors_comments.off", "OFF # a comment\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 255 0 0\n4 0 1 2 3\n");
    put_text("off", "coff.off", "COFF\n3 1 3\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n");
    snprintf(path, sizeof path, "%s/cube.glb", scratch);
    put_file("gltf", "cube.glb", path);
    put_file("scene_glb", "cube_unlabeled.glb", path);
}

static void gltf_seeds(const char *scratch)
{
    /* a labeled scene: structure and objects with extras, a material with a texture, a group node */
    float tri_pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    float tri_uv[] = {0, 0, 1, 0, 0, 1};
    float tri_col[] = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0.5f};
    uint32_t tri_idx[] = {0, 1, 2};
    t2s_mesh tri = {.nv = 3, .nf = 1, .pos = tri_pos, .uv = tri_uv, .col = tri_col, .tri = tri_idx};
    t2s_image tex;
    if (t2s_image_alloc(&tex, 2, 2, 1)) die("image");
    for (int i = 0; i < 16; i++) tex.px[i] = (float)(i % 5) / 4.0f;
    float shift[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 2, 0, 1, 1};
    t2s_export_material mats[] = {{.name = "paint", .base_color = {0.8f, 0.7f, 0.6f, 1}, .texture = &tex}};
    t2s_export_node nodes[] = {
        {.name = "room", .parent = -1, .material = -1},
        {.name = "Floor", .parent = 0, .mesh = &tri, .material = 0, .t2s_structure = "floor"},
        {.name = "Wall_1", .parent = 0, .mesh = &tri, .material = -1},
        {.name = "bed", .parent = -1, .matrix = shift, .mesh = &tri, .material = 0, .t2s_class = "bed", .t2s_text = "a bed"},
        {.name = "Nightstand.001", .parent = 3, .mesh = &tri, .material = -1},
    };
    char path[4200];
    snprintf(path, sizeof path, "%s/labeled.glb", scratch);
    t2s_export_opts u8 = {.color = T2S_EXPORT_COLOR_U8};
    if (t2s_export_glb(path, nodes, 5, mats, 1, &u8)) die(path);
    put_file("gltf", "labeled.glb", path);
    put_file("scene_glb", "labeled.glb", path);
    t2s_image_free(&tex);
    /* .gltf text with a data-URI buffer: one triangle, KHR_texture_transform on a sampler */
    static const char gltf[] =
        "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
        "\"nodes\":[{\"name\":\"chair\",\"mesh\":0,\"translation\":[1,0,0],\"rotation\":[0,0,0,1],\"scale\":[1,2,1],"
        "\"extras\":{\"t2s_class\":\"chair\",\"t2s_text\":\"a chair\"},\"children\":[1]},{\"name\":\"Wall_2\",\"mesh\":0}],"
        "\"meshes\":[{\"name\":\"tri\",\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"material\":0,\"mode\":4}]}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,0.5,0.5,1]}}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}],"
        "\"buffers\":[{\"byteLength\":42,\"uri\":\"data:application/octet-stream;base64,"
        "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA\"}]}";
    put_text("gltf", "triangle.gltf", gltf);
    put_text("scene_glb", "triangle.gltf", gltf);
}

/* The demo manifest with every mesh replaced by the scratch cubes (the harness's folder has
 * them), so mutations keep the structure but load in microseconds. */
static void manifest_seeds(void)
{
    char *text;
    size_t size;
    if (t2s_read_file(T2S_SOURCE_DIR "/assets/demo/scene.json", &text, &size)) die("scene.json");
    cJSON *j = cJSON_Parse(text);
    free(text);
    if (!j) die("demo scene.json does not parse");
    static const char *const meshes[] = {"cube.obj", "cube.off", "cube.glb"};
    int k = 0;
    const char *lists[] = {"structure", "objects"};
    for (int l = 0; l < 2; l++) {
        cJSON *e;
        cJSON_ArrayForEach(e, cJSON_GetObjectItem(j, lists[l])) {
            const char *mesh = l == 0 ? "cube.obj" : meshes[k++ % 3];
            cJSON_ReplaceItemInObject(e, "mesh", cJSON_CreateString(mesh));
        }
    }
    char *demo = cJSON_Print(j);
    cJSON_Delete(j);
    if (!demo) die("out of memory");
    put_text("scene_manifest", "demo_cubes.json", demo);
    free(demo);
    put_text("scene_manifest", "up_z_front_matrix.json",
             "{\"name\":\"z\",\"up\":\"+z\",\"structure\":[{\"mesh\":\"cube.off\",\"class\":\"floor\",\"group\":\"g\"}],"
             "\"objects\":[{\"id\":\"a\",\"class\":\"box\",\"mesh\":\"cube.glb\",\"front\":[0,-1,0],"
             "\"transform\":{\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}},"
             "{\"id\":\"b\",\"class\":\"box\",\"mesh\":\"cube.obj\",\"transform\":{\"scale\":[1,2,3],\"rotation_quat\":[0,0,0,1]}}]}");
}

static void clip_seeds(const char *scratch)
{
    clip_config c;
    fuzz_tiny_clip_config(&c);
    char *json = clip_config_to_json(&c);
    if (!json) die("out of memory");
    put_text("clip_config", "tiny.json", json);
    free(json);
    put_text("clip_config", "legacy_dict.json",
             "{\"projection_dim\":512,\"text_config\":{\"hidden_act\":\"gelu\"},\"text_config_dict\":{\"hidden_size\":512,"
             "\"num_attention_heads\":8},\"vision_config_dict\":{\"patch_size\":16,\"image_size\":224,\"layer_norm_eps\":1e-6}}");
    put_text("clip_config", "empty.json", "{}");
    clip_model *m;
    if (clip_model_alloc(&c, &m)) die("clip model");
    for (size_t i = 0; i < m->n_floats; i++) m->data[i] = (float)(i % 7) * 0.25f - 0.5f;
    static const struct { clip_naming naming; clip_dtype dtype; const char *name; } kinds[] = {
        {CLIP_NAMING_HF, CLIP_DTYPE_F32, "hf_f32.safetensors"},
        {CLIP_NAMING_OPENAI, CLIP_DTYPE_F16, "openai_f16.safetensors"},
        {CLIP_NAMING_HF, CLIP_DTYPE_BF16, "hf_bf16.safetensors"},
    };
    for (int i = 0; i < 3; i++) {
        char dir[4200], path[4300];
        snprintf(dir, sizeof dir, "%s/clip%d", scratch, i);
        if (clip_model_save(m, dir, kinds[i].naming, kinds[i].dtype)) die(dir);
        snprintf(path, sizeof path, "%s/model.safetensors", dir);
        put_file("safetensors", kinds[i].name, path);
    }
    clip_model_free(m);
}

static void tokenizer_seeds(const char *scratch)
{
    char dir[4200], path[4300];
    snprintf(dir, sizeof dir, "%s/vocab", scratch);
    if (fuzz_write_tiny_vocab(dir)) die(dir);
    char *vocab, *merges;
    size_t nv, nm;
    snprintf(path, sizeof path, "%s/vocab.json", dir);
    if (t2s_read_file(path, &vocab, &nv)) die(path);
    snprintf(path, sizeof path, "%s/merges.txt", dir);
    if (t2s_read_file(path, &merges, &nm)) die(path);
    put_tokenizer_files("hf_tiny", 0, vocab, nv, merges, nm);
    put_tokenizer_files("openai_short", 1, merges, nm, NULL, 0); /* too few merges: the error path */
    /* the gzip layer itself */
    snprintf(path, sizeof path, "%s/merges.txt.gz", scratch);
    gzFile gz = gzopen(path, "wb9");
    if (!gz || gzwrite(gz, merges, (unsigned)nm) != (int)nm || gzclose(gz) != Z_OK) die(path);
    char *gzdata;
    size_t ngz;
    if (t2s_read_file(path, &gzdata, &ngz)) die(path);
    put_tokenizer_files("gzip_raw", 2, gzdata, ngz, NULL, 0);
    free(gzdata);
    free(vocab);
    free(merges);

    static const char *const texts[] = {
        "a photo of a cat", "A Bed with WHITE pillows, and 3 lamps!", "&amp; &lt;b&gt; &#x41;&#65; &nbsp;&apos;&copy",
        "\xEF\xAC\x81ne \xEF\xBC\xA1\xEF\xBC\xA2 \xE2\x80\x9Cquoted\xE2\x80\x9D \xE2\x80\x98it\xE2\x80\x99s\xE2\x80\x99",
        "\xC4\xB0stanbul \xCE\x9F\xCE\x94\xCE\x9F\xCE\xA3 caf\x65\xCC\x81", "<|startoftext|>a cat<|endoftext|>",
        "\x1b[31mred\x1b[0m \xC2\x85\xC2\x93x\xC2\x94 tab\there", "they're we've I'm you'll he'd it's",
        "\xF0\x9F\x90\x88 \xE7\x8C\xAB 1234567890", "a a a a a a a a a a a a a a a a a a a a a a a a a",
    };
    for (size_t i = 0; i < sizeof texts / sizeof *texts; i++) {
        char name[32];
        snprintf(name, sizeof name, "text%02zu.txt", i);
        put_text("tokenizer_text", name, texts[i]);
    }
}

static void checkpoint_seeds(const char *scratch)
{
    t2s_ckpt c;
    t2s_ckpt_init(&c);
    float params[4] = {0.5f, -1, 2, 0};
    if (t2s_ckpt_put_u64(&c, "stage", 2) || t2s_ckpt_put(&c, "params", params, sizeof params) ||
        t2s_ckpt_put(&c, "odd_size", "abcde", 5) || t2s_ckpt_put(&c, "empty", "", 0))
        die("checkpoint");
    char path[4200];
    snprintf(path, sizeof path, "%s/run.ckpt", scratch);
    if (t2s_ckpt_save(&c, path)) die(path);
    t2s_ckpt_free(&c);
    put_file("checkpoint", "four_entries.ckpt", path);
    /* more than the first 16 slots, so that loading grows the entry table */
    t2s_ckpt_init(&c);
    for (int i = 0; i < 20; i++) {
        char name[16];
        snprintf(name, sizeof name, "e%02d", i);
        if (t2s_ckpt_put_u64(&c, name, (uint64_t)i * 977)) die("checkpoint");
    }
    if (t2s_ckpt_save(&c, path)) die(path);
    t2s_ckpt_free(&c);
    put_file("checkpoint", "twenty_entries.ckpt", path);
    /* written by hand: what t2s_ckpt_save never writes but a reader must take or refuse */
    static const struct { const char *file; int n; const char *names[3]; uint32_t sizes[3]; int pad_last, bad_hash; } raw[] = {
        {"duplicate_name.ckpt", 2, {"stage", "stage"}, {8, 8}, 1, 0},
        {"wrong_sizes.ckpt", 2, {"stage", "params"}, {4, 8}, 1, 0},
        {"unpadded_last.ckpt", 2, {"params", "odd"}, {16, 5}, 0, 0},
        {"bad_hash.ckpt", 1, {"stage"}, {8}, 1, 1},
        {"no_entries.ckpt", 0, {NULL}, {0}, 1, 0},
    };
    for (size_t r = 0; r < sizeof raw / sizeof raw[0]; r++) {
        unsigned char buf[512] = {'T', '2', 'S', 'C', 'K', 'P', 'T', '1'};
        size_t n = 8;
        memcpy(buf + n, &raw[r].n, 4), n += 4;
        for (int e = 0; e < raw[r].n; e++) {
            unsigned char data[16];
            for (uint32_t k = 0; k < raw[r].sizes[e]; k++) data[k] = (unsigned char)(k * 37 + e);
            const uint64_t size = raw[r].sizes[e], h = t2s_hash64(0, data, size) ^ (uint64_t)raw[r].bad_hash;
            memset(buf + n, 0, 64);
            memcpy(buf + n, raw[r].names[e], strlen(raw[r].names[e]));
            memcpy(buf + n + 64, &size, 8);
            memcpy(buf + n + 72, &h, 8);
            n += 80;
            memcpy(buf + n, data, size);
            n += e + 1 < raw[r].n || raw[r].pad_last ? (size + 7) / 8 * 8 : size;
        }
        put("checkpoint", raw[r].file, buf, n);
    }
}

static void settings_seeds(void)
{
    static const char *const presets[] = {"paper", "fast", "tiny"};
    for (int i = 0; i < 3; i++) {
        t2s_settings s;
        if (t2s_settings_preset(&s, presets[i])) die(presets[i]);
        char *json = t2s_settings_to_json(&s), name[32];
        if (!json) die("out of memory");
        snprintf(name, sizeof name, "%s.json", presets[i]);
        put_text("settings", name, json);
        free(json);
    }
    put_text("settings", "overrides.json",
             "{\"preset\":\"fast\",\"seed\":7,\"parts\":{\"iterations\":3,\"lr\":0.01},\"parts.segment_method\":\"graph\",\"displacement\":true}");
    /* every section nested, every field type, and each kind of refusal */
    put_text("settings", "nested_all.json",
             "{\"structure\":{\"candidates\":3,\"poses\":2,\"size\":64,\"clip_weight\":0.5,\"region_weight\":1,"
             "\"any_surface\":true,\"per_element\":false},\"parts\":{\"views\":2,\"size\":32,\"merge_delta_e\":3,"
             "\"max_rounds\":2,\"segment_method\":\"katz\",\"segment_levels\":2},\"base\":{\"views\":2,\"size\":32,"
             "\"scene_poses\":1,\"object_views\":1,\"object_clip_weight\":0.1,\"scene_clip_weight\":0.2,"
             "\"object_hist_weight\":0.3},\"views\":{\"fresh\":true,\"heldout\":2},\"detail\":{\"without_clip\":true,"
             "\"iterations\":2,\"views\":2,\"size\":32,\"lr\":0.001,\"crops\":1,\"crop_min_area\":0.1,"
             "\"crop_max_area\":0.5,\"lr_decay\":0.9,\"lr_decay_every\":10,\"subdivide_faces\":1000,"
             "\"eigen_count\":8,\"alpha\":2,\"displacement\":false},\"output\":{\"export\":\"texture\","
             "\"texture_size\":1024},\"checkpoint_every\":5}");
    static const char *const refusals[] = {
        "{\"nope\":1}", "{\"seed\":-1}", "{\"seed\":\"7\"}", "{\"seed\":1.5}", "{\"base.lr\":\"fast\"}",
        "{\"base.lr\":-1e39}", "{\"parts.segment_method\":3}", "{\"output.export\":\"a-very-long-export-mode-name\"}",
        "{\"views.fresh\":1}", "{\"structure\":[1]}", "{\"base\":{\"nope\":2}}", "{\"preset\":\"nope\"}",
        "{\"preset\":\"tiny\",\"preset\":\"paper\"}", "[]", "{\"detail\":{\"crops\":{\"x\":1}}}", "{\"base.iterations\":null}"};
    for (size_t i = 0; i < sizeof refusals / sizeof refusals[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "refused%02zu.json", i);
        put_text("settings", name, refusals[i]);
    }
}

/* A 1x1 8-bit RGB uncompressed little-endian TIFF: header, 9 IFD entries, BitsPerSample, pixel. */
static const unsigned char tiff[] = {
    'I', 'I', 42, 0, 8, 0, 0, 0, 9, 0,
    0x00, 0x01, 3, 0, 1, 0, 0, 0, 1, 0, 0, 0,   /* 256 ImageWidth 1 */
    0x01, 0x01, 3, 0, 1, 0, 0, 0, 1, 0, 0, 0,   /* 257 ImageLength 1 */
    0x02, 0x01, 3, 0, 3, 0, 0, 0, 122, 0, 0, 0, /* 258 BitsPerSample at 122 */
    0x03, 0x01, 3, 0, 1, 0, 0, 0, 1, 0, 0, 0,   /* 259 Compression none */
    0x06, 0x01, 3, 0, 1, 0, 0, 0, 2, 0, 0, 0,   /* 262 Photometric RGB */
    0x11, 0x01, 4, 0, 1, 0, 0, 0, 128, 0, 0, 0, /* 273 StripOffsets 128 */
    0x15, 0x01, 3, 0, 1, 0, 0, 0, 3, 0, 0, 0,   /* 277 SamplesPerPixel 3 */
    0x16, 0x01, 3, 0, 1, 0, 0, 0, 1, 0, 0, 0,   /* 278 RowsPerStrip 1 */
    0x17, 0x01, 4, 0, 1, 0, 0, 0, 3, 0, 0, 0,   /* 279 StripByteCounts 3 */
    0, 0, 0, 0,                                 /* no next IFD */
    8, 0, 8, 0, 8, 0,                           /* 122: 8, 8, 8 */
    200, 100, 50};                              /* 128: the pixel */

static void image_seeds(void)
{
    t2s_image target, small;
    if (t2s_image_load(T2S_SOURCE_DIR "/assets/demo/target.png", &target) || t2s_image_resize(&target, 16, 12, &small))
        die("target.png");
    t2s_image_free(&target);
    for (int alpha = 0; alpha < 2; alpha++) {
        void *png;
        size_t n;
        if (t2s_image_encode_png(&small, alpha, &png, &n)) die("png");
        put("image", alpha ? "target_small_rgba.png" : "target_small.png", png, n);
        free(png);
    }
    /* the other formats the sniffer lets through, written by OpenImageIO */
    uint8_t rgba[16 * 12 * 4];
    for (size_t i = 0; i < 16 * 12; i++)
        for (int c = 0; c < 4; c++) rgba[4 * i + c] = (uint8_t)(c < 3 ? 255.f * small.px[4 * i + c] + 0.5f : 200);
    static const struct { const char *file, *format, *type, *compression; int nch; } kinds[] = {
        {"target.jpg", "jpeg", "uint8", NULL, 3},      {"target_gray.jpg", "jpeg", "uint8", NULL, 1},
        {"target.exr", "openexr", "half", NULL, 4},    {"target_zip.exr", "openexr", "float", "zip", 3},
        {"target.webp", "webp", "uint8", NULL, 4},     {"target_lzw.tif", "tiff", "uint16", "lzw", 4},
        {"target16.png", "png", "uint16", NULL, 3},    {"target_gray.png", "png", "uint8", NULL, 2},
        {"target_rle.hdr", "hdr", "float", NULL, 3},   {"target32.bmp", "bmp", "uint8", NULL, 4},
    };
    for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        uint8_t px[16 * 12 * 4];
        for (size_t i = 0; i < 16 * 12; i++)
            for (int c = 0; c < kinds[k].nch; c++) px[kinds[k].nch * i + c] = rgba[4 * i + c];
        void *data;
        size_t n;
        if (seed_encode_image(px, 16, 12, kinds[k].nch, kinds[k].format, kinds[k].type, kinds[k].compression, &data, &n))
            continue; /* a format this OpenImageIO lacks: no seed, nothing to fuzz through it either */
        put("image", kinds[k].file, data, n);
        free(data);
    }
    t2s_image_free(&small);
    /* Radiance HDR, 2x1, flat (unencoded) RGBE pixels */
    static const unsigned char hdr[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 2\n\x80\x40\x20\x81\x10\x20\x30\x7f";
    put("image", "two.hdr", hdr, sizeof hdr - 1);
    put("image", "one_rgb.tif", tiff, sizeof tiff);
    /* 2x1 24-bit BMP */
    static const unsigned char bmp[] = {'B', 'M', 62, 0, 0, 0, 0, 0, 0, 0, 54, 0, 0, 0, 40, 0, 0, 0, 2, 0, 0, 0,
                                        1, 0, 0, 0, 1, 0, 24, 0, 0, 0, 0, 0, 8, 0, 0, 0, 0x13, 0x0b, 0, 0, 0x13, 0x0b,
                                        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 255, 0, 0};
    put("image", "two.bmp", bmp, sizeof bmp);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: make_fuzz_seeds OUT_DIR\n");
        return 2;
    }
    out_root = argv[1];
    char scratch[4000];
    snprintf(scratch, sizeof scratch, "%s/.scratch", out_root);
    if (t2s_mkdir_p(scratch)) die(scratch);
    mesh_seeds(scratch);
    gltf_seeds(scratch);
    manifest_seeds();
    clip_seeds(scratch);
    tokenizer_seeds(scratch);
    checkpoint_seeds(scratch);
    settings_seeds();
    image_seeds();
    return 0;
}

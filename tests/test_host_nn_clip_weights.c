/* CLIP weights: generated checkpoints (HF and OpenAI naming, F32/F16/BF16) load into the same
 * canonical layout; the OpenAI transposes and the HF q/k/v stacking are checked against the raw
 * file bytes; corrupt files (truncated, bad header, missing / unknown / mis-shaped tensor, bad
 * dtype, config mismatch) fail with an error naming the file and the tensor. */
#define _XOPEN_SOURCE 700
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "testutil.h"

#include "core/fs.h"
#include "nn/clip_random.h"
#include "nn/clip_weights.h"

static clip_config small_cfg(void)
{
    clip_config c;
    clip_config_small(&c, 64, 2, 4, 64, 512);
    c.text.heads = 2; /* the towers may differ */
    c.vision.mlp = 192;
    return c;
}

static char tmp_root[4096];

static int setup(void **state)
{
    tu_tmpdir(tmp_root, sizeof tmp_root);
    return 0;
}

static int teardown(void **state)
{
    tu_rmtree(tmp_root);
    return 0;
}

static void subdir(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", tmp_root, name);
}

static clip_model *load_ok(const char *dir)
{
    clip_model *m = NULL;
    if (clip_model_load(dir, &m) != T2S_OK) fail_msg("load %s: %s", dir, t2s_last_error());
    return m;
}

/* Raw view of a safetensors file for the tests (independent of the loader). */
typedef struct raw_st {
    char *bytes;
    size_t size, header_len;
    cJSON *header;
} raw_st;

static void raw_read(const char *dir, raw_st *r)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/model.safetensors", dir);
    assert_int_equal(t2s_read_file(path, &r->bytes, &r->size), T2S_OK);
    uint64_t n = 0;
    for (int i = 7; i >= 0; i--) n = (n << 8) | (unsigned char)r->bytes[i];
    r->header_len = (size_t)n;
    r->header = cJSON_ParseWithLength(r->bytes + 8, r->header_len);
    assert_non_null(r->header);
}

static float raw_f32(const raw_st *r, const char *name, size_t index)
{
    cJSON *e = cJSON_GetObjectItemCaseSensitive(r->header, name);
    if (!e) fail_msg("no tensor %s in the file", name);
    assert_string_equal(cJSON_GetObjectItem(e, "dtype")->valuestring, "F32");
    size_t off = (size_t)cJSON_GetArrayItem(cJSON_GetObjectItem(e, "data_offsets"), 0)->valuedouble;
    float v;
    memcpy(&v, r->bytes + 8 + r->header_len + off + 4 * index, 4);
    return v;
}

/* Write the raw file back with a modified header (padded with spaces to its old length so the
 * data offsets stay valid) or with its bytes cut. */
static void raw_write(const char *dir, const raw_st *r, cJSON *header, size_t cut_to)
{
    char path[4200];
    if (snprintf(path, sizeof path, "%s/model.safetensors", dir) >= (int)sizeof path) fail_msg("path too long: %s", dir);
    char *copy = malloc(r->size);
    memcpy(copy, r->bytes, r->size);
    if (header) {
        char *h = cJSON_PrintUnformatted(header);
        size_t n = strlen(h);
        assert_true(n <= r->header_len);
        memcpy(copy + 8, h, n);
        memset(copy + 8 + n, ' ', r->header_len - n);
        free(h);
    }
    assert_int_equal(t2s_write_file_atomic(path, copy, cut_to ? cut_to : r->size), T2S_OK);
    free(copy);
}

static void raw_free(raw_st *r)
{
    cJSON_Delete(r->header);
    free(r->bytes);
}

static void test_config_round_trip(void **state)
{
    clip_config c = small_cfg(), d;
    c.vision.act = CLIP_ACT_GELU;
    c.text.ln_eps = 1e-6f;
    char *json = clip_config_to_json(&c);
    char dir[4200], path[4300];
    subdir(dir, sizeof dir, "cfg");
    assert_int_equal(t2s_mkdir_p(dir), T2S_OK);
    snprintf(path, sizeof path, "%s/config.json", dir);
    assert_int_equal(t2s_write_file_atomic(path, json, strlen(json)), T2S_OK);
    free(json);
    assert_int_equal(clip_config_load(path, &d), T2S_OK);
    assert_memory_equal(&c, &d, sizeof c);
    /* missing fields take the ViT-B/32 defaults, as transformers does; *_config_dict overrides */
    const char *legacy = "{\"model_type\": \"clip\", \"text_config\": {}, \"text_config_dict\": {\"hidden_size\": 256,"
                         " \"num_attention_heads\": 4}, \"vision_config\": {\"patch_size\": 16}}";
    assert_int_equal(t2s_write_file_atomic(path, legacy, strlen(legacy)), T2S_OK);
    assert_int_equal(clip_config_load(path, &d), T2S_OK);
    clip_config_vit_b32(&c);
    c.text.width = 256;
    c.text.heads = 4;
    c.patch_size = 16;
    assert_memory_equal(&c, &d, sizeof c);
    /* bad configs name the file and the field */
    const char *bad[] = {
        "{\"text_config\": {\"hidden_size\": 64, \"num_attention_heads\": 5}, \"vision_config\": {}}",
        "{\"text_config\": {}, \"vision_config\": {\"image_size\": 100}}",
        "{\"text_config\": {\"hidden_act\": \"relu\"}, \"vision_config\": {}}",
        "{\"model_type\": \"bert\", \"text_config\": {}, \"vision_config\": {}}",
        "{\"text_config\": {\"num_hidden_layers\": \"twelve\"}, \"vision_config\": {}}",
        "{\"text_config\": {}, \"vision_config\": {\"num_channels\": 1}}",
        "[1, 2]",
        "{\"hidden_size\": 12}",
    };
    const char *field[] = {"num_attention_heads", "patch_size", "hidden_act", "model_type", "num_hidden_layers",
                           "num_channels", "JSON object", "text_config"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(t2s_write_file_atomic(path, bad[i], strlen(bad[i])), T2S_OK);
        assert_int_equal(clip_config_load(path, &d), T2S_E_INPUT);
        if (!strstr(t2s_last_error(), path) || !strstr(t2s_last_error(), field[i]))
            fail_msg("config %zu: error \"%s\" should name %s and %s", i, t2s_last_error(), path, field[i]);
    }
}

/* Both namings and all dtypes load to the canonical model the generator drew. */
static void test_load_all_formats(void **state)
{
    clip_config c = small_cfg();
    clip_model *ref;
    assert_int_equal(clip_random_model(&c, 11, &ref), T2S_OK);
    static const struct { clip_naming naming; clip_dtype dtype; const char *name, *dt; } v[] = {
        {CLIP_NAMING_HF, CLIP_DTYPE_F32, "hf_f32", "F32"}, {CLIP_NAMING_OPENAI, CLIP_DTYPE_F32, "oa_f32", "F32"},
        {CLIP_NAMING_HF, CLIP_DTYPE_F16, "hf_f16", "F16"}, {CLIP_NAMING_OPENAI, CLIP_DTYPE_BF16, "oa_bf16", "BF16"},
    };
    for (size_t k = 0; k < sizeof v / sizeof v[0]; k++) {
        char dir[4200];
        subdir(dir, sizeof dir, v[k].name);
        assert_int_equal(clip_random_write(dir, &c, 11, v[k].naming, v[k].dtype), T2S_OK);
        clip_model *m = load_ok(dir);
        assert_int_equal(m->n_floats, ref->n_floats);
        assert_memory_equal(&m->cfg, &ref->cfg, sizeof c);
        assert_string_equal(m->file_dtype, v[k].dt);
        assert_int_equal(m->file_naming, (int)v[k].naming);
        for (size_t i = 0; i < m->n_floats; i++) {
            float want = ref->data[i];
            if (v[k].dtype == CLIP_DTYPE_F16) want = t2s_f16_to_f32(t2s_f32_to_f16(want));
            if (v[k].dtype == CLIP_DTYPE_BF16) want = t2s_bf16_to_f32(t2s_f32_to_bf16(want));
            if (m->data[i] != want) fail_msg("%s: float %zu is %.9g, want %.9g", v[k].name, i, m->data[i], want);
        }
        clip_model_free(m);
    }
    /* the .safetensors path itself works too */
    char path[4300];
    subdir(path, sizeof path, "hf_f32/model.safetensors");
    clip_model *m = load_ok(path);
    clip_model_free(m);
    clip_model_free(ref);
}

/* The canonical layout against the raw file bytes: HF q/k/v rows stacked into qkv, OpenAI's
 * visual.proj / text_projection transposed, conv weight as [out][c][y][x]. */
static void test_layout_semantics(void **state)
{
    clip_config c = small_cfg();
    char hf[4200], oa[4200];
    subdir(hf, sizeof hf, "sem_hf");
    subdir(oa, sizeof oa, "sem_oa");
    assert_int_equal(clip_random_write(hf, &c, 5, CLIP_NAMING_HF, CLIP_DTYPE_F32), T2S_OK);
    assert_int_equal(clip_random_write(oa, &c, 5, CLIP_NAMING_OPENAI, CLIP_DTYPE_F32), T2S_OK);
    clip_model *m = load_ok(hf);
    raw_st rh, ro;
    raw_read(hf, &rh);
    raw_read(oa, &ro);
    int vw = c.vision.width, tw = c.text.width, pd = c.proj_dim;
    const clip_layer *L = &m->vision_layers[1];
    for (int i = 0; i < vw; i += 7)
        for (int j = 0; j < vw; j += 5) {
            assert_true(L->qkv_w[(size_t)i * vw + j] == raw_f32(&rh, "vision_model.encoder.layers.1.self_attn.q_proj.weight", (size_t)i * vw + j));
            assert_true(L->qkv_w[(size_t)(vw + i) * vw + j] == raw_f32(&rh, "vision_model.encoder.layers.1.self_attn.k_proj.weight", (size_t)i * vw + j));
            assert_true(L->qkv_w[(size_t)(2 * vw + i) * vw + j] == raw_f32(&rh, "vision_model.encoder.layers.1.self_attn.v_proj.weight", (size_t)i * vw + j));
            assert_true(L->qkv_w[(size_t)(vw + i) * vw + j] == raw_f32(&ro, "visual.transformer.resblocks.1.attn.in_proj_weight", (size_t)(vw + i) * vw + j));
        }
    assert_true(m->text_layers[0].qkv_b[2 * tw + 3] == raw_f32(&rh, "text_model.encoder.layers.0.self_attn.v_proj.bias", 3));
    assert_true(m->text_layers[0].qkv_b[2 * tw + 3] == raw_f32(&ro, "transformer.resblocks.0.attn.in_proj_bias", 2 * tw + 3));
    for (int o = 0; o < pd; o += 3)
        for (int i = 0; i < vw; i += 5) {
            /* visual_projection [proj][vw]; OpenAI visual.proj is [vw][proj] */
            assert_true(m->visual_projection[(size_t)o * vw + i] == raw_f32(&rh, "visual_projection.weight", (size_t)o * vw + i));
            assert_true(m->visual_projection[(size_t)o * vw + i] == raw_f32(&ro, "visual.proj", (size_t)i * pd + o));
        }
    for (int o = 0; o < pd; o += 3)
        for (int i = 0; i < tw; i += 5)
            assert_true(m->text_projection[(size_t)o * tw + i] == raw_f32(&ro, "text_projection", (size_t)i * pd + o));
    /* conv weight [vw][3][p][p]: element (o=2, c=1, y=3, x=4) */
    int P = c.patch_size;
    size_t idx = (((size_t)2 * 3 + 1) * P + 3) * P + 4;
    assert_true(m->patch_embedding[idx] == raw_f32(&rh, "vision_model.embeddings.patch_embedding.weight", idx));
    assert_true(m->patch_embedding[idx] == raw_f32(&ro, "visual.conv1.weight", idx));
    /* the HF file carries position_ids buffers, which the loader ignores */
    assert_non_null(cJSON_GetObjectItemCaseSensitive(rh.header, "vision_model.embeddings.position_ids"));
    raw_free(&rh);
    raw_free(&ro);
    clip_model_free(m);
}

/* Expect clip_model_load(dir) to fail with T2S_E_INPUT and an error containing all of words. */
static void expect_load_error(const char *dir, const char *w1, const char *w2)
{
    clip_model *m = NULL;
    t2s_status s = clip_model_load(dir, &m);
    if (s == T2S_OK) {
        clip_model_free(m);
        fail_msg("%s: loaded a corrupt checkpoint (expected an error naming %s)", dir, w1);
    }
    assert_int_equal(s, T2S_E_INPUT);
    assert_null(m);
    const char *e = t2s_last_error();
    if (!strstr(e, dir) || (w1 && !strstr(e, w1)) || (w2 && !strstr(e, w2)))
        fail_msg("error \"%s\" should name %s, %s and %s", e, dir, w1 ? w1 : "", w2 ? w2 : "");
    printf("  expected error: %s\n", e);
}

static void test_corrupt_files(void **state)
{
    clip_config c = small_cfg();
    char dir[4200], cfgp[4300];
    subdir(dir, sizeof dir, "corrupt");
    assert_int_equal(clip_random_write(dir, &c, 3, CLIP_NAMING_HF, CLIP_DTYPE_F32), T2S_OK);
    raw_st r;
    raw_read(dir, &r);

    /* truncated in the middle of the data: the tensor that runs past the end is named */
    raw_write(dir, &r, NULL, r.size / 2);
    expect_load_error(dir, "truncated", "tensor '");
    /* truncated inside the header */
    raw_write(dir, &r, NULL, 8 + r.header_len / 2);
    expect_load_error(dir, "truncated", NULL);
    /* shorter than the length prefix */
    raw_write(dir, &r, NULL, 5);
    expect_load_error(dir, "truncated", NULL);

    /* bad header: not JSON */
    char *copy = malloc(r.size);
    memcpy(copy, r.bytes, r.size);
    char path[4300];
    snprintf(path, sizeof path, "%s/model.safetensors", dir);
    copy[8] = '[';
    assert_int_equal(t2s_write_file_atomic(path, copy, r.size), T2S_OK);
    expect_load_error(dir, "bad header", NULL);
    copy[8] = '{';
    char *last = copy + 8 + r.header_len - 1;
    while (*last != '}') last--;
    *last = ','; /* the header's closing brace */
    assert_int_equal(t2s_write_file_atomic(path, copy, r.size), T2S_OK);
    expect_load_error(dir, "bad header", "JSON");
    free(copy);

    /* bad header: entry without data_offsets */
    cJSON *h = cJSON_Duplicate(r.header, 1);
    cJSON_DeleteItemFromObject(cJSON_GetObjectItem(h, "vision_model.pre_layrnorm.bias"), "data_offsets");
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "bad header", "vision_model.pre_layrnorm.bias");

    /* missing tensor */
    h = cJSON_Duplicate(r.header, 1);
    cJSON_DeleteItemFromObject(h, "vision_model.post_layernorm.bias");
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "missing tensor", "vision_model.post_layernorm.bias");

    /* unknown extra tensor (renamed) */
    h = cJSON_Duplicate(r.header, 1);
    cJSON *e = cJSON_DetachItemFromObject(h, "text_model.final_layer_norm.bias");
    cJSON_AddItemToObject(h, "text_model.final_layer_nrm.bias", e);
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "unknown tensor", "text_model.final_layer_nrm.bias");

    /* wrong shape (same byte count, transposed) */
    h = cJSON_Duplicate(r.header, 1);
    cJSON *sh = cJSON_GetObjectItem(cJSON_GetObjectItem(h, "vision_model.encoder.layers.1.mlp.fc1.weight"), "shape");
    cJSON_ReplaceItemInArray(sh, 0, cJSON_CreateNumber(c.vision.width));
    cJSON_ReplaceItemInArray(sh, 1, cJSON_CreateNumber(c.vision.mlp));
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "vision_model.encoder.layers.1.mlp.fc1.weight", "[64, 192]");

    /* shape and byte count disagree */
    h = cJSON_Duplicate(r.header, 1);
    sh = cJSON_GetObjectItem(cJSON_GetObjectItem(h, "logit_scale"), "shape");
    cJSON_AddItemToArray(sh, cJSON_CreateNumber(2));
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "logit_scale", "bytes");

    /* unsupported dtype on a weight */
    h = cJSON_Duplicate(r.header, 1);
    cJSON_ReplaceItemInObject(cJSON_GetObjectItem(h, "text_projection.weight"), "dtype", cJSON_CreateString("I32"));
    raw_write(dir, &r, h, 0);
    cJSON_Delete(h);
    expect_load_error(dir, "text_projection.weight", "I32");

    /* a valid file that does not match config.json: one layer more in the config */
    raw_write(dir, &r, NULL, 0);
    clip_model *m = load_ok(dir);
    clip_model_free(m);
    clip_config c3 = c;
    c3.vision.layers = 3;
    char *json = clip_config_to_json(&c3);
    snprintf(cfgp, sizeof cfgp, "%s/config.json", dir);
    assert_int_equal(t2s_write_file_atomic(cfgp, json, strlen(json)), T2S_OK);
    free(json);
    expect_load_error(dir, "missing tensor", "vision_model.encoder.layers.2.");
    /* a narrower config: every shape disagrees; the first one is named */
    c3 = c;
    c3.text.mlp = 128;
    json = clip_config_to_json(&c3);
    assert_int_equal(t2s_write_file_atomic(cfgp, json, strlen(json)), T2S_OK);
    free(json);
    expect_load_error(dir, "text_model.encoder.layers.0.mlp.fc1.weight", "config.json implies [128, 64]");

    /* no model.safetensors at all */
    char empty[4200];
    subdir(empty, sizeof empty, "empty");
    assert_int_equal(t2s_mkdir_p(empty), T2S_OK);
    expect_load_error(empty, "model.safetensors", NULL);
    raw_free(&r);
}

static void test_half_conversions(void **state)
{
    assert_int_equal(t2s_f32_to_f16(1.0f), 0x3C00);
    assert_int_equal(t2s_f32_to_f16(-2.0f), 0xC000);
    assert_int_equal(t2s_f32_to_f16(65504.0f), 0x7BFF);
    assert_int_equal(t2s_f32_to_f16(65520.0f), 0x7C00); /* rounds up to infinity */
    assert_int_equal(t2s_f32_to_f16(5.9604645e-8f), 0x0001);
    assert_int_equal(t2s_f32_to_f16(2.0e-8f), 0x0000);
    assert_int_equal(t2s_f32_to_f16(1.0f + 1.0f / 2048), 0x3C00); /* tie to even */
    assert_int_equal(t2s_f32_to_f16(1.0f + 3.0f / 2048), 0x3C02);
    assert_int_equal(t2s_f32_to_bf16(1.0f), 0x3F80);
    assert_int_equal(t2s_f32_to_bf16(1.0f + 1.0f / 256), 0x3F80); /* tie to even */
    assert_int_equal(t2s_f32_to_bf16(1.0f + 3.0f / 256), 0x3F82);
    for (uint32_t h = 0; h < 0x10000; h++) {
        if ((h & 0x7C00) == 0x7C00 && (h & 0x3FF)) continue; /* NaN payloads */
        float f = t2s_f16_to_f32((uint16_t)h);
        if (t2s_f32_to_f16(f) != h) fail_msg("f16 0x%04x -> %g -> 0x%04x", h, f, t2s_f32_to_f16(f));
        float b = t2s_bf16_to_f32((uint16_t)h);
        if ((h & 0x7F80) == 0x7F80 && (h & 0x7F)) continue;
        if (t2s_f32_to_bf16(b) != h) fail_msg("bf16 0x%04x -> %g -> 0x%04x", h, b, t2s_f32_to_bf16(b));
    }
    assert_true(t2s_f16_to_f32(0x0400) == ldexpf(1.0f, -14));
    assert_true(t2s_f16_to_f32(0x0001) == ldexpf(1.0f, -24));
    assert_true(isinf(t2s_f16_to_f32(0xFC00)) && t2s_f16_to_f32(0xFC00) < 0);
}

static void test_layout_size(void **state)
{
    /* full ViT-B/32: the canonical arrays hold exactly the parameters of the checkpoint */
    clip_config c;
    clip_config_vit_b32(&c);
    clip_model *m;
    assert_int_equal(clip_model_alloc(&c, &m), T2S_OK);
    int n = clip_tensor_list(m, CLIP_NAMING_HF, NULL, 0);
    clip_tensor_ref *refs = malloc((size_t)n * sizeof *refs);
    clip_tensor_list(m, CLIP_NAMING_HF, refs, n);
    size_t total = 0;
    for (int i = 0; i < n; i++) {
        size_t k = 1;
        for (int d = 0; d < refs[i].ndim; d++) k *= (size_t)refs[i].shape[d];
        total += k;
    }
    assert_int_equal(total, m->n_floats);
    assert_int_equal(m->n_floats, 151277313); /* openai/clip-vit-base-patch32 parameter count */
    assert_int_equal(n, clip_tensor_list(m, CLIP_NAMING_OPENAI, NULL, 0) + 12 * 2 * 4);
    free(refs);
    clip_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_round_trip), cmocka_unit_test(test_load_all_formats),
        cmocka_unit_test(test_layout_semantics),  cmocka_unit_test(test_corrupt_files),
        cmocka_unit_test(test_half_conversions),  cmocka_unit_test(test_layout_size),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}

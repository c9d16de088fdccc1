/* What text2scene needs from a Vulkan device (src/gpu/requirements.def): the first missing
 * required row names a device's problem; `info --requirements` prints the table that
 * docs/requirements.md carries verbatim; `info --json` lists every device with its real name,
 * whether it is usable and what it has; a device that lacks a requirement (SwiftShader, where
 * chromium ships it) is named in the refusal. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "core/cpu.h"
#include "core/fs.h"
#include "gpu/gpu.h"
#include "testutil.h"

static const char *swiftshader_icd = "/usr/lib/chromium/vk_swiftshader_icd.json";

static void test_first_missing_requirement(void **state)
{
    uint32_t n;
    const gpu_requirement *r = gpu_requirements(&n);
    assert_int_equal(n, GPU_REQ_COUNT);
    uint64_t all = (1ull << GPU_REQ_COUNT) - 1;
    assert_int_equal(gpu_first_missing_requirement(all), -1);
    uint64_t required = 0;
    for (uint32_t i = 0; i < n; i++) {
        assert_non_null(r[i].vulkan_name);
        assert_non_null(r[i].needed_for);
        if (!r[i].fallback) required |= 1ull << i;
    }
    assert_int_equal(gpu_first_missing_requirement(required), -1); /* rows with a fallback never refuse */
    for (uint32_t i = 0; i < n; i++) {
        int want = r[i].fallback ? -1 : (int)i;
        assert_int_equal(gpu_first_missing_requirement(all & ~(1ull << i)), want);
    }
    /* the first in table order wins: without push descriptors and int64 atomics, push descriptors */
    uint64_t two = all & ~(1ull << GPU_REQ_push_descriptor) & ~(1ull << GPU_REQ_buffer_int64_atomics);
    int first = gpu_first_missing_requirement(two);
    if (!r[GPU_REQ_push_descriptor].fallback) assert_int_equal(first, GPU_REQ_push_descriptor);
}

static void test_docs_carry_the_table(void **state)
{
    static char out[32768];
    char err[2048];
    int rc = tu_run_tool_out("T2S_VALIDATE=0", "info --requirements", out, sizeof out, err, sizeof err);
    if (rc != 0) fail_msg("info --requirements exited %d: %s", rc, err);
    assert_non_null(strstr(out, "| VK_KHR_push_descriptor |"));
    char *doc;
    size_t nd;
    assert_int_equal(t2s_read_file(T2S_SOURCE_DIR "/docs/requirements.md", &doc, &nd), T2S_OK);
    if (!strstr(doc, out))
        fail_msg("docs/requirements.md lacks the table `text2scene info --requirements` prints; paste it:\n%s", out);
    free(doc);
}

/* `info --json` under env_prefix: the parsed object; *rc the exit code, err its stderr. */
static cJSON *info_json(const char *env_prefix, int *rc, char *err, size_t err_size)
{
    static char out[262144];
    *rc = tu_run_tool_out(env_prefix, "info --json", out, sizeof out, err, err_size);
    cJSON *j = cJSON_Parse(out);
    if (!j) fail_msg("info --json (%s) is not JSON (exit %d): %.300s / %s", env_prefix, *rc, out, err);
    return j;
}

static void check_devices(const cJSON *j)
{
    const cJSON *devs = cJSON_GetObjectItem(j, "devices");
    assert_true(cJSON_GetArraySize(devs) > 0);
    for (int i = 0; i < cJSON_GetArraySize(devs); i++) {
        const cJSON *d = cJSON_GetArrayItem(devs, i);
        const cJSON *name = cJSON_GetObjectItem(d, "name"), *usable = cJSON_GetObjectItem(d, "usable");
        assert_true(cJSON_IsString(name) && name->valuestring[0]);
        assert_true(cJSON_IsBool(usable));
        const cJSON *missing = cJSON_GetObjectItem(d, "missing");
        assert_true(cJSON_IsTrue(usable) ? cJSON_IsNull(missing) : cJSON_IsString(missing));
        const cJSON *has = cJSON_GetObjectItem(d, "has");
        assert_int_equal(cJSON_GetArraySize(has), GPU_REQ_COUNT);
        printf("device %d: %s: %s\n", i, name->valuestring, cJSON_IsTrue(usable) ? "usable" : missing->valuestring);
    }
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(j, "requirements")), GPU_REQ_COUNT);
}

static void test_json_names_every_device(void **state)
{
    char err[4096];
    int rc;
    cJSON *j = info_json(NULL, &rc, err, sizeof err);
    if (rc != 0) fail_msg("info --json exited %d: %s", rc, err);
    check_devices(j);
    const cJSON *chosen = cJSON_GetObjectItem(j, "chosen");
    int idx = cJSON_GetObjectItem(chosen, "index")->valueint;
    const cJSON *d = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "devices"), idx);
    assert_string_equal(cJSON_GetObjectItem(chosen, "name")->valuestring, cJSON_GetObjectItem(d, "name")->valuestring);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(d, "usable")));
    cJSON_Delete(j);
}

/* SwiftShader alone: its real name in the listing, and when it lacks a requirement, the refusal
 * names the device and the requirement and exits 1 (a runtime failure, not bad usage). */
static void test_swiftshader_named(void **state)
{
    if (access(swiftshader_icd, R_OK) != 0) {
        tu_skip_note(1, "%s absent (Debian package chromium)", swiftshader_icd);
        skip();
    }
    char env[700], err[4096];
    snprintf(env, sizeof env, "T2S_VALIDATE=0 VK_ICD_FILENAMES=%s", swiftshader_icd);
    int rc;
    cJSON *j = info_json(env, &rc, err, sizeof err);
    check_devices(j);
    const cJSON *d = cJSON_GetArrayItem(cJSON_GetObjectItem(j, "devices"), 0);
    char name[256];
    snprintf(name, sizeof name, "%s", cJSON_GetObjectItem(d, "name")->valuestring);
    assert_non_null(strstr(name, "SwiftShader"));
    if (cJSON_IsTrue(cJSON_GetObjectItem(d, "usable"))) {
        assert_int_equal(rc, 0);
        assert_string_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "chosen"), "name")->valuestring, name);
    } else {
        assert_int_equal(rc, 1);
        char want[600];
        snprintf(want, sizeof want, "device '%s' lacks %s", name, cJSON_GetObjectItem(d, "missing")->valuestring);
        if (!strstr(err, want)) fail_msg("stderr lacks \"%s\": %s", want, err);
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "chosen")));
    }
    cJSON_Delete(j);
    /* the text listing names it too */
    static char out[65536];
    rc = tu_run_tool_out(env, "info", out, sizeof out, err, sizeof err);
    printf("%s", out);
    assert_non_null(strstr(out, name));
}

/* llvmpipe's vector width: where the user sets none, 512 bits on Zen 5 (AVX-512 on a 512-bit FP
 * datapath), llvmpipe's default elsewhere; LP_NATIVE_VECTOR_WIDTH always wins. `info` says which. */
static void test_vector_width_choice(void **state)
{
    (void)state;
    static char out[32768];
    char err[2048];
    int rc = tu_run_tool_out("env -u LP_NATIVE_VECTOR_WIDTH T2S_VALIDATE=0", "info", out, sizeof out, err, sizeof err);
    if (rc != 0) fail_msg("info exited %d: %s", rc, err);
    if (!strstr(out, "* device") || !strstr(out, "llvmpipe")) {
        tu_skip_note(0, "the chosen device is not llvmpipe: no vector width to choose");
        return;
    }
    const t2s_cpu *c = t2s_cpu_get();
    const int zen5 = c->zen && c->avx512f && c->fp_datapath >= 512;
    const char *line = strstr(out, "vector width: ");
    if (!line) fail_msg("info prints no vector width line on llvmpipe:\n%s", out);
    if (zen5 && (!strstr(line, "512 bits (chosen") || !strstr(out, "512 bits)")))
        fail_msg("Zen 5 with AVX-512, no LP_NATIVE_VECTOR_WIDTH: expected 512 bits chosen:\n%s", out);
    if (!zen5 && (!strstr(line, "llvmpipe's default") || strstr(out, "512 bits)")))
        fail_msg("no Zen 5: expected llvmpipe's default width:\n%s", out);
    rc = tu_run_tool_out("LP_NATIVE_VECTOR_WIDTH=256 T2S_VALIDATE=0", "info", out, sizeof out, err, sizeof err);
    if (rc != 0) fail_msg("info at LP_NATIVE_VECTOR_WIDTH=256 exited %d: %s", rc, err);
    if (!strstr(out, "vector width: 256 bits (LP_NATIVE_VECTOR_WIDTH)") || !strstr(out, "256 bits)"))
        fail_msg("LP_NATIVE_VECTOR_WIDTH=256 is not what info reports or llvmpipe runs:\n%s", out);
}

int main(void)
{
    if (!getenv("T2S_TOOL")) { tu_skip_note(0, "T2S_TOOL not set"); return 77; }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_first_missing_requirement),
        cmocka_unit_test(test_docs_carry_the_table),
        cmocka_unit_test(test_json_names_every_device),
        cmocka_unit_test(test_swiftshader_named),
        cmocka_unit_test(test_vector_width_choice),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

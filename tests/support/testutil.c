#define _GNU_SOURCE /* nftw, program_invocation_short_name */
#include "testutil.h"

#include "nn/clip_random.h"

#include <cjson/cJSON.h>

#include <errno.h>
#include <fnmatch.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <vulkan/vulkan.h>

#include "core/fs.h"
#include "io/image.h"

gpu_ctx *tu_gpu;
static uint32_t seen_messages;

/* GPU-assisted validation (the *_gpuav ctest entries) before Vulkan-ValidationLayers 1.3.250 does
 * not track vkCmdPushDescriptorSetKHR (KhronosGroup/Vulkan-ValidationLayers#5321, fixed by #5744):
 * every dispatch is reported as "UNASSIGNED-Descriptor uninitialized" and, with that muted, as
 * "VUID-vkCmdDispatch-None-02706 ... Descriptor size is 1", whatever the buffers are. Such a run
 * checks nothing, so it is a skip. Returns 1 (after the note) when this run is one. */
static int gpu_assisted_unusable(void)
{
    const char *en = getenv("VK_LAYER_ENABLES");
    if (!en || !strstr(en, "GPU_ASSISTED")) return 0;
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, NULL);
    VkLayerProperties *props = calloc(n ? n : 1, sizeof *props);
    if (!props) return 0;
    vkEnumerateInstanceLayerProperties(&n, props);
    uint32_t version = 0;
    for (uint32_t i = 0; i < n; i++)
        if (!strcmp(props[i].layerName, "VK_LAYER_KHRONOS_validation")) version = props[i].specVersion;
    free(props);
    if (!version || version >= VK_MAKE_API_VERSION(0, 1, 3, 250)) return 0;
    tu_skip_note(0, "GPU-assisted validation: VK_LAYER_KHRONOS_validation %u.%u.%u predates push-descriptor tracking "
                 "(Vulkan-ValidationLayers#5321; taken as fixed from 1.3.250); it reports 'UNASSIGNED-Descriptor uninitialized' "
                 "on every dispatch, so this run would check nothing", VK_API_VERSION_MAJOR(version),
                 VK_API_VERSION_MINOR(version), VK_API_VERSION_PATCH(version));
    return 1;
}

int tu_gpu_setup(void **state)
{
    if (gpu_assisted_unusable()) exit(77);
    gpu_options opt = {.device = NULL, .validate = 1, .profile = -1};
    if (getenv("T2S_VALIDATE") && !strcmp(getenv("T2S_VALIDATE"), "0")) opt.validate = 0;
    if (gpu_create(&opt, &tu_gpu) != T2S_OK) {
        fprintf(stderr, "cannot create GPU context: %s\n", t2s_last_error());
        return -1;
    }
    seen_messages = 0;
    /* The *_lanes16 / *_lanes4 entries (tests/CMakeLists.txt) run llvmpipe at 512 / 128 bits so the
     * kernel choices for those sizes are the ones tested: a run that silently fell back to 8 lanes
     * would test nothing new. Likewise a *_noi64 entry must get the 32-bit-word kernels. */
    if (getenv("T2S_NO_INT64") && strcmp(getenv("T2S_NO_INT64"), "0") && !gpu_get_profile(tu_gpu)->fixed_words) {
        fprintf(stderr, "T2S_NO_INT64 is set but the profile kept the 64-bit kernels\n");
        return -1;
    }
    const char *want = getenv("T2S_TEST_SUBGROUP");
    if (want && *want) {
        const gpu_profile *p = gpu_get_profile(tu_gpu);
        if (p->subgroup_size != (uint32_t)atoi(want)) {
            if (strstr(p->device_name, "llvmpipe")) {
                fprintf(stderr, "T2S_TEST_SUBGROUP=%s but llvmpipe runs %u-lane subgroups (LP_NATIVE_VECTOR_WIDTH ignored?)\n",
                        want, p->subgroup_size);
                return -1;
            }
            tu_skip_note(0, "%u-lane subgroups wanted, %s has %u; running at %u", (unsigned)atoi(want), p->device_name,
                         p->subgroup_size, p->subgroup_size);
        }
    }
    /* The *_sets entries bind with descriptor sets */
    const char *desc = getenv("T2S_DESCRIPTORS");
    if (desc && !strcmp(desc, "sets") && gpu_get_profile(tu_gpu)->push_descriptors) {
        fprintf(stderr, "T2S_DESCRIPTORS=sets but the context binds with push descriptors\n");
        return -1;
    }
    /* The *_gpuprofile entries: the GPU profile's kernel choices must really be the ones in force */
    const char *kind = getenv("T2S_PROFILE_KIND");
    if (kind && !strcmp(kind, "gpu")) {
        const gpu_profile *p = gpu_get_profile(tu_gpu);
        if (p->is_cpu || !p->prefer_shared_tiles || !p->profile_forced || p->unified_memory) {
            fprintf(stderr, "T2S_PROFILE_KIND=gpu but the profile is not the GPU one (is_cpu %d, shared tiles %d, "
                            "mapped memory %d)\n", p->is_cpu, p->prefer_shared_tiles, p->unified_memory);
            return -1;
        }
    }
    return 0;
}

int tu_gpu_teardown(void **state)
{
    uint32_t n = gpu_validation_messages(tu_gpu);
    gpu_destroy(tu_gpu);
    tu_gpu = NULL;
    if (n) {
        fprintf(stderr, "%u validation messages\n", n);
        return -1;
    }
    return 0;
}

void tu_assert_no_validation_messages(void)
{
    uint32_t n = gpu_validation_messages(tu_gpu);
    if (n != seen_messages) {
        uint32_t d = n - seen_messages;
        seen_messages = n;
        fail_msg("%u Vulkan validation message(s) (see stderr)", d);
    }
}

double tu_nmse(const float *a, const float *ref, size_t n)
{
    double num = 0, den = 0;
    for (size_t i = 0; i < n; i++) {
        double d = (double)a[i] - (double)ref[i];
        num += d * d;
        den += (double)ref[i] * (double)ref[i];
    }
    if (den < 1e-30) den = 1e-30;
    return num / den;
}

void tu_assert_nmse(const char *what, const float *got, const float *ref, size_t n, double tol)
{
    double e = tu_nmse(got, ref, n);
    if (!(e <= tol)) {
        size_t worst = 0;
        double wd = -1;
        for (size_t i = 0; i < n; i++) {
            double d = fabs((double)got[i] - (double)ref[i]);
            if (!(d <= wd)) { wd = d; worst = i; }
        }
        fail_msg("%s: nmse %.3g > %.3g (worst element %zu: got %.9g, want %.9g)", what, e, tol, worst,
                 (double)got[worst], (double)ref[worst]);
    }
}

double tu_rel_l2(const float *a, const float *ref, size_t n)
{
    return sqrt(tu_nmse(a, ref, n));
}

void tu_fill_uniform(float *x, size_t n, float lo, float hi, uint64_t seed)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 1, 2));
    for (size_t i = 0; i < n; i++) x[i] = lo + (hi - lo) * t2s_rng_uniform(&r);
}

void tu_fill_normal(float *x, size_t n, float stddev, uint64_t seed)
{
    t2s_rng r;
    t2s_rng_init(&r, t2s_rng_key(seed, 3, 4));
    for (size_t i = 0; i < n; i++) x[i] = stddev * t2s_rng_normal(&r);
}

gpu_buf tu_alloc(size_t n)
{
    gpu_buf b;
    if (gpu_alloc(tu_gpu, n * sizeof(float), &b) != T2S_OK) fail_msg("gpu_alloc: %s", t2s_last_error());
    return b;
}

gpu_buf tu_upload(const float *x, size_t n)
{
    gpu_buf b = tu_alloc(n);
    if (gpu_upload(tu_gpu, b, 0, x, n * sizeof(float)) != T2S_OK) fail_msg("gpu_upload: %s", t2s_last_error());
    return b;
}

float *tu_download(gpu_buf b, size_t n)
{
    float *x = malloc(n * sizeof(float) + 4);
    if (gpu_download(tu_gpu, b, 0, x, n * sizeof(float)) != T2S_OK) fail_msg("gpu_download: %s", t2s_last_error());
    return x;
}

int tu_skipped;

static int under_ci(void)
{
    const char *ci = getenv("CI");
    return ci && (!strcmp(ci, "true") || !strcmp(ci, "1"));
}

void tu_skip_note(int required_in_ci, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (required_in_ci && under_ci()) fail_msg("CI=true, but %s", msg);
    printf("SKIP: %s\n", msg);
    fflush(stdout);
    tu_skipped++;
}

int tu_exit(int failed)
{
    if (failed) return failed > 76 ? 1 : failed;
    if (tu_skipped) printf("SKIP: %d check(s) of this test binary did not run (see the SKIP lines); exit 77\n", tu_skipped);
    return tu_skipped ? 77 : 0;
}

/* 1 when name passes the filter (see testutil.h) */
static int case_selected(const char *filter, const char *name)
{
    int plain = 0, hit = 0;
    char *copy = strdup(filter), *save = NULL;
    assert_non_null(copy);
    for (char *p = strtok_r(copy, ",", &save); p; p = strtok_r(NULL, ",", &save)) {
        if (*p == '-') {
            if (fnmatch(p + 1, name, 0) == 0) {
                free(copy);
                return 0;
            }
        } else {
            plain = 1;
            hit |= fnmatch(p, name, 0) == 0;
        }
    }
    free(copy);
    return hit || !plain;
}

size_t tu_filter_cases(const char *var, const char *group, const struct CMUnitTest *tests, size_t n,
                       struct CMUnitTest *out)
{
    const char *filter = getenv(var);
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        if (!filter || !*filter || case_selected(filter, tests[i].name)) out[k++] = tests[i];
    if (k == 0 && n > 0) {
        fprintf(stderr, "%s: %s='%s' matches none of its %zu cases:\n", group, var, filter, n);
        for (size_t i = 0; i < n; i++) fprintf(stderr, "  %s\n", tests[i].name);
    } else if (filter && *filter) {
        printf("%s: %s='%s': %zu of %zu cases\n", group, var, filter, k, n);
        fflush(stdout);
    }
    return k;
}

int tu_run_group(const char *group, const struct CMUnitTest *tests, size_t n, CMFixtureFunction setup,
                 CMFixtureFunction teardown)
{
    if (!group) group = program_invocation_short_name;
    struct CMUnitTest *sel = malloc((n ? n : 1) * sizeof *sel);
    size_t k = tu_filter_cases("T2S_TEST_CASE", group, tests, n, sel);
    int failed = k ? _cmocka_run_group_tests(group, sel, k, setup, teardown) : 1;
    free(sel);
    return failed;
}

const char *tu_shared_data(const char *rel, char *buf, size_t size)
{
    const char *root = getenv("T2S_SHARED_DATA");
    if (root) snprintf(buf, size, "%s/%s", root, rel);
    else snprintf(buf, size, "%s/../shared/data/%s", t2s_data_dir(), rel); /* the source tree's neighbour */
    struct stat st;
    if (stat(buf, &st) != 0) {
        tu_skip_note(1, "%s not found (shared data absent)", buf);
        return NULL;
    }
    return buf;
}

const char *tu_clip_model(const char *dir, const char *name, int image_size, uint64_t seed, char *model, size_t size)
{
    char vocab[1024];
    if (!tu_shared_data("clip_tokenizer/vocab.json", vocab, sizeof vocab)) return NULL;
    snprintf(model, size, "%s/%s", dir, name);
    clip_config cfg;
    clip_config_small(&cfg, 64, 2, 2, image_size, 49408);
    if (clip_random_write(model, &cfg, seed, CLIP_NAMING_HF, CLIP_DTYPE_F32) != T2S_OK) fail_msg("%s", t2s_last_error());
    *strrchr(vocab, '/') = 0;
    char cmd[3200];
    snprintf(cmd, sizeof cmd, "cp '%s/vocab.json' '%s/merges.txt' '%s/'", vocab, vocab, model);
    if (system(cmd) != 0) fail_msg("%s failed", cmd);
    return model;
}

const char *tu_tiny_clip(const char *dir, char *model, size_t size) { return tu_clip_model(dir, "clip", 64, 11, model, size); }

const char *tu_small_scene(const char *dir, char *path, size_t size)
{
    snprintf(path, size, "%s/small.json", dir);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"name\": \"small\", \"structure\": [{\"mesh\": \"%s/assets/demo/room.obj\", \"class\": \"wall\"}],\n"
             " \"objects\": [{\"id\": \"lamp\", \"mesh\": \"%s/assets/demo/lamp.obj\", \"class\": \"lamp\"},\n"
             "              {\"id\": \"chair\", \"mesh\": \"%s/assets/demo/chair.obj\", \"class\": \"chair\", \"text\": \"a wooden chair\"}]}\n",
             t2s_data_dir(), t2s_data_dir(), t2s_data_dir());
    tu_write_text(path, json);
    return path;
}

double tu_run_hist_after(const char *run_dir)
{
    cJSON *sum = tu_read_json(run_dir, "summary.json");
    const cJSON *v = cJSON_GetObjectItem(cJSON_GetObjectItem(sum, "losses"), "hist_after");
    if (!cJSON_IsNumber(v)) fail_msg("%s/summary.json: no losses.hist_after", run_dir);
    double h = v->valuedouble;
    cJSON_Delete(sum);
    return h;
}

t2s_image tu_run_overview(const char *run_dir)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/renders/overview.png", run_dir);
    t2s_image img = {0};
    if (t2s_image_load(p, &img) != T2S_OK) fail_msg("%s", t2s_last_error());
    return img;
}

double tu_image_mad(const t2s_image *a, uint32_t xa, const t2s_image *b, uint32_t xb, uint32_t w)
{
    if (a->h != b->h || xa + w > a->w || xb + w > b->w)
        fail_msg("image MAD: columns [%u, +%u) of %ux%u against [%u, +%u) of %ux%u", xa, w, a->w, a->h, xb, w, b->w, b->h);
    double sum = 0;
    for (uint32_t y = 0; y < a->h; y++)
        for (uint32_t x = 0; x < w; x++)
            for (int k = 0; k < 3; k++)
                sum += fabs((double)a->px[4 * ((size_t)y * a->w + xa + x) + k] - b->px[4 * ((size_t)y * b->w + xb + x) + k]);
    return sum / (3.0 * a->h * w);
}

double tu_overview_mad(const char *a_dir, const char *b_dir)
{
    t2s_image a = tu_run_overview(a_dir), b = tu_run_overview(b_dir);
    if (a.w != b.w || a.h != b.h) fail_msg("overview sizes differ: %ux%u, %ux%u", a.w, a.h, b.w, b.h);
    double mad = tu_image_mad(&a, 0, &b, 0, a.w);
    t2s_image_free(&a), t2s_image_free(&b);
    return mad;
}

const char *tu_tmpdir(char *buf, size_t size)
{
    const char *base = getenv("TMPDIR");
    snprintf(buf, size, "%s/t2s-test-XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(buf)) fail_msg("mkdtemp failed");
    return buf;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(path) == 0 ? 0 : -1;
}

int tu_rmtree(const char *dir)
{
    struct stat st;
    if (lstat(dir, &st) != 0 && errno == ENOENT) return 0;
    return nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS) == 0 ? 0 : -1;
}

void tu_write_file(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) fail_msg("%s: cannot create (%s)", path, strerror(errno));
    size_t put = n ? fwrite(data, 1, n, f) : 0;
    int closed = fclose(f);
    if (put != n || closed != 0) fail_msg("%s: write failed after %zu of %zu bytes", path, put, n);
}

void tu_write_text(const char *path, const char *text) { tu_write_file(path, text, strlen(text)); }

/* A fresh empty file for captured output; its path goes into buf. */
static void capture_file(char *buf, size_t size)
{
    const char *base = getenv("TMPDIR");
    snprintf(buf, size, "%s/t2s-capture-XXXXXX", base && *base ? base : "/tmp");
    int fd = mkstemp(buf);
    if (fd < 0) fail_msg("mkstemp %s: %s", buf, strerror(errno));
    close(fd);
}

/* Copy up to size - 1 bytes of path into buf (NUL-terminated; empty when unreadable), then
 * delete the file. */
static void take_capture(const char *path, char *buf, size_t size)
{
    if (buf && size) {
        buf[0] = 0;
        FILE *f = fopen(path, "rb");
        if (f) {
            size_t n = fread(buf, 1, size - 1, f);
            buf[n] = 0;
            fclose(f);
        }
    }
    remove(path);
}

static int exit_code(int st)
{
    if (st == -1) return -1;
    if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const char *tu_tool(void)
{
    const char *tool = getenv("T2S_TOOL");
    if (tool && *tool && access(tool, X_OK) == 0) return tool;
    tu_skip_note(0, "T2S_TOOL %s: it names the text2scene binary; run the test through ctest, or "
                 "tools/run-test.sh NAME, which gives it the environment ctest does (docs/testing.md)",
                 tool && *tool ? "not executable" : "not set");
    return NULL;
}

int tu_run_tool_out(const char *env_prefix, const char *args, char *out, size_t out_size, char *err, size_t err_size)
{
    const char *tool = getenv("T2S_TOOL");
    if (!tool || !*tool) fail_msg("T2S_TOOL not set: run the test through ctest or tools/run-test.sh (testing.md)");
    char out_path[1024] = "", err_path[1024];
    if (out) capture_file(out_path, sizeof out_path);
    capture_file(err_path, sizeof err_path);
    size_t len = strlen(args) + strlen(tool) + 2 * sizeof out_path + (env_prefix ? strlen(env_prefix) : 0) + 32;
    char *cmd = malloc(len);
    if (out)
        snprintf(cmd, len, "%s '%s' %s >'%s' 2>'%s'", env_prefix ? env_prefix : "", tool, args, out_path, err_path);
    else
        snprintf(cmd, len, "%s '%s' %s 2>'%s'", env_prefix ? env_prefix : "", tool, args, err_path);
    fflush(stdout);
    int rc = exit_code(system(cmd));
    free(cmd);
    if (out) take_capture(out_path, out, out_size);
    take_capture(err_path, err, err_size);
    return rc;
}

int tu_run_tool(const char *env_prefix, const char *args, char *err, size_t err_size)
{
    return tu_run_tool_out(env_prefix, args, NULL, 0, err, err_size);
}

void tu_run_tool_pair(const char *what, const char *const env[2], const char *const args[2], char *const err_out[2],
                      size_t err_size)
{
    const char *tool = getenv("T2S_TOOL");
    if (!tool || !*tool) fail_msg("T2S_TOOL not set: run the test through ctest or tools/run-test.sh (testing.md)");
    char err_path[2][1024], err[2][8192];
    pid_t pid[2];
    fflush(stdout);
    fflush(stderr);
    for (int k = 0; k < 2; k++) {
        capture_file(err_path[k], sizeof err_path[k]);
        size_t len = strlen(args[k]) + strlen(tool) + sizeof err_path[k] + (env[k] ? strlen(env[k]) : 0) + 32;
        char *cmd = malloc(len);
        if (!cmd) fail_msg("%s: out of memory", what);
        snprintf(cmd, len, "%s '%s' %s 2>'%s'", env[k] ? env[k] : "", tool, args[k], err_path[k]);
        pid[k] = fork();
        if (pid[k] == 0) {
            execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
            _exit(127);
        }
        free(cmd);
        if (pid[k] < 0) fail_msg("%s: fork: %s", what, strerror(errno));
    }
    int rc[2];
    for (int k = 0; k < 2; k++) {
        int st;
        rc[k] = waitpid(pid[k], &st, 0) == pid[k] ? exit_code(st) : -1;
        take_capture(err_path[k], err[k], sizeof err[k]);
    }
    for (int k = 0; k < 2; k++)
        if (rc[k] != 0) fail_msg("%s: `%s` (%s) failed (%d): %s", what, args[k], env[k] ? env[k] : "no env", rc[k], err[k]);
    if (err_out)
        for (int k = 0; k < 2; k++) snprintf(err_out[k], err_size, "%s", err[k]);
}

int tu_validate_gltf(const char *path)
{
    static int warned;
    char script[4200];
    struct stat st;
    snprintf(script, sizeof script, "%s/tools/validate-gltf.js", t2s_data_dir());
    if (stat(script, &st) != 0 || system("command -v node >/dev/null 2>&1") != 0) {
        if (!warned++) tu_skip_note(1, "glTF validation of %s (node or tools/validate-gltf.js absent)", path);
        return 0;
    }
    /* the script itself also tries <repo>/build/node/node_modules */
    const char *np = getenv("NODE_PATH"), *bd = getenv("T2S_BUILD_DIR");
    char node_path[8400], build[4200];
    snprintf(build, sizeof build, "%s/build", t2s_data_dir());
    snprintf(node_path, sizeof node_path, "%s%s%s/node/node_modules", np && *np ? np : "", np && *np ? ":" : "",
             bd && *bd ? bd : build);
    char log[1024];
    capture_file(log, sizeof log);
    size_t len = strlen(node_path) + strlen(script) + strlen(path) + strlen(log) + 64;
    char *cmd = malloc(len);
    snprintf(cmd, len, "NODE_PATH='%s' node '%s' '%s' >'%s' 2>&1", node_path, script, path, log);
    fflush(stdout);
    int rc = exit_code(system(cmd));
    free(cmd);
    char text[8192];
    take_capture(log, text, sizeof text);
    if (rc == 2 && strstr(text, "gltf-validator not found")) {
        if (!warned++)
            tu_skip_note(1, "glTF validation of %s (npm module gltf-validator absent; npm install --prefix build/node "
                         "gltf-validator)", path);
        return 0;
    }
    if (rc != 0) fail_msg("glTF validator rejects %s (exit %d):\n%s", path, rc, text);
    printf("%s", text); /* the one-line summary */
    return 1;
}

struct cJSON *tu_read_json(const char *dir, const char *rel)
{
    char p[1024], *text;
    size_t n;
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    if (t2s_read_file(p, &text, &n) != T2S_OK) fail_msg("%s: %s", p, t2s_last_error());
    cJSON *j = cJSON_Parse(text);
    free(text);
    if (!j) fail_msg("%s: not valid JSON", p);
    return j;
}

cJSON *tu_read_glb(const char *path, uint8_t **bin)
{
    FILE *f = fopen(path, "rb");
    if (!f) fail_msg("%s: cannot open", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)n);
    if (!b || n < 28 || fread(b, 1, (size_t)n, f) != (size_t)n) fail_msg("%s: cannot read", path);
    fclose(f);
    uint32_t jn;
    memcpy(&jn, b + 12, 4);
    if ((long)jn > n - 28) fail_msg("%s: JSON chunk of %u bytes in a file of %ld", path, jn, n);
    char *json = malloc(jn + 1);
    memcpy(json, b + 20, jn);
    json[jn] = 0;
    cJSON *root = cJSON_Parse(json);
    free(json);
    if (!root) fail_msg("%s: the JSON chunk does not parse", path);
    *bin = malloc((size_t)n - 28 - jn + 1);
    memcpy(*bin, b + 28 + jn, (size_t)n - 28 - jn);
    free(b);
    return root;
}

t2s_image tu_glb_texture(const cJSON *root, const uint8_t *bin, int texture)
{
    const cJSON *t = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "textures"), texture);
    const cJSON *im = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "images"), cJSON_GetObjectItem(t, "source")->valueint);
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "bufferViews"), cJSON_GetObjectItem(im, "bufferView")->valueint);
    const cJSON *off = cJSON_GetObjectItem(v, "byteOffset");
    t2s_image img = {0};
    if (t2s_image_load_memory(bin + (off ? off->valueint : 0), (size_t)cJSON_GetObjectItem(v, "byteLength")->valuedouble,
                              "glb texture", &img) != T2S_OK)
        fail_msg("%s", t2s_last_error());
    return img;
}

#define _XOPEN_SOURCE 700 /* nftw */
#include "testutil.h"

#include "nn/clip_random.h"

#include <cjson/cJSON.h>

#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/fs.h"

gpu_ctx *tu_gpu;
static uint32_t seen_messages;

int tu_gpu_setup(void **state)
{
    gpu_options opt = {.device = NULL, .validate = 1, .profile = -1};
    if (getenv("T2S_VALIDATE") && !strcmp(getenv("T2S_VALIDATE"), "0")) opt.validate = 0;
    if (gpu_create(&opt, &tu_gpu) != T2S_OK) {
        fprintf(stderr, "cannot create GPU context: %s\n", t2s_last_error());
        return -1;
    }
    seen_messages = 0;
    /* The *_lanes16 entries (tests/CMakeLists.txt) run llvmpipe at 512 bits so the 16-lane CPU
     * kernels are the ones tested: a run that silently fell back to 8 lanes would test nothing new. */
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

const char *tu_tiny_clip(const char *dir, char *model, size_t size)
{
    char vocab[1024];
    if (!tu_shared_data("clip_tokenizer/vocab.json", vocab, sizeof vocab)) return NULL;
    snprintf(model, size, "%s/clip", dir);
    clip_config cfg;
    clip_config_small(&cfg, 64, 2, 2, 64, 49408);
    if (clip_random_write(model, &cfg, 11, CLIP_NAMING_HF, CLIP_DTYPE_F32) != T2S_OK) fail_msg("%s", t2s_last_error());
    *strrchr(vocab, '/') = 0;
    char cmd[3200];
    snprintf(cmd, sizeof cmd, "cp '%s/vocab.json' '%s/merges.txt' '%s/'", vocab, vocab, model);
    if (system(cmd) != 0) fail_msg("%s failed", cmd);
    return model;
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

int tu_run_tool_out(const char *env_prefix, const char *args, char *out, size_t out_size, char *err, size_t err_size)
{
    const char *tool = getenv("T2S_TOOL");
    if (!tool || !*tool) fail_msg("T2S_TOOL not set (run through ctest)");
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

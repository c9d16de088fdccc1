#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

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

const char *tu_shared_data(const char *rel, char *buf, size_t size)
{
    const char *root = getenv("T2S_SHARED_DATA");
    if (!root) root = T2S_SOURCE_DIR "/../shared/data";
    snprintf(buf, size, "%s/%s", root, rel);
    struct stat st;
    if (stat(buf, &st) != 0) {
        printf("SKIP: %s not found (shared data absent)\n", buf);
        return NULL;
    }
    return buf;
}

const char *tu_tmpdir(char *buf, size_t size)
{
    const char *base = getenv("TMPDIR");
    snprintf(buf, size, "%s/t2s-test-XXXXXX", base && *base ? base : "/tmp");
    if (!mkdtemp(buf)) fail_msg("mkdtemp failed");
    return buf;
}

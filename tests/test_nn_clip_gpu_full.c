#define _POSIX_C_SOURCE 200809L
/* One full-size CLIP (openai/clip-vit-base-patch32 dimensions, random weights) through the GPU
 * image and text towers, against the plain C reference: embeddings cosine >= 0.99999. Checks
 * that nothing at the real sizes (weights per tensor view under maxStorageBufferRange, 50 tokens,
 * 12 heads, 3072-wide MLP, the 49408 x 512 token table) breaks what the small-model test covers.
 * Prints the GPU forward time (lavapipe on CI: a few seconds). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "testutil.h"

#include "nn/clip_gpu.h"
#include "nn/clip_random.h"
#include "nn/clip_ref.h"

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static double cosine(const float *a, const float *b, int n)
{
    double ab = 0, aa = 0, bb = 0;
    for (int i = 0; i < n; i++) {
        ab += (double)a[i] * b[i];
        aa += (double)a[i] * a[i];
        bb += (double)b[i] * b[i];
    }
    return ab / (sqrt(aa) * sqrt(bb) + 1e-30);
}

static void test_full_size_forward(void **state)
{
    clip_config cfg;
    clip_config_vit_b32(&cfg);
    clip_model *m;
    assert_int_equal(clip_random_model(&cfg, 99, &m), T2S_OK);
    clip_gpu *cg;
    double t0 = now_ms();
    if (clip_gpu_load_ex(tu_gpu, m, 0, &cg) != T2S_OK) fail_msg("%s", t2s_last_error());
    double t_load = now_ms() - t0;
    const int S = cfg.image_size, P = cfg.proj_dim, n = 3 * S * S;
    float *px = malloc((size_t)n * sizeof *px), *got = malloc(P * sizeof *got), *ref = malloc(P * sizeof *ref);
    tu_fill_uniform(px, (size_t)n, 0.0f, 1.0f, 5);
    t0 = now_ms();
    assert_int_equal(clip_gpu_encode_images(cg, px, 1, got), T2S_OK);
    double t_gpu = now_ms() - t0;
    t0 = now_ms();
    assert_int_equal(clip_ref_image(m, px, ref, NULL), T2S_OK);
    double t_ref = now_ms() - t0;
    double cs = cosine(got, ref, P);
    printf("full-size image forward: load %.0f ms, GPU %.0f ms (incl. pipeline creation), C reference %.0f ms, "
           "cosine %.9f\n", t_load, t_gpu, t_ref, cs);
    if (!(cs >= 0.99999)) fail_msg("image embedding cosine with the reference %.9f < 0.99999", cs);

    int32_t ids[77] = {CLIP_SOT_TOKEN, 320, 1125, 539, 320, 2368, CLIP_EOT_TOKEN}; /* "a photo of a cat" */
    assert_int_equal(clip_gpu_encode_text(cg, ids, 77, got), T2S_OK);
    assert_int_equal(clip_ref_text(m, ids, 77, ref), T2S_OK);
    cs = cosine(got, ref, P);
    if (!(cs >= 0.99999)) fail_msg("text embedding cosine with the reference %.9f < 0.99999", cs);
    free(px);
    free(got);
    free(ref);
    clip_gpu_free(cg);
    clip_model_free(m);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_full_size_forward)};
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}

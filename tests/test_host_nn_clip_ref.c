/* C reference of the CLIP towers on small random models saved and re-loaded through the
 * checkpoint loader: pixel gradient of 1 - cos against central finite differences, causal mask
 * and end-token pooling of the text tower, patch order of the image tower. */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "testutil.h"

#include "nn/clip_random.h"
#include "nn/clip_ref.h"

static const int32_t photo_of_a_cat[] = {49406, 320, 1125, 539, 320, 2368, 49407};

static clip_model *make_model(int width, int layers, int heads, int image, clip_act act, uint64_t seed)
{
    clip_config c;
    clip_config_small(&c, width, layers, heads, image, 49408);
    c.vision.act = act;
    c.text.act = act;
    char dir[4096];
    tu_tmpdir(dir, sizeof dir);
    if (clip_random_write(dir, &c, seed, CLIP_NAMING_OPENAI, CLIP_DTYPE_F32) != T2S_OK) fail_msg("%s", t2s_last_error());
    clip_model *m;
    if (clip_model_load(dir, &m) != T2S_OK) fail_msg("%s", t2s_last_error());
    tu_rmtree(dir); /* the model is in memory now */
    return m;
}

static double loss_at(const clip_model *m, const float *px, const float *text)
{
    double l;
    if (clip_ref_image_loss_grad(m, px, text, &l, NULL, NULL) != T2S_OK) fail_msg("%s", t2s_last_error());
    return l;
}

/* Central differences of the loss against the analytic pixel gradient: along a random direction
 * over all pixels (Richardson-extrapolated; tolerance 2e-4 relative) and for single pixels (1e-2 relative + 1e-3 of the
 * largest gradient entry; float forward passes limit how small h can be). */
static void check_gradient(const clip_model *m, uint64_t seed)
{
    int S = m->cfg.image_size;
    size_t n = (size_t)3 * S * S;
    float *px = malloc(n * sizeof *px), *g = malloc(n * sizeof *g), *dir = malloc(n * sizeof *dir),
          *xp = malloc(n * sizeof *xp), text[512];
    tu_fill_uniform(px, n, 0.1f, 0.9f, seed);
    tu_fill_uniform(dir, n, -1.0f, 1.0f, seed + 1);
    assert_int_equal(clip_ref_text(m, photo_of_a_cat, 7, text), T2S_OK);
    double loss;
    assert_int_equal(clip_ref_image_loss_grad(m, px, text, &loss, NULL, g), T2S_OK);
    assert_true(loss > 0 && loss < 2);
    double gd = 0, gmax = 0;
    size_t imax = 0;
    for (size_t i = 0; i < n; i++) {
        gd += (double)g[i] * dir[i];
        if (fabs(g[i]) > gmax) { gmax = fabs(g[i]); imax = i; }
    }
    assert_true(gmax > 0);
    /* Richardson extrapolation of central differences at h and h/2: O(h^4) truncation error */
    double h = 1e-2, d[2], lp, lm, fd;
    for (int k = 0; k < 2; k++) {
        double hk = k ? h / 2 : h;
        for (size_t i = 0; i < n; i++) xp[i] = (float)(px[i] + hk * dir[i]);
        lp = loss_at(m, xp, text);
        for (size_t i = 0; i < n; i++) xp[i] = (float)(px[i] - hk * dir[i]);
        lm = loss_at(m, xp, text);
        d[k] = (lp - lm) / (2 * hk);
    }
    fd = (4 * d[1] - d[0]) / 3;
    printf("  directional derivative: analytic %.9g, finite difference %.9g (rel %.2g)\n", gd, fd, fabs(fd - gd) / fabs(gd));
    assert_true(fabs(fd - gd) <= 2e-4 * fabs(gd));
    size_t pick[6] = {imax, 0, n / 3 + 17, n / 2 + (size_t)S / 2, n - 1 - (size_t)S, (size_t)S * S + 33};
    for (int k = 0; k < 6; k++) {
        size_t i = pick[k];
        memcpy(xp, px, n * sizeof *xp);
        xp[i] = (float)(px[i] + h);
        lp = loss_at(m, xp, text);
        xp[i] = (float)(px[i] - h);
        lm = loss_at(m, xp, text);
        fd = (lp - lm) / (2 * h);
        if (!(fabs(fd - g[i]) <= 1e-2 * fabs(g[i]) + 1e-3 * gmax))
            fail_msg("pixel %zu: analytic %.6g, finite difference %.6g", i, (double)g[i], fd);
    }
    free(px);
    free(g);
    free(dir);
    free(xp);
}

static void test_pixel_gradient_quick_gelu(void **state)
{
    clip_model *m = make_model(64, 2, 4, 64, CLIP_ACT_QUICK_GELU, 21);
    check_gradient(m, 100);
    clip_model_free(m);
}

static void test_pixel_gradient_gelu_3x3_patches(void **state)
{
    clip_model *m = make_model(32, 1, 2, 96, CLIP_ACT_GELU, 22);
    check_gradient(m, 200);
    clip_model_free(m);
}

/* The backward is linear in d_emb and matches the convenience entry point. */
static void test_backward_entry_points(void **state)
{
    clip_model *m = make_model(32, 1, 2, 64, CLIP_ACT_QUICK_GELU, 23);
    int S = 64, P = m->cfg.proj_dim;
    size_t n = (size_t)3 * S * S;
    float *px = malloc(n * sizeof *px), *g1 = malloc(n * sizeof *g1), *g2 = malloc(n * sizeof *g2);
    float text[64], emb[64], emb2[64], de[64];
    tu_fill_uniform(px, n, 0, 1, 5);
    assert_int_equal(clip_ref_text(m, photo_of_a_cat, 7, text), T2S_OK);
    double loss;
    assert_int_equal(clip_ref_image_loss_grad(m, px, text, &loss, emb, g1), T2S_OK);
    clip_ref_tape *tp;
    assert_int_equal(clip_ref_image(m, px, emb2, &tp), T2S_OK);
    assert_memory_equal(emb, emb2, sizeof(float) * P);
    assert_int_equal(clip_ref_tape_tokens(tp), 5);
    assert_non_null(clip_ref_tape_hidden(tp, 0));
    assert_non_null(clip_ref_tape_hidden(tp, 1));
    assert_null(clip_ref_tape_hidden(tp, 2));
    double l2 = clip_ref_cosine_loss(emb2, text, P, de);
    assert_true(l2 == loss);
    for (int i = 0; i < P; i++) de[i] *= 2;
    assert_int_equal(clip_ref_image_backward(m, tp, de, g2), T2S_OK);
    for (size_t i = 0; i < n; i++) assert_float_equal(g2[i], 2 * g1[i], 1e-6 * fabs(g1[i]) + 1e-12);
    /* cosine of a vector with itself */
    assert_true(fabs(clip_ref_cosine_loss(emb, emb, P, NULL)) < 1e-12);
    clip_ref_tape_free(tp);
    free(px);
    free(g1);
    free(g2);
    clip_model_free(m);
}

/* Causal mask and end-token pooling: nothing after <|endoftext|> matters; what is before does. */
static void test_text_causal(void **state)
{
    clip_model *m = make_model(64, 2, 4, 64, CLIP_ACT_QUICK_GELU, 24);
    int32_t ids[77] = {0}, ids2[77];
    memcpy(ids, photo_of_a_cat, sizeof photo_of_a_cat);
    float a[64], b[64], c[64];
    assert_int_equal(clip_ref_text(m, ids, 77, a), T2S_OK);
    memcpy(ids2, ids, sizeof ids);
    for (int i = 7; i < 77; i++) ids2[i] = 1000 + i; /* junk after the end token */
    assert_int_equal(clip_ref_text(m, ids2, 77, b), T2S_OK);
    assert_memory_equal(a, b, sizeof a);
    for (int i = 7; i < 77; i++) ids2[i] = 49407; /* Hugging Face pads with the end token */
    assert_int_equal(clip_ref_text(m, ids2, 77, b), T2S_OK);
    assert_memory_equal(a, b, sizeof a);
    assert_int_equal(clip_ref_text(m, ids, 7, b), T2S_OK); /* only up to the end token */
    assert_memory_equal(a, b, sizeof a);
    memcpy(ids2, ids, sizeof ids);
    ids2[5] = 1929; /* cat -> dog */
    assert_int_equal(clip_ref_text(m, ids2, 77, c), T2S_OK);
    double cosd = 1 - clip_ref_cosine_loss(a, c, 64, NULL);
    assert_true(cosd < 0.9999);
    ids2[5] = 2368;
    ids2[1] = 1125; /* a change at the start reaches the end token through attention */
    assert_int_equal(clip_ref_text(m, ids2, 77, c), T2S_OK);
    assert_true(1 - clip_ref_cosine_loss(a, c, 64, NULL) < 0.9999);
    ids2[1] = 49408;
    assert_int_equal(clip_ref_text(m, ids2, 77, c), T2S_E_INPUT);
    assert_int_equal(clip_ref_text(m, ids2, 78, c), T2S_E_USAGE);
    clip_model_free(m);
}

/* Attention is permutation-equivariant: swapping two patches of the image together with their
 * position embeddings leaves the class token unchanged; swapping only the patches does not. This
 * pins the patch-to-token order (row-major over the grid) and the [c][y][x] patch vectors. */
static void test_patch_order(void **state)
{
    clip_model *m = make_model(32, 2, 2, 64, CLIP_ACT_QUICK_GELU, 25);
    int S = 64, p = 32, w = m->cfg.vision.width;
    size_t n = (size_t)3 * S * S;
    float *px = malloc(n * sizeof *px), *sw = malloc(n * sizeof *sw), a[32], b[32];
    tu_fill_uniform(px, n, 0, 1, 9);
    memcpy(sw, px, n * sizeof *sw);
    /* swap patch (row 0, col 1) = token 2 with patch (row 1, col 0) = token 3 */
    for (int ch = 0; ch < 3; ch++)
        for (int y = 0; y < p; y++)
            for (int x = 0; x < p; x++) {
                size_t i = ((size_t)ch * S + y) * S + p + x, j = ((size_t)ch * S + p + y) * S + x;
                float t = sw[i];
                sw[i] = sw[j];
                sw[j] = t;
            }
    assert_int_equal(clip_ref_image(m, px, a, NULL), T2S_OK);
    assert_int_equal(clip_ref_image(m, sw, b, NULL), T2S_OK);
    assert_true(1 - clip_ref_cosine_loss(a, b, 32, NULL) < 0.99999);
    float *pos = m->vision_pos_embedding;
    for (int i = 0; i < w; i++) {
        float t = pos[2 * w + i];
        pos[2 * w + i] = pos[3 * w + i];
        pos[3 * w + i] = t;
    }
    assert_int_equal(clip_ref_image(m, sw, b, NULL), T2S_OK);
    for (int i = 0; i < 32; i++) assert_float_equal(a[i], b[i], 1e-5 * (fabs(a[i]) + 1e-3));
    free(px);
    free(sw);
    clip_model_free(m);
}

/* Golden values: the first embedding entries of a seeded tiny model (width 32, 2 layers, 2 heads,
 * 64x64 image) computed by an independent pure-Python implementation of Hugging Face
 * CLIPModel's forward (modeling_clip.py semantics, reading the same model.safetensors). They
 * depend on the generator (clip_random.c) and core/rng.c: regenerate if those change on purpose. */
static void test_golden_tiny_model(void **state)
{
    static const float want_image[2][8] = {
        {0.18669977f, 0.33302541f, -0.28253459f, 0.4776173f, -1.2223135f, 0.34391631f, -3.5094278f, 0.085353917f},
        {0.18754724f, 0.3316327f, -0.28187823f, 0.47384791f, -1.2213911f, 0.35164913f, -3.5201329f, 0.088172209f}};
    static const float want_text[8] = {2.6733478f, 0.07080558f, 0.28469673f, -0.68012216f, 1.4048061f, 0.042609563f, 0.094934969f, 1.6734243f};
    for (int gelu = 0; gelu < 2; gelu++) {
        clip_config c;
        clip_config_small(&c, 32, 2, 2, 64, 49408);
        c.vision.act = gelu ? CLIP_ACT_GELU : CLIP_ACT_QUICK_GELU;
        char dir[4096];
        tu_tmpdir(dir, sizeof dir);
        assert_int_equal(clip_random_write(dir, &c, 3, CLIP_NAMING_HF, CLIP_DTYPE_F32), T2S_OK);
        clip_model *m;
        assert_int_equal(clip_model_load(dir, &m), T2S_OK);
        tu_rmtree(dir);
        size_t n = 3 * 64 * 64;
        float *px = malloc(n * sizeof *px), e[32], t[32];
        t2s_rng r;
        t2s_rng_init(&r, 9);
        for (size_t i = 0; i < n; i++) px[i] = t2s_rng_uniform(&r);
        int32_t ids[77] = {49406, 320, 1125, 539, 320, 2368, 49407, 500, 600};
        assert_int_equal(clip_ref_image(m, px, e, NULL), T2S_OK);
        assert_int_equal(clip_ref_text(m, ids, 77, t), T2S_OK);
        for (int i = 0; i < 8; i++) {
            assert_float_equal(e[i], want_image[gelu][i], 2e-6);
            assert_float_equal(t[i], want_text[i], 2e-6);
        }
        free(px);
        clip_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pixel_gradient_quick_gelu), cmocka_unit_test(test_pixel_gradient_gelu_3x3_patches),
        cmocka_unit_test(test_backward_entry_points),     cmocka_unit_test(test_text_causal),
        cmocka_unit_test(test_patch_order),               cmocka_unit_test(test_golden_tiny_model),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}

/* CLIP towers on the GPU against the plain C reference (nn/clip_ref.h), on a small random model
 * of the ViT-B/32 architecture (width 64, 2 layers, 4 heads, 96x96 images = 3x3 patches + class
 * token) that the test writes as config.json + model.safetensors and reads back through the real
 * loader.
 * Tolerances: embeddings cosine >= 0.99999 with the reference, pixel gradients
 * relative L2 <= 1e-4; finite differences of the GPU forward agree with the GPU gradient within
 * 2% + 1e-6 on the pixels with the largest gradients; batching and resubmission change nothing
 * (bit-identical). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include "nn/clip_gpu.h"
#include "nn/ops.h"
#include "nn/clip_random.h"
#include "nn/clip_ref.h"

#define COS_TOL 0.99999
#define GRAD_TOL 1e-4

static clip_model *model;
static clip_gpu *cg;
static char model_dir[4096];
static uint32_t S, P, NPIX; /* image size, projection dim, floats per image */

static int group_setup(void **state)
{
    if (tu_gpu_setup(state)) return -1;
    clip_config cfg;
    clip_config_small(&cfg, 64, 2, 4, 96, 1000);
    char *dir = model_dir;
    tu_tmpdir(dir, sizeof model_dir);
    if (clip_random_write(dir, &cfg, 1234, CLIP_NAMING_HF, CLIP_DTYPE_F32) != T2S_OK ||
        clip_model_load(dir, &model) != T2S_OK || clip_gpu_load_ex(tu_gpu, model, 0, &cg) != T2S_OK) {
        fprintf(stderr, "setup: %s\n", t2s_last_error());
        return -1;
    }
    S = (uint32_t)model->cfg.image_size;
    P = (uint32_t)model->cfg.proj_dim;
    NPIX = 3 * S * S;
    return 0;
}

static int group_teardown(void **state)
{
    clip_gpu_free(cg);
    clip_model_free(model);
    return tu_gpu_teardown(state);
}

static double cosine(const float *a, const float *b, uint32_t n)
{
    double ab = 0, aa = 0, bb = 0;
    for (uint32_t i = 0; i < n; i++) {
        ab += (double)a[i] * b[i];
        aa += (double)a[i] * a[i];
        bb += (double)b[i] * b[i];
    }
    return ab / (sqrt(aa) * sqrt(bb) + 1e-30);
}

static float *images(uint32_t n, uint64_t seed)
{
    float *px = malloc((size_t)n * NPIX * sizeof *px);
    tu_fill_uniform(px, (size_t)n * NPIX, 0.0f, 1.0f, seed);
    return px;
}

static void test_text_matches_reference(void **state)
{
    /* ids below the vocabulary; the end token is the largest id (as <|endoftext|> is) */
    int32_t a[77] = {998, 5, 17, 300, 999}, b[77] = {998, 42, 999}, c[77];
    c[0] = 998;
    for (int i = 1; i < 76; i++) c[i] = (int32_t)((i * 37) % 990 + 1);
    c[76] = 999; /* a full context: every position computed */
    int32_t *ids[3] = {a, b, c};
    float ref[64], got[64];
    for (int k = 0; k < 3; k++) {
        assert_int_equal(clip_ref_text(model, ids[k], 77, ref), T2S_OK);
        assert_int_equal(clip_gpu_encode_text(cg, ids[k], 77, got), T2S_OK);
        double cs = cosine(got, ref, P);
        if (!(cs >= COS_TOL)) fail_msg("text %d: cosine with the reference %.9f < %.5f", k, cs, COS_TOL);
        tu_assert_nmse("text embedding", got, ref, P, 1e-9);
    }
    /* the cache answers the same ids again without a new computation, with the same bits */
    uint32_t entries, hits0, hits1, misses0, misses1;
    clip_gpu_text_cache_stats(cg, &entries, &hits0, &misses0);
    float again[64];
    assert_int_equal(clip_gpu_encode_text(cg, a, 77, again), T2S_OK);
    clip_gpu_text_cache_stats(cg, &entries, &hits1, &misses1);
    assert_int_equal(hits1, hits0 + 1);
    assert_int_equal(misses1, misses0);
    assert_int_equal(clip_ref_text(model, a, 77, ref), T2S_OK);
    assert_true(cosine(again, ref, P) >= COS_TOL);
    /* bad ids are refused, naming the position */
    int32_t bad[3] = {998, 5000, 999};
    assert_int_equal(clip_gpu_encode_text(cg, bad, 3, got), T2S_E_INPUT);
    assert_non_null(strstr(t2s_last_error(), "position 1"));
    tu_assert_no_validation_messages();
}

static void test_image_forward_matches_reference(void **state)
{
    const uint32_t n = 3;
    float *px = images(n, 7), *got = malloc(n * P * sizeof *got), ref[64];
    assert_int_equal(clip_gpu_encode_images(cg, px, n, got), T2S_OK);
    for (uint32_t i = 0; i < n; i++) {
        assert_int_equal(clip_ref_image(model, px + (size_t)i * NPIX, ref, NULL), T2S_OK);
        double cs = cosine(got + i * P, ref, P);
        printf("image %u: cosine with the reference %.9f\n", i, cs);
        if (!(cs >= COS_TOL)) fail_msg("image %u: cosine with the reference %.9f < %.5f", i, cs, COS_TOL);
        tu_assert_nmse("image embedding", got + i * P, ref, P, 1e-9);
    }
    free(px);
    free(got);
    tu_assert_no_validation_messages();
}

static void test_pixel_gradient_matches_reference(void **state)
{
    float *px = images(1, 11), *g = malloc(NPIX * sizeof *g), *ref = malloc(NPIX * sizeof *ref);
    float text[64];
    int32_t ids[77] = {998, 123, 456, 999};
    assert_int_equal(clip_gpu_encode_text(cg, ids, 77, text), T2S_OK);
    float cs;
    assert_int_equal(clip_gpu_image_text_grad(cg, px, text, &cs, NULL, g), T2S_OK);
    double loss;
    assert_int_equal(clip_ref_image_loss_grad(model, px, text, &loss, NULL, ref), T2S_OK);
    for (uint32_t i = 0; i < NPIX; i++) ref[i] = -ref[i]; /* d cos = -d (1 - cos) */
    assert_true(fabs((1.0 - loss) - cs) < 1e-6);
    double e = tu_rel_l2(g, ref, NPIX);
    printf("d cos / d pixels vs reference: relative L2 %.3g (tolerance %.0e)\n", e, GRAD_TOL);
    if (!(e <= GRAD_TOL)) fail_msg("d cos / d pixels: relative L2 %.3g > %.0e", e, GRAD_TOL);
    free(px);
    free(g);
    free(ref);
    tu_assert_no_validation_messages();
}

/* Central differences of the GPU forward at the 6 pixels with the largest |gradient|: checks
 * the GPU backward against the GPU forward, independently of the reference. */
/* Round an array to IEEE halves in place (what fp16 weight storage keeps). */
static void round_half(float *x, size_t n)
{
    for (size_t i = 0; i < n; i++) x[i] = t2s_f16_to_f32(t2s_f32_to_f16(x[i]));
}

static void round_linear_weights(clip_model *m)
{
    const clip_config *c = &m->cfg;
    const clip_tower_config *tw[2] = {&c->text, &c->vision};
    clip_layer *layers[2] = {m->text_layers, m->vision_layers};
    for (int t = 0; t < 2; t++)
        for (int l = 0; l < tw[t]->layers; l++) {
            size_t w = (size_t)tw[t]->width, h = (size_t)tw[t]->mlp;
            round_half(layers[t][l].qkv_w, 3 * w * w);
            round_half(layers[t][l].out_w, w * w);
            round_half(layers[t][l].fc1_w, h * w);
            round_half(layers[t][l].fc2_w, w * h);
        }
    round_half(m->text_projection, (size_t)c->proj_dim * c->text.width);
    round_half(m->visual_projection, (size_t)c->proj_dim * c->vision.width);
    round_half(m->patch_embedding, (size_t)c->vision.width * 3 * c->patch_size * c->patch_size);
}

/* fp16 weight storage: (1) it computes exactly the model whose linear weights are rounded to
 * halves (the fp32 tolerances against the C reference of that model), (2) its error against
 * the fp32 model is small (cosine >= 0.999, gradient relative L2 <= 2e-2 on this random model),
 * (3) it stores less and keys its caches apart. */
static void test_fp16_weights(void **state)
{
    if (!nn_gemm_f16_supported(gpu_get_profile(tu_gpu))) skip();
    clip_gpu *h = NULL;
    clip_model *rounded = NULL;
    assert_int_equal(clip_gpu_load_ex(tu_gpu, model, 1, &h), T2S_OK);
    assert_true(clip_gpu_fp16(h) && !clip_gpu_fp16(cg));
    assert_true(clip_gpu_model_hash(h) != clip_gpu_model_hash(cg));
    printf("weights: fp32 %llu bytes, fp16 %llu bytes\n", (unsigned long long)clip_gpu_weight_bytes(cg),
           (unsigned long long)clip_gpu_weight_bytes(h));
    assert_true(clip_gpu_weight_bytes(h) < 0.75 * clip_gpu_weight_bytes(cg));
    assert_int_equal(clip_model_load(model_dir, &rounded), T2S_OK);
    round_linear_weights(rounded);

    int32_t ids[77] = {998, 123, 456, 999};
    float t16[64], t32[64], tref[64];
    assert_int_equal(clip_gpu_encode_text(h, ids, 77, t16), T2S_OK);
    assert_int_equal(clip_gpu_encode_text(cg, ids, 77, t32), T2S_OK);
    assert_int_equal(clip_ref_text(rounded, ids, 77, tref), T2S_OK);
    double c_exact = cosine(t16, tref, P), c_err = cosine(t16, t32, P);
    printf("fp16 text: cosine %.9f with the rounded-weight reference, %.7f with fp32\n", c_exact, c_err);
    if (!(c_exact >= COS_TOL)) fail_msg("fp16 text vs rounded reference: cosine %.9f", c_exact);
    if (!(c_err >= 0.999)) fail_msg("fp16 text vs fp32: cosine %.7f < 0.999", c_err);

    float *px = images(1, 23), *g16 = malloc(NPIX * sizeof *g16), *g32 = malloc(NPIX * sizeof *g32);
    float *gref = malloc(NPIX * sizeof *gref), e16[64], e32[64], eref[64], cs;
    assert_int_equal(clip_gpu_encode_images(h, px, 1, e16), T2S_OK);
    assert_int_equal(clip_gpu_encode_images(cg, px, 1, e32), T2S_OK);
    assert_int_equal(clip_ref_image(rounded, px, eref, NULL), T2S_OK);
    c_exact = cosine(e16, eref, P), c_err = cosine(e16, e32, P);
    printf("fp16 image: cosine %.9f with the rounded-weight reference, %.7f with fp32\n", c_exact, c_err);
    if (!(c_exact >= COS_TOL)) fail_msg("fp16 image vs rounded reference: cosine %.9f", c_exact);
    if (!(c_err >= 0.999)) fail_msg("fp16 image vs fp32: cosine %.7f < 0.999", c_err);

    assert_int_equal(clip_gpu_image_text_grad(h, px, t32, &cs, NULL, g16), T2S_OK);
    assert_int_equal(clip_gpu_image_text_grad(cg, px, t32, &cs, NULL, g32), T2S_OK);
    double loss;
    assert_int_equal(clip_ref_image_loss_grad(rounded, px, t32, &loss, NULL, gref), T2S_OK);
    for (uint32_t i = 0; i < NPIX; i++) gref[i] = -gref[i];
    double ge = tu_rel_l2(g16, gref, NPIX), gerr = tu_rel_l2(g16, g32, NPIX);
    printf("fp16 pixel gradient: relative L2 %.3g to the rounded-weight reference, %.3g to fp32\n", ge, gerr);
    if (!(ge <= GRAD_TOL)) fail_msg("fp16 gradient vs rounded reference: relative L2 %.3g", ge);
    if (!(gerr <= 2e-2)) fail_msg("fp16 gradient vs fp32: relative L2 %.3g > 2e-2", gerr);
    free(px), free(g16), free(g32), free(gref);
    clip_model_free(rounded);
    clip_gpu_free(h);
    tu_assert_no_validation_messages();
}

/* The weight layout (32-column slabs or row-major) changes no result: the same products in the
 * same order, so embeddings and pixel gradients are identical to the bit. */
static void test_weight_layouts_identical(void **state)
{
    clip_gpu *other = NULL;
    assert_int_equal(clip_gpu_load_layout(tu_gpu, model, 0, !clip_gpu_slab(cg), &other), T2S_OK);
    assert_true(clip_gpu_slab(other) != clip_gpu_slab(cg));
    int32_t ids[77] = {998, 321, 654, 999};
    float ta[64], tb[64], ea[64], eb[64], ca, cb;
    float *px = images(1, 29), *ga = malloc(NPIX * sizeof *ga), *gb = malloc(NPIX * sizeof *gb);
    assert_int_equal(clip_gpu_encode_text(cg, ids, 77, ta), T2S_OK);
    assert_int_equal(clip_gpu_encode_text(other, ids, 77, tb), T2S_OK);
    assert_memory_equal(ta, tb, sizeof ta);
    assert_int_equal(clip_gpu_encode_images(cg, px, 1, ea), T2S_OK);
    assert_int_equal(clip_gpu_encode_images(other, px, 1, eb), T2S_OK);
    assert_memory_equal(ea, eb, sizeof ea);
    assert_int_equal(clip_gpu_image_text_grad(cg, px, ta, &ca, NULL, ga), T2S_OK);
    assert_int_equal(clip_gpu_image_text_grad(other, px, ta, &cb, NULL, gb), T2S_OK);
    assert_memory_equal(ga, gb, NPIX * sizeof *ga);
    assert_true(ca == cb);
    free(px), free(ga), free(gb);
    clip_gpu_free(other);
    tu_assert_no_validation_messages();
}

static void test_pixel_gradient_finite_differences(void **state)
{
    float *px = images(1, 13), *g = malloc(NPIX * sizeof *g);
    float text[64];
    int32_t ids[77] = {998, 77, 999};
    assert_int_equal(clip_gpu_encode_text(cg, ids, 77, text), T2S_OK);
    float c0;
    assert_int_equal(clip_gpu_image_text_grad(cg, px, text, &c0, NULL, g), T2S_OK);
    for (int k = 0; k < 6; k++) {
        uint32_t best = 0;
        for (uint32_t i = 0; i < NPIX; i++)
            if (fabsf(g[i]) > fabsf(g[best])) best = i;
        const float h = 1e-2f;
        float emb[64], e_plus[64], e_minus[64];
        float keep = px[best];
        px[best] = keep + h;
        assert_int_equal(clip_gpu_encode_images(cg, px, 1, e_plus), T2S_OK);
        px[best] = keep - h;
        assert_int_equal(clip_gpu_encode_images(cg, px, 1, e_minus), T2S_OK);
        px[best] = keep;
        (void)emb;
        double fd = (cosine(e_plus, text, P) - cosine(e_minus, text, P)) / (2.0 * h);
        double tol = 0.02 * fabs(g[best]) + 1e-6;
        if (!(fabs(fd - g[best]) <= tol))
            fail_msg("pixel %u: finite difference %.6g, gradient %.6g", best, fd, (double)g[best]);
        g[best] = 0; /* next largest */
    }
    free(px);
    free(g);
    tu_assert_no_validation_messages();
}

/* A recorded step with B = 3 views, each with its own text: loss and gradients match the
 * reference, equal the B = 1 results image by image, and repeat bit for bit on resubmission. */
static void test_batched_step(void **state)
{
    const uint32_t B = 3;
    float *px = images(B, 17);
    float texts[3 * 64];
    int32_t ids[3][77] = {{998, 1, 999}, {998, 2, 3, 999}, {998, 4, 5, 6, 999}};
    for (int t = 0; t < 3; t++) assert_int_equal(clip_gpu_encode_text(cg, ids[t], 77, texts + t * P), T2S_OK);
    int32_t views[3] = {2, 0, 1};
    const float weight = 0.7f;

    clip_gpu_step *st;
    assert_int_equal(clip_gpu_step_create(cg, B, 3, weight, &st), T2S_OK);
    assert_int_equal(clip_gpu_step_set_texts(st, texts, 3), T2S_OK);
    assert_int_equal(clip_gpu_step_set_views(st, views), T2S_OK);
    assert_int_equal(gpu_upload(tu_gpu, clip_gpu_step_pixels(st), 0, px, (uint64_t)B * NPIX * 4), T2S_OK);
    float loss;
    assert_int_equal(clip_gpu_step_run(st, &loss), T2S_OK);
    float *grad = tu_download(clip_gpu_step_dpixels(st), (size_t)B * NPIX);
    float *emb = malloc(B * P * sizeof *emb);
    assert_int_equal(clip_gpu_step_embeddings(st, emb), T2S_OK);

    /* reference: loss = weight * mean (1 - cos_b); d pixels_b = weight / B * d (1 - cos_b) */
    double ref_loss = 0;
    float *ref = malloc(NPIX * sizeof *ref), *one = malloc(NPIX * sizeof *one), e1[64];
    for (uint32_t b = 0; b < B; b++) {
        double l;
        assert_int_equal(clip_ref_image_loss_grad(model, px + b * NPIX, texts + views[b] * P, &l, NULL, ref), T2S_OK);
        ref_loss += weight * l / B;
        for (uint32_t i = 0; i < NPIX; i++) ref[i] *= weight / B;
        double e = tu_rel_l2(grad + b * NPIX, ref, NPIX);
        if (!(e <= GRAD_TOL)) fail_msg("view %u: d loss / d pixels relative L2 %.3g > %.0e", b, e, GRAD_TOL);
        /* B = 1 gives the same image's embedding and gradient (up to the 1/B factor) */
        float c1;
        assert_int_equal(clip_gpu_image_text_grad(cg, px + b * NPIX, texts + views[b] * P, &c1, e1, one), T2S_OK);
        if (memcmp(e1, emb + b * P, P * sizeof *e1) != 0) fail_msg("view %u: embedding differs between B=3 and B=1", b);
        for (uint32_t i = 0; i < NPIX; i++) one[i] *= -weight / B;
        double eb = tu_rel_l2(grad + b * NPIX, one, NPIX);
        if (!(eb <= 1e-6)) fail_msg("view %u: gradient B=3 vs B=1 relative L2 %.3g", b, eb);
    }
    if (!(fabs(loss - ref_loss) <= 1e-6)) fail_msg("loss %.9f, reference %.9f", (double)loss, ref_loss);

    /* resubmission: bit-identical */
    float loss2;
    assert_int_equal(clip_gpu_step_run(st, &loss2), T2S_OK);
    float *grad2 = tu_download(clip_gpu_step_dpixels(st), (size_t)B * NPIX);
    assert_memory_equal(&loss, &loss2, sizeof loss);
    assert_memory_equal(grad, grad2, (size_t)B * NPIX * sizeof *grad);

    /* another view assignment without re-recording changes the loss as the reference says */
    int32_t same[3] = {0, 0, 0};
    assert_int_equal(clip_gpu_step_set_views(st, same), T2S_OK);
    assert_int_equal(clip_gpu_step_run(st, &loss2), T2S_OK);
    ref_loss = 0;
    for (uint32_t b = 0; b < B; b++) {
        double l;
        assert_int_equal(clip_ref_image_loss_grad(model, px + b * NPIX, texts, &l, NULL, NULL), T2S_OK);
        ref_loss += weight * l / B;
    }
    if (!(fabs(loss2 - ref_loss) <= 1e-6)) fail_msg("loss after new views %.9f, reference %.9f", (double)loss2, ref_loss);

    clip_gpu_step_free(st);
    free(px);
    free(grad);
    free(grad2);
    free(emb);
    free(ref);
    free(one);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_text_matches_reference),
        cmocka_unit_test(test_image_forward_matches_reference),
        cmocka_unit_test(test_pixel_gradient_matches_reference),
        cmocka_unit_test(test_pixel_gradient_finite_differences),
        cmocka_unit_test(test_batched_step),
        cmocka_unit_test(test_fp16_weights),
        cmocka_unit_test(test_weight_layouts_identical),
    };
    return tu_exit(tu_run_tests(tests, group_setup, group_teardown));
}

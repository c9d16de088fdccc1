/* text2scene clip: CLIP embeddings of images and texts on the GPU, their cosine matrix, and
 * optionally d cos(image 0, text 0) / d pixels as a .npy (what the stages optimise against). */
#include <math.h>
#include <stdio.h>

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "core/json_alloc.h"
#include "app/clip_locate.h"
#include "app/progress.h"
#include "core/fs.h"
#include "io/image.h"
#include "nn/clip_gpu.h"
#include "nn/clip_tokenizer.h"
#include "nn/clip_weights.h"

static const char *usage_text =
    "usage: text2scene clip [--model DIR] [--image IMG]... [--text STR]... [--fp16] [--json] [--grad-out FILE.npy]\n"
    "  CLIP image and text embeddings (L2-normalised) and their cosine matrix, on the GPU.\n"
    "  --model DIR      Hugging Face CLIP folder (config.json, model.safetensors, vocab.json,\n"
    "                   merges.txt); default: $T2S_CLIP, else the folder tools/get-clip.sh fills\n"
    "                   (${XDG_DATA_HOME:-~/.local/share}/text2scene/clip-vit-base-patch32)\n"
    "  --image IMG      an image file: short side resized to the model's size (bicubic), centre crop\n"
    "  --text STR       a text (tokenized with the model folder's vocabulary)\n"
    "  --grad-out FILE  write d cos(image 0, text 0) / d pixels of the preprocessed image 0 as a\n"
    "                   float32 .npy of shape (3, S, S) (pixel values in [0, 1]; S = 224 for ViT-B/32)\n"
    "  --fp16           store the linear layers' weights as fp16 on the device (half the weight\n"
    "                   memory; arithmetic stays fp32; default: $T2S_CLIP_FP16)\n"
    "  --json           one JSON object: {\"images\", \"texts\", \"cosine\", ...}\n";

enum { MAX_ITEMS = 256 };

/* NumPy .npy v1.0 of a C-order float32 array, written atomically. */
static t2s_status write_npy(const char *path, const float *x, const int *shape, int ndim)
{
    char hdr[128];
    int n = snprintf(hdr, sizeof hdr, "{'descr': '<f4', 'fortran_order': False, 'shape': (");
    size_t count = 1;
    for (int i = 0; i < ndim; i++) {
        n += snprintf(hdr + n, sizeof hdr - n, "%s%d%s", i ? ", " : "", shape[i], ndim == 1 ? "," : "");
        count *= (size_t)shape[i];
    }
    n += snprintf(hdr + n, sizeof hdr - n, "), }");
    size_t total = 10 + (size_t)n + 1, pad = (64 - total % 64) % 64; /* header ends on a 64-byte boundary */
    size_t hlen = (size_t)n + pad + 1;
    unsigned char *buf = malloc(10 + hlen + count * 4);
    if (!buf) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    memcpy(buf, "\x93NUMPY\x01\x00", 8);
    buf[8] = (unsigned char)(hlen & 0xff);
    buf[9] = (unsigned char)(hlen >> 8);
    memcpy(buf + 10, hdr, (size_t)n);
    memset(buf + 10 + n, ' ', pad);
    buf[10 + n + pad] = '\n';
    memcpy(buf + 10 + hlen, x, count * 4); /* little-endian hosts only (x86-64, arm64) */
    t2s_status s = t2s_write_file_atomic(path, buf, 10 + hlen + count * 4);
    free(buf);
    return s;
}

static void normalize(float *v, int n)
{
    double ss = 0;
    for (int i = 0; i < n; i++) ss += (double)v[i] * v[i];
    double inv = ss > 0 ? 1.0 / sqrt(ss) : 0;
    for (int i = 0; i < n; i++) v[i] = (float)(v[i] * inv);
}

static void print_vec(const float *v, int n)
{
    for (int i = 0; i < n; i++) printf("%s%.6f", i ? " " : "", (double)v[i]);
}

/* Decode + CLIP-preprocess an image file into planar 3 x S x S floats. */
static t2s_status load_image(const char *path, int S, float *out)
{
    t2s_image img = {0}, pre = {0};
    T2S_TRY(t2s_image_load(path, &img));
    t2s_status s = t2s_image_clip_preprocess(&img, (uint32_t)S, &pre);
    t2s_image_free(&img);
    if (s != T2S_OK) return t2s_fail(s, "%s: %s", path, t2s_last_error());
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < S * S; i++) out[(size_t)c * S * S + i] = pre.px[4 * (size_t)i + c];
    t2s_image_free(&pre);
    return T2S_OK;
}

typedef struct run {
    const char *model_dir;
    const char **images, **texts;
    int n_images, n_texts, json, fp16;
    const char *grad_out;
    clip_model *m;
    clip_tokenizer *tok;
    gpu_ctx *g;
    clip_gpu *cg;
    float *pixels, *img_emb, *txt_emb, *grad;
    int32_t *ids_used;
} run;

static t2s_status compute(run *r)
{
    T2S_TRY(clip_model_load(r->model_dir, &r->m));
    const clip_config *cfg = &r->m->cfg;
    int S = cfg->image_size, P = cfg->proj_dim;
    if (r->n_texts) T2S_TRY(clip_tokenizer_load(r->model_dir, &r->tok));
    size_t npix = 3 * (size_t)S * S;
    r->pixels = malloc((r->n_images ? r->n_images : 1) * npix * sizeof *r->pixels);
    r->img_emb = malloc((r->n_images + 1) * (size_t)P * sizeof(float));
    r->txt_emb = malloc((r->n_texts + 1) * (size_t)P * sizeof(float));
    r->ids_used = calloc(r->n_texts + 1, sizeof *r->ids_used);
    if (!r->pixels || !r->img_emb || !r->txt_emb || !r->ids_used) return T2S_NOMEM("allocation");
    /* every input is read before the GPU starts: bad input fails fast */
    for (int i = 0; i < r->n_images; i++) T2S_TRY(load_image(r->images[i], S, r->pixels + i * npix));
    int32_t(*ids)[CLIP_CONTEXT_LENGTH] = malloc((r->n_texts + 1) * sizeof *ids);
    if (!ids) return T2S_NOMEM("allocation");
    int ctx = cfg->context < CLIP_CONTEXT_LENGTH ? cfg->context : CLIP_CONTEXT_LENGTH;
    t2s_status s = T2S_OK;
    for (int i = 0; i < r->n_texts && s == T2S_OK; i++) {
        int n, cut;
        s = clip_tokenize_ctx(r->tok, r->texts[i], ctx, ids[i], &n, &cut);
        if (s != T2S_OK) s = t2s_fail(s, "text %d: %s", i + 1, t2s_last_error());
        r->ids_used[i] = n;
        int again = 0; /* once per distinct text */
        for (int j = 0; cut && j < i && !again; j++) again = !strcmp(r->texts[j], r->texts[i]);
        if (s == T2S_OK && cut && !again) app_warn_clip_cut(NULL, r->texts[i], cut, n);
    }
    if (s == T2S_OK) s = gpu_create(NULL, &r->g);
    if (s == T2S_OK) s = clip_gpu_load_ex(r->g, r->m, r->fp16 || clip_gpu_fp16_default(), &r->cg);
    for (int i = 0; i < r->n_texts && s == T2S_OK; i++) s = clip_gpu_encode_text(r->cg, ids[i], ctx, r->txt_emb + i * P);
    free(ids);
    T2S_TRY(s);
    if (r->n_images) T2S_TRY(clip_gpu_encode_images(r->cg, r->pixels, (uint32_t)r->n_images, r->img_emb));
    if (r->grad_out) {
        r->grad = malloc(npix * sizeof *r->grad);
        if (!r->grad) return T2S_NOMEM("allocation");
        T2S_TRY(clip_gpu_image_text_grad(r->cg, r->pixels, r->txt_emb, NULL, NULL, r->grad));
        T2S_TRY(write_npy(r->grad_out, r->grad, (int[]){3, S, S}, 3));
    }
    for (int i = 0; i < r->n_images; i++) normalize(r->img_emb + i * P, P);
    for (int i = 0; i < r->n_texts; i++) normalize(r->txt_emb + i * P, P);
    return T2S_OK;
}

static double dot(const float *a, const float *b, int n)
{
    double d = 0;
    for (int i = 0; i < n; i++) d += (double)a[i] * b[i];
    return d;
}

static t2s_status print_results(const run *r)
{
    int P = r->m->cfg.proj_dim;
    if (r->json) {
        cJSON *root = cJSON_CreateObject();
        cJSON_AddStringToObject(root, "model", r->model_dir);
        cJSON_AddStringToObject(root, "device", gpu_get_profile(r->g)->device_name);
        cJSON_AddNumberToObject(root, "dim", P);
        cJSON_AddBoolToObject(root, "fp16_weights", clip_gpu_fp16(r->cg));
        int non_finite = 0;
        cJSON *images = cJSON_AddArrayToObject(root, "images");
        for (int i = 0; i < r->n_images; i++) {
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "path", r->images[i]);
            t2s_json_set(o, "embedding", app_json_floats(r->img_emb + i * P, P, &non_finite));
            t2s_json_append(images, o);
        }
        cJSON *texts = cJSON_AddArrayToObject(root, "texts");
        for (int i = 0; i < r->n_texts; i++) {
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "text", r->texts[i]);
            cJSON_AddNumberToObject(o, "tokens", (int)r->ids_used[i]);
            t2s_json_set(o, "embedding", app_json_floats(r->txt_emb + i * P, P, &non_finite));
            t2s_json_append(texts, o);
        }
        cJSON *cos = cJSON_AddArrayToObject(root, "cosine");
        for (int i = 0; i < r->n_images; i++) {
            cJSON *row = cJSON_CreateArray();
            for (int t = 0; t < r->n_texts; t++) {
                const double d = dot(r->img_emb + i * P, r->txt_emb + t * P, P);
                if (isfinite(d)) t2s_json_append(row, cJSON_CreateNumber(d));
                else t2s_json_append(row, cJSON_CreateNull()), non_finite++;
            }
            t2s_json_append(cos, row);
        }
        if (r->grad_out) cJSON_AddStringToObject(root, "grad_out", r->grad_out);
        else cJSON_AddNullToObject(root, "grad_out");
        if (non_finite) fprintf(stderr, "text2scene clip: warning: %d values are not finite (NaN or infinite), written as null\n", non_finite);
        return app_json_print(root);
    }
    for (int i = 0; i < r->n_images; i++) {
        printf("image %d: %s\n  ", i, r->images[i]);
        print_vec(r->img_emb + i * P, P);
        printf("\n");
    }
    for (int t = 0; t < r->n_texts; t++) {
        printf("text %d: %s\n  ", t, r->texts[t]);
        print_vec(r->txt_emb + t * P, P);
        printf("\n");
    }
    if (r->n_images && r->n_texts) {
        printf("cosine (rows: images, columns: texts):\n");
        for (int i = 0; i < r->n_images; i++) {
            printf("  image %-3d", i);
            for (int t = 0; t < r->n_texts; t++) printf(" %9.6f", dot(r->img_emb + i * P, r->txt_emb + t * P, P));
            printf("\n");
        }
    }
    if (r->grad_out) printf("d cos(image 0, text 0) / d pixels written to %s\n", r->grad_out);
    return T2S_OK;
}

int cmd_clip(int argc, char **argv)
{
    static const char *images[MAX_ITEMS], *texts[MAX_ITEMS];
    run r = {.images = images, .texts = texts};
    const char *pos[1];
    int n_pos;
    app_opt opts[] = {
        {"model", 1, &r.model_dir, NULL},
        {"image", 1, NULL, NULL, images, &r.n_images, MAX_ITEMS},
        {"text", 1, NULL, NULL, texts, &r.n_texts, MAX_ITEMS},
        {"json", 0, NULL, &r.json},
        {"grad-out", 1, &r.grad_out, NULL},
        {"fp16", 0, NULL, &r.fp16},
    };
    int rc = app_parse("clip", argc, argv, opts, 6, pos, &n_pos, 0, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    app_clip_location loc;
    app_clip_locate(r.model_dir, &loc);
    if (loc.source == APP_CLIP_NONE)
        return app_usage_error("clip", "no model: give --model DIR, set T2S_CLIP or run tools/get-clip.sh (it fills %s)",
                               loc.default_dir[0] ? loc.default_dir : "~/.local/share/text2scene/clip-vit-base-patch32");
    r.model_dir = loc.dir;
    if (!r.n_images && !r.n_texts) return app_usage_error("clip", "nothing to embed: give --image IMG and/or --text STR");
    if (r.grad_out && (!r.n_images || !r.n_texts))
        return app_usage_error("clip", "--grad-out needs at least one --image and one --text");

    t2s_status s = compute(&r);
    if (s == T2S_OK) s = print_results(&r);
    if (s == T2S_OK) {
        rc = fflush(stdout) == 0 ? EXIT_OK : EXIT_FAIL;
    } else {
        rc = app_fail("clip", s);
    }
    clip_gpu_free(r.cg);
    if (r.g) gpu_destroy(r.g);
    clip_tokenizer_free(r.tok);
    clip_model_free(r.m);
    free(r.pixels);
    free(r.img_emb);
    free(r.txt_emb);
    free(r.grad);
    free(r.ids_used);
    return rc;
}

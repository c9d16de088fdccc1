/* text2scene hist: the colour-histogram loss L_hist between two images (HistoGAN RGB-uv
 * histograms, Hellinger distance; src/style/loss/hist.h), and optionally pictures of the histograms. */
#include <math.h>
#include <stdio.h>

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "core/fs.h"
#include "core/json_alloc.h"
#include "gpu/gpu.h"
#include "io/image.h"
#include "style/loss/hist.h"

static const char *usage_text =
    "usage: text2scene hist IMG_A IMG_B [--json] [--out DIR] [--max-size PX]\n"
    "  Prints L_hist(A, B) = (1/sqrt2) ||sqrt H(A) - sqrt H(B)||_2, with H the jointly normalised\n"
    "  3 x 64 x 64 RGB-uv histograms (log-chroma over [-3, 3], inverse-quadratic kernel,\n"
    "  sigma 0.02, weighted by intensity) of the images' sRGB values. Transparent pixels are\n"
    "  background: each pixel counts with its alpha.\n"
    "  --out DIR      also write DIR/hist_a.png and DIR/hist_b.png: the R, G, B histograms side by\n"
    "                 side (rows u = log(c/c1), cols v = log(c/c2), from -3 at the top/left),\n"
    "                 brightness sqrt(H / max H)\n"
    "  --max-size PX  downscale (bicubic) so the longer side is at most PX first (default 512;\n"
    "                 0 = full resolution). The histogram barely depends on resolution.\n"
    "  --json         machine-readable output\n";

/* Planar sRGB float image + alpha weights (mask NULL when the image is fully opaque). */
typedef struct planar {
    t2s_hist_desc d;
    float *rgb, *mask;
} planar;

static t2s_status load_planar(const char *path, uint32_t max_size, planar *out)
{
    memset(out, 0, sizeof *out);
    t2s_image img, small;
    T2S_TRY(t2s_image_load(path, &img));
    t2s_image_to_srgb(&img);
    uint32_t longer = img.w > img.h ? img.w : img.h;
    if (max_size && longer > max_size) {
        double s = (double)max_size / longer;
        uint32_t w = (uint32_t)fmax(1, round(img.w * s)), h = (uint32_t)fmax(1, round(img.h * s));
        t2s_status st = t2s_image_resize(&img, w, h, &small);
        t2s_image_free(&img);
        T2S_TRY(st);
        img = small;
    }
    size_t hw = (size_t)img.w * img.h;
    out->d = (t2s_hist_desc){1, img.w, img.h, 0, 0};
    out->rgb = malloc(3 * hw * sizeof(float));
    out->mask = malloc(hw * sizeof(float));
    if (!out->rgb || !out->mask) {
        t2s_image_free(&img);
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path);
    }
    int opaque = 1;
    for (size_t i = 0; i < hw; i++) {
        for (int c = 0; c < 3; c++) out->rgb[c * hw + i] = img.px[4 * i + c];
        out->mask[i] = img.px[4 * i + 3];
        opaque &= img.px[4 * i + 3] >= 1.0f;
    }
    t2s_image_free(&img);
    if (opaque) {
        free(out->mask);
        out->mask = NULL;
    }
    out->d.has_mask = out->mask != NULL;
    return T2S_OK;
}

/* R, G, B histograms side by side, each 64x64 scaled 4x, tinted by its channel. */
static t2s_status write_hist_png(const char *path, const float *h)
{
    enum { S = 4, N = T2S_HIST_BINS };
    t2s_image img;
    T2S_TRY(t2s_image_alloc(&img, 3 * N * S, N * S, 1));
    float mx = 0;
    for (int k = 0; k < T2S_HIST_SIZE; k++) mx = fmaxf(mx, h[k]);
    for (uint32_t y = 0; y < img.h; y++)
        for (uint32_t x = 0; x < img.w; x++) {
            int c = x / (N * S), i = y / S, j = (x % (N * S)) / S;
            float v = mx > 0 ? sqrtf(h[c * N * N + i * N + j] / mx) : 0;
            float *p = img.px + 4 * ((size_t)y * img.w + x);
            for (int k = 0; k < 3; k++) p[k] = k == c ? v : 0.35f * v;
            p[3] = 1;
        }
    t2s_status s = t2s_image_write_png(path, &img, 0);
    t2s_image_free(&img);
    return s;
}

int cmd_hist(int argc, char **argv)
{
    int json = 0;
    const char *out_dir = NULL, *max_s = NULL;
    app_opt opts[] = {{"json", 0, NULL, &json}, {"out", 1, &out_dir, NULL}, {"max-size", 1, &max_s, NULL}};
    const char *pos[2];
    int n_pos;
    int rc = app_parse("hist", argc, argv, opts, 3, pos, &n_pos, 2, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (n_pos != 2) return app_usage_error("hist", "needs two images, IMG_A and IMG_B");
    uint32_t max_size = 512;
    if (max_s) {
        if (!app_parse_u32_range(max_s, 0, 65536, &max_size))
            return app_usage_error("hist", "--max-size wants a pixel count in 0..65536, got '%s'", max_s);
    }
    planar a, b;
    t2s_status s = load_planar(pos[0], max_size, &a);
    if (s != T2S_OK) return app_fail("hist", s);
    s = load_planar(pos[1], max_size, &b);
    if (s != T2S_OK) {
        free(a.rgb); free(a.mask);
        return app_fail("hist", s);
    }
    gpu_ctx *g = NULL;
    float *ha = malloc(T2S_HIST_SIZE * sizeof(float)), *hb = malloc(T2S_HIST_SIZE * sizeof(float)), loss = 0;
    if (!ha || !hb) s = T2S_NOMEM("allocation");
    if (s == T2S_OK) s = gpu_create(NULL, &g);
    if (s == T2S_OK) s = t2s_hist_compute(g, &b.d, b.rgb, b.mask, hb);
    if (s == T2S_OK) s = t2s_hist_loss(g, &a.d, a.rgb, a.mask, hb, ha, &loss);
    if (s == T2S_OK && out_dir) {
        char pa[4096], pb[4096];
        t2s_path_join(pa, sizeof pa, out_dir, "hist_a.png");
        t2s_path_join(pb, sizeof pb, out_dir, "hist_b.png");
        s = t2s_mkdir_p(out_dir);
        if (s == T2S_OK) s = write_hist_png(pa, ha);
        if (s == T2S_OK) s = write_hist_png(pb, hb);
    }
    if (s == T2S_OK) {
        if (json) {
            cJSON *root = cJSON_CreateObject();
            if (isfinite(loss)) cJSON_AddNumberToObject(root, "l_hist", loss);
            else cJSON_AddNullToObject(root, "l_hist"), fprintf(stderr, "text2scene hist: warning: L_hist is not finite\n");
            const struct { const char *name; uint32_t w, h; int masked; } im[2] = {
                {"a", a.d.width, a.d.height, a.mask != NULL}, {"b", b.d.width, b.d.height, b.mask != NULL}};
            for (int i = 0; i < 2; i++) {
                cJSON *o = cJSON_AddObjectToObject(root, im[i].name);
                cJSON_AddNumberToObject(o, "width", im[i].w);
                cJSON_AddNumberToObject(o, "height", im[i].h);
                cJSON_AddBoolToObject(o, "masked", im[i].masked);
            }
            s = app_json_print(root);
        } else
            printf("L_hist = %.6f   (A %ux%u%s, B %ux%u%s)\n", loss, a.d.width, a.d.height, a.mask ? ", alpha mask" : "",
                   b.d.width, b.d.height, b.mask ? ", alpha mask" : "");
    }
    if (g) gpu_destroy(g);
    free(ha); free(hb); free(a.rgb); free(a.mask); free(b.rgb); free(b.mask);
    return s == T2S_OK ? EXIT_OK : app_fail("hist", s);
}

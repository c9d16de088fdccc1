/* Images: channel expansion, explicit sRGB transfer, bicubic resize, CLIP preprocessing, PNG
 * writing. Decoding/encoding itself is OpenImageIO (io/image_adapter.cpp), or libpng + libjpeg
 * in a minimal build (io/image_minimal.c). */
#include "io/image.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/image_oiio.h"

t2s_status t2s_image_alloc(t2s_image *img, uint32_t w, uint32_t h, int srgb)
{
    memset(img, 0, sizeof *img);
    if (w == 0 || h == 0 || (uint64_t)w * h > (1ull << 28))
        return t2s_fail(T2S_E_USAGE, "image size %ux%u is not allowed", w, h);
    img->px = calloc((size_t)w * h * 4, sizeof(float));
    if (!img->px) return t2s_fail(T2S_E_RUNTIME, "out of memory for a %ux%u image", w, h);
    img->w = w; img->h = h; img->srgb = srgb;
    return T2S_OK;
}

void t2s_image_free(t2s_image *img)
{
    if (!img) return;
    free(img->px);
    memset(img, 0, sizeof *img);
}

/* nch interleaved channels -> RGBA: grey replicated, missing alpha = 1. */
static t2s_status to_rgba(t2s_oiio_pixels *p, t2s_image *out)
{
    t2s_status s = t2s_image_alloc(out, p->w, p->h, p->is_float ? 0 : !p->linear);
    if (s) { free(p->px); return s; }
    size_t n = (size_t)p->w * p->h;
    int colour = p->alpha >= 0 ? p->nch - 1 : p->nch; /* colour channels before alpha */
    if (colour > 3) colour = 3;
    for (size_t i = 0; i < n; i++) {
        const float *src = p->px + i * p->nch;
        float *d = out->px + 4 * i;
        if (colour >= 3) { d[0] = src[0]; d[1] = src[1]; d[2] = src[2]; }
        else if (colour == 2) { d[0] = src[0]; d[1] = src[1]; d[2] = 0; }
        else { d[0] = d[1] = d[2] = src[0]; }
        d[3] = p->alpha >= 0 ? src[p->alpha] : 1.0f;
    }
    free(p->px);
    p->px = NULL;
    return T2S_OK;
}

t2s_status t2s_image_load(const char *path, t2s_image *out)
{
    memset(out, 0, sizeof *out);
    t2s_oiio_pixels p;
    T2S_TRY(t2s_oiio_read(path, NULL, 0, NULL, &p));
    return to_rgba(&p, out);
}

const char *t2s_image_sniff(const void *data, size_t n)
{
    const uint8_t *b = data;
    if (n >= 8 && !memcmp(b, "\x89PNG\r\n\x1a\n", 8)) return "png";
    if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpg";
    if (n >= 4 && !memcmp(b, "\x76\x2f\x31\x01", 4)) return "exr";
    if (n >= 4 && (!memcmp(b, "II*\0", 4) || !memcmp(b, "MM\0*", 4))) return "tif";
    if (n >= 2 && b[0] == 'B' && b[1] == 'M') return "bmp";
    if (n >= 12 && !memcmp(b, "RIFF", 4) && !memcmp(b + 8, "WEBP", 4)) return "webp";
    if (n >= 10 && !memcmp(b, "#?RADIANCE", 10)) return "hdr";
    return NULL;
}

/* libpng allocates (and clears) a chunk's buffer from the length its header claims before reading
 * it, so a few bytes claiming a 2 GB text chunk cost seconds and gigabytes before failing: a
 * chunk longer than what the buffer still holds is refused first, naming the chunk. */
t2s_status t2s_png_chunks_fit(const void *data, size_t n, const char *what)
{
    const uint8_t *b = data;
    size_t at = 8;
    while (at + 12 <= n) {
        uint32_t len = (uint32_t)b[at] << 24 | (uint32_t)b[at + 1] << 16 | (uint32_t)b[at + 2] << 8 | b[at + 3];
        char type[5] = {0};
        for (int i = 0; i < 4; i++) type[i] = (b[at + 4 + i] >= 32 && b[at + 4 + i] < 127) ? (char)b[at + 4 + i] : '?';
        if (len > n - at - 12)
            return t2s_fail(T2S_E_INPUT, "%s: PNG chunk '%s' claims %u bytes, but only %zu remain", what, type, len,
                            n - at - 12);
        if (!memcmp(type, "IEND", 4)) break;
        at += 12 + (size_t)len;
    }
    return T2S_OK;
}

t2s_status t2s_image_load_memory(const void *data, size_t size, const char *what, t2s_image *out)
{
    memset(out, 0, sizeof *out);
    const char *ext = t2s_image_sniff(data, size);
    if (!ext) return t2s_fail(T2S_E_INPUT, "%s: not an image format this tool can decode (PNG, JPEG, EXR, TIFF, ...)", what);
    if (!strcmp(ext, "png")) T2S_TRY(t2s_png_chunks_fit(data, size, what));
    t2s_oiio_pixels p;
    T2S_TRY(t2s_oiio_read(what, data, size, ext, &p));
    return to_rgba(&p, out);
}

/* ------------------------------------------------------------------ colour */

float t2s_srgb_to_linear(float v)
{
    double x = v < 0 ? 0 : v > 1 ? 1 : v;
    return (float)(x <= 0.04045 ? x / 12.92 : pow((x + 0.055) / 1.055, 2.4));
}

float t2s_linear_to_srgb(float v)
{
    double x = v < 0 ? 0 : v > 1 ? 1 : v;
    return (float)(x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055);
}

void t2s_image_to_linear(t2s_image *img)
{
    if (!img->srgb) return;
    size_t n = (size_t)img->w * img->h;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) img->px[4 * i + c] = t2s_srgb_to_linear(img->px[4 * i + c]);
    img->srgb = 0;
}

void t2s_image_to_srgb(t2s_image *img)
{
    if (img->srgb) return;
    size_t n = (size_t)img->w * img->h;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) img->px[4 * i + c] = t2s_linear_to_srgb(img->px[4 * i + c]);
    img->srgb = 1;
}

/* ------------------------------------------------------------------ PNG out */

static uint8_t to_u8(float v)
{
    if (!(v > 0)) return 0;  /* also NaN */
    if (v >= 1) return 255;
    return (uint8_t)(v * 255.0f + 0.5f);
}

t2s_status t2s_image_encode_png(const t2s_image *img, int alpha, void **data, size_t *size)
{
    *data = NULL; *size = 0;
    if (!img || !img->px || !img->w || !img->h) return t2s_fail(T2S_E_USAGE, "encode PNG: empty image");
    int nch = alpha ? 4 : 3;
    size_t n = (size_t)img->w * img->h;
    uint8_t *b = malloc(n * nch);
    if (!b) return t2s_fail(T2S_E_RUNTIME, "out of memory encoding a %ux%u PNG", img->w, img->h);
    for (size_t i = 0; i < n; i++) {
        const float *p = img->px + 4 * i;
        for (int c = 0; c < 3; c++) b[i * nch + c] = to_u8(img->srgb ? p[c] : t2s_linear_to_srgb(p[c]));
        if (alpha) b[i * nch + 3] = to_u8(p[3]);
    }
    t2s_status s = t2s_oiio_encode_png(b, img->w, img->h, nch, data, size);
    free(b);
    return s;
}

t2s_status t2s_image_write_png(const char *path, const t2s_image *img, int alpha)
{
    void *data; size_t size;
    t2s_status s = t2s_image_encode_png(img, alpha, &data, &size);
    if (s) {
        char msg[1024];
        snprintf(msg, sizeof msg, "%s", t2s_last_error());
        return t2s_fail(s, "%s: %s", path, msg);
    }
    s = t2s_write_file_atomic(path, data, size);
    free(data);
    return s;
}

/* ------------------------------------------------------------------ resize */

/* Keys cubic, a = -0.5 (PIL's BICUBIC). */
static double cubic(double x)
{
    const double a = -0.5;
    x = fabs(x);
    if (x < 1) return ((a + 2) * x - (a + 3)) * x * x + 1;
    if (x < 2) return (((x - 5) * x + 8) * x - 4) * a;
    return 0;
}

/* Per output index: first input index, tap count, and normalised weights (PIL's scheme: the
 * kernel is stretched by the scale factor when shrinking, window clipped to the image). */
typedef struct taps { int *first, *count; double *w; int max; } taps;

static t2s_status make_taps(uint32_t in, uint32_t outn, taps *t)
{
    double scale = (double)in / outn, fs = scale > 1 ? scale : 1, support = 2.0 * fs;
    t->max = (int)ceil(support) * 2 + 1;
    t->first = malloc(outn * sizeof(int));
    t->count = malloc(outn * sizeof(int));
    t->w = calloc((size_t)outn * t->max, sizeof(double));
    if (!t->first || !t->count || !t->w) return t2s_fail(T2S_E_RUNTIME, "out of memory resizing");
    for (uint32_t i = 0; i < outn; i++) {
        double centre = (i + 0.5) * scale;
        int lo = (int)floor(centre - support + 0.5), hi = (int)floor(centre + support + 0.5);
        if (lo < 0) lo = 0;
        if (hi > (int)in) hi = (int)in;
        if (hi - lo > t->max) hi = lo + t->max;
        double sum = 0, *w = t->w + (size_t)i * t->max;
        for (int j = lo; j < hi; j++) sum += w[j - lo] = cubic((j + 0.5 - centre) / fs);
        for (int j = lo; j < hi && sum != 0; j++) w[j - lo] /= sum;
        t->first[i] = lo;
        t->count[i] = hi - lo;
    }
    return T2S_OK;
}

static void free_taps(taps *t) { free(t->first); free(t->count); free(t->w); }

t2s_status t2s_image_resize(const t2s_image *src, uint32_t w, uint32_t h, t2s_image *dst)
{
    memset(dst, 0, sizeof *dst);
    if (!src || !src->px) return t2s_fail(T2S_E_USAGE, "resize: empty source image");
    T2S_TRY(t2s_image_alloc(dst, w, h, src->srgb));
    taps tx = {0}, ty = {0};
    float *mid = malloc((size_t)w * src->h * 4 * sizeof(float));
    t2s_status s = mid ? make_taps(src->w, w, &tx) : t2s_fail(T2S_E_RUNTIME, "out of memory resizing");
    if (!s) s = make_taps(src->h, h, &ty);
    if (s) { free(mid); free_taps(&tx); free_taps(&ty); t2s_image_free(dst); return s; }
    for (uint32_t y = 0; y < src->h; y++)
        for (uint32_t x = 0; x < w; x++) {
            double acc[4] = {0};
            const double *wt = tx.w + (size_t)x * tx.max;
            for (int k = 0; k < tx.count[x]; k++) {
                const float *p = src->px + 4 * ((size_t)y * src->w + tx.first[x] + k);
                for (int c = 0; c < 4; c++) acc[c] += wt[k] * p[c];
            }
            for (int c = 0; c < 4; c++) mid[4 * ((size_t)y * w + x) + c] = (float)acc[c];
        }
    for (uint32_t y = 0; y < h; y++) {
        const double *wt = ty.w + (size_t)y * ty.max;
        for (uint32_t x = 0; x < w; x++) {
            double acc[4] = {0};
            for (int k = 0; k < ty.count[y]; k++) {
                const float *p = mid + 4 * ((size_t)(ty.first[y] + k) * w + x);
                for (int c = 0; c < 4; c++) acc[c] += wt[k] * p[c];
            }
            for (int c = 0; c < 4; c++) dst->px[4 * ((size_t)y * w + x) + c] = (float)acc[c];
        }
    }
    free(mid);
    free_taps(&tx);
    free_taps(&ty);
    return T2S_OK;
}

t2s_status t2s_image_clip_preprocess(const t2s_image *src, uint32_t size, t2s_image *dst)
{
    memset(dst, 0, sizeof *dst);
    if (!src || !src->px || size == 0) return t2s_fail(T2S_E_USAGE, "CLIP preprocess: empty image or size 0");
    t2s_image s = *src, conv = {0};
    if (!src->srgb) {
        /* CLIP was trained on sRGB-encoded photos: resize in that space, as PIL would */
        size_t n = (size_t)src->w * src->h * 4;
        T2S_TRY(t2s_image_alloc(&conv, src->w, src->h, 0));
        memcpy(conv.px, src->px, n * sizeof(float));
        t2s_image_to_srgb(&conv);
        s = conv;
    }
    /* torchvision Resize(int): short side -> size, long side -> int(size * long / short) */
    uint32_t w, h;
    if (s.w <= s.h) { w = size; h = (uint32_t)((double)size * s.h / s.w); }
    else { h = size; w = (uint32_t)((double)size * s.w / s.h); }
    if (w < size) w = size;
    if (h < size) h = size;
    t2s_image r;
    t2s_status st = t2s_image_resize(&s, w, h, &r);
    t2s_image_free(&conv);
    if (st) return st;
    /* CenterCrop: offsets round((in - out) / 2) */
    uint32_t x0 = (uint32_t)floor((w - size) / 2.0 + 0.5), y0 = (uint32_t)floor((h - size) / 2.0 + 0.5);
    st = t2s_image_alloc(dst, size, size, 1);
    if (!st)
        for (uint32_t y = 0; y < size; y++)
            memcpy(dst->px + 4 * (size_t)y * size, r.px + 4 * ((size_t)(y + y0) * w + x0), 4 * size * sizeof(float));
    t2s_image_free(&r);
    return st;
}

/* The image I/O of a build without OpenImageIO (T2S_IMAGE_IO=minimal, the relocatable bundle
 * of tools/bundle.sh): the calls of io/image_oiio.h done with libpng and libjpeg(-turbo), the
 * libraries OpenImageIO itself decodes these formats with, and with the same choices (palette,
 * low bit depths and tRNS expanded, 16-bit kept; sRGB unless a PNG says gamma 1.0; CMYK JPEG to
 * RGB). PNG and JPEG are what a scene's textures (glTF allows only these two) and target photos
 * come in; other formats are refused with one line naming the format, so a bundle user knows
 * to convert the file rather than suspect it. */
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <png.h>

#include "core/fs.h"
#include "io/image_oiio.h"

enum { MAX_SIDE = 32768 };
#define MAX_PIXELS (1ull << 28)

static t2s_status check_shape(const char *what, uint64_t w, uint64_t h)
{
    if (w == 0 || h == 0) return t2s_fail(T2S_E_INPUT, "%s: unsupported image shape %llux%llu", what,
                                          (unsigned long long)w, (unsigned long long)h);
    if (w * h > MAX_PIXELS || w > MAX_SIDE || h > MAX_SIDE)
        return t2s_fail(T2S_E_INPUT, "%s: image of %llux%llu is too large (at most 32768 per side, 2^28 pixels)", what,
                        (unsigned long long)w, (unsigned long long)h);
    return T2S_OK;
}

/* ------------------------------------------------------------------ PNG */

typedef struct png_src { const uint8_t *p; size_t n, at; } png_src;
typedef struct png_err { jmp_buf jmp; char msg[200]; int oom; } png_err;

static void png_on_error(png_structp png, png_const_charp msg)
{
    png_err *e = png_get_error_ptr(png);
    snprintf(e->msg, sizeof e->msg, "%s", msg);
    longjmp(e->jmp, 1);
}
static void png_on_warning(png_structp png, png_const_charp msg) { (void)png, (void)msg; }

static void png_read_mem(png_structp png, png_bytep out, png_size_t n)
{
    png_src *s = png_get_io_ptr(png);
    if (n > s->n - s->at) png_error(png, "unexpected end of file");
    memcpy(out, s->p + s->at, n);
    s->at += n;
}

static t2s_status read_png(const char *what, const uint8_t *data, size_t size, t2s_oiio_pixels *out)
{
    png_err err = {0};
    png_src src = {data, size, 0};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_on_error, png_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory decoding", what);
    }
    /* volatile: assigned after setjmp and read after a longjmp back to it */
    uint8_t *volatile rows = NULL;
    png_bytep *volatile rowp = NULL;
    float *volatile px = NULL;
    if (setjmp(err.jmp)) {
        free(rows), free(rowp), free(px);
        png_destroy_read_struct(&png, &info, NULL);
        if (err.oom) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory decoding", what);
        return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, err.msg[0] ? err.msg : "PNG error");
    }
    png_set_read_fn(png, &src, png_read_mem);
    png_set_user_limits(png, MAX_SIDE, MAX_SIDE);
    png_read_info(png, info);
    png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    t2s_status s = check_shape(what, w, h);
    if (s) {
        png_destroy_read_struct(&png, &info, NULL);
        return s;
    }
    int srgb_intent;
    double gamma = 0;
    int linear = !png_get_sRGB(png, info, &srgb_intent) && png_get_gAMA(png, info, &gamma) && gamma == 1.0;
    png_set_expand(png); /* palette -> RGB, grey below 8 bits -> 8, tRNS -> alpha */
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    png_set_swap(png); /* 16-bit samples are big-endian in the file */
#endif
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    const int nch = png_get_channels(png, info), depth = png_get_bit_depth(png, info);
    const size_t stride = png_get_rowbytes(png, info);
    if (nch < 1 || nch > 4 || (depth != 8 && depth != 16) || stride != (size_t)w * nch * (depth / 8))
        png_error(png, "unexpected pixel layout");
    rows = malloc(stride * h);
    rowp = malloc(sizeof(png_bytep) * h);
    px = malloc(sizeof(float) * w * h * nch);
    if (!rows || !rowp || !px) {
        err.oom = 1;
        png_error(png, "out of memory");
    }
    for (png_uint_32 y = 0; y < h; y++) rowp[y] = rows + y * stride;
    png_read_image(png, rowp);
    /* no png_read_end: what follows the pixels (text, time, IEND) is not needed, and a broken
     * trailer does not spoil them (OpenImageIO reads such files too) */
    const size_t n = (size_t)w * h * nch;
    if (depth == 8)
        for (size_t i = 0; i < n; i++) px[i] = rows[i] / 255.0f;
    else
        for (size_t i = 0; i < n; i++) px[i] = ((const uint16_t *)rows)[i] / 65535.0f;
    free(rows), free(rowp);
    png_destroy_read_struct(&png, &info, NULL);
    *out = (t2s_oiio_pixels){.w = w, .h = h, .nch = nch, .alpha = nch == 2 || nch == 4 ? nch - 1 : -1,
                             .is_float = 0, .linear = linear, .px = px};
    return T2S_OK;
}

typedef struct png_sink { uint8_t *p; size_t n, cap; int oom; } png_sink;

static void png_write_mem(png_structp png, png_bytep data, png_size_t n)
{
    png_sink *s = png_get_io_ptr(png);
    if (s->n + n > s->cap) {
        size_t cap = s->cap ? s->cap : 65536;
        while (cap < s->n + n) cap *= 2;
        uint8_t *p = realloc(s->p, cap);
        if (!p) {
            s->oom = 1;
            png_error(png, "out of memory");
        }
        s->p = p, s->cap = cap;
    }
    memcpy(s->p + s->n, data, n);
    s->n += n;
}
static void png_flush_mem(png_structp png) { (void)png; }

t2s_status t2s_oiio_encode_png(const uint8_t *px, uint32_t w, uint32_t h, int nch, void **data, size_t *size)
{
    *data = NULL;
    *size = 0;
    if (nch != 3 && nch != 4) return t2s_fail(T2S_E_USAGE, "PNG encoding: %d channels (3 or 4)", nch);
    png_err err = {0};
    png_sink sink = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, png_on_error, png_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return t2s_fail(T2S_E_RUNTIME, "out of memory encoding PNG");
    }
    if (setjmp(err.jmp)) {
        free(sink.p);
        png_destroy_write_struct(&png, &info);
        return t2s_fail(T2S_E_RUNTIME, "PNG encoding failed: %s", sink.oom ? "out of memory" : err.msg);
    }
    png_set_write_fn(png, &sink, png_write_mem, png_flush_mem);
    png_set_IHDR(png, info, w, h, 8, nch == 4 ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL); /* the values are sRGB-encoded */
    png_write_info(png, info);
    for (uint32_t y = 0; y < h; y++) png_write_row(png, (png_const_bytep)(px + (size_t)y * w * nch));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    *data = sink.p;
    *size = sink.n;
    return T2S_OK;
}

/* ------------------------------------------------------------------ JPEG */

typedef struct jpg_err { struct jpeg_error_mgr mgr; jmp_buf jmp; } jpg_err;

static void jpg_on_error(j_common_ptr c)
{
    jpg_err *e = (jpg_err *)c->err;
    longjmp(e->jmp, 1);
}
static void jpg_on_message(j_common_ptr c) { (void)c; }

static t2s_status read_jpeg(const char *what, const uint8_t *data, size_t size, t2s_oiio_pixels *out)
{
    struct jpeg_decompress_struct d;
    jpg_err err;
    d.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = jpg_on_error;
    err.mgr.output_message = jpg_on_message;
    uint8_t *volatile row = NULL;
    float *volatile px = NULL;
    if (setjmp(err.jmp)) {
        char msg[JMSG_LENGTH_MAX] = "JPEG error";
        if (err.mgr.msg_code) err.mgr.format_message((j_common_ptr)&d, msg);
        jpeg_destroy_decompress(&d);
        free(row), free(px);
        return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, msg);
    }
    jpeg_create_decompress(&d);
    jpeg_mem_src(&d, data, (unsigned long)size);
    jpeg_read_header(&d, TRUE);
    t2s_status s = check_shape(what, d.image_width, d.image_height);
    if (s) {
        jpeg_destroy_decompress(&d);
        return s;
    }
    const int cmyk = d.jpeg_color_space == JCS_CMYK || d.jpeg_color_space == JCS_YCCK;
    d.out_color_space = cmyk ? JCS_CMYK : d.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_start_decompress(&d);
    const uint32_t w = d.output_width, h = d.output_height;
    const int in_ch = d.output_components, nch = cmyk ? 3 : in_ch;
    row = malloc((size_t)w * in_ch);
    px = malloc(sizeof(float) * w * h * nch);
    if (!row || !px) {
        jpeg_destroy_decompress(&d);
        free(row), free(px);
        return t2s_fail(T2S_E_RUNTIME, "%s: out of memory decoding", what);
    }
    while (d.output_scanline < h) {
        const uint32_t y = d.output_scanline;
        JSAMPROW r = row;
        jpeg_read_scanlines(&d, &r, 1);
        float *o = px + (size_t)y * w * nch;
        for (uint32_t x = 0; x < w; x++) {
            const uint8_t *p = row + (size_t)x * in_ch;
            if (cmyk) { /* Adobe's CMYK JPEGs store inverted ink: R = C' K' / 255 */
                for (int c = 0; c < 3; c++) o[3 * x + c] = (p[c] * p[3] / 255.0f) / 255.0f;
            } else {
                for (int c = 0; c < nch; c++) o[(size_t)x * nch + c] = p[c] / 255.0f;
            }
        }
    }
    jpeg_finish_decompress(&d);
    jpeg_destroy_decompress(&d);
    free(row);
    *out = (t2s_oiio_pixels){.w = w, .h = h, .nch = nch, .alpha = -1, .is_float = 0, .linear = 0, .px = px};
    return T2S_OK;
}

/* ------------------------------------------------------------------ dispatch */

t2s_status t2s_oiio_read(const char *what, const void *data, size_t size, const char *ext, t2s_oiio_pixels *out)
{
    (void)ext; /* the bytes say what they are */
    memset(out, 0, sizeof *out);
    char *file = NULL;
    if (!data) {
        size_t n;
        T2S_TRY(t2s_read_file(what, &file, &n)); /* "path: cannot open: ..." */
        data = file, size = n;
    }
    static const char *names[][2] = {{"exr", "OpenEXR"}, {"tif", "TIFF"}, {"bmp", "BMP"}, {"webp", "WebP"},
                                     {"hdr", "Radiance HDR"}};
    const char *fmt = t2s_image_sniff(data, size);
    t2s_status s;
    if (fmt && !strcmp(fmt, "png")) { /* a file too, not only an embedded image (image.c checks those) */
        s = data == file ? t2s_png_chunks_fit(data, size, what) : T2S_OK;
        if (s == T2S_OK) s = read_png(what, data, size, out);
    }
    else if (fmt && !strcmp(fmt, "jpg")) s = read_jpeg(what, data, size, out);
    else if (fmt) {
        const char *name = fmt;
        for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
            if (!strcmp(fmt, names[i][0])) name = names[i][1];
        s = t2s_fail(T2S_E_INPUT, "%s: %s images are not read by this build (its minimal image I/O reads PNG and JPEG; "
                                  "convert the file to PNG, or use a build with OpenImageIO)", what, name);
    }
    else s = t2s_fail(T2S_E_INPUT, "%s: cannot decode image: not PNG or JPEG (the formats this build reads)", what);
    free(file);
    return s;
}

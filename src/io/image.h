/* Images on the host: float RGBA, row-major, top row first, straight (not premultiplied) alpha.
 * Files are read and written through OpenImageIO (src/io/image_adapter.cpp; a build with
 * T2S_IMAGE_IO=minimal: libpng + libjpeg, PNG and JPEG only, src/io/image_minimal.c); everything else
 * (colour transfer, resizing, CLIP preprocessing) is plain C in src/io/image.c.
 *
 * Colour: an image records whether its RGB values are sRGB-encoded (srgb = 1: PNG/JPEG/TIFF
 * as stored) or linear (srgb = 0: EXR, or after t2s_image_to_linear). Nothing converts
 * silently; callers convert with the explicit functions below. Alpha is always linear. */
#ifndef T2S_IO_IMAGE_H
#define T2S_IO_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

typedef struct t2s_image {
    uint32_t w, h;
    float *px;   /* w*h*4 RGBA, px[4*(y*w + x) + c]; malloc'd */
    int srgb;    /* 1: RGB are sRGB-encoded values in [0,1]; 0: linear */
} t2s_image;

/* Fresh image of w×h, all zero (transparent black). */
t2s_status t2s_image_alloc(t2s_image *img, uint32_t w, uint32_t h, int srgb);
void t2s_image_free(t2s_image *img);

/* Decode PNG (8/16-bit, grey, grey+alpha, palette, RGB, RGBA), JPEG, EXR, TIFF, ... into float
 * RGBA: grey is replicated to RGB, missing alpha is 1. Integer formats are scaled to [0,1] and
 * marked srgb = 1 (unless the file says it is linear); float formats (EXR, HDR) are srgb = 0.
 * Undecodable or missing file: T2S_E_INPUT with "path: problem". */
t2s_status t2s_image_load(const char *path, t2s_image *out);
/* Same from bytes in memory (e.g. an image embedded in a .glb); `what` names it in errors. */
t2s_status t2s_image_load_memory(const void *data, size_t size, const char *what, t2s_image *out);

/* Write an 8-bit sRGB PNG, atomically (no partial file under `path` on failure). Linear images
 * are encoded with the sRGB transfer function; sRGB images are written as they are. Values are
 * clamped to [0,1] and rounded. `alpha` = 0 writes RGB only. */
t2s_status t2s_image_write_png(const char *path, const t2s_image *img, int alpha);
/* Same encoding into a malloc'd buffer (for embedding in a .glb). */
t2s_status t2s_image_encode_png(const t2s_image *img, int alpha, void **data, size_t *size);

/* The exact sRGB transfer functions (IEC 61966-2-1, piecewise: linear toe below 0.04045 /
 * 0.0031308, 2.4 power above). Inputs outside [0,1] are clamped. */
float t2s_srgb_to_linear(float v);
float t2s_linear_to_srgb(float v);
/* Convert RGB in place (alpha untouched) and set img->srgb; no-op when already in that space. */
void t2s_image_to_linear(t2s_image *img);
void t2s_image_to_srgb(t2s_image *img);

/* Bicubic resize (Keys a = -0.5, with the kernel widened when downscaling so it antialiases,
 * as PIL's BICUBIC does) of every channel, in the image's own colour space. */
t2s_status t2s_image_resize(const t2s_image *src, uint32_t w, uint32_t h, t2s_image *dst);
/* CLIP preprocessing of an image file or decoded image: convert to sRGB, resize so the short
 * side is `size` (bicubic as above), centre crop to size×size. Output srgb = 1, values in
 * [0,1] (the CLIP mean/std normalisation is left to the model). */
t2s_status t2s_image_clip_preprocess(const t2s_image *src, uint32_t size, t2s_image *dst);

#endif

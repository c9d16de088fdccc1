/* Internal to src/io: the calls that decode and encode image files, made by OpenImageIO
 * (src/io/image_adapter.cpp) or, in a build with T2S_IMAGE_IO=minimal (the relocatable bundle),
 * by libpng and libjpeg (src/io/image_minimal.c: PNG and JPEG only). Everything else about
 * images is C (src/io/image.c). */
#ifndef T2S_IO_IMAGE_OIIO_H
#define T2S_IO_IMAGE_OIIO_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Decoded pixels as stored: nch interleaved float channels, integer formats scaled to [0,1]. */
typedef struct t2s_oiio_pixels {
    uint32_t w, h;
    int nch;          /* channels in px */
    int alpha;        /* index of the alpha channel or -1 */
    int is_float;     /* the file stores float/half samples */
    int linear;       /* 1: file says linear, 0: sRGB or unspecified */
    float *px;        /* malloc'd */
} t2s_oiio_pixels;

/* The format by content (so embedded images need no trustworthy mime type): "png", "jpg", "exr",
 * "tif", "bmp", "webp", "hdr", or NULL (src/io/image.c). */
const char *t2s_image_sniff(const void *data, size_t size);

/* A PNG's chunks each claim no more bytes than the buffer still holds: libpng allocates (and
 * clears) a chunk's buffer from its claimed length before reading it. Errors name the chunk. */
t2s_status t2s_png_chunks_fit(const void *data, size_t size, const char *what);

/* data == NULL: read the file `what`; else decode `size` bytes (`ext` picks the format, e.g. "png").
 * Errors name `what`. */
t2s_status t2s_oiio_read(const char *what, const void *data, size_t size, const char *ext, t2s_oiio_pixels *out);
/* Encode 8-bit interleaved pixels (nch 3 or 4) as PNG into a malloc'd buffer. */
t2s_status t2s_oiio_encode_png(const uint8_t *px, uint32_t w, uint32_t h, int nch, void **data, size_t *size);

#ifdef __cplusplus
}
#endif

#endif

/* Seed images in the formats the image sniffer accepts besides PNG (JPEG, OpenEXR, WebP, TIFF
 * with LZW, 16-bit PNG, Radiance HDR), written by OpenImageIO from a small RGB(A) 8-bit image. */
#ifndef T2S_FUZZ_SEED_IMAGES_H
#define T2S_FUZZ_SEED_IMAGES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The file bytes of px (w x h, nch 8-bit channels) encoded as `format` (an OpenImageIO format
 * name: "jpeg", "openexr", ...) with `type` ("uint8", "uint16", "half", "float") and optional
 * compression (NULL: the format's default). malloc'd into *data; 0 on success, -1 when the
 * format is not available. */
int seed_encode_image(const uint8_t *px, uint32_t w, uint32_t h, int nch, const char *format, const char *type,
                      const char *compression, void **data, size_t *size);

#ifdef __cplusplus
}
#endif

#endif

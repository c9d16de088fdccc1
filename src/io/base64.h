/* Base64 (RFC 4648, with padding, no line breaks) of a byte buffer (src/io/base64.c). Used to
 * hand binary files to a page's classic script where a fetch() is not allowed (file:// pages). */
#ifndef T2S_IO_BASE64_H
#define T2S_IO_BASE64_H

#include <stddef.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* *text is malloc'd and NUL-terminated, *len excludes the NUL. */
t2s_status t2s_base64_encode(const void *data, size_t size, char **text, size_t *len);

#ifdef __cplusplus
}
#endif

#endif

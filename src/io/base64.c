/* Base64 (RFC 4648 alphabet, '=' padding, no line breaks). */
#include "io/base64.h"

#include <stdint.h>
#include <stdlib.h>

t2s_status t2s_base64_encode(const void *data, size_t size, char **text, size_t *len)
{
    static const char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    *text = NULL;
    *len = 0;
    if (size > (SIZE_MAX - 1) / 4 * 3 - 3) return t2s_fail(T2S_E_RUNTIME, "base64: input of %zu bytes is too large", size);
    const size_t n = (size + 2) / 3 * 4;
    char *out = malloc(n + 1);
    if (!out) return t2s_fail(T2S_E_RUNTIME, "base64: out of memory (%zu bytes)", n + 1);
    const uint8_t *in = data;
    size_t o = 0, i = 0;
    for (; i + 3 <= size; i += 3) {
        const uint32_t v = (uint32_t)in[i] << 16 | (uint32_t)in[i + 1] << 8 | in[i + 2];
        out[o++] = abc[v >> 18], out[o++] = abc[v >> 12 & 63], out[o++] = abc[v >> 6 & 63], out[o++] = abc[v & 63];
    }
    if (i < size) {
        const uint32_t v = (uint32_t)in[i] << 16 | (i + 1 < size ? (uint32_t)in[i + 1] << 8 : 0);
        out[o++] = abc[v >> 18], out[o++] = abc[v >> 12 & 63];
        out[o++] = i + 1 < size ? abc[v >> 6 & 63] : '=';
        out[o++] = '=';
    }
    out[o] = 0;
    *text = out;
    *len = o;
    return T2S_OK;
}

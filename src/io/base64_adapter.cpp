// The C++ behind io/base64.h: OpenImageIO's Strutil::base64_encode.
#include <OpenImageIO/strutil.h>

#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

extern "C" {
#include "core/status.h"
#include "io/base64.h"
}

extern "C" t2s_status t2s_base64_encode(const void *data, size_t size, char **text, size_t *len)
{
    *text = nullptr;
    *len = 0;
    try {
        std::string s = OIIO::Strutil::base64_encode(OIIO::string_view(static_cast<const char *>(data), size));
        char *p = static_cast<char *>(malloc(s.size() + 1));
        if (!p) return t2s_fail(T2S_E_RUNTIME, "base64: out of memory (%zu bytes)", s.size());
        memcpy(p, s.data(), s.size());
        p[s.size()] = 0;
        *text = p;
        *len = s.size();
        return T2S_OK;
    } catch (const std::bad_alloc &) {
        return t2s_fail(T2S_E_RUNTIME, "base64: out of memory (%zu input bytes)", size);
    }
}

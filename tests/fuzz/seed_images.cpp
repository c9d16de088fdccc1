// See seed_images.h: a thin OpenImageIO adapter for make_fuzz_seeds.
#include "seed_images.h"

#include <cstdlib>
#include <cstring>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

extern "C" int seed_encode_image(const uint8_t *px, uint32_t w, uint32_t h, int nch, const char *format, const char *type,
                                 const char *compression, void **data, size_t *size)
{
    *data = nullptr;
    *size = 0;
    try {
        std::vector<unsigned char> buf;
        OIIO::Filesystem::IOVecOutput vec(buf);
        auto out = OIIO::ImageOutput::create(format);
        if (!out) return -1;
        OIIO::ImageSpec spec((int)w, (int)h, nch, OIIO::TypeDesc(type));
        if (compression) spec.attribute("compression", compression);
        const std::string name = std::string("seed.") + format;
        if (!out->set_ioproxy(&vec) || !out->open(name, spec) || !out->write_image(OIIO::TypeDesc::UINT8, px) ||
            !out->close())
            return -1;
        void *d = malloc(buf.size() ? buf.size() : 1);
        if (!d) return -1;
        memcpy(d, buf.data(), buf.size());
        *data = d;
        *size = buf.size();
        return 0;
    } catch (...) {
        return -1;
    }
}

// The only C++ of image I/O: OpenImageIO decodes files and memory, and encodes PNG.
// Channel expansion, colour spaces and resizing are C (io/image.c).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "core/status.h"
#include "io/image_oiio.h"
}

namespace {

std::string first_line(std::string s)
{
    size_t b = s.find_first_not_of(" \n\r\t");
    if (b == std::string::npos) return "unknown decoder error";
    size_t e = s.find_first_of("\r\n", b);
    return s.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

}  // namespace

extern "C" t2s_status t2s_oiio_read(const char *what, const void *data, size_t size, const char *ext,
                                    t2s_oiio_pixels *out)
{
    memset(out, 0, sizeof *out);
    try {
        std::unique_ptr<OIIO::ImageInput> in;
        OIIO::Filesystem::IOMemReader mem(data, data ? size : 0);
        if (!data) {
            FILE *f = fopen(what, "rb");
            if (!f) return t2s_fail(T2S_E_INPUT, "%s: cannot open (%s)", what, strerror(errno));
            fclose(f);
            OIIO::ImageSpec config;
            config.attribute("oiio:UnassociatedAlpha", 1);  // straight alpha, as stored
            in = OIIO::ImageInput::open(what, &config);
        } else {
            std::string name = std::string("memory.") + (ext && *ext ? ext : "png");
            // The proxy goes in the open config: an open() without it resets the proxy.
            in = OIIO::ImageInput::create(ext && *ext ? ext : "png");  // a format name: a file name would be opened
            OIIO::ImageSpec spec, config;
            void *proxy = &mem;
            config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
            config.attribute("oiio:UnassociatedAlpha", 1);  // straight alpha, as stored
            if (in && !in->open(name, spec, config))
                return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, first_line(in->geterror()).c_str());
        }
        if (!in) return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, first_line(OIIO::geterror()).c_str());
        const OIIO::ImageSpec &spec = in->spec();
        if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
            return t2s_fail(T2S_E_INPUT, "%s: unsupported image shape %dx%d, %d channels", what, spec.width, spec.height,
                            spec.nchannels);
        // Per side too: OpenImageIO reads in chunks of 64 scanlines as float, so a 62-byte BMP
        // claiming 33M x 1 pixels would make it allocate 26 GB before finding the data missing.
        if ((uint64_t)spec.width * spec.height > (1ull << 28) || spec.width > 32768 || spec.height > 32768)
            return t2s_fail(T2S_E_INPUT, "%s: image of %dx%d is too large (at most 32768 per side, 2^28 pixels)", what,
                            spec.width, spec.height);
        int nch = spec.nchannels > 4 ? 4 : spec.nchannels;
        size_t n = (size_t)spec.width * spec.height * nch;
        float *px = (float *)malloc(n * sizeof(float));
        if (!px) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory decoding", what);
        if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, px)) {
            free(px);
            std::string msg = first_line(in->geterror());
            OIIO::geterror();  // also clear the global message, so no stale error is kept
            return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, msg.c_str());
        }
        out->w = (uint32_t)spec.width;
        out->h = (uint32_t)spec.height;
        out->nch = nch;
        out->alpha = spec.alpha_channel >= 0 && spec.alpha_channel < nch ? spec.alpha_channel : -1;
        if (out->alpha < 0 && (nch == 2 || nch == 4)) out->alpha = nch - 1;
        OIIO::TypeDesc::BASETYPE bt = (OIIO::TypeDesc::BASETYPE)spec.format.basetype;
        out->is_float = bt == OIIO::TypeDesc::FLOAT || bt == OIIO::TypeDesc::HALF || bt == OIIO::TypeDesc::DOUBLE;
        std::string cs = spec.get_string_attribute("oiio:ColorSpace");
        out->linear = cs == "Linear" || cs == "linear" || cs == "lin_srgb" || cs == "scene_linear";
        out->px = px;
        in->close();
        return T2S_OK;
    } catch (const std::exception &e) {
        return t2s_fail(T2S_E_INPUT, "%s: cannot decode image: %s", what, e.what());
    }
}

extern "C" t2s_status t2s_oiio_encode_png(const uint8_t *px, uint32_t w, uint32_t h, int nch, void **data, size_t *size)
{
    *data = nullptr;
    *size = 0;
    try {
        std::vector<unsigned char> buf;
        OIIO::Filesystem::IOVecOutput vec(buf);
        auto out = OIIO::ImageOutput::create("memory.png");
        if (!out) return t2s_fail(T2S_E_RUNTIME, "PNG encoder unavailable: %s", first_line(OIIO::geterror()).c_str());
        OIIO::ImageSpec spec((int)w, (int)h, nch, OIIO::TypeDesc::UINT8);
        spec.attribute("oiio:ColorSpace", "sRGB");
        spec.attribute("oiio:UnassociatedAlpha", 1);  // our alpha is straight: write it as is
        if (!out->set_ioproxy(&vec) || !out->open("memory.png", spec) ||
            !out->write_image(OIIO::TypeDesc::UINT8, px) || !out->close())
            return t2s_fail(T2S_E_RUNTIME, "PNG encoding failed: %s", first_line(out->geterror()).c_str());
        void *d = malloc(buf.size() ? buf.size() : 1);
        if (!d) return t2s_fail(T2S_E_RUNTIME, "out of memory encoding PNG");
        memcpy(d, buf.data(), buf.size());
        *data = d;
        *size = buf.size();
        return T2S_OK;
    } catch (const std::exception &e) {
        return t2s_fail(T2S_E_RUNTIME, "PNG encoding failed: %s", e.what());
    }
}

// The OpenImageIO module (libvp_image_oiio.so, vp_image_module.h): decodes and encodes PNG, JPEG
// and TIFF. Loaded only by the commands that read or write such images, so the 260 shared
// libraries behind OpenImageIO's plugins stay out of every other process. It calls none of our
// functions: results and one-line reasons go back through the table below.
#include "vp_image_module.h"

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <utility>

#include "vp_bridge_guard.hpp"

using namespace OIIO;

namespace {

// OpenImageIO messages can span lines; our errors are one line (the header-only helper of the
// other bridges; its guard, which sets our error state, is not used here).
std::string one_line(std::string s) { return vp_bridge_one_line(std::move(s)); }

vp_status fail(char *err, size_t n, vp_status code, const std::string &why)
{
    snprintf(err, n, "%s", one_line(why).c_str());
    return code;
}

// No C++ exception may cross into C (the role vp_bridge_guard.hpp has in the other bridges,
// whose error state this module does not share).
template <class Body> vp_status guarded(char *err, size_t n, vp_status code, Body &&body) noexcept
{
    try {
        return body();
    } catch (const std::bad_alloc &) {
        return fail(err, n, VP_ERR_MEM, "out of memory");
    } catch (const std::exception &e) {
        return fail(err, n, code, e.what());
    } catch (...) {
        return fail(err, n, code, "unknown C++ exception");
    }
}

vp_status probe_image(const char *path, int *w, int *h, int *channels, char *err, size_t n)
{
    auto in = ImageInput::open(path);
    if (!in) return fail(err, n, VP_ERR_FORMAT, "not a readable image: " + one_line(OIIO::geterror()));
    const ImageSpec &spec = in->spec();
    *w = spec.width, *h = spec.height;
    *channels = spec.nchannels >= 3 ? 3 : 1;
    in->close();
    return VP_OK;
}

vp_status read_image(const char *path, vp_image *img, char *err, size_t n)
{
    auto in = ImageInput::open(path);
    if (!in) return fail(err, n, VP_ERR_FORMAT, "not a readable image: " + one_line(OIIO::geterror()));
    const ImageSpec &spec = in->spec();
    int nc = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || nc <= 0) return fail(err, n, VP_ERR_FORMAT, "image has no pixels");
    if (spec.depth > 1) return fail(err, n, VP_ERR_FORMAT, "volume images are not supported");
    int bits = (spec.format == TypeDesc::UINT8 || spec.format == TypeDesc::INT8) ? 8 : 16;
    int keep = nc >= 3 ? 3 : 1; // drop alpha (and any extra channels)
    size_t bytes = (size_t)spec.width * (size_t)spec.height * (size_t)keep * (size_t)(bits / 8);
    void *data = calloc(1, bytes);
    if (!data) return fail(err, n, VP_ERR_MEM, "cannot allocate " + std::to_string(bytes) + " bytes");
    TypeDesc td = bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16;
    if (!in->read_image(0, 0, 0, keep, td, data)) {
        free(data);
        return fail(err, n, VP_ERR_FORMAT, "corrupt or truncated image: " + one_line(in->geterror()));
    }
    in->close();
    *img = vp_image{spec.width, spec.height, keep, bits, data};
    return VP_OK;
}

vp_status write_image(const char *path, const vp_image *img, char *err, size_t n)
{
    auto out = ImageOutput::create(path);
    if (!out) return fail(err, n, VP_ERR_IO, "no writer: " + one_line(OIIO::geterror()));
    TypeDesc td = img->bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16;
    ImageSpec spec(img->w, img->h, img->channels, td);
    size_t len = strlen(path);
    if (len >= 4 && strcasecmp(path + len - 4, ".png") == 0) spec.attribute("png:compressionLevel", 3); // fast, still small
    bool ok = out->open(path, spec) && out->write_image(td, img->data);
    std::string e = ok ? std::string() : one_line(out->geterror());
    ok = out->close() && ok;
    if (!ok) return fail(err, n, VP_ERR_IO, "write failed: " + (e.empty() ? one_line(out->geterror()) : e));
    return VP_OK;
}

vp_status probe_entry(const char *path, int *w, int *h, int *channels, char *err, size_t n)
{
    return guarded(err, n, VP_ERR_FORMAT, [&] { return probe_image(path, w, h, channels, err, n); });
}

vp_status read_entry(const char *path, vp_image *img, char *err, size_t n)
{
    return guarded(err, n, VP_ERR_FORMAT, [&] { return read_image(path, img, err, n); });
}

vp_status write_entry(const char *path, const vp_image *img, char *err, size_t n)
{
    return guarded(err, n, VP_ERR_IO, [&] { return write_image(path, img, err, n); });
}

const vp_image_codec codec = {probe_entry, read_entry, write_entry};

} // namespace

extern "C" __attribute__((visibility("default"))) const vp_image_codec *image_oiio_v1(void) { return &codec; }

// Image read/write behind io/vp_image_io.h: OpenImageIO for PNG/JPEG/TIFF, plus the native VHP
// planar-RGB .raw frames read directly. Only this file sees the OpenImageIO C++ API.
#include "vp_image_io.h"

#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>

#include "vp_bridge_guard.hpp"
#include "vp_atomic.h"

using namespace OIIO;

namespace {

// OpenImageIO messages can span lines; our errors are one line.
std::string one_line(std::string s) { return vp_bridge_one_line(std::move(s)); }

bool ends_with_ci(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

vp_status read_vhp_raw(const char *path, vp_image *img)
{
    const size_t plane = (size_t)VP_VHP_RAW_W * VP_VHP_RAW_H;
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || (size_t)st.st_size != 3 * plane) {
        fclose(fp);
        return vp_error_set(VP_ERR_FORMAT,
                            "%s: not a VHP .raw frame: %lld bytes, expected %zu (2048 x 1216 planar RGB)",
                            path, (long long)st.st_size, 3 * plane);
    }
    unsigned char *planar = (unsigned char *)malloc(3 * plane);
    vp_status s = planar ? vp_image_alloc(img, VP_VHP_RAW_W, VP_VHP_RAW_H, 3, 8) : VP_ERR_MEM;
    if (s) {
        free(planar);
        fclose(fp);
        return s == VP_ERR_MEM && !planar ? vp_error_set(VP_ERR_MEM, "%s: out of memory", path) : s;
    }
    size_t got = fread(planar, 1, 3 * plane, fp);
    fclose(fp);
    if (got != 3 * plane) {
        free(planar);
        vp_image_free(img);
        return vp_error_set(VP_ERR_IO, "%s: short read (%zu of %zu bytes)", path, got, 3 * plane);
    }
    unsigned char *rgb = (unsigned char *)img->data;
    for (size_t i = 0; i < plane; i++) {
        rgb[3 * i] = planar[i];
        rgb[3 * i + 1] = planar[plane + i];
        rgb[3 * i + 2] = planar[2 * plane + i];
    }
    free(planar);
    return VP_OK;
}

} // namespace

extern "C" {

void vp_image_init(vp_image *img) { memset(img, 0, sizeof *img); }

vp_status vp_image_alloc(vp_image *img, int w, int h, int channels, int bits)
{
    vp_image_init(img);
    if (w <= 0 || h <= 0 || (channels != 1 && channels != 3) || (bits != 8 && bits != 16))
        return vp_error_set(VP_ERR_ARG, "image: invalid size %d x %d x %d channels, %d bits", w, h, channels, bits);
    size_t n = (size_t)w * h * channels * (bits / 8);
    img->data = calloc(1, n);
    if (!img->data) return vp_error_set(VP_ERR_MEM, "image: cannot allocate %zu bytes", n);
    img->w = w, img->h = h, img->channels = channels, img->bits = bits;
    return VP_OK;
}

void vp_image_free(vp_image *img)
{
    free(img->data);
    vp_image_init(img);
}

} // extern "C"

namespace {

vp_status probe_image(const char *path, int *w, int *h, int *channels)
{
    if (ends_with_ci(path, ".raw")) {
        struct stat st;
        if (stat(path, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        if ((size_t)st.st_size != (size_t)3 * VP_VHP_RAW_W * VP_VHP_RAW_H)
            return vp_error_set(VP_ERR_FORMAT, "%s: not a VHP .raw frame: %lld bytes, expected %zu", path,
                                (long long)st.st_size, (size_t)3 * VP_VHP_RAW_W * VP_VHP_RAW_H);
        *w = VP_VHP_RAW_W, *h = VP_VHP_RAW_H, *channels = 3;
        return VP_OK;
    }
    struct stat st;
    if (stat(path, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    auto in = ImageInput::open(path);
    if (!in) return vp_error_set(VP_ERR_FORMAT, "%s: not a readable image: %s", path, one_line(OIIO::geterror()).c_str());
    const ImageSpec &spec = in->spec();
    *w = spec.width, *h = spec.height;
    *channels = spec.nchannels >= 3 ? 3 : 1;
    in->close();
    return VP_OK;
}

vp_status read_image(const char *path, vp_image *img)
{
    if (ends_with_ci(path, ".raw")) return read_vhp_raw(path, img);
    struct stat st;
    if (stat(path, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode)) return vp_error_set(VP_ERR_IO, "%s: is a directory, not an image", path);
    auto in = ImageInput::open(path);
    if (!in) return vp_error_set(VP_ERR_FORMAT, "%s: not a readable image: %s", path, one_line(OIIO::geterror()).c_str());
    const ImageSpec &spec = in->spec();
    int nc = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || nc <= 0)
        return vp_error_set(VP_ERR_FORMAT, "%s: image has no pixels", path);
    if (spec.depth > 1) return vp_error_set(VP_ERR_FORMAT, "%s: volume images are not supported", path);
    int bits = (spec.format == TypeDesc::UINT8 || spec.format == TypeDesc::INT8) ? 8 : 16;
    int keep = nc >= 3 ? 3 : 1; // drop alpha (and any extra channels)
    vp_status s = vp_image_alloc(img, spec.width, spec.height, keep, bits);
    if (s) return s;
    TypeDesc td = bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16;
    bool ok = in->read_image(0, 0, 0, keep, td, img->data);
    if (!ok) {
        std::string e = one_line(in->geterror());
        vp_image_free(img);
        return vp_error_set(VP_ERR_FORMAT, "%s: corrupt or truncated image: %s", path, e.c_str());
    }
    in->close();
    return VP_OK;
}

vp_status write_image(const char *path, const vp_image *img)
{
    if (!img->data || img->w <= 0 || img->h <= 0 || (img->channels != 1 && img->channels != 3) ||
        (img->bits != 8 && img->bits != 16))
        return vp_error_set(VP_ERR_ARG, "%s: invalid image to write", path);
    if (!(ends_with_ci(path, ".png") || ends_with_ci(path, ".jpg") || ends_with_ci(path, ".jpeg") ||
          ends_with_ci(path, ".tif") || ends_with_ci(path, ".tiff")))
        return vp_error_set(VP_ERR_ARG, "%s: unknown image extension (use .png, .jpg, .tif)", path);
    if (img->bits == 16 && (ends_with_ci(path, ".jpg") || ends_with_ci(path, ".jpeg")))
        return vp_error_set(VP_ERR_ARG, "%s: JPEG cannot hold 16-bit samples", path);
    vp_atomic a;
    vp_status s = vp_atomic_begin(&a, path);
    if (s) return s;
    auto out = ImageOutput::create(a.tmp);
    if (!out) return vp_error_set(VP_ERR_IO, "%s: no writer: %s", path, one_line(OIIO::geterror()).c_str());
    TypeDesc td = img->bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16;
    ImageSpec spec(img->w, img->h, img->channels, td);
    if (ends_with_ci(path, ".png")) spec.attribute("png:compressionLevel", 3); // fast, still small
    bool ok = out->open(a.tmp, spec) && out->write_image(td, img->data);
    std::string e = ok ? std::string() : one_line(out->geterror());
    ok = out->close() && ok;
    if (!ok) {
        if (e.empty()) e = one_line(out->geterror());
        vp_atomic_abort(&a);
        return vp_error_set(VP_ERR_IO, "%s: write failed: %s", path, e.c_str());
    }
    return vp_atomic_commit(&a);
}

} // namespace

// The entry points: C callers, no exception may leave them (vp_bridge_guard.hpp).
extern "C" {

vp_status vp_image_probe(const char *path, int *w, int *h, int *channels)
{
    return vp_bridge_guard(path, VP_ERR_FORMAT, [&] { return probe_image(path, w, h, channels); });
}

vp_status vp_image_read(const char *path, vp_image *img)
{
    vp_image_init(img);
    vp_status s = vp_bridge_guard(path, VP_ERR_FORMAT, [&] { return read_image(path, img); });
    if (s) vp_image_free(img); // (an exception may have left the pixels allocated)
    return s;
}

vp_status vp_image_write(const char *path, const vp_image *img)
{
    return vp_bridge_guard(path, VP_ERR_IO, [&] { return write_image(path, img); });
}

vp_status vp_image_write_rgb8(const char *path, int w, int h, const uint8_t *rgb)
{
    vp_image img = {w, h, 3, 8, (void *)rgb};
    return vp_image_write(path, &img);
}

vp_status vp_image_write_grey16(const char *path, int w, int h, const uint16_t *grey)
{
    vp_image img = {w, h, 1, 16, (void *)grey};
    return vp_image_write(path, &img);
}

} // extern "C"

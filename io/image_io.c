/* Image read/write behind vp_image_io.h: the VHP planar-RGB .raw frames read here, everything
 * else decoded and encoded by the OpenImageIO module (vp_image_module.h), loaded on the first
 * call that needs it, except PNG writing: libpng (png_write.h) spares a command that only writes
 * figures the module's load. */
#include "vp_image_io.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "vp_atomic.h"
#include "vp_image_module.h"
#include "vp_module.h"
#include "png_write.h"

static int ends_with_ci(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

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

static const vp_image_codec *codec(void)
{
    vp_image_codec_entry entry = (vp_image_codec_entry)vp_module_entry("image_oiio");
    return entry ? entry() : NULL;
}

static vp_status raw_size_check(const char *path, long long size)
{
    const size_t want = (size_t)3 * VP_VHP_RAW_W * VP_VHP_RAW_H;
    if (size >= 0 && (size_t)size == want) return VP_OK;
    return vp_error_set(VP_ERR_FORMAT, "%s: not a VHP .raw frame: %lld bytes, expected %zu (2048 x 1216 planar RGB)",
                        path, size, want);
}

static vp_status read_vhp_raw(const char *path, vp_image *img)
{
    const size_t plane = (size_t)VP_VHP_RAW_W * VP_VHP_RAW_H;
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    vp_status s = fstat(fileno(fp), &st) == 0 ? raw_size_check(path, (long long)st.st_size)
                                               : vp_error_set(VP_ERR_IO, "%s: cannot stat: %s", path, strerror(errno));
    unsigned char *planar = s ? NULL : malloc(3 * plane);
    if (!s && !planar) s = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    if (!s) s = vp_image_alloc(img, VP_VHP_RAW_W, VP_VHP_RAW_H, 3, 8);
    size_t got = s ? 0 : fread(planar, 1, 3 * plane, fp);
    fclose(fp);
    if (!s && got != 3 * plane) s = vp_error_set(VP_ERR_IO, "%s: short read (%zu of %zu bytes)", path, got, 3 * plane);
    if (s) {
        free(planar);
        vp_image_free(img);
        return s;
    }
    unsigned char *rgb = img->data;
    for (size_t i = 0; i < plane; i++) {
        rgb[3 * i] = planar[i];
        rgb[3 * i + 1] = planar[plane + i];
        rgb[3 * i + 2] = planar[2 * plane + i];
    }
    free(planar);
    return VP_OK;
}

/* The checks every read makes before a decoder sees the file, so their messages do not depend
 * on the decoder. */
static vp_status check_readable(const char *path, struct stat *st)
{
    if (!path) return vp_error_set(VP_ERR_ARG, "image: no path");
    if (stat(path, st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st->st_mode)) return vp_error_set(VP_ERR_IO, "%s: is a directory, not an image", path);
    return VP_OK;
}

vp_status vp_image_probe(const char *path, int *w, int *h, int *channels)
{
    struct stat st;
    vp_status s = check_readable(path, &st);
    if (s) return s;
    if (ends_with_ci(path, ".raw")) {
        if ((s = raw_size_check(path, (long long)st.st_size))) return s;
        *w = VP_VHP_RAW_W, *h = VP_VHP_RAW_H, *channels = 3;
        return VP_OK;
    }
    const vp_image_codec *c = codec();
    if (!c) return VP_ERR_IO; /* (vp_module_entry said why) */
    char err[1024];
    s = c->probe(path, w, h, channels, err, sizeof err);
    return s ? vp_error_set(s, "%s: %s", path, err) : VP_OK;
}

vp_status vp_image_read(const char *path, vp_image *img)
{
    vp_image_init(img);
    struct stat st;
    vp_status s = check_readable(path, &st);
    if (s) return s;
    if (ends_with_ci(path, ".raw")) return read_vhp_raw(path, img);
    const vp_image_codec *c = codec();
    if (!c) return VP_ERR_IO; /* (vp_module_entry said why) */
    char err[1024];
    if ((s = c->read(path, img, err, sizeof err))) {
        vp_image_free(img);
        return vp_error_set(s, "%s: %s", path, err);
    }
    return VP_OK;
}

vp_status vp_image_write(const char *path, const vp_image *img)
{
    if (!path) return vp_error_set(VP_ERR_ARG, "image: no path");
    if (!img || !img->data || img->w <= 0 || img->h <= 0 || (img->channels != 1 && img->channels != 3) ||
        (img->bits != 8 && img->bits != 16))
        return vp_error_set(VP_ERR_ARG, "%s: invalid image to write", path);
    if (!(ends_with_ci(path, ".png") || ends_with_ci(path, ".jpg") || ends_with_ci(path, ".jpeg") ||
          ends_with_ci(path, ".tif") || ends_with_ci(path, ".tiff")))
        return vp_error_set(VP_ERR_ARG, "%s: unknown image extension (use .png, .jpg, .tif)", path);
    if (img->bits == 16 && (ends_with_ci(path, ".jpg") || ends_with_ci(path, ".jpeg")))
        return vp_error_set(VP_ERR_ARG, "%s: JPEG cannot hold 16-bit samples", path);
    if (ends_with_ci(path, ".png")) {
        vp_atomic a;
        vp_status s = vp_atomic_fopen(&a, path);
        if (!s && (s = vp_png_write(a.fp, path, img))) vp_atomic_abort(&a);
        return s ? s : vp_atomic_commit(&a);
    }
    const vp_image_codec *c = codec();
    if (!c) return VP_ERR_IO; /* (vp_module_entry said why) */
    vp_atomic a;
    vp_status s = vp_atomic_begin(&a, path);
    if (s) return s;
    char err[1024];
    /* the temporary name keeps the extension, which chooses the encoder */
    if ((s = c->write(a.tmp, img, err, sizeof err))) {
        vp_atomic_abort(&a);
        return vp_error_set(s, "%s: %s", path, err);
    }
    return vp_atomic_commit(&a);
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

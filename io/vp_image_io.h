/* 2D images: reading and writing PNG, JPEG and TIFF through OpenImageIO (io/image_bridge.cpp),
 * and the native Visible Human .raw frames (2048 x 1216, planar RGB) read directly.
 * Pixels are interleaved, row-major from the top-left corner, 8- or 16-bit unsigned. */
#ifndef VP_IMAGE_IO_H
#define VP_IMAGE_IO_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int w, h;
    int channels; /* 1 (grey) or 3 (RGB); alpha is dropped on reading */
    int bits;     /* 8 (data is uint8_t) or 16 (data is uint16_t) */
    void *data;   /* w * h * channels samples */
} vp_image;

/* The native VHP frame: 2048 x 1216 pixels, all R bytes, then G, then B. */
#define VP_VHP_RAW_W 2048
#define VP_VHP_RAW_H 1216

VP_API void vp_image_init(vp_image *img);
/* Allocates zeroed pixels; channels 1 or 3, bits 8 or 16. */
VP_API vp_status vp_image_alloc(vp_image *img, int w, int h, int channels, int bits);
VP_API void vp_image_free(vp_image *img);
static inline size_t vp_image_samples(const vp_image *img)
{
    return (size_t)img->w * (size_t)img->h * (size_t)img->channels;
}

/* Reads an image by content (PNG, JPEG, TIFF, anything OpenImageIO reads) or, for a ".raw"
 * name, a VHP native frame (the size must be exactly 2048*1216*3 bytes). Sources of more than
 * 8 bits per sample become 16-bit; grey+alpha becomes grey, RGBA becomes RGB. Errors name the
 * file: missing, unreadable, corrupt or truncated. */
VP_API vp_status vp_image_read(const char *path, vp_image *img);
/* Reads only the size and channel count (cheap: the header). */
VP_API vp_status vp_image_probe(const char *path, int *w, int *h, int *channels);
/* Writes by extension (.png .jpg .jpeg .tif .tiff), atomically (temporary file with the same
 * extension, then rename). */
VP_API vp_status vp_image_write(const char *path, const vp_image *img);
/* Convenience: an 8-bit RGB buffer (w * h * 3 bytes, interleaved). */
VP_API vp_status vp_image_write_rgb8(const char *path, int w, int h, const uint8_t *rgb);
/* Convenience: a 16-bit grey buffer (e.g. a label image of tissue ids). */
VP_API vp_status vp_image_write_grey16(const char *path, int w, int h, const uint16_t *grey);

#ifdef __cplusplus
}
#endif
#endif

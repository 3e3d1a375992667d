/* The C interface between io/image_io.c and the OpenImageIO module (io/oiio/image_bridge.cpp,
 * built as libvp_image_oiio.so and loaded on first use: core/vp_module.h). The module only
 * decodes and encodes; file checks, the VHP .raw frames, atomic output and our error state stay
 * in image_io.c. Each function returns VP_OK, or a vp_status code with the reason on one line
 * in err, without the file name, which the caller puts in front (err never NULL, err_n > 0). */
#ifndef VP_IMAGE_MODULE_H
#define VP_IMAGE_MODULE_H

#include <stddef.h>

#include "vp_image_io.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* Size and channels (3 when the file has 3 or more, else 1) from the header. */
    vp_status (*probe)(const char *path, int *w, int *h, int *channels, char *err, size_t err_n);
    /* Decodes into img (8 or 16 bits, alpha dropped); img->data from calloc, for free(). */
    vp_status (*read)(const char *path, vp_image *img, char *err, size_t err_n);
    /* Encodes img into path, whose extension chooses the format (.png .jpg .tif ...). */
    vp_status (*write)(const char *path, const vp_image *img, char *err, size_t err_n);
} vp_image_codec;

/* The module's entry, found by name: "image_oiio" -> image_oiio_v1. */
typedef const vp_image_codec *(*vp_image_codec_entry)(void);

#ifdef __cplusplus
}
#endif
#endif

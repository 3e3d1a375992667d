/* PNG encoding with libpng for vp_image_write (io/image_io.c): writing a PNG needs no
 * OpenImageIO module, whose first load (260 shared libraries) cost the 2 mm head's solve
 * about half of its figures' time. */
#ifndef VP_PNG_WRITE_H
#define VP_PNG_WRITE_H

#include <stdio.h>

#include "vp_image_io.h"

/* img (1 or 3 channels, 8 or 16 bits) to the open file fp; path names the file in errors. */
vp_status vp_png_write(FILE *fp, const char *path, const vp_image *img);

#endif

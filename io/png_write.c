/* PNG images through libpng (png_write.h). */
#include "png_write.h"

#include <png.h>
#include <setjmp.h>
#include <stdlib.h>

/* The figures are a few hundred kB of flat colour: zlib's level 1 keeps them within a few per
 * cent of the default level's size at a fraction of its time. */
#define PNG_ZLEVEL 1

typedef struct {
    char msg[256];
} png_err;

static void on_error(png_structp png, png_const_charp msg)
{
    png_err *e = png_get_error_ptr(png);
    snprintf(e->msg, sizeof e->msg, "%s", msg);
    longjmp(png_jmpbuf(png), 1);
}

static void on_warning(png_structp png, png_const_charp msg) { (void)png, (void)msg; }

/* The encoding itself: rows point into img's data. A libpng error jumps back to the setjmp here
 * with its message in the error pointer's png_err; no local set after setjmp is read after the
 * jump, so none needs to be volatile. */
static int encode(png_structp png, png_infop info, FILE *fp, const vp_image *img, png_bytep *rows)
{
    if (setjmp(png_jmpbuf(png))) return -1;
    png_init_io(png, fp);
    png_set_compression_level(png, PNG_ZLEVEL);
    png_set_IHDR(png, info, (png_uint_32)img->w, (png_uint_32)img->h, img->bits,
                 img->channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (img->bits == 16) png_set_swap(png); /* PNG's samples are big-endian, ours the host's */
    png_write_image(png, rows);
    png_write_end(png, info);
    return 0;
}

vp_status vp_png_write(FILE *fp, const char *path, const vp_image *img)
{
    const size_t stride = (size_t)img->w * img->channels * (img->bits / 8);
    png_bytep *rows = malloc((size_t)img->h * sizeof *rows);
    if (!rows) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    for (int y = 0; y < img->h; y++) rows[y] = (png_bytep)img->data + (size_t)y * stride;
    png_err e = {""};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &e, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    vp_status st = VP_OK;
    if (!png || !info) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    else if (encode(png, info, fp, img, rows)) st = vp_error_set(VP_ERR_IO, "%s: cannot write PNG: %s", path, e.msg);
    png_destroy_write_struct(&png, &info);
    free(rows);
    return st;
}

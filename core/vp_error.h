/* Status codes and the last error message: every fallible vp_ function returns a vp_status
 * and, on failure, leaves a one-line message naming what failed, which file and why. */
#ifndef VP_ERROR_H
#define VP_ERROR_H

#include "vp_api.h"
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    VP_OK = 0,
    VP_ERR_ARG,     /* bad argument or option value */
    VP_ERR_IO,      /* a file could not be opened, read or written */
    VP_ERR_FORMAT,  /* a file was read but its content is wrong or corrupt */
    VP_ERR_MEM,     /* allocation failed or the request is too large for memory */
    VP_ERR_NUMERIC, /* NaN, divergence, no convergence */
    VP_ERR_INTERNAL
} vp_status;

/* Sets the thread's last error message (printf-style) and returns code, so that
 * `return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));` reads well. */
VP_API vp_status vp_error_set(vp_status code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Text from a file, made fit to quote in a one-line message: at most size - 1 bytes into out,
 * in single quotes, up to the first line break or NUL of text[0..len); bytes that are not
 * printable ASCII become '?'; "..." follows when anything was cut. Returns out. */
VP_API const char *vp_quote(const char *text, size_t len, char *out, size_t size);

/* The last message of this thread ("" when none). Messages are one line: vp_error_set turns line
 * breaks and other control bytes into spaces and '?'. */
VP_API const char *vp_error_message(void);
VP_API void vp_error_clear(void);

/* Short name of a status ("io error", "format error", ...). */
VP_API const char *vp_status_name(vp_status s);

#ifdef __cplusplus
}
#endif
#endif

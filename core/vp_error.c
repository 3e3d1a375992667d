/* The thread-local last-error message behind vp_error_set / vp_error_message. */
#include "vp_error.h"

#include <stdarg.h>
#include <stdio.h>

static _Thread_local char g_msg[1024];

vp_status vp_error_set(vp_status code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(g_msg, sizeof g_msg, fmt, ap);
    va_end(ap);
    return code;
}

const char *vp_error_message(void) { return g_msg; }

void vp_error_clear(void) { g_msg[0] = '\0'; }

const char *vp_status_name(vp_status s)
{
    switch (s) {
    case VP_OK: return "ok";
    case VP_ERR_ARG: return "bad argument";
    case VP_ERR_IO: return "i/o error";
    case VP_ERR_FORMAT: return "format error";
    case VP_ERR_MEM: return "out of memory";
    case VP_ERR_NUMERIC: return "numerical error";
    default: return "internal error";
    }
}

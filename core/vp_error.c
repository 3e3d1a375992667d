/* The thread-local last-error message behind vp_error_set / vp_error_message. */
#include "vp_error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char g_msg[1024];

vp_status vp_error_set(vp_status code, const char *fmt, ...)
{
    /* Formatted apart first: callers may pass vp_error_message() itself as an argument. */
    char msg[sizeof g_msg];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* One line always: a file name or library text with line breaks or control bytes in it
     * must not split the message or drive the terminal. */
    for (char *p = msg; *p; p++) {
        unsigned char c = (unsigned char)*p;
        if (c == '\n' || c == '\r' || c == '\t') *p = ' ';
        else if (c < 0x20 || c == 0x7f) *p = '?';
    }
    memcpy(g_msg, msg, sizeof g_msg);
    return code;
}

const char *vp_quote(const char *text, size_t len, char *out, size_t size)
{
    if (size < 8) {
        if (size) out[0] = '\0';
        return out;
    }
    size_t room = size - 6, k = 0; /* quotes, "...", NUL */
    out[k++] = '\'';
    size_t i = 0;
    for (; i < len && text[i] && text[i] != '\n' && k < room; i++) {
        unsigned char c = (unsigned char)text[i];
        out[k++] = c >= 0x20 && c < 0x7f ? (char)c : '?';
    }
    while (k > 1 && out[k - 1] == ' ') k--;
    out[k++] = '\'';
    if (i < len && text[i] && !(text[i] == '\n' && i + 1 >= len)) out[k++] = '.', out[k++] = '.', out[k++] = '.';
    out[k] = '\0';
    return out;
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

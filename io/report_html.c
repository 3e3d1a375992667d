/* The page buffer of `voxphantom report` (io/vp_report.h): appends, HTML escaping, PNG files
 * embedded as base64 data URIs (RFC 4648) and the atomic write of the finished page. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_report.h"

void vp_html_init(vp_html *h) { memset(h, 0, sizeof *h); }

void vp_html_free(vp_html *h)
{
    free(h->s);
    memset(h, 0, sizeof *h);
}

static int reserve(vp_html *h, size_t extra)
{
    if (h->oom) return -1;
    if (h->len + extra + 1 <= h->cap) return 0;
    size_t cap = h->cap ? h->cap : 1 << 16;
    while (cap < h->len + extra + 1) cap *= 2;
    char *s = realloc(h->s, cap);
    if (!s) {
        h->oom = 1;
        return -1;
    }
    h->s = s, h->cap = cap;
    return 0;
}

void vp_html_printf(vp_html *h, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    va_list aq;
    va_copy(aq, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n >= 0 && !reserve(h, (size_t)n)) {
        vsnprintf(h->s + h->len, (size_t)n + 1, fmt, aq);
        h->len += (size_t)n;
    }
    va_end(aq);
}

void vp_html_text(vp_html *h, const char *text)
{
    for (const char *p = text; *p; p++) {
        switch (*p) {
        case '&': vp_html_printf(h, "&amp;"); break;
        case '<': vp_html_printf(h, "&lt;"); break;
        case '>': vp_html_printf(h, "&gt;"); break;
        case '"': vp_html_printf(h, "&quot;"); break;
        default:
            if (!reserve(h, 1)) h->s[h->len++] = *p, h->s[h->len] = 0;
        }
    }
}

static void base64(vp_html *h, const unsigned char *d, size_t n)
{
    static const char A[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    if (reserve(h, (n + 2) / 3 * 4)) return;
    char *o = h->s + h->len;
    size_t i = 0;
    for (; i + 2 < n; i += 3) {
        unsigned v = (unsigned)d[i] << 16 | (unsigned)d[i + 1] << 8 | d[i + 2];
        *o++ = A[v >> 18], *o++ = A[v >> 12 & 63], *o++ = A[v >> 6 & 63], *o++ = A[v & 63];
    }
    if (i < n) {
        unsigned v = (unsigned)d[i] << 16 | (i + 1 < n ? (unsigned)d[i + 1] << 8 : 0);
        *o++ = A[v >> 18], *o++ = A[v >> 12 & 63];
        *o++ = i + 1 < n ? A[v >> 6 & 63] : '=';
        *o++ = '=';
    }
    h->len = (size_t)(o - h->s);
    h->s[h->len] = 0;
}

vp_status vp_html_img_png(vp_html *h, const char *png_path, const char *alt, const char *style)
{
    FILE *f = fopen(png_path, "rb");
    if (!f) return vp_error_set(VP_ERR_IO, "%s: cannot open the image", png_path);
    unsigned char *d = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n == cap) {
            cap = cap ? 2 * cap : 1 << 16;
            unsigned char *nd = realloc(d, cap);
            if (!nd) {
                free(d), fclose(f);
                return vp_error_set(VP_ERR_MEM, "%s: out of memory", png_path);
            }
            d = nd;
        }
        size_t r = fread(d + n, 1, cap - n, f);
        n += r;
        if (r == 0) break;
    }
    int bad = ferror(f);
    fclose(f);
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bad || n < 8 || memcmp(d, sig, 8) != 0) {
        free(d);
        return vp_error_set(VP_ERR_FORMAT, "%s: not a PNG file", png_path);
    }
    vp_html_printf(h, "<img alt=\"");
    vp_html_text(h, alt);
    vp_html_printf(h, "\"%s%s%s src=\"data:image/png;base64,", style ? " style=\"" : "", style ? style : "", style ? "\"" : "");
    base64(h, d, n);
    vp_html_printf(h, "\">");
    free(d);
    return VP_OK;
}

vp_status vp_html_write(const vp_html *h, const char *path)
{
    if (h->oom) return vp_error_set(VP_ERR_MEM, "%s: out of memory while building the page", path);
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp)
        return vp_error_set(VP_ERR_IO, "%s: path too long", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) return vp_error_set(VP_ERR_IO, "%s: cannot create the file", tmp);
    int ok = fwrite(h->s ? h->s : "", 1, h->len, f) == h->len;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        return vp_error_set(VP_ERR_IO, "%s: cannot write the page", path);
    }
    return VP_OK;
}

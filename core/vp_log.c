/* Levelled logging to stderr and the terminal-only progress bar. */
#define _POSIX_C_SOURCE 200809L
#include "vp_log.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

static vp_log_level g_level = VP_LOG_INFO;

void vp_log_set_level(vp_log_level level) { g_level = level; }
vp_log_level vp_log_get_level(void) { return g_level; }

void vp_log(vp_log_level level, const char *fmt, ...)
{
    static const char *prefix[] = {"error: ", "warning: ", "", "debug: "};
    if (level > g_level) return;
    va_list ap;
    va_start(ap, fmt);
    fputs(prefix[level], stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

double vp_time_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A bar only makes sense for a person watching: not when stderr is a file or pipe, and not in CI
 * (CI=true is set there even when a pseudo-terminal is attached). */
static int progress_wanted(void)
{
    const char *ci = getenv("CI");
    if (ci && *ci && ci[0] != '0') return 0;
    return isatty(STDERR_FILENO) && g_level >= VP_LOG_INFO;
}

vp_progress vp_progress_start(const char *label, size_t total)
{
    vp_progress p = {label, total, vp_time_now(), 0.0, progress_wanted(), ""};
    return p;
}

void vp_progress_step(vp_progress *p, size_t done)
{
    if (!p->enabled || p->total == 0) return;
    double now = vp_time_now();
    if (done < p->total && now - p->last_draw < 0.1) return;
    p->last_draw = now;
    const int width = 30;
    double frac = (double)done / (double)p->total;
    int fill = (int)(frac * width);
    double eta = done > 0 ? (now - p->t0) * (1.0 - frac) / frac : 0.0;
    fprintf(stderr, "\r%s [", p->label);
    for (int i = 0; i < width; i++) fputc(i < fill ? '=' : (i == fill ? '>' : ' '), stderr);
    fprintf(stderr, "] %zu/%zu ETA %.0fs  %-40.40s", done, p->total, eta, p->note);
    fflush(stderr);
}

void vp_progress_note(vp_progress *p, const char *note)
{
    snprintf(p->note, sizeof p->note, "%s", note ? note : "");
}

void vp_progress_end(vp_progress *p)
{
    if (!p->enabled) return;
    vp_progress_step(p, p->total);
    fprintf(stderr, " %.1fs\n", vp_time_now() - p->t0);
}

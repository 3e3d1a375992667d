/* Logging with levels to stderr, and a progress bar that is drawn only on a terminal (never in
 * CI, never when stderr is redirected). */
#ifndef VP_LOG_H
#define VP_LOG_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VP_LOG_ERROR = 0, VP_LOG_WARN = 1, VP_LOG_INFO = 2, VP_LOG_DEBUG = 3 } vp_log_level;

void vp_log_set_level(vp_log_level level);
vp_log_level vp_log_get_level(void);
void vp_log(vp_log_level level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
#define vp_log_error(...) vp_log(VP_LOG_ERROR, __VA_ARGS__)
#define vp_log_warn(...) vp_log(VP_LOG_WARN, __VA_ARGS__)
#define vp_log_info(...) vp_log(VP_LOG_INFO, __VA_ARGS__)
#define vp_log_debug(...) vp_log(VP_LOG_DEBUG, __VA_ARGS__)

/* Progress of one long task: vp_progress_start("segment", nslices); vp_progress_step(&p, i+1);
 * vp_progress_end(&p). Draws "label [=====>   ] 40/100 ETA 12s" on a terminal only. */
typedef struct {
    const char *label;
    size_t total;
    double t0;
    double last_draw;
    int enabled;
    char note[64];  /* shown after the ETA (vp_progress_note), e.g. the item just finished */
} vp_progress;

vp_progress vp_progress_start(const char *label, size_t total);
void vp_progress_step(vp_progress *p, size_t done);
void vp_progress_end(vp_progress *p);
/* Sets the note drawn after the ETA at the next step (cut to fit). */
void vp_progress_note(vp_progress *p, const char *note);

/* Wall-clock seconds (monotonic). */
double vp_time_now(void);

#ifdef __cplusplus
}
#endif
#endif

/* The C interface between segment/annotate_window.c and the HighGUI module
 * (segment/highgui/window_bridge.cpp, built as libvp_annot_window.so and loaded when the first
 * window opens: core/vp_module.h), so that only `voxphantom annotate` with a window loads OpenCV's
 * HighGUI and the Qt libraries behind it. The module only shows pictures and reports the mouse
 * and raw key codes; drawing (vp_annot_render), the key map and our error state stay in the
 * program. A failure comes back as a vp_status code with the reason on one line in err (never
 * NULL, err_n > 0). */
#ifndef VP_ANNOT_WINDOW_MODULE_H
#define VP_ANNOT_WINDOW_MODULE_H

#include <stddef.h>

#include "vp_annotate.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* Opens a window titled title (no toolbar or context menu, so right clicks reach us). */
    vp_status (*open)(const char *title, void **win, char *err, size_t err_n);
    /* Shows pic, 8-bit RGB, in the window. */
    vp_status (*show)(void *win, const vp_image *pic, char *err, size_t err_n);
    /* The next event, in the order it happened: a click or a move (mouse moves coalesced), or a
     * key as type VP_ANNOT_KEY with key the raw HighGUI waitKeyEx code; polls HighGUI every 30 ms.
     * 0 when the window was closed (or failed). */
    int (*next)(void *win, vp_annot_event *ev);
    void (*close)(void *win);
} vp_annot_window_ops;

/* The module's entry, found by name: "annot_window" -> annot_window_v1. */
typedef const vp_annot_window_ops *(*vp_annot_window_entry)(void);

#ifdef __cplusplus
}
#endif
#endif

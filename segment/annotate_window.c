/* The window of `voxphantom annotate` (vp_annotate.h): HighGUI, and the Qt libraries behind it,
 * live in a module loaded when the first window opens (vp_annot_window_module.h), so no other
 * command loads them; each frame is drawn here by vp_annot_render and shown by the module, whose
 * raw key codes become the editor's keys here. */
#include <stdlib.h>

#include "vp_annot_window_module.h"
#include "vp_log.h"
#include "vp_module.h"

struct vp_annot_window {
    const vp_annot_window_ops *ops;
    void *win;
};

#define NO_DISPLAY "no display (set DISPLAY, or write polygon files by hand: docs/segmentation.md)"

vp_status vp_annot_window_open(const char *title, vp_annot_window **out)
{
    *out = NULL;
    /* before loading HighGUI: without a display it could only fail */
    const char *d = getenv("DISPLAY"), *wl = getenv("WAYLAND_DISPLAY");
    if (!(d && *d) && !(wl && *wl)) return vp_error_set(VP_ERR_IO, NO_DISPLAY);
    vp_annot_window_entry entry = (vp_annot_window_entry)vp_module_entry("annot_window");
    if (!entry) return vp_error_set(VP_ERR_IO, "window: %s", vp_error_message());
    vp_annot_window *w = calloc(1, sizeof *w);
    if (!w) return vp_error_set(VP_ERR_MEM, "window: out of memory");
    w->ops = entry();
    char err[512];
    vp_status st = w->ops->open(title, &w->win, err, sizeof err);
    if (st) {
        free(w);
        return vp_error_set(st, NO_DISPLAY ": %s", err);
    }
    *out = w;
    return VP_OK;
}

vp_status vp_annot_window_draw(vp_annot_window *w, const vp_annot_state *s, const vp_image *img)
{
    vp_image pic;
    vp_status st = vp_annot_render(s, img, &pic);
    char err[512];
    if (!st && (st = w->ops->show(w->win, &pic, err, sizeof err))) st = vp_error_set(st, "window: drawing failed: %s", err);
    vp_image_free(&pic);
    return st;
}

int vp_annot_window_next(vp_annot_window *w, vp_annot_event *ev)
{
    for (;;) {
        if (!w->ops->next(w->win, ev)) return 0;
        if (ev->type != VP_ANNOT_KEY) return 1;
        const int raw = ev->key;
        ev->key = vp_annot_key_from_highgui(raw);
        vp_log_debug("annotate: HighGUI key code 0x%x -> %d", (unsigned)raw, ev->key);
        if (ev->key != VP_KEY_NONE) return 1;
    }
}

void vp_annot_window_close(vp_annot_window *w)
{
    if (!w) return;
    w->ops->close(w->win);
    free(w);
}

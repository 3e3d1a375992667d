/* The polygon tracer behind `voxphantom annotate` (the study's main_direct_zoom.m: left click
 * adds a node, right click removes the last one, Enter goes to the next image, zoom): an editor
 * state machine fed with events (segment/annotate.c, no OpenCV, so tests drive it headless) and a
 * thin HighGUI window that turns mouse and keys into those events and shows the state
 * (segment/highgui/window_bridge.cpp) as vp_annot_render draws it (segment/cv/annotate_bridge.cpp).
 * The result is a polygon file (segment/vp_polygons.h, "px"). */
#ifndef VP_ANNOTATE_H
#define VP_ANNOTATE_H

#include "vp_api.h"

#include <stddef.h>
#include <stdint.h>

#include "vp_error.h"
#include "vp_image_io.h"
#include "vp_polygons.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VP_ANNOT_CLICK, VP_ANNOT_MOVE, VP_ANNOT_KEY, VP_ANNOT_RESIZE } vp_annot_event_type;
typedef enum { VP_ANNOT_LEFT = 0, VP_ANNOT_RIGHT = 1 } vp_annot_button;

/* Key codes: printable keys are their ASCII code; the others follow. */
enum {
    VP_KEY_ENTER = 0x100,
    VP_KEY_BACKSPACE,
    VP_KEY_ESC,
    VP_KEY_LEFT,
    VP_KEY_RIGHT,
    VP_KEY_UP,
    VP_KEY_DOWN,
    VP_KEY_NONE = -1
};

typedef struct {
    vp_annot_event_type type;
    int x, y;   /* CLICK, MOVE: screen pixel (view canvas, top-left 0,0); RESIZE: view w, h */
    int button; /* CLICK: vp_annot_button */
    int key;    /* KEY: ASCII or VP_KEY_* */
} vp_annot_event;

/* The view: screen pixel centre s and image pixel coordinate u (pixel centres at integers) are
 * related by u + 0.5 = pan + (s + 0.5) / zoom; pan is the image position (in pixel edges) of the
 * view's left/top edge. The image is drawn with the same transform, so a click lands on the
 * pixel that is shown under the cursor. */
typedef struct {
    double zoom;
    double pan[2];
    int w, h; /* view size in screen pixels (the status line is drawn below it) */
} vp_annot_view;

#define VP_ANNOT_ZOOM_MIN (1.0 / 16)
#define VP_ANNOT_ZOOM_MAX 64.0
#define VP_ANNOT_PAN_PX 64 /* one arrow key press pans this many screen pixels */

typedef struct {
    /* the stack */
    int n_images;
    char (*names)[128]; /* slice names: base names without extension, as `segment` matches them */
    int cur;            /* current image */
    int img_w, img_h;   /* current image size (pixels) */
    int file_w, file_h; /* image_size written to the file (the first image's) */
    const vp_tissue_table *tissues;
    int tissue;         /* current tissue: row index into tissues, or tissues->n for "outside" */
    /* the polygons of every image, in file order; loaded ones first */
    vp_polyset polys;
    int active;         /* polygon being edited on this image (index into polys), or -1 */
    int ring_open;      /* the active polygon's last ring is being traced */
    vp_annot_view view;
    int cursor[2];      /* last known cursor position (screen): the centre of keyboard zooms */
    const char *out_path; /* saved on every image change and on quit; NULL: never */
    int image_changed;  /* set when cur changed (the caller loads the new image) */
    int done;           /* q / Esc / Enter on the last image: saved, stop */
    char message[160];  /* feedback for the status line ("a ring needs at least 3 nodes") */
} vp_annot_state;

/* Starts an editor over n image names, first image w x h, with the polygons of ps (taken over;
 * ps is emptied) and the first tissue selected (or `tissue_name`, "outside" allowed). zoom is the
 * initial zoom; the view is at most max_w x max_h screen pixels. */
VP_API vp_status vp_annot_init(vp_annot_state *s, char (*names)[128], int n, int w, int h, const vp_tissue_table *t,
                        const char *tissue_name, vp_polyset *ps, double zoom, int max_w, int max_h,
                        const char *out_path);
VP_API void vp_annot_free(vp_annot_state *s);

/* Applies one event. Changing image or quitting closes the open ring (dropped when shorter than
 * 3 nodes) and saves the file; a failed save returns its error. */
VP_API vp_status vp_annot_handle(vp_annot_state *s, const vp_annot_event *ev);
/* Sets the size of the current image after the caller loaded it; zoom and pan are kept (the
 * pan is reset when the size differs). Clears image_changed. */
VP_API void vp_annot_set_image_size(vp_annot_state *s, int w, int h);

/* The view transform (see vp_annot_view). */
VP_API void vp_annot_screen_to_image(const vp_annot_view *v, double sx, double sy, double *ux, double *uy);
VP_API void vp_annot_image_to_screen(const vp_annot_view *v, double ux, double uy, double *sx, double *sy);

/* Name and colour of the current tissue, and of a polygon's tissue id ("outside": white). */
VP_API const char *vp_annot_tissue_name(const vp_annot_state *s, uint16_t id);
VP_API void vp_annot_tissue_rgb(const vp_annot_state *s, uint16_t id, uint8_t rgb[3]);
VP_API uint16_t vp_annot_current_id(const vp_annot_state *s);
/* Whether polygon k is drawn on the current image (its slice or "*"). */
VP_API int vp_annot_on_image(const vp_annot_state *s, int k);
/* The status line: "avf1432a (3/10)  tissue fat  nodes 5  zoom 2x  | message". */
VP_API void vp_annot_status(const vp_annot_state *s, char *buf, size_t n);

/* Writes the polygons as a polygon file: closed rings of every image, the open ring too when it
 * has at least 3 nodes (an open ring of fewer is left out). Atomic. */
VP_API vp_status vp_annot_save(const vp_annot_state *s);

/* Event scripts (`annotate --script`): one event a line, '#' starts a comment:
 *   click X Y [left|right]   move X Y   resize W H
 *   key NAME   (a single character, or Enter Backspace Esc Left Right Up Down Plus Minus Space)
 *   snapshot FILE.png   (not an editor event: the caller writes what the window would show)
 * Errors name the file and the line. */
typedef struct {
    vp_annot_event ev;
    char snapshot[512]; /* non-empty: a snapshot line (ev unused) */
} vp_annot_script_line;
VP_API vp_status vp_annot_script_read(const char *path, vp_annot_script_line **lines, int *n);
/* Translates a HighGUI waitKeyEx code (GTK or Qt backend, X11 keysyms or Qt key codes) into a
 * key code; VP_KEY_NONE for keys the editor does not use. */
VP_API int vp_annot_key_from_highgui(int raw);

/* ---- the window (segment/annotate_window.c: OpenCV HighGUI in a module loaded on first use;
 * vp_annot_render in annotate_bridge.cpp) ---- */
typedef struct vp_annot_window vp_annot_window;
/* Opens the window; no display (or a HighGUI failure) is an error saying so. */
VP_API vp_status vp_annot_window_open(const char *title, vp_annot_window **w);
/* Draws the current image (8/16-bit, grey or RGB), the polygons of this image in their tissue
 * colours, the traced ring with its nodes and the status line. */
VP_API vp_status vp_annot_window_draw(vp_annot_window *w, const vp_annot_state *s, const vp_image *img);
/* What the window shows (the view, then the status line below it) as an 8-bit RGB image of
 * max(view.w, VP_ANNOT_MIN_W) x (view.h + VP_ANNOT_STATUS_H) pixels (wide enough for the status
 * line; clicks right of the view are ignored); needs no display. */
#define VP_ANNOT_STATUS_H 24
#define VP_ANNOT_MIN_W 480
VP_API vp_status vp_annot_render(const vp_annot_state *s, const vp_image *img, vp_image *out);
/* Waits for the next event; returns 0 when the window was closed by the user. */
VP_API int vp_annot_window_next(vp_annot_window *w, vp_annot_event *ev);
VP_API void vp_annot_window_close(vp_annot_window *w);

#ifdef __cplusplus
}
#endif
#endif

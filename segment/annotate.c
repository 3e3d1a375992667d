/* The editor state machine of `voxphantom annotate` (the study's main_direct_zoom.m workflow:
 * click-to-trace polygons image by image, with zoom): events in, polygons and a view out, no
 * OpenCV, so the window (highgui/window_bridge.cpp) and the tests (--script) drive the same code. */
#include "vp_annotate.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_polygons_write.h"

static void say(vp_annot_state *s, const char *msg)
{
    snprintf(s->message, sizeof s->message, "%s", msg);
}

/* ---- view ---- */

void vp_annot_screen_to_image(const vp_annot_view *v, double sx, double sy, double *ux, double *uy)
{
    *ux = v->pan[0] + (sx + 0.5) / v->zoom - 0.5;
    *uy = v->pan[1] + (sy + 0.5) / v->zoom - 0.5;
}

void vp_annot_image_to_screen(const vp_annot_view *v, double ux, double uy, double *sx, double *sy)
{
    *sx = (ux + 0.5 - v->pan[0]) * v->zoom - 0.5;
    *sy = (uy + 0.5 - v->pan[1]) * v->zoom - 0.5;
}

static void view_fit(vp_annot_state *s, int max_w, int max_h)
{
    double z = s->view.zoom;
    int w = (int)ceil(s->img_w * z), h = (int)ceil(s->img_h * z);
    s->view.w = w < max_w ? w : max_w;
    s->view.h = h < max_h ? h : max_h;
    if (s->view.w < 1) s->view.w = 1;
    if (s->view.h < 1) s->view.h = 1;
}

/* Zooms by factor f keeping the image point under screen (sx, sy) in place. */
static void view_zoom(vp_annot_state *s, double f, int sx, int sy)
{
    double z = s->view.zoom * f;
    if (z < VP_ANNOT_ZOOM_MIN || z > VP_ANNOT_ZOOM_MAX) {
        say(s, "zoom limit");
        return;
    }
    for (int a = 0; a < 2; a++) {
        double c = (a ? sy : sx) + 0.5;
        s->view.pan[a] += c / s->view.zoom - c / z;
    }
    s->view.zoom = z;
}

static void view_pan(vp_annot_state *s, int dx, int dy)
{
    s->view.pan[0] += dx * VP_ANNOT_PAN_PX / s->view.zoom;
    s->view.pan[1] += dy * VP_ANNOT_PAN_PX / s->view.zoom;
}

/* ---- tissues ---- */

uint16_t vp_annot_current_id(const vp_annot_state *s)
{
    return s->tissue < s->tissues->n ? s->tissues->rows[s->tissue].id : 0;
}

const char *vp_annot_tissue_name(const vp_annot_state *s, uint16_t id)
{
    const vp_tissue *row = id ? vp_tissue_table_find_id(s->tissues, id) : NULL;
    return row ? row->name : "outside";
}

void vp_annot_tissue_rgb(const vp_annot_state *s, uint16_t id, uint8_t rgb[3])
{
    const vp_tissue *row = id ? vp_tissue_table_find_id(s->tissues, id) : NULL;
    for (int c = 0; c < 3; c++) rgb[c] = row ? row->rgb[c] : 255;
}

static void set_tissue(vp_annot_state *s, int row)
{
    s->tissue = row;
    /* a polygon being traced takes the new tissue too: the usual fix for a wrong choice */
    if (s->ring_open && s->active >= 0) s->polys.items[s->active].id = vp_annot_current_id(s);
    snprintf(s->message, sizeof s->message, "tissue %s", vp_annot_tissue_name(s, vp_annot_current_id(s)));
}

/* ---- polygons ---- */

int vp_annot_on_image(const vp_annot_state *s, int k)
{
    const char *sl = s->polys.items[k].slice;
    return strcmp(sl, "*") == 0 || strcmp(sl, s->names[s->cur]) == 0;
}

static int n_vertices(const vp_polygon *p)
{
    int nv = 0;
    for (int r = 0; r < p->n_rings; r++) nv += p->counts[r];
    return nv;
}

/* The last polygon traced for this very image (not the "*" ones), or -1. */
static int last_of_image(const vp_annot_state *s)
{
    for (int k = s->polys.n - 1; k >= 0; k--)
        if (strcmp(s->polys.items[k].slice, s->names[s->cur]) == 0) return k;
    return -1;
}

static vp_status grow(void **p, size_t elem, int n)
{
    void *q = realloc(*p, elem * (size_t)(n > 0 ? n : 1));
    if (!q) return vp_error_set(VP_ERR_MEM, "out of memory");
    *p = q;
    return VP_OK;
}

static vp_status start_polygon(vp_annot_state *s)
{
    vp_status st = grow((void **)&s->polys.items, sizeof *s->polys.items, s->polys.n + 1);
    if (st) return st;
    vp_polygon *p = &s->polys.items[s->polys.n];
    memset(p, 0, sizeof *p);
    p->id = vp_annot_current_id(s);
    snprintf(p->slice, sizeof p->slice, "%s", s->names[s->cur]);
    s->active = s->polys.n++;
    s->ring_open = 0;
    return VP_OK;
}

static vp_status start_ring(vp_annot_state *s)
{
    vp_polygon *p = &s->polys.items[s->active];
    vp_status st = grow((void **)&p->counts, sizeof *p->counts, p->n_rings + 1);
    if (st) return st;
    p->counts[p->n_rings++] = 0;
    s->ring_open = 1;
    return VP_OK;
}

static vp_status add_node(vp_annot_state *s, double x, double y)
{
    vp_status st;
    if (!s->ring_open) {
        if ((st = start_polygon(s)) || (st = start_ring(s))) return st;
    }
    vp_polygon *p = &s->polys.items[s->active];
    int nv = n_vertices(p);
    if ((st = grow((void **)&p->xy, 2 * sizeof *p->xy, nv + 1))) return st;
    p->xy[2 * nv] = x, p->xy[2 * nv + 1] = y;
    p->counts[p->n_rings - 1]++;
    s->message[0] = '\0';
    return VP_OK;
}

static void drop_polygon(vp_annot_state *s, int k)
{
    free(s->polys.items[k].counts), free(s->polys.items[k].xy);
    memmove(&s->polys.items[k], &s->polys.items[k + 1], (size_t)(s->polys.n - k - 1) * sizeof *s->polys.items);
    s->polys.n--;
}

/* Right click: removes the last node of this image, reopening closed rings and earlier
 * polygons as it goes back, so repeated clicks undo the whole image in reverse order. */
static void undo_node(vp_annot_state *s)
{
    if (s->active < 0) {
        s->active = last_of_image(s);
        s->ring_open = 0;
        if (s->active < 0) {
            say(s, "nothing to undo on this image");
            return;
        }
    }
    vp_polygon *p = &s->polys.items[s->active];
    s->ring_open = p->n_rings > 0;
    if (p->n_rings > 0) {
        int *last = &p->counts[p->n_rings - 1];
        if (*last > 0) (*last)--;
        if (*last == 0) { /* the ring is gone; the one before stays closed */
            p->n_rings--;
            s->ring_open = 0;
        }
    }
    if (p->n_rings == 0) {
        drop_polygon(s, s->active);
        s->active = -1;
    }
    s->message[0] = '\0';
}

static void close_ring(vp_annot_state *s)
{
    if (!s->ring_open) {
        say(s, "no open ring to close");
        return;
    }
    vp_polygon *p = &s->polys.items[s->active];
    if (p->counts[p->n_rings - 1] < 3) {
        say(s, "a ring needs at least 3 nodes");
        return;
    }
    s->ring_open = 0;
    say(s, p->n_rings > 1 ? "hole closed" : "polygon closed (h: add a hole)");
}

static vp_status start_hole(vp_annot_state *s)
{
    if (s->ring_open) {
        close_ring(s);
        if (s->ring_open) return VP_OK; /* too few nodes: the message says so */
    }
    if (s->active < 0) s->active = last_of_image(s);
    if (s->active < 0) {
        say(s, "no polygon to add a hole to on this image");
        return VP_OK;
    }
    say(s, "tracing a hole");
    return start_ring(s);
}

/* Leaving an image: an open ring of at least 3 nodes is closed, a shorter one is dropped. */
static void finish_image(vp_annot_state *s)
{
    if (s->ring_open) {
        vp_polygon *p = &s->polys.items[s->active];
        if (p->counts[p->n_rings - 1] < 3) {
            p->n_rings--;
            if (p->n_rings == 0) drop_polygon(s, s->active);
        }
    }
    s->ring_open = 0;
    s->active = -1;
}

static vp_status go_to(vp_annot_state *s, int next)
{
    finish_image(s);
    vp_status st = vp_annot_save(s);
    if (st) return st;
    if (next >= s->n_images) {
        s->done = 1;
        return VP_OK;
    }
    if (next < 0) {
        say(s, "first image");
        return VP_OK;
    }
    if (next != s->cur) s->cur = next, s->image_changed = 1;
    s->message[0] = '\0';
    return VP_OK;
}

/* ---- events ---- */

static vp_status handle_key(vp_annot_state *s, int key)
{
    int nt = s->tissues->n + 1; /* the rows and "outside" */
    switch (key) {
    case 'c': close_ring(s); return VP_OK;
    case 'h': return start_hole(s);
    case 't': set_tissue(s, (s->tissue + 1) % nt); return VP_OK;
    case '+': case '=': view_zoom(s, 2.0, s->cursor[0], s->cursor[1]); return VP_OK;
    case '-': view_zoom(s, 0.5, s->cursor[0], s->cursor[1]); return VP_OK;
    case VP_KEY_LEFT: case 'a': view_pan(s, -1, 0); return VP_OK;
    case VP_KEY_RIGHT: case 'd': view_pan(s, 1, 0); return VP_OK;
    case VP_KEY_UP: case 'w': view_pan(s, 0, -1); return VP_OK;
    case VP_KEY_DOWN: case 's': view_pan(s, 0, 1); return VP_OK;
    case VP_KEY_ENTER: return go_to(s, s->cur + 1);
    case VP_KEY_BACKSPACE: return go_to(s, s->cur - 1);
    case 'q': case VP_KEY_ESC: {
        vp_status st = go_to(s, s->cur); /* saves */
        if (!st) s->done = 1;
        return st;
    }
    default:
        if (key >= '0' && key <= '9') { /* 1..9 pick rows 1..9, 0 the tenth */
            int row = key == '0' ? 9 : key - '1';
            if (row < s->tissues->n) set_tissue(s, row);
            else say(s, "no tissue with that number");
        }
        return VP_OK;
    }
}

vp_status vp_annot_handle(vp_annot_state *s, const vp_annot_event *ev)
{
    if (s->done) return VP_OK;
    switch (ev->type) {
    case VP_ANNOT_MOVE: s->cursor[0] = ev->x, s->cursor[1] = ev->y; return VP_OK;
    case VP_ANNOT_RESIZE:
        if (ev->x > 0 && ev->y > 0) s->view.w = ev->x, s->view.h = ev->y;
        return VP_OK;
    case VP_ANNOT_KEY: return handle_key(s, ev->key);
    case VP_ANNOT_CLICK: {
        s->cursor[0] = ev->x, s->cursor[1] = ev->y;
        if (ev->button == VP_ANNOT_RIGHT) {
            undo_node(s);
            return VP_OK;
        }
        if (ev->x < 0 || ev->y < 0 || ev->x >= s->view.w || ev->y >= s->view.h) return VP_OK; /* status line */
        double ux, uy;
        vp_annot_screen_to_image(&s->view, ev->x, ev->y, &ux, &uy);
        /* the node is the centre of the image pixel under the cursor */
        double px = floor(ux + 0.5), py = floor(uy + 0.5);
        if (px < 0 || py < 0 || px >= s->img_w || py >= s->img_h) {
            say(s, "outside the image");
            return VP_OK;
        }
        return add_node(s, px, py);
    }
    }
    return VP_OK;
}

/* ---- set-up ---- */

vp_status vp_annot_init(vp_annot_state *s, char (*names)[128], int n, int w, int h, const vp_tissue_table *t,
                        const char *tissue_name, vp_polyset *ps, double zoom, int max_w, int max_h,
                        const char *out_path)
{
    memset(s, 0, sizeof *s);
    if (n < 1) return vp_error_set(VP_ERR_ARG, "no images to annotate");
    if (!(zoom >= VP_ANNOT_ZOOM_MIN && zoom <= VP_ANNOT_ZOOM_MAX))
        return vp_error_set(VP_ERR_ARG, "zoom %g outside %g..%g", zoom, VP_ANNOT_ZOOM_MIN, VP_ANNOT_ZOOM_MAX);
    s->tissue = 0;
    if (tissue_name) {
        if (strcasecmp(tissue_name, "outside") == 0) s->tissue = t->n;
        else {
            const vp_tissue *row = vp_tissue_table_find_name(t, tissue_name);
            if (!row) return vp_error_set(VP_ERR_ARG, "--tissue %s: unknown tissue (not in the tissue table)", tissue_name);
            s->tissue = (int)(row - t->rows);
        }
    }
    s->names = names;
    s->n_images = n;
    s->tissues = t;
    s->img_w = s->file_w = w;
    s->img_h = s->file_h = h;
    s->view.zoom = zoom;
    view_fit(s, max_w, max_h);
    s->active = -1;
    s->out_path = out_path;
    if (ps) s->polys = *ps, memset(ps, 0, sizeof *ps);
    return VP_OK;
}

void vp_annot_free(vp_annot_state *s)
{
    vp_polyset_free(&s->polys);
}

void vp_annot_set_image_size(vp_annot_state *s, int w, int h)
{
    /* the same zoom and pan on the next slice: one traces the same structure slice after slice */
    if (w != s->img_w || h != s->img_h) s->view.pan[0] = s->view.pan[1] = 0;
    s->img_w = w, s->img_h = h;
    s->image_changed = 0;
}

void vp_annot_status(const vp_annot_state *s, char *buf, size_t n)
{
    int nodes = 0;
    if (s->ring_open && s->active >= 0) {
        const vp_polygon *p = &s->polys.items[s->active];
        nodes = p->counts[p->n_rings - 1];
    }
    int on = 0;
    for (int k = 0; k < s->polys.n; k++) on += vp_annot_on_image(s, k);
    snprintf(buf, n, "%s (%d/%d)  tissue %s  nodes %d  polygons %d  zoom %gx%s%s", s->names[s->cur], s->cur + 1,
             s->n_images, vp_annot_tissue_name(s, vp_annot_current_id(s)), nodes, on, s->view.zoom,
             s->message[0] ? "  | " : "", s->message);
}

vp_status vp_annot_save(const vp_annot_state *s)
{
    if (!s->out_path) return VP_OK;
    /* a shallow copy without the open ring when it is still too short to be a polygon */
    vp_polyset out = {malloc((size_t)(s->polys.n > 0 ? s->polys.n : 1) * sizeof *s->polys.items), 0};
    if (!out.items) return vp_error_set(VP_ERR_MEM, "%s: out of memory", s->out_path);
    for (int k = 0; k < s->polys.n; k++) {
        vp_polygon p = s->polys.items[k];
        if (k == s->active && s->ring_open && p.counts[p.n_rings - 1] < 3) p.n_rings--;
        if (p.n_rings > 0) out.items[out.n++] = p;
    }
    vp_status st = vp_polyset_write(s->out_path, &out, s->tissues, s->file_w, s->file_h);
    free(out.items);
    return st;
}

/* ---- scripts and key codes ---- */

static const struct {
    const char *name;
    int key;
} k_keys[] = {{"Enter", VP_KEY_ENTER},   {"Return", VP_KEY_ENTER}, {"Backspace", VP_KEY_BACKSPACE},
              {"Esc", VP_KEY_ESC},       {"Escape", VP_KEY_ESC},   {"Left", VP_KEY_LEFT},
              {"Right", VP_KEY_RIGHT},   {"Up", VP_KEY_UP},        {"Down", VP_KEY_DOWN},
              {"Plus", '+'},             {"Minus", '-'},           {"Space", ' '}};

static int key_by_name(const char *w)
{
    if (strlen(w) == 1 && isgraph((unsigned char)w[0])) return w[0];
    for (size_t i = 0; i < sizeof k_keys / sizeof k_keys[0]; i++)
        if (strcasecmp(w, k_keys[i].name) == 0) return k_keys[i].key;
    return VP_KEY_NONE;
}

static vp_status parse_line(char *line, const char *path, int ln, vp_annot_script_line *out, int *got)
{
    *got = 0;
    char *hash = strchr(line, '#');
    if (hash) *hash = '\0';
    char w[4][512] = {{0}};
    int n = sscanf(line, "%511s %511s %511s %511s", w[0], w[1], w[2], w[3]);
    if (n <= 0) return VP_OK;
    memset(out, 0, sizeof *out);
    vp_annot_event *ev = &out->ev;
    if (strcmp(w[0], "snapshot") == 0) {
        if (n != 2) return vp_error_set(VP_ERR_FORMAT, "%s:%d: snapshot needs one file name", path, ln);
        snprintf(out->snapshot, sizeof out->snapshot, "%s", w[1]);
        *got = 1;
        return VP_OK;
    }
    char *end1 = NULL, *end2 = NULL;
    long a = n >= 2 ? strtol(w[1], &end1, 10) : 0, b = n >= 3 ? strtol(w[2], &end2, 10) : 0;
    int two_ints = n >= 3 && end1 && !*end1 && end2 && !*end2;
    if (strcmp(w[0], "key") == 0 && n == 2) {
        ev->type = VP_ANNOT_KEY;
        if ((ev->key = key_by_name(w[1])) == VP_KEY_NONE)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: unknown key '%s'", path, ln, w[1]);
    } else if (strcmp(w[0], "click") == 0 && two_ints && n <= 4) {
        ev->type = VP_ANNOT_CLICK;
        if (n == 4 && strcmp(w[3], "right") == 0) ev->button = VP_ANNOT_RIGHT;
        else if (n == 4 && strcmp(w[3], "left") != 0)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: button '%s' is not left or right", path, ln, w[3]);
    } else if ((strcmp(w[0], "move") == 0 || strcmp(w[0], "resize") == 0) && two_ints && n == 3) {
        ev->type = w[0][0] == 'm' ? VP_ANNOT_MOVE : VP_ANNOT_RESIZE;
    } else {
        return vp_error_set(VP_ERR_FORMAT, "%s:%d: cannot read event '%s' (click X Y [left|right], move X Y, "
                            "resize W H, key NAME, snapshot FILE)", path, ln, w[0]);
    }
    ev->x = (int)a, ev->y = (int)b;
    *got = 1;
    return VP_OK;
}

vp_status vp_annot_script_read(const char *path, vp_annot_script_line **events, int *n)
{
    *events = NULL, *n = 0;
    FILE *fp = fopen(path, "r");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    char line[1024];
    vp_status st = VP_OK;
    int cap = 0, ln = 0;
    while (!st && fgets(line, sizeof line, fp)) {
        ln++;
        vp_annot_script_line ev;
        int got;
        if ((st = parse_line(line, path, ln, &ev, &got)) || !got) continue;
        if (*n == cap) cap = 2 * cap + 16, st = grow((void **)events, sizeof **events, cap);
        if (!st) (*events)[(*n)++] = ev;
    }
    if (!st && ferror(fp)) st = vp_error_set(VP_ERR_IO, "%s: read failed", path);
    fclose(fp);
    if (st) free(*events), *events = NULL, *n = 0;
    return st;
}

int vp_annot_key_from_highgui(int raw)
{
    if (raw < 0) return VP_KEY_NONE;
    /* Qt key codes carry 0x01000000, modifiers above it; X11 keysyms (GTK, and Qt's native
     * codes) sit in the low 16 bits with modifiers above */
    int k = (raw & 0x01000000) ? (raw & 0x0100FFFF) : (raw & 0xFFFF);
    switch (k) {
    case 13: case 10: case 0xFF0D: case 0xFF8D: case 0x01000004: case 0x01000005: return VP_KEY_ENTER;
    case 8: case 127: case 0xFF08: case 0x01000003: return VP_KEY_BACKSPACE;
    case 27: case 0xFF1B: case 0x01000000: return VP_KEY_ESC;
    case 0xFF51: case 0x01000012: return VP_KEY_LEFT;
    case 0xFF52: case 0x01000013: return VP_KEY_UP;
    case 0xFF53: case 0x01000014: return VP_KEY_RIGHT;
    case 0xFF54: case 0x01000015: return VP_KEY_DOWN;
    case 0xFFAB: return '+';
    case 0xFFAD: return '-';
    default: break;
    }
    if (k >= 0xFFB0 && k <= 0xFFB9) return '0' + (k - 0xFFB0); /* keypad digits */
    if (k >= 32 && k < 127) return tolower(k);
    return VP_KEY_NONE;
}

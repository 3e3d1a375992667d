// libvp_annot_window.so: the window of `voxphantom annotate` in OpenCV HighGUI
// (vp_annot_window_module.h). Mouse events and raw key codes go into one queue in the order they
// happened; the picture comes drawn (vp_annot_render). Calls nothing of ours: errors come back as
// text.
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <deque>
#include <new>
#include <string>

#include "vp_annot_window_module.h"

namespace {

struct window {
    std::string title;
    std::deque<vp_annot_event> queue;
};

void on_mouse(int event, int x, int y, int, void *user)
{
    auto *w = static_cast<window *>(user);
    vp_annot_event ev = {};
    ev.x = x, ev.y = y;
    if (event == cv::EVENT_LBUTTONDOWN) ev.type = VP_ANNOT_CLICK, ev.button = VP_ANNOT_LEFT;
    else if (event == cv::EVENT_RBUTTONDOWN) ev.type = VP_ANNOT_CLICK, ev.button = VP_ANNOT_RIGHT;
    else if (event == cv::EVENT_MOUSEMOVE) {
        ev.type = VP_ANNOT_MOVE;
        if (!w->queue.empty() && w->queue.back().type == VP_ANNOT_MOVE) w->queue.pop_back(); // coalesce
    } else return;
    w->queue.push_back(ev);
}

// The exception's text on one line into err.
void reason(const char *what, char *err, size_t n)
{
    std::snprintf(err, n, "%s", what);
    for (char *p = err; *p; p++)
        if (*p == '\n' || *p == '\r') *p = ' ';
}

vp_status open_window(const char *title, void **out, char *err, size_t n)
{
    *out = nullptr;
    auto *w = new (std::nothrow) window;
    if (!w) return std::snprintf(err, n, "out of memory"), VP_ERR_MEM;
    try {
        w->title = title;
        // GUI_NORMAL: no toolbar or context menu in the Qt backend, so right clicks reach us
        cv::namedWindow(w->title, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
        cv::setMouseCallback(w->title, on_mouse, w);
    } catch (const std::exception &e) {
        delete w;
        return reason(e.what(), err, n), VP_ERR_IO;
    } catch (...) {
        delete w;
        return reason("HighGUI failed", err, n), VP_ERR_IO;
    }
    *out = w;
    return VP_OK;
}

vp_status show(void *win, const vp_image *pic, char *err, size_t n)
{
    auto *w = static_cast<window *>(win);
    try {
        cv::Mat rgb(pic->h, pic->w, CV_8UC3, pic->data), bgr;
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        cv::imshow(w->title, bgr);
    } catch (const std::exception &e) {
        return reason(e.what(), err, n), VP_ERR_INTERNAL;
    } catch (...) {
        return reason("HighGUI failed", err, n), VP_ERR_INTERNAL;
    }
    return VP_OK;
}

// next, which may throw (HighGUI, the event queue).
int next_event(window *w, vp_annot_event *ev)
{
    for (;;) {
        if (!w->queue.empty()) {
            *ev = w->queue.front();
            w->queue.pop_front();
            return 1;
        }
        int raw = cv::waitKeyEx(30);
        if (cv::getWindowProperty(w->title, cv::WND_PROP_VISIBLE) < 1) return 0;
        if (raw >= 0) {
            // clicks that came in while waiting happened before this key
            vp_annot_event k = {};
            k.type = VP_ANNOT_KEY, k.key = raw;
            w->queue.push_back(k);
        }
    }
}

int next(void *win, vp_annot_event *ev)
{
    // a window that fails (closed under us, no memory) ends the session like closing it: the
    // caller saves and quits
    try {
        return next_event(static_cast<window *>(win), ev);
    } catch (...) {
        return 0;
    }
}

void close_window(void *win)
{
    auto *w = static_cast<window *>(win);
    if (!w) return;
    try {
        cv::destroyWindow(w->title);
        cv::waitKey(1);
    } catch (...) {
        // the window is gone already
    }
    delete w;
}

const vp_annot_window_ops k_ops = {open_window, show, next, close_window};

} // namespace

extern "C" __attribute__((visibility("default"))) const vp_annot_window_ops *annot_window_v1(void)
{
    return &k_ops;
}

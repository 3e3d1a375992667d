// What the window of `voxphantom annotate` shows, drawn with OpenCV's imgproc: the image through
// the view transform, the polygons, the status line (vp_annot_render). No editing logic lives
// here (annotate.c), and no window: that is HighGUI's, in its module (annotate_window.c).
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <vector>

#include "vp_annotate.h"
#include "vp_bridge_guard.hpp"

static cv::Mat to_bgr8(const vp_image *img)
{
    int depth = img->bits == 16 ? CV_16U : CV_8U;
    cv::Mat src(img->h, img->w, CV_MAKETYPE(depth, img->channels), img->data), out;
    if (img->bits == 16) src.convertTo(out, CV_8U, 1.0 / 257.0);
    else out = src;
    cv::Mat bgr;
    cv::cvtColor(out, bgr, img->channels == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_RGB2BGR);
    return bgr;
}

// Screen points of ring r of polygon p, in 1/16 pixels (cv drawing with shift = 4).
static std::vector<cv::Point> ring_points(const vp_annot_state *s, const vp_polygon *p, int r)
{
    int off = 0;
    for (int i = 0; i < r; i++) off += p->counts[i];
    std::vector<cv::Point> pts;
    for (int i = 0; i < p->counts[r]; i++) {
        double sx, sy;
        vp_annot_image_to_screen(&s->view, p->xy[2 * (off + i)], p->xy[2 * (off + i) + 1], &sx, &sy);
        pts.emplace_back(cvRound(sx * 16), cvRound(sy * 16));
    }
    return pts;
}

// The window's picture: the image through the view transform, the polygons of this image
// (filled at 25 %), the traced ring with its nodes, the status line.
static cv::Mat render(const vp_annot_state *s, const vp_image *img)
{
    const vp_annot_view *v = &s->view;
    cv::Mat canvas(v->h + VP_ANNOT_STATUS_H, std::max(v->w, VP_ANNOT_MIN_W), CV_8UC3, cv::Scalar(40, 40, 40));
    cv::Mat view = canvas(cv::Rect(0, 0, v->w, v->h));
    // the forward map of vp_annot_image_to_screen
    cv::Mat M = (cv::Mat_<double>(2, 3) << v->zoom, 0, (0.5 - v->pan[0]) * v->zoom - 0.5, 0, v->zoom,
                 (0.5 - v->pan[1]) * v->zoom - 0.5);
    cv::warpAffine(to_bgr8(img), view, M, view.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(40, 40, 40));
    cv::Mat fill = view.clone();
    int any_fill = 0;
    for (int k = 0; k < s->polys.n; k++) {
        if (!vp_annot_on_image(s, k)) continue;
        const vp_polygon *p = &s->polys.items[k];
        uint8_t rgb[3];
        vp_annot_tissue_rgb(s, p->id, rgb);
        cv::Scalar col(rgb[2], rgb[1], rgb[0]);
        int open_ring = (k == s->active && s->ring_open) ? p->n_rings - 1 : -1;
        std::vector<std::vector<cv::Point>> closed;
        for (int r = 0; r < p->n_rings; r++) {
            std::vector<cv::Point> pts = ring_points(s, p, r);
            if (pts.empty()) continue;
            if (r == open_ring) {
                cv::polylines(view, pts, false, col, 2, cv::LINE_AA, 4);
                for (const cv::Point &q : pts) cv::circle(view, q, 3 * 16, cv::Scalar(255, 255, 255), 1, cv::LINE_AA, 4);
            } else {
                cv::polylines(view, pts, true, col, k == s->active ? 2 : 1, cv::LINE_AA, 4);
                closed.push_back(pts);
            }
        }
        if (!closed.empty()) cv::fillPoly(fill, closed, col, cv::LINE_8, 4), any_fill = 1;
    }
    if (any_fill) cv::addWeighted(fill, 0.25, view, 0.75, 0, view);
    char line[512];
    vp_annot_status(s, line, sizeof line);
    cv::putText(canvas, line, cv::Point(6, v->h + VP_ANNOT_STATUS_H - 7), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    return canvas;
}

extern "C" vp_status vp_annot_render(const vp_annot_state *s, const vp_image *img, vp_image *out)
{
    vp_image_init(out);
    vp_status st = vp_bridge_guard("window: drawing failed", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat c = render(s, img);
        vp_status a = vp_image_alloc(out, c.cols, c.rows, 3, 8);
        if (a) return a;
        cv::Mat rgb(c.rows, c.cols, CV_8UC3, out->data);
        cv::cvtColor(c, rgb, cv::COLOR_BGR2RGB);
        return VP_OK;
    });
    if (st) vp_image_free(out);
    return st;
}

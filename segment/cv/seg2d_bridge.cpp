// OpenCV implementation of segment/vp_seg2d.h: body mask, region growing, clean-up and filling
// undecided pixels (the interpolation between keyframes is interpolate_bridge.cpp).
#include "vp_seg2d.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <vector>

#include "vp_bridge_guard.hpp"

namespace {

cv::Mat wrap_rgb(const vp_image *img) { return cv::Mat(img->h, img->w, CV_8UC3, img->data); }

// Bounding boxes of every id present, found in one pass.
struct Boxes {
    std::vector<int> x0, y0, x1, y1;
    std::vector<uint16_t> ids;
};

Boxes label_boxes(const uint16_t *lab, int w, int h)
{
    Boxes b;
    std::vector<int> slot(65536, -1);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint16_t v = lab[(size_t)y * w + x];
            if (v == VP_SEG_UNSET) continue;
            int s = slot[v];
            if (s < 0) {
                s = slot[v] = (int)b.ids.size();
                b.ids.push_back(v), b.x0.push_back(x), b.y0.push_back(y), b.x1.push_back(x), b.y1.push_back(y);
            } else {
                b.x0[s] = std::min(b.x0[s], x), b.x1[s] = std::max(b.x1[s], x);
                b.y1[s] = y;
            }
        }
    return b;
}

cv::Rect box_rect(const Boxes &b, int s, int margin, int w, int h)
{
    int x0 = std::max(0, b.x0[s] - margin), y0 = std::max(0, b.y0[s] - margin);
    int x1 = std::min(w - 1, b.x1[s] + margin), y1 = std::min(h - 1, b.y1[s] + margin);
    return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

// Labels the 8- or 4-connected components of a binary mask (labels only: OpenCV's statistics
// pass costs several times the labelling itself) and counts their pixels.
int components(const cv::Mat &mask, int conn, cv::Mat &cc, std::vector<int> &area)
{
    int n = cv::connectedComponents(mask, cc, conn, CV_32S);
    area.assign(n, 0);
    for (int y = 0; y < cc.rows; y++) {
        const int *c = cc.ptr<int>(y);
        for (int x = 0; x < cc.cols; x++) area[c[x]]++;
    }
    return n;
}

// Marks pixels of components (of mask, 8-connected) smaller than min_area, or all but the
// largest when keep_largest, in `drop`.
void small_components(const cv::Mat &mask, int min_area, int keep_largest, cv::Mat &drop)
{
    cv::Mat cc;
    std::vector<int> area;
    int n = components(mask, 8, cc, area);
    drop.create(mask.size(), CV_8U);
    if (n <= 1) {
        drop.setTo(0);
        return;
    }
    int best = 1;
    for (int i = 2; i < n; i++)
        if (area[i] > area[best]) best = i;
    std::vector<uint8_t> kill(n, 0);
    bool any = false;
    for (int i = 1; i < n; i++) any |= kill[i] = (keep_largest && i != best) || area[i] < min_area;
    if (!any) {
        drop.setTo(0);
        return;
    }
    for (int y = 0; y < mask.rows; y++) {
        const int *c = cc.ptr<int>(y);
        uint8_t *d = drop.ptr<uint8_t>(y);
        for (int x = 0; x < mask.cols; x++) d[x] = kill[c[x]];
    }
}

// The holes of a binary mask: its zero pixels not 4-connected (through zero pixels) to the image
// border, as 255.
cv::Mat holes_of(const cv::Mat &mask)
{
    cv::Mat bg = mask == 0, cc;
    int n = cv::connectedComponents(bg, cc, 4, CV_32S);
    std::vector<uint8_t> hole(n, 255);
    hole[0] = 0; // the mask itself
    const int w = mask.cols, h = mask.rows;
    for (int x = 0; x < w; x++) hole[cc.at<int>(0, x)] = hole[cc.at<int>(h - 1, x)] = 0;
    for (int y = 0; y < h; y++) hole[cc.at<int>(y, 0)] = hole[cc.at<int>(y, w - 1)] = 0;
    cv::Mat out(mask.size(), CV_8U);
    for (int y = 0; y < h; y++) {
        const int *c = cc.ptr<int>(y);
        uint8_t *o = out.ptr<uint8_t>(y);
        for (int x = 0; x < w; x++) o[x] = hole[c[x]];
    }
    return out;
}

// Fills holes of a binary mask (0/255): background not connected to the border becomes 255.
cv::Mat fill_holes(const cv::Mat &mask) { return mask | holes_of(mask); }

// The component labels found on the frame's border (each once).
std::vector<int> border_labels(const cv::Mat &cc, int n)
{
    std::vector<uint8_t> seen(n, 0);
    const int w = cc.cols, h = cc.rows;
    for (int x = 0; x < w; x++) seen[cc.at<int>(0, x)] = seen[cc.at<int>(h - 1, x)] = 1;
    for (int y = 0; y < h; y++) seen[cc.at<int>(y, 0)] = seen[cc.at<int>(y, w - 1)] = 1;
    std::vector<int> out;
    for (int i = 0; i < n; i++)
        if (seen[i]) out.push_back(i);
    return out;
}

// The share of the frame's border pixels set in a binary mask.
double border_share(const cv::Mat &m)
{
    const int w = m.cols, h = m.rows;
    if (w < 3 || h < 3) return 0;
    int n = cv::countNonZero(m.row(0)) + cv::countNonZero(m.row(h - 1)) + cv::countNonZero(m.col(0)) +
            cv::countNonZero(m.col(w - 1));
    return n / (2.0 * (w + h));
}

// The border pixels outside the tray take the body value of their inward neighbour (after the
// border was closed with gel to find the body).
void reopen_border(const cv::Mat &tray, cv::Mat &body)
{
    const int w = body.cols, h = body.rows;
    auto fix = [&](int x, int y, int ix, int iy) {
        if (!tray.at<uint8_t>(y, x)) body.at<uint8_t>(y, x) = body.at<uint8_t>(iy, ix);
    };
    for (int x = 0; x < w; x++) fix(x, 0, x, 1), fix(x, h - 1, x, h - 2);
    for (int y = 0; y < h; y++) fix(0, y, 1, y), fix(w - 1, y, w - 2, y);
}

cv::Mat disk(int r) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)); }

} // namespace

extern "C" {

void vp_seg_set_cv_threads(int n)
{
    try {
        cv::setNumThreads(n);
    } catch (...) {
        // OpenCV keeps its own thread count: slower, never wrong
    }
}

vp_status vp_seg_body_mask(const vp_image *rgb, double min_area_px, uint8_t *mask)
{
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_ARG, "body mask: needs an 8-bit colour image (got %d channel(s), %d bits)",
                            rgb->channels, rgb->bits);
    return vp_bridge_guard("body mask", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat im = wrap_rgb(rgb);
        cv::Mat gel(rgb->h, rgb->w, CV_8U);
        for (int y = 0; y < im.rows; y++) {
            const uint8_t *p = im.ptr<uint8_t>(y);
            uint8_t *g = gel.ptr<uint8_t>(y);
            for (int x = 0; x < im.cols; x++, p += 3) {
                int r = p[0], gg = p[1], b = p[2];
                // The gelatin is blue to teal, from dark shadows to pale streaks; tissue never has
                // blue (and green) well above red.
                g[x] = (b > r + 15 && b + gg > 2 * r + 40) ? 255 : 0;
            }
        }
        // Specks of gel inside tissue and flecks of tissue colour in the gel are noise.
        cv::morphologyEx(gel, gel, cv::MORPH_OPEN, disk(1));
        // The gel tray: the largest gel component; the body is what lies in its holes.
        cv::Mat cc;
        std::vector<int> area;
        int n = components(gel, 8, cc, area);
        if (n <= 1) {
            memset(mask, 0, (size_t)rgb->w * rgb->h);
            return VP_OK;
        }
        int best = 1;
        for (int i = 2; i < n; i++)
            if (area[i] > area[best]) best = i;
        // A photograph cropped inside the gel may cut the body at the frame's edge, which can split
        // the gel in two (a head touching the left and right edges): every large gel component at
        // the frame's edge is tray too. And where the tray makes most of the frame's border, the
        // body at the edge is no hole of it: the border is closed with gel, and given back to the
        // body below. A VHP frame's border is the black surround, where neither applies.
        std::vector<uint8_t> in_tray(n, 0);
        in_tray[best] = 255;
        for (int i : border_labels(cc, n))
            if (i && area[i] >= min_area_px) in_tray[i] = 255;
        cv::Mat tray(cc.size(), CV_8U);
        for (int y = 0; y < cc.rows; y++) {
            const int *c = cc.ptr<int>(y);
            uint8_t *t = tray.ptr<uint8_t>(y);
            for (int x = 0; x < cc.cols; x++) t[x] = in_tray[c[x]];
        }
        const bool closed = border_share(tray) >= 0.5;
        cv::Mat tray0;
        if (closed) {
            tray0 = tray.clone();
            tray.row(0).setTo(255), tray.row(tray.rows - 1).setTo(255);
            tray.col(0).setTo(255), tray.col(tray.cols - 1).setTo(255);
        }
        cv::Mat body = holes_of(tray);
        // Holes smaller than min_area_px, and holes that are not tissue: shadows and pale streaks
        // in the gel, markers. Tissue is red to yellow on average; these are grey or bluish.
        int nb = components(body, 8, cc, area);
        std::vector<int64_t> sr(nb, 0), sb(nb, 0);
        for (int y = 0; y < im.rows; y++) {
            const uint8_t *p = im.ptr<uint8_t>(y);
            const int *c = cc.ptr<int>(y);
            for (int x = 0; x < im.cols; x++)
                if (c[x]) sr[c[x]] += p[3 * x], sb[c[x]] += p[3 * x + 2];
        }
        const int min_area = (int)std::max(1.0, min_area_px);
        std::vector<uint8_t> keep(nb, 0);
        for (int i = 1; i < nb; i++) keep[i] = area[i] >= min_area && sr[i] >= sb[i] + 15 * (int64_t)area[i] ? 255 : 0;
        for (int y = 0; y < im.rows; y++) {
            const int *c = cc.ptr<int>(y);
            uint8_t *b = body.ptr<uint8_t>(y);
            for (int x = 0; x < im.cols; x++) b[x] = keep[c[x]];
        }
        body = fill_holes(body);
        if (closed) reopen_border(tray0, body);
        cv::Mat out(rgb->h, rgb->w, CV_8U, mask);
        cv::threshold(body, out, 0, 1, cv::THRESH_BINARY);
        return VP_OK;
    });
}

vp_status vp_seg_region_grow(const vp_image *rgb, const int *seeds_xy, int n_seeds, double tol,
                             const uint8_t *limit, uint8_t *mask)
{
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_ARG, "region growing: needs an 8-bit colour image");
    return vp_bridge_guard("region growing", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat lab, sm;
        cv::cvtColor(wrap_rgb(rgb), lab, cv::COLOR_RGB2Lab);
        cv::medianBlur(lab, sm, 5);
        cv::Mat fm = cv::Mat::zeros(rgb->h + 2, rgb->w + 2, CV_8U);
        if (limit) {
            cv::Mat lim(rgb->h, rgb->w, CV_8U, (void *)limit);
            fm(cv::Rect(1, 1, rgb->w, rgb->h)).setTo(1, lim == 0);
        }
        cv::Scalar d(tol, tol, tol);
        for (int s = 0; s < n_seeds; s++) {
            int x = seeds_xy[2 * s], y = seeds_xy[2 * s + 1];
            if (x < 0 || y < 0 || x >= rgb->w || y >= rgb->h)
                return vp_error_set(VP_ERR_ARG, "region growing: seed (%d, %d) outside the %d x %d image", x, y, rgb->w, rgb->h);
            if (fm.at<uint8_t>(y + 1, x + 1)) continue;
            cv::floodFill(sm, fm, cv::Point(x, y), cv::Scalar(), nullptr, d, d,
                          4 | cv::FLOODFILL_FIXED_RANGE | cv::FLOODFILL_MASK_ONLY | (2 << 8));
        }
        cv::Mat out(rgb->h, rgb->w, CV_8U, mask);
        cv::Mat grown = fm(cv::Rect(1, 1, rgb->w, rgb->h)) == 2;
        out.setTo(1, grown);
        return VP_OK;
    });
}

vp_status vp_seg_fill_unset(uint16_t *lab, int w, int h)
{
    return vp_bridge_guard("fill undecided pixels", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat L(h, w, CV_16U, lab);
        cv::Mat decided = L != VP_SEG_UNSET;
        if (cv::countNonZero(decided) == (int)((size_t)w * h)) return VP_OK;
        if (cv::countNonZero(decided) == 0) {
            L.setTo(0);
            return VP_OK;
        }
        // Work in the bounding box of the undecided pixels (plus a margin) only.
        cv::Mat und = ~decided;
        cv::Rect bb = cv::boundingRect(und);
        int m = 64;
        for (;;) {
            cv::Rect r(std::max(0, bb.x - m), std::max(0, bb.y - m), 0, 0);
            r.width = std::min(w, bb.x + bb.width + m) - r.x;
            r.height = std::min(h, bb.y + bb.height + m) - r.y;
            cv::Mat dec = decided(r);
            if (cv::countNonZero(dec) == 0 && r.area() < w * h) {
                m *= 4;
                continue;
            }
            // distanceTransform labels each pixel with the index of its nearest zero pixel.
            cv::Mat dist, idx;
            cv::distanceTransform(~dec, dist, idx, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
            std::vector<uint16_t> val(1, 0);
            std::vector<int> cnt;
            val.resize((size_t)r.area() + 1, 0);
            for (int y = 0; y < r.height; y++) {
                const uint8_t *d = dec.ptr<uint8_t>(y);
                const uint16_t *l = L.ptr<uint16_t>(y + r.y) + r.x;
                const int *ix = idx.ptr<int>(y);
                for (int x = 0; x < r.width; x++)
                    if (d[x]) val[ix[x]] = l[x];
            }
            for (int y = 0; y < r.height; y++) {
                const uint8_t *d = dec.ptr<uint8_t>(y);
                uint16_t *l = L.ptr<uint16_t>(y + r.y) + r.x;
                const int *ix = idx.ptr<int>(y);
                for (int x = 0; x < r.width; x++)
                    if (!d[x]) l[x] = val[ix[x]];
            }
            break;
        }
        return VP_OK;
    });
}

vp_status vp_seg_cleanup(uint16_t *lab, int w, int h, const vp_seg_clean *clean)
{
    return vp_bridge_guard("clean-up", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat L(h, w, CV_16U, lab);
        for (int k = 0; k < clean->n_rules; k++) {
            const vp_seg_rule *r = &clean->rules[k];
            cv::Mat m = L == r->id;
            if (r->open_px > 0) {
                cv::Mat o;
                cv::morphologyEx(m, o, cv::MORPH_OPEN, disk(r->open_px));
                L.setTo(VP_SEG_UNSET, m & ~o);
                m = o;
            }
            if (r->close_px > 0) {
                cv::Mat c;
                cv::morphologyEx(m, c, cv::MORPH_CLOSE, disk(r->close_px));
                L.setTo(r->id, c);
                m = c;
            }
            if (r->fill_holes) {
                cv::Mat f = fill_holes(m);
                L.setTo(r->id, f);
                m = f;
            }
            if (r->keep_largest || r->min_area_px > 0) {
                cv::Mat drop;
                small_components(m, r->min_area_px, r->keep_largest, drop);
                L.setTo(VP_SEG_UNSET, drop);
            }
        }
        if (clean->min_area_px > 1) {
            Boxes b = label_boxes(lab, w, h);
            for (size_t s = 0; s < b.ids.size(); s++) {
                cv::Rect rr = box_rect(b, (int)s, 0, w, h);
                cv::Mat sub = L(rr);
                cv::Mat m = sub == b.ids[s], drop;
                small_components(m, clean->min_area_px, 0, drop);
                sub.setTo(VP_SEG_UNSET, drop);
            }
        }
        vp_status st = vp_seg_fill_unset(lab, w, h);
        if (st) return st;
        return VP_OK;
    });
}

} // extern "C"

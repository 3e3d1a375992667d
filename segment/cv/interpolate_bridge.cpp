// Shape-based interpolation between keyframes behind vp_seg_interpolate (segment/vp_seg2d.h),
// on OpenCV's distance transforms: linearly interpolated signed distances (S. P. Raya & J. K.
// Udupa, "Shape-based interpolation of multidimensional objects", IEEE TMI 9(1), 1990; G. J.
// Grevera & J. K. Udupa, IEEE TMI 15(6), 1996), either of nested boundaries (the regions
// enclosed by the outer skin, the outer skull, the inner skull, ...: shells keep their
// thickness) or of each tissue's mask.
#include "vp_seg2d.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "vp_bridge_guard.hpp"

namespace {

// Signed distances are clamped to +-kClamp pixels: beyond that a region's shape no longer
// matters, and an all-background keyframe must not outweigh every tissue by the image size.
constexpr float kClamp = 64.f;

// Signed distance of a binary mask (0/255): negative inside, positive outside (pixels).
void signed_distance(const cv::Mat &mask, cv::Mat &sdf)
{
    cv::Mat din, dout;
    cv::distanceTransform(mask, din, cv::DIST_L2, cv::DIST_MASK_5);
    cv::distanceTransform(~mask, dout, cv::DIST_L2, cv::DIST_MASK_5);
    sdf = dout - din;
    cv::min(sdf, kClamp, sdf);
    cv::max(sdf, -kClamp, sdf);
}

// A region missing from one keyframe is taken there as a point at the centroid of its shape in
// the other keyframe, so that it shrinks towards that point between the two.
void point_distance(const cv::Mat &other, cv::Mat &sdf)
{
    cv::Moments mo = cv::moments(other, true);
    double cx = mo.m10 / mo.m00, cy = mo.m01 / mo.m00;
    sdf.create(other.size(), CV_32F);
    for (int y = 0; y < sdf.rows; y++) {
        float *p = sdf.ptr<float>(y);
        for (int x = 0; x < sdf.cols; x++)
            p[x] = std::min(kClamp, (float)std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy)) + 1.f);
    }
}

// Signed distances of a region in both keyframes (the point of the other where it is absent).
void region_distances(const cv::Mat &ma, const cv::Mat &mb, cv::Mat &sa, cv::Mat &sb)
{
    bool ina = cv::countNonZero(ma) > 0, inb = cv::countNonZero(mb) > 0;
    if (ina) signed_distance(ma, sa);
    else point_distance(mb, sa);
    if (inb) signed_distance(mb, sb);
    else point_distance(ma, sb);
}

// The ids present in either keyframe, ascending.
std::vector<uint16_t> ids_present(const uint16_t *a, const uint16_t *b, size_t n)
{
    std::vector<uint8_t> seen(65536, 0);
    for (size_t i = 0; i < n; i++) seen[a[i]] = seen[b[i]] = 1;
    std::vector<uint16_t> ids;
    for (int v = 0; v < 65536; v++)
        if (seen[v]) ids.push_back((uint16_t)v);
    return ids;
}

// Each tissue's own mask; each pixel takes the tissue of least distance.
void per_tissue(const cv::Mat &A, const cv::Mat &B, const std::vector<uint16_t> &ids, int n_between, uint16_t **out)
{
    const int w = A.cols, h = A.rows;
    std::vector<cv::Mat> best(n_between);
    for (int i = 0; i < n_between; i++) {
        best[i] = cv::Mat(h, w, CV_32F, cv::Scalar(1e30f));
        std::fill(out[i], out[i] + (size_t)w * h, ids.empty() ? 0 : ids[0]);
    }
    cv::Mat sa, sb, s;
    for (uint16_t id : ids) {
        region_distances(A == id, B == id, sa, sb);
        for (int i = 0; i < n_between; i++) {
            double t = (double)(i + 1) / (n_between + 1);
            cv::addWeighted(sa, 1.0 - t, sb, t, 0.0, s);
            cv::Mat win = s < best[i];
            s.copyTo(best[i], win);
            cv::Mat O(h, w, CV_16U, out[i]);
            O.setTo(id, win);
        }
    }
}

// The tissues (not 0) from the outside in: by the 10th percentile of the distance of their
// pixels to the body's surface (the border of the non-zero pixels) in both keyframes, which is
// the depth where a layer begins (skin 1 px, fat 5, skull 10, CSF 16, grey matter 21 and white
// matter 26 on a 1 mm Colin27 section), whatever lies deeper within it (the ventricles' CSF).
std::vector<uint16_t> outside_in(const cv::Mat &A, const cv::Mat &B, const std::vector<uint16_t> &ids)
{
    std::vector<int> slot(65536, -1);
    std::vector<std::vector<float>> depth;
    std::vector<uint16_t> order;
    for (uint16_t id : ids)
        if (id) slot[id] = (int)order.size(), order.push_back(id), depth.emplace_back();
    for (const cv::Mat *L : {&A, &B}) {
        cv::Mat body = *L != 0, d;
        cv::distanceTransform(body, d, cv::DIST_L2, cv::DIST_MASK_5);
        for (int y = 0; y < L->rows; y++) {
            const uint16_t *l = L->ptr<uint16_t>(y);
            const float *dp = d.ptr<float>(y);
            for (int x = 0; x < L->cols; x++)
                if (l[x]) depth[slot[l[x]]].push_back(dp[x]);
        }
    }
    std::vector<float> p10(order.size());
    for (size_t k = 0; k < order.size(); k++) {
        std::vector<float> &v = depth[k];
        size_t q = v.size() / 10;
        std::nth_element(v.begin(), v.begin() + q, v.end());
        p10[k] = v[q];
    }
    std::vector<size_t> idx(order.size());
    for (size_t k = 0; k < idx.size(); k++) idx[k] = k;
    std::stable_sort(idx.begin(), idx.end(), [&](size_t x, size_t y) { return p10[x] < p10[y]; });
    std::vector<uint16_t> sorted;
    for (size_t k : idx) sorted.push_back(order[k]);
    return sorted;
}

// Nested boundaries: boundary j encloses the tissues order[j..]; a pixel takes the innermost
// tissue whose boundary encloses it. The distances of nested regions are ordered (a region
// inside another is at least as far from every point), linear interpolation keeps that order,
// and the running maximum keeps it where a region missing from a keyframe became a point.
void nested(const cv::Mat &A, const cv::Mat &B, const std::vector<uint16_t> &ids, int n_between, uint16_t **out)
{
    const int w = A.cols, h = A.rows;
    std::vector<uint16_t> order = outside_in(A, B, ids);
    std::vector<int> rank(65536, -1);
    for (size_t j = 0; j < order.size(); j++) rank[order[j]] = (int)j;
    cv::Mat RA(h, w, CV_32S), RB(h, w, CV_32S);
    for (int y = 0; y < h; y++) {
        const uint16_t *a = A.ptr<uint16_t>(y), *b = B.ptr<uint16_t>(y);
        int *ra = RA.ptr<int>(y), *rb = RB.ptr<int>(y);
        for (int x = 0; x < w; x++) ra[x] = rank[a[x]], rb[x] = rank[b[x]];
    }
    std::vector<cv::Mat> run(n_between);
    for (int i = 0; i < n_between; i++) {
        run[i] = cv::Mat(h, w, CV_32F, cv::Scalar(-1e30f));
        std::fill(out[i], out[i] + (size_t)w * h, 0);
    }
    cv::Mat sa, sb, s;
    for (size_t j = 0; j < order.size(); j++) {
        region_distances(RA >= (int)j, RB >= (int)j, sa, sb);
        for (int i = 0; i < n_between; i++) {
            double t = (double)(i + 1) / (n_between + 1);
            cv::addWeighted(sa, 1.0 - t, sb, t, 0.0, s);
            cv::max(run[i], s, run[i]);
            cv::Mat O(h, w, CV_16U, out[i]);
            O.setTo(order[j], run[i] < 0);
        }
    }
}

} // namespace

extern "C" vp_status vp_seg_interpolate(const uint16_t *a, const uint16_t *b, int w, int h, int n_between,
                                        vp_seg_interp method, uint16_t **out)
{
    if (n_between <= 0) return VP_OK;
    return vp_bridge_guard("interpolation", VP_ERR_INTERNAL, [&]() -> vp_status {
        cv::Mat A(h, w, CV_16U, (void *)a), B(h, w, CV_16U, (void *)b);
        std::vector<uint16_t> ids = ids_present(a, b, (size_t)w * h);
        if (method == VP_SEG_INTERP_PER_TISSUE) per_tissue(A, B, ids, n_between, out);
        else nested(A, B, ids, n_between, out);
        return VP_OK;
    });
}

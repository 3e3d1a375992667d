// Phase correlation behind segment/vp_register.h (C. D. Kuglin & D. C. Hines 1975), on OpenCV's
// DFT: the translation of one slice's grey image against another, with the significance of its
// peak. Not cv::phaseCorrelate: on frames of odd size it reports half a pixel for identical
// images, and its 5 x 5 centroid puts a 1-pixel shift at 1.4-1.9 pixels on a real section. And
// the body's centroid in a frame (its contrast against the border's colour), for small sections.
#include "vp_register.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "vp_bridge_guard.hpp"

namespace {

// The width of the correlation peak (pixels): the normalised cross-power spectrum is weighed by
// a Gaussian low-pass of this sigma, which keeps the noise and texture of the photographs (all
// frequencies count alike in phase correlation) from splitting the peak.
constexpr double kPeakSigma = 1.5;
// The peak's neighbourhood left out of its noise estimate (pixels either side).
constexpr int kPeakRadius = 5;

// Hann-windowed, mean-free copy of a w x h float image, zero-padded to M x N.
cv::Mat windowed(const float *p, int w, int h, const cv::Mat &win, int M, int N)
{
    cv::Mat a(h, w, CV_32F, const_cast<float *>(p)), out = cv::Mat::zeros(M, N, CV_32F);
    // Without its (window-weighted) mean, the flat background (gel) does not leave the window's
    // own shape in both images, which would pull the peak to zero shift.
    double mean = cv::sum(a.mul(win))[0] / cv::sum(win)[0];
    cv::Mat roi = out(cv::Rect(0, 0, w, h));
    cv::multiply(a - mean, win, roi);
    return out;
}

// Sub-pixel offset of a peak from three samples (a Gaussian through them, i.e. a parabola
// through their logarithms; a plain parabola where a sample is not positive).
double peak_offset(double l, double c, double r)
{
    if (l > 0 && c > 0 && r > 0) l = std::log(l), c = std::log(c), r = std::log(r);
    double den = l - 2 * c + r;
    if (!(den < 0)) return 0;
    double d = 0.5 * (l - r) / den;
    return d < -0.5 ? -0.5 : d > 0.5 ? 0.5 : d;
}

} // namespace

extern "C" vp_status vp_seg_phase_shift(const float *ref, const float *img, int w, int h, double *dx, double *dy,
                                        double *significance)
{
    return vp_bridge_guard("registration", VP_ERR_INTERNAL, [&]() -> vp_status {
        if (w < 2 * kPeakRadius + 3 || h < 2 * kPeakRadius + 3)
            return vp_error_set(VP_ERR_ARG, "registration: a %d x %d frame is too small to register", w, h);
        const int M = cv::getOptimalDFTSize(h), N = cv::getOptimalDFTSize(w);
        cv::Mat win;
        cv::createHanningWindow(win, cv::Size(w, h), CV_32F);
        cv::Mat A, B;
        cv::dft(windowed(ref, w, h, win, M, N), A, cv::DFT_COMPLEX_OUTPUT);
        cv::dft(windowed(img, w, h, win, M, N), B, cv::DFT_COMPLEX_OUTPUT);
        // img = ref moved by d: B conj(A) = |.| exp(-2 pi i f.d), whose inverse peaks at +d.
        const double s2 = 2.0 * M_PI * M_PI * kPeakSigma * kPeakSigma;
        for (int v = 0; v < M; v++) {
            const double fv = (v <= M / 2 ? v : v - M) / (double)M;
            cv::Vec2f *a = A.ptr<cv::Vec2f>(v);
            const cv::Vec2f *b = B.ptr<cv::Vec2f>(v);
            for (int u = 0; u < N; u++) {
                const double fu = (u <= N / 2 ? u : u - N) / (double)N;
                const double re = (double)b[u][0] * a[u][0] + (double)b[u][1] * a[u][1];
                const double im = (double)b[u][1] * a[u][0] - (double)b[u][0] * a[u][1];
                const double mag = std::sqrt(re * re + im * im);
                const double g = mag > 1e-20 ? std::exp(-s2 * (fu * fu + fv * fv)) / mag : 0.0;
                a[u] = cv::Vec2f((float)(re * g), (float)(im * g));
            }
        }
        cv::Mat C;
        cv::idft(A, C, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
        cv::Point pk;
        double top;
        cv::minMaxLoc(C, nullptr, &top, nullptr, &pk);
        auto at = [&](int y, int x) { return (double)C.at<float>((y + M) % M, (x + N) % N); };
        double ox = peak_offset(at(pk.y, pk.x - 1), top, at(pk.y, pk.x + 1));
        double oy = peak_offset(at(pk.y - 1, pk.x), top, at(pk.y + 1, pk.x));
        *dx = (pk.x > N / 2 ? pk.x - N : pk.x) + ox;
        *dy = (pk.y > M / 2 ? pk.y - M : pk.y) + oy;
        // The peak against the noise of the rest of the surface (peak-to-sidelobe ratio).
        double s = 0, ss = 0;
        long n = 0;
        for (int y = 0; y < M; y++) {
            const float *c = C.ptr<float>(y);
            int ry = std::abs(y - pk.y);
            ry = std::min(ry, M - ry);
            for (int x = 0; x < N; x++) {
                int rx = std::abs(x - pk.x);
                rx = std::min(rx, N - rx);
                if (rx <= kPeakRadius && ry <= kPeakRadius) continue;
                s += c[x], ss += (double)c[x] * c[x], n++;
            }
        }
        const double mean = s / n, sd = std::sqrt(std::max(ss / n - mean * mean, 1e-30));
        if (significance) *significance = (top - mean) / sd;
        return VP_OK;
    });
}

extern "C" vp_status vp_seg_body_centroid(const uint8_t *rgb, int w, int h, double *area, double *cx, double *cy)
{
    return vp_bridge_guard("registration", VP_ERR_INTERNAL, [&]() -> vp_status {
        *area = *cx = *cy = 0;
        if (w < 3 || h < 3) return vp_error_set(VP_ERR_ARG, "registration: a %d x %d frame is too small", w, h);
        cv::Mat in(h, w, CV_8UC3, const_cast<uint8_t *>(rgb)), sm;
        // The 5 x 5 mean takes the per-pixel noise (and most of the texture) out of the contrast.
        cv::blur(in, sm, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REPLICATE);
        std::vector<cv::Vec3b> border;
        for (int x = 0; x < w; x++) {
            border.push_back(sm.at<cv::Vec3b>(0, x));
            border.push_back(sm.at<cv::Vec3b>(h - 1, x));
        }
        for (int y = 1; y < h - 1; y++) {
            border.push_back(sm.at<cv::Vec3b>(y, 0));
            border.push_back(sm.at<cv::Vec3b>(y, w - 1));
        }
        // The background: the border's median colour, channel by channel (a body that touches the
        // border on less than half of it does not move it).
        double bg[3];
        std::vector<uint8_t> ch(border.size());
        for (int c = 0; c < 3; c++) {
            for (size_t i = 0; i < border.size(); i++) ch[i] = border[i][c];
            std::nth_element(ch.begin(), ch.begin() + ch.size() / 2, ch.end());
            bg[c] = ch[ch.size() / 2];
        }
        auto dist = [&](const cv::Vec3b &v) {
            double a = v[0] - bg[0], b = v[1] - bg[1], c = v[2] - bg[2];
            return std::sqrt(a * a + b * b + c * c);
        };
        std::vector<double> bd(border.size());
        for (size_t i = 0; i < border.size(); i++) bd[i] = dist(border[i]);
        std::nth_element(bd.begin(), bd.begin() + bd.size() / 2, bd.end());
        const double thr = std::max(VP_REGISTER_BODY_CONTRAST, 4 * bd[bd.size() / 2]);
        double n = 0, sx = 0, sy = 0;
        for (int y = 0; y < h; y++) {
            const cv::Vec3b *r = sm.ptr<cv::Vec3b>(y);
            for (int x = 0; x < w; x++)
                if (dist(r[x]) > thr) n++, sx += x, sy += y;
        }
        if (n > 0) *area = n, *cx = sx / n, *cy = sy / n;
        return VP_OK;
    });
}

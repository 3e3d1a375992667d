// OpenCV phase correlation behind segment/vp_register.h (Kuglin & Hines 1975): the translation
// of one slice's grey image against the previous one, Hann-windowed against edge effects.
#include "vp_register.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

extern "C" vp_status vp_seg_phase_shift(const float *ref, const float *img, int w, int h, double *dx, double *dy,
                                        double *response)
{
    try {
        cv::Mat a0(h, w, CV_32F, const_cast<float *>(ref)), b0(h, w, CV_32F, const_cast<float *>(img)), a, b;
        // The photographs' noise and texture differ from slice to slice; phase correlation
        // weighs all frequencies alike, so they are smoothed away first.
        cv::GaussianBlur(a0, a, cv::Size(0, 0), 2.0);
        cv::GaussianBlur(b0, b, cv::Size(0, 0), 2.0);
        cv::Mat win;
        cv::createHanningWindow(win, a.size(), CV_32F);
        // Without its (window-weighted) mean, the flat background (gel) does not leave the window's
        // own shape in both images, which would pull the peak to zero shift.
        double ws = cv::sum(win)[0];
        a -= cv::sum(a.mul(win))[0] / ws;
        b -= cv::sum(b.mul(win))[0] / ws;
        double r = 0;
        cv::Point2d p = cv::phaseCorrelate(a, b, win, &r);
        *dx = p.x, *dy = p.y;
        if (response) *response = r;
    } catch (const cv::Exception &e) {
        return vp_error_set(VP_ERR_INTERNAL, "registration: %s", e.what());
    }
    return VP_OK;
}

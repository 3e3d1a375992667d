// Per-tissue Gaussian colour-texture classifier (quadratic discriminant analysis; Hastie,
// Tibshirani & Friedman, The Elements of Statistical Learning, 2nd ed., section 4.3) behind
// segment/vp_classifier.h. OpenCV supplies the CIELAB conversion and the local filters.
#include "vp_classifier.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "vp_log.h"
#include "vp_seg2d.h"

namespace {
constexpr int NF = VP_CLASSIFIER_FEATURES;

struct ClassModel {
    uint16_t id;
    int64_t n = 0;
    double sum[NF] = {};
    double sxx[NF][NF] = {};
    // Fitted: mean, inverse Cholesky factor (lower triangle, row-major), 0.5*log det.
    float mu[NF];
    float li[NF][NF];
    float half_logdet;
    float threshold = 0.f;
};

// The 10 feature planes: L,a,b; 3x3 mean L,a,b; 5x5 std of L; context mean L,a,b over ctx x ctx
// (all CV_32F).
void features(const vp_image *img, int ctx, cv::Mat f[NF])
{
    cv::Mat rgb(img->h, img->w, CV_8UC3, img->data), lab, mean;
    cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);
    cv::Mat labf;
    lab.convertTo(labf, CV_32F);
    cv::blur(labf, mean, cv::Size(3, 3), cv::Point(-1, -1), cv::BORDER_REFLECT);
    cv::Mat ch[3], mch[3];
    cv::split(labf, ch);
    cv::split(mean, mch);
    cv::Mat m5, sq5;
    cv::blur(ch[0], m5, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REFLECT);
    cv::blur(ch[0].mul(ch[0]), sq5, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REFLECT);
    cv::Mat var = sq5 - m5.mul(m5);
    cv::max(var, 0.0, var);
    cv::sqrt(var, f[6]);
    for (int i = 0; i < 3; i++) f[i] = ch[i], f[3 + i] = mch[i];
    if (ctx) {
        cv::Mat cmean, cch[3];
        cv::blur(labf, cmean, cv::Size(ctx, ctx), cv::Point(-1, -1), cv::BORDER_REFLECT);
        cv::split(cmean, cch);
        for (int i = 0; i < 3; i++) f[7 + i] = cch[i];
    }
}
} // namespace

struct vp_classifier {
    std::vector<ClassModel> cls;
    int slot[65536];
    int ctx = 0; // context window (px), 0: off
    int nf = 7;  // features in use: 7, or 10 with the context window
    bool trained = false;
};

extern "C" {

vp_status vp_classifier_new(vp_classifier **c)
{
    *c = new (std::nothrow) vp_classifier();
    if (!*c) return vp_error_set(VP_ERR_MEM, "classifier: out of memory");
    for (int &s : (*c)->slot) s = -1;
    return VP_OK;
}

void vp_classifier_free(vp_classifier *c) { delete c; }

vp_status vp_classifier_add(vp_classifier *c, const vp_image *rgb, const uint16_t *labels, const char *what)
{
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_FORMAT, "%s: the classifier needs an 8-bit colour image (got %d channel(s), %d bits)",
                            what, rgb->channels, rgb->bits);
    try {
        cv::Mat f[NF];
        features(rgb, c->ctx, f);
        const size_t n = (size_t)rgb->w * rgb->h;
        const int nf = c->nf;
        std::vector<const float *> fp(nf);
        for (int k = 0; k < nf; k++) fp[k] = f[k].ptr<float>(0);
        for (size_t i = 0; i < n; i++) {
            uint16_t id = labels[i];
            if (id == VP_SEG_UNSET) continue;
            int s = c->slot[id];
            if (s < 0) {
                if ((int)c->cls.size() >= VP_CLASSIFIER_MAX_CLASSES)
                    return vp_error_set(VP_ERR_ARG, "%s: more than %d tissues to train", what, VP_CLASSIFIER_MAX_CLASSES);
                s = c->slot[id] = (int)c->cls.size();
                c->cls.emplace_back();
                c->cls.back().id = id;
            }
            ClassModel &m = c->cls[s];
            double x[NF];
            for (int k = 0; k < nf; k++) x[k] = fp[k][i];
            m.n++;
            for (int a = 0; a < nf; a++) {
                m.sum[a] += x[a];
                for (int b = 0; b <= a; b++) m.sxx[a][b] += x[a] * x[b];
            }
        }
    } catch (const cv::Exception &e) {
        return vp_error_set(VP_ERR_INTERNAL, "%s: %s", what, e.what());
    }
    c->trained = false;
    return VP_OK;
}

vp_status vp_classifier_train(vp_classifier *c)
{
    // A tissue with too few annotated pixels cannot be modelled: it is left out, with a warning.
    std::vector<ClassModel> kept;
    for (const ClassModel &m : c->cls) {
        if (m.n >= 20) kept.push_back(m);
        else vp_log_warn("classifier: tissue %u has only %lld annotated pixels (need 20): not trained", m.id, (long long)m.n);
    }
    c->cls.swap(kept);
    for (int &s : c->slot) s = -1;
    for (size_t k = 0; k < c->cls.size(); k++) c->slot[c->cls[k].id] = (int)k;
    if (c->cls.empty()) return vp_error_set(VP_ERR_ARG, "classifier: no annotated pixels to train on");
    const int nf = c->nf;
    for (ClassModel &m : c->cls) {
        double mu[NF], cov[NF][NF];
        for (int a = 0; a < nf; a++) mu[a] = m.sum[a] / m.n;
        for (int a = 0; a < nf; a++)
            for (int b = 0; b <= a; b++) cov[a][b] = cov[b][a] = m.sxx[a][b] / m.n - mu[a] * mu[b];
        // A floor on the variances: a perfectly uniform synthetic tissue must not give a
        // singular covariance, and 8-bit quantisation alone is worth ~1/12 per channel.
        for (int a = 0; a < nf; a++) cov[a][a] += 1.0;
        // Cholesky cov = L L^T, then invert L (lower triangular).
        double L[NF][NF] = {}, Li[NF][NF] = {};
        for (int i = 0; i < nf; i++)
            for (int j = 0; j <= i; j++) {
                double s = cov[i][j];
                for (int k = 0; k < j; k++) s -= L[i][k] * L[j][k];
                if (i == j) {
                    if (s <= 0) return vp_error_set(VP_ERR_NUMERIC, "classifier: tissue %u: singular covariance", m.id);
                    L[i][i] = std::sqrt(s);
                } else {
                    L[i][j] = s / L[j][j];
                }
            }
        double logdet = 0;
        for (int i = 0; i < nf; i++) {
            logdet += 2 * std::log(L[i][i]);
            Li[i][i] = 1.0 / L[i][i];
            for (int j = 0; j < i; j++) {
                double s = 0;
                for (int k = j; k < i; k++) s -= L[i][k] * Li[k][j];
                Li[i][j] = s / L[i][i];
            }
        }
        for (int a = 0; a < nf; a++) {
            m.mu[a] = (float)mu[a];
            for (int b = 0; b < nf; b++) m.li[a][b] = (float)Li[a][b];
        }
        m.half_logdet = (float)(0.5 * logdet);
    }
    c->trained = true;
    return VP_OK;
}

vp_status vp_classifier_set_context(vp_classifier *c, int px)
{
    if (px != 0 && (px < 3 || px > 255))
        return vp_error_set(VP_ERR_ARG, "classifier: context window %d px not in 3..255", px);
    c->ctx = px ? px | 1 : 0;
    c->nf = px ? NF : NF - 3;
    c->trained = false;
    c->cls.clear();
    for (int &s : c->slot) s = -1;
    return VP_OK;
}

int vp_classifier_n_classes(const vp_classifier *c) { return (int)c->cls.size(); }
uint16_t vp_classifier_class_id(const vp_classifier *c, int k) { return c->cls[k].id; }
int64_t vp_classifier_class_pixels(const vp_classifier *c, int k) { return c->cls[k].n; }

vp_status vp_classifier_set_threshold(vp_classifier *c, uint16_t id, double p)
{
    if (!(p >= 0 && p <= 1)) return vp_error_set(VP_ERR_ARG, "classifier: threshold %g of tissue %u is not in [0, 1]", p, id);
    if (c->slot[id] < 0) return vp_error_set(VP_ERR_ARG, "classifier: tissue %u has no training pixels", id);
    c->cls[c->slot[id]].threshold = (float)p;
    return VP_OK;
}

vp_status vp_classifier_apply(const vp_classifier *c, const vp_image *rgb, const uint8_t *mask, uint16_t *out)
{
    if (!c->trained) return vp_error_set(VP_ERR_ARG, "classifier: not trained");
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_FORMAT, "classifier: needs an 8-bit colour image (got %d channel(s), %d bits)",
                            rgb->channels, rgb->bits);
    const int K = (int)c->cls.size(), w = rgb->w, h = rgb->h, nf = c->nf;
    try {
        cv::Mat f[NF];
        features(rgb, c->ctx, f);
        std::vector<int> idx(w);
        std::vector<float> x((size_t)nf * w), score((size_t)K * w), d((size_t)nf * w), yb(w);
        for (int y = 0; y < h; y++) {
            uint16_t *o = out + (size_t)y * w;
            const uint8_t *mk = mask ? mask + (size_t)y * w : nullptr;
            int n = 0;
            for (int i = 0; i < w; i++) {
                if (mk && !mk[i]) {
                    o[i] = 0;
                    continue;
                }
                idx[n++] = i;
            }
            if (!n) continue;
            for (int k = 0; k < nf; k++) {
                const float *src = f[k].ptr<float>(y);
                float *dst = &x[(size_t)k * w];
                for (int j = 0; j < n; j++) dst[j] = src[idx[j]];
            }
            // Score of class k: 0.5 |Li (x - mu)|^2 + 0.5 log det (the negative log-likelihood).
            for (int k = 0; k < K; k++) {
                const ClassModel &m = c->cls[k];
                float *sc = &score[(size_t)k * w];
                for (int j = 0; j < n; j++) sc[j] = 0.f;
                for (int a = 0; a < nf; a++) {
                    float *da = &d[(size_t)a * w];
                    const float *xa = &x[(size_t)a * w];
                    for (int j = 0; j < n; j++) da[j] = xa[j] - m.mu[a];
                }
                for (int a = 0; a < nf; a++) {
                    // y_a = sum_b Li[a][b] d_b, accumulated plane by plane so the loops vectorise.
                    float *ya = yb.data();
                    for (int j = 0; j < n; j++) ya[j] = 0.f;
                    for (int b = 0; b <= a; b++) {
                        const float l = m.li[a][b], *db = &d[(size_t)b * w];
                        for (int j = 0; j < n; j++) ya[j] += l * db[j];
                    }
                    for (int j = 0; j < n; j++) sc[j] += ya[j] * ya[j];
                }
                for (int j = 0; j < n; j++) sc[j] = 0.5f * sc[j] + m.half_logdet;
            }
            for (int j = 0; j < n; j++) {
                int best = 0;
                float sb = score[j];
                for (int k = 1; k < K; k++)
                    if (score[(size_t)k * w + j] < sb) sb = score[(size_t)k * w + j], best = k;
                float thr = c->cls[best].threshold;
                uint16_t lab = c->cls[best].id;
                if (thr > 0.f) {
                    float z = 0.f;
                    for (int k = 0; k < K; k++) z += std::exp(sb - score[(size_t)k * w + j]);
                    if (1.f / z < thr) lab = VP_SEG_UNSET;
                }
                o[idx[j]] = lab;
            }
        }
    } catch (const cv::Exception &e) {
        return vp_error_set(VP_ERR_INTERNAL, "classifier: %s", e.what());
    }
    return VP_OK;
}

} // extern "C"

// Per-tissue Gaussian-mixture colour-texture classifier (quadratic discriminant analysis with two
// Gaussians per tissue; Hastie, Tibshirani & Friedman, The Elements of Statistical Learning, 2nd
// ed., sections 4.3 and 6.8) behind segment/vp_classifier.h. OpenCV supplies the CIELAB conversion.
#include "vp_classifier.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "vp_bridge_guard.hpp"
#include "vp_log.h"
#include "vp_seg2d.h"

namespace {
constexpr int NF = VP_CLASSIFIER_FEATURES;

// Sums of one set of training pixels.
struct Acc {
    int64_t n = 0;
    double sum[NF] = {};
    double sxx[NF][NF] = {};
    void add(const double *x, int nf)
    {
        n++;
        for (int a = 0; a < nf; a++) {
            sum[a] += x[a];
            for (int b = 0; b <= a; b++) sxx[a][b] += x[a] * x[b];
        }
    }
};

// A tissue's look, as two Gaussians (a mixture): its own colour and texture (the window
// features over its own pixels only, from all its annotated pixels), and its look next to other
// tissues (the plain features of its pixels whose 5 x 5 window holds another tissue, which mix
// in the neighbours). A thin layer (skin) is almost all boundary in the training slices; the
// first part still knows it where a slice cuts it obliquely and it shows its own colour over a
// wide band.
// The depth prior's bins: the distance to the body's surface (mm), upper edges; the last bin
// is open.
constexpr int kDepthBins = 19;
constexpr float kDepthEdge[kDepthBins - 1] = {1, 2, 3, 4, 5, 6, 7, 8, 10, 12, 14, 17, 20, 25, 30, 40, 50, 70};
// The share of a tissue's depth prior spread over all bins: a depth not seen in training
// costs at most -log(0.05 / 19) = 6 nats, so that colour still decides where it is clear.
constexpr double kDepthFloor = 0.05;

struct ClassModel {
    uint16_t id;
    Acc part[2];
    int64_t n = 0;
    float threshold = 0.f;
    int64_t depth_n[kDepthBins] = {};
    float depth_cost[kDepthBins] = {}; // -log P(depth bin | tissue)
};

// One fitted Gaussian: mean, inverse Cholesky factor (lower triangle), 0.5*log det; cls is the
// index of its tissue.
struct Gauss {
    int cls;
    float mu[NF];
    float li[NF][NF];
    float limu[NF]; // Li mu
    float half_logdet;
};

// Fewer boundary pixels than this get no Gaussian of their own.
constexpr int64_t kMinPart = 50;

// The features of a frame, row by row. CIELAB comes from OpenCV (its 8-bit conversion, a
// look-up table); the 3 x 3 means and the 5 x 5 lightness deviation are box sums in integers
// over the rows of one output row, computed only over the span that is classified, so no
// full-frame float planes are made (they cost more in memory traffic and page faults than the
// arithmetic). The context means (optional) are a float box filter of the whole frame.
struct Features {
    int w = 0, h = 0, ctx = 0;
    bool has_depth = false;
    cv::Mat lab;            // CV_8UC3
    cv::Mat cmean;          // CV_32FC3, context means (ctx > 0)
    cv::Mat depth;          // CV_8U, the depth bin of every pixel (has_depth)
    std::vector<int> xi;    // reflected column of x - 2, for x in [0, w + 4)
    std::vector<int> yi;    // reflected row of y - 2, for y in [0, h + 4)
    std::vector<int> s3;    // 3-row sums of L, a, b (interleaved), padded columns
    std::vector<int> s5, q5; // 5-row sums of L and L^2, padded columns

    // Converts the frame to CIELAB where features will be asked for: the box around the pixels
    // where `want` is not `skip` (all when `want` is NULL) plus the 2 pixels the windows reach;
    // with a body mask and its pixel size (mm, > 0) the depth bins too.
    template <typename T> void load(const vp_image *img, int ctx_px, const uint8_t *body, double mm_per_px,
                                    const T *want, T skip)
    {
        w = img->w, h = img->h, ctx = ctx_px;
        has_depth = body && mm_per_px > 0;
        if (has_depth) depth_bins(body, mm_per_px);
        xi.resize((size_t)w + 4), yi.resize((size_t)h + 4);
        for (int x = 0; x < w + 4; x++) xi[x] = cv::borderInterpolate(x - 2, w, cv::BORDER_REFLECT);
        for (int y = 0; y < h + 4; y++) yi[y] = cv::borderInterpolate(y - 2, h, cv::BORDER_REFLECT);
        s3.resize(3 * ((size_t)w + 4)), s5.resize((size_t)w + 4), q5.resize((size_t)w + 4);
        cv::Mat rgb(h, w, CV_8UC3, img->data);
        lab.create(h, w, CV_8UC3);
        int bx0 = w, bx1 = -1, by0 = h, by1 = -1;
        for (int y = 0; want && y < h; y++) {
            const T *r = want + (size_t)y * w;
            int a = 0, b = w - 1;
            while (a < w && r[a] == skip) a++;
            if (a == w) continue;
            while (r[b] == skip) b--;
            bx0 = std::min(bx0, a), bx1 = std::max(bx1, b), by0 = std::min(by0, y), by1 = y;
        }
        if (!want) bx0 = 0, bx1 = w - 1, by0 = 0, by1 = h - 1;
        if (bx1 >= 0) {
            bx0 = std::max(0, bx0 - 2), by0 = std::max(0, by0 - 2);
            bx1 = std::min(w - 1, bx1 + 2), by1 = std::min(h - 1, by1 + 2);
            cv::Rect r(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
            cv::Mat dst = lab(r);
            cv::cvtColor(rgb(r), dst, cv::COLOR_RGB2Lab);
        }
        if (ctx) {
            cv::Mat full;
            cv::cvtColor(rgb, full, cv::COLOR_RGB2Lab);
            cv::boxFilter(full, cmean, CV_32F, cv::Size(ctx, ctx), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
        }
    }

    // Features of row y, pixels x0..x1-1, into f[k][0 .. x1-x0) (nf planes).
    void row(int y, int x0, int x1, int nf, float *const *f)
    {
        const uint8_t *r[5];
        for (int d = 0; d < 5; d++) r[d] = lab.ptr<uint8_t>(yi[y + d]);
        // column sums over the padded columns x0-2 .. x1+1 (index p = x + 2)
        for (int p = x0; p < x1 + 4; p++) {
            const int c = 3 * xi[p];
            int sl = 0, ql = 0;
            for (int d = 0; d < 5; d++) {
                int v = r[d][c];
                sl += v, ql += v * v;
            }
            s5[p] = sl, q5[p] = ql;
            for (int ch = 0; ch < 3; ch++) s3[3 * p + ch] = r[1][c + ch] + r[2][c + ch] + r[3][c + ch];
        }
        const uint8_t *l0 = r[2];
        for (int x = x0; x < x1; x++) {
            const int j = x - x0, p = x + 2;
            for (int ch = 0; ch < 3; ch++) {
                f[ch][j] = l0[3 * x + ch];
                f[3 + ch][j] = (float)(s3[3 * (p - 1) + ch] + s3[3 * p + ch] + s3[3 * (p + 1) + ch]) * (1.f / 9.f);
            }
            int s = s5[p - 2] + s5[p - 1] + s5[p] + s5[p + 1] + s5[p + 2];
            int q = q5[p - 2] + q5[p - 1] + q5[p] + q5[p + 1] + q5[p + 2];
            int v625 = 25 * q - s * s; // 625 x the variance, exact
            f[6][j] = std::sqrt((float)(v625 > 0 ? v625 : 0)) * (1.f / 25.f);
        }
        if (nf > 7) {
            const float *cm = cmean.ptr<float>(y);
            for (int x = x0; x < x1; x++)
                for (int ch = 0; ch < 3; ch++) f[7 + ch][x - x0] = cm[3 * x + ch];
        }
    }

    // The depth bin of every pixel: its distance to the border of the body mask.
    void depth_bins(const uint8_t *body, double mm_per_px)
    {
        cv::Mat b(h, w, CV_8U, const_cast<uint8_t *>(body)), d;
        cv::distanceTransform(b != 0, d, cv::DIST_L2, cv::DIST_MASK_5);
        depth.create(h, w, CV_8U);
        for (int y = 0; y < h; y++) {
            const float *s = d.ptr<float>(y);
            uint8_t *o = depth.ptr<uint8_t>(y);
            for (int x = 0; x < w; x++)
                o[x] = (uint8_t)(std::upper_bound(kDepthEdge, kDepthEdge + kDepthBins - 1, (float)(s[x] * mm_per_px)) -
                                 kDepthEdge);
        }
    }

    // Features 0..6 of pixel (x, y) of a training slice with the windows restricted to the
    // pixels of its own tissue; returns whether the 5 x 5 window holds another annotated tissue.
    int own(const uint16_t *labels, int x, int y, double *f) const
    {
        const uint16_t id = labels[(size_t)y * w + x];
        double s3[3] = {0, 0, 0}, n3 = 0, s5 = 0, q5 = 0, n5 = 0;
        int edge = 0;
        for (int dy = -2; dy <= 2; dy++) {
            const int yy = y + dy;
            if (yy < 0 || yy >= h) continue;
            const uint16_t *ln = labels + (size_t)yy * w;
            const uint8_t *lr = lab.ptr<uint8_t>(yy);
            for (int dx = -2; dx <= 2; dx++) {
                const int xx = x + dx;
                if (xx < 0 || xx >= w) continue;
                if (ln[xx] != id) {
                    edge |= ln[xx] != VP_SEG_UNSET;
                    continue;
                }
                const double l = lr[3 * xx];
                s5 += l, q5 += l * l, n5++;
                if (dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1)
                    for (int ch = 0; ch < 3; ch++) s3[ch] += lr[3 * xx + ch];
                n3 += dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1;
            }
        }
        const uint8_t *p = lab.ptr<uint8_t>(y) + 3 * x;
        for (int ch = 0; ch < 3; ch++) f[ch] = p[ch], f[3 + ch] = s3[ch] / n3;
        const double var = q5 / n5 - (s5 / n5) * (s5 / n5);
        f[6] = std::sqrt(var > 0 ? var : 0);
        return edge;
    }
};

// Scores of n pixels (features x[a][0..n), readable up to a multiple of 8) under K Gaussians:
// score[k * stride + j] = 0.5 |Li x - Li mu|^2 + 0.5 log det (the negative log-likelihood),
// written up to a multiple of 8 (stride leaves room). Eight pixels at a time in registers (GCC
// vector extensions: two SSE registers by default; on x86-64 a second copy for AVX2/FMA
// processors is chosen at load time), chunks of pixels so the rows stay in the L1 cache.
typedef float v8f __attribute__((vector_size(32), aligned(4)));
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void score_span(const Gauss *g, int K, int nf, const float *const *x, int n, int stride, float *score)
{
    constexpr int CH = 256;
    for (int j0 = 0; j0 < n; j0 += CH) {
        const int nv = (std::min(CH, n - j0) + 7) / 8;
        for (int k = 0; k < K; k++) {
            const Gauss &G = g[k];
            v8f *sc = (v8f *)(score + (size_t)k * stride + j0);
            for (int a = 0; a < nf; a++) {
                const float *li = G.li[a], c = G.limu[a];
                for (int v = 0; v < nv; v++) {
                    v8f y = li[0] * *(const v8f *)(x[0] + j0 + 8 * v) - c;
                    for (int b = 1; b <= a; b++) y += li[b] * *(const v8f *)(x[b] + j0 + 8 * v);
                    sc[v] = a ? sc[v] + y * y : y * y;
                }
            }
            for (int v = 0; v < nv; v++) sc[v] = 0.5f * sc[v] + G.half_logdet;
        }
    }
}

// One Features per thread, kept between frames: same-size frames reuse its buffers.
Features &thread_features()
{
    static thread_local Features tf;
    return tf;
}
// Fits a Gaussian to the pixels of `a`; false when the covariance is singular.
bool fit(const Acc &m, int nf, Gauss &g)
{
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
                if (s <= 0) return false;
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
        g.mu[a] = (float)mu[a];
        for (int b = 0; b < nf; b++) g.li[a][b] = (float)Li[a][b];
    }
    for (int a = 0; a < nf; a++) {
        double t = 0;
        for (int b = 0; b <= a; b++) t += Li[a][b] * mu[b];
        g.limu[a] = (float)t;
    }
    g.half_logdet = (float)(0.5 * logdet);
    return true;
}
} // namespace

struct vp_classifier {
    std::vector<ClassModel> cls;
    std::vector<Gauss> gauss;
    int slot[65536];
    int ctx = 0;         // context window (px), 0: off
    int nf = 7;          // features in use: 7, or 10 with the context window
    double depth_mm = 0; // pixel size of the depth prior (mm), 0: off
    bool trained = false;
};

namespace {
// Adds the depth prior's cost of each Gaussian's tissue to its scores of row y (pixels x0 ..
// x0 + n), when the frame has a body mask.
void add_depth_cost(const vp_classifier *c, const Features &F, int y, int x0, int n, int ws, float *score)
{
    if (!(c->depth_mm > 0) || !F.has_depth) return;
    const uint8_t *b = F.depth.ptr<uint8_t>(y) + x0;
    for (size_t g = 0; g < c->gauss.size(); g++) {
        const float *dc = c->cls[c->gauss[g].cls].depth_cost;
        float *sc = score + g * (size_t)ws;
        for (int j = 0; j < n; j++) sc[j] += dc[b[j]];
    }
}
} // namespace

extern "C" {

vp_status vp_classifier_new(vp_classifier **c)
{
    *c = new (std::nothrow) vp_classifier();
    if (!*c) return vp_error_set(VP_ERR_MEM, "classifier: out of memory");
    for (int &s : (*c)->slot) s = -1;
    return VP_OK;
}

void vp_classifier_free(vp_classifier *c) { delete c; }

vp_status vp_classifier_add(vp_classifier *c, const vp_image *rgb, const uint16_t *labels, const uint8_t *body,
                            const char *what)
{
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_FORMAT, "%s: the classifier needs an 8-bit colour image (got %d channel(s), %d bits)",
                            what, rgb->channels, rgb->bits);
    return vp_bridge_guard(what, VP_ERR_INTERNAL, [&]() -> vp_status {
        Features &F = thread_features();
        if (c->depth_mm > 0 && !body)
            return vp_error_set(VP_ERR_ARG, "%s: the classifier's depth prior needs the body mask", what);
        F.load<uint16_t>(rgb, c->ctx, body, c->depth_mm, labels, VP_SEG_UNSET);
        const int nf = c->nf, w = rgb->w;
        std::vector<float> buf((size_t)nf * w);
        float *fp[NF];
        for (int k = 0; k < nf; k++) fp[k] = &buf[(size_t)k * w];
        for (int y = 0; y < rgb->h; y++) {
            const uint16_t *ly = labels + (size_t)y * w;
            int x0 = 0, x1 = w;
            while (x0 < w && ly[x0] == VP_SEG_UNSET) x0++;
            while (x1 > x0 && ly[x1 - 1] == VP_SEG_UNSET) x1--;
            if (x0 >= x1) continue;
            F.row(y, x0, x1, nf, fp);
            for (int i = x0; i < x1; i++) {
                uint16_t id = ly[i];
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
                for (int k = 0; k < nf; k++) x[k] = fp[k][i - x0];
                // The tissue's own look: the window features over its own pixels only.
                double own[NF];
                int edge = F.own(labels, i, y, own);
                for (int k = 7; k < nf; k++) own[k] = x[k];
                m.part[0].add(own, nf);
                if (edge) m.part[1].add(x, nf);
                if (F.has_depth) m.depth_n[F.depth.at<uint8_t>(y, i)]++;
                m.n++;
            }
        }
        c->trained = false;
        return VP_OK;
    });
}

// vp_classifier_train, which may throw (out of memory).
static vp_status train_models(vp_classifier *c)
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
    c->gauss.clear();
    double total = 0;
    for (const ClassModel &m : c->cls) total += (double)m.n;
    for (size_t k = 0; k < c->cls.size(); k++) {
        const ClassModel &m = c->cls[k];
        // too few boundary pixels for a Gaussian of their own: one for the tissue
        Acc parts[2] = {m.part[0], m.part[1]};
        int np = parts[1].n >= kMinPart ? 2 : 1;
        for (int q = 0; q < np; q++) {
            Gauss gs;
            gs.cls = (int)k;
            if (!fit(parts[q], nf, gs)) return vp_error_set(VP_ERR_NUMERIC, "classifier: tissue %u: singular covariance", m.id);
            // the tissue's prior, its share of the training pixels: a tissue seen on a few hundred
            // pixels (glial matter) does not take its look-alikes' (grey matter) pixels
            gs.half_logdet -= (float)std::log((double)m.n / total);
            c->gauss.push_back(gs);
        }
    }
    for (ClassModel &m : c->cls)
        for (int b = 0; b < kDepthBins; b++)
            m.depth_cost[b] = c->depth_mm > 0 ? (float)-std::log((1 - kDepthFloor) * (double)m.depth_n[b] / (double)m.n +
                                                                   kDepthFloor / kDepthBins)
                                              : 0.f;
    c->trained = true;
    return VP_OK;
}

vp_status vp_classifier_train(vp_classifier *c)
{
    return vp_bridge_guard("classifier", VP_ERR_INTERNAL, [&] { return train_models(c); });
}

vp_status vp_classifier_set_context(vp_classifier *c, int px)
{
    if (px != 0 && (px < 3 || px > 255))
        return vp_error_set(VP_ERR_ARG, "classifier: context window %d px not in 3..255", px);
    c->ctx = px ? px | 1 : 0;
    c->nf = px ? NF : NF - 3;
    c->trained = false;
    c->cls.clear();
    c->gauss.clear();
    for (int &s : c->slot) s = -1;
    return VP_OK;
}

vp_status vp_classifier_set_depth(vp_classifier *c, double mm_per_px)
{
    if (!(mm_per_px >= 0 && mm_per_px < 1e3)) return vp_error_set(VP_ERR_ARG, "classifier: pixel size %g mm", mm_per_px);
    c->depth_mm = mm_per_px;
    c->trained = false;
    c->cls.clear();
    c->gauss.clear();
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
    const int K = (int)c->gauss.size(), w = rgb->w, h = rgb->h, nf = c->nf;
    return vp_bridge_guard("classifier", VP_ERR_INTERNAL, [&]() -> vp_status {
        Features &F = thread_features();
        F.load<uint8_t>(rgb, c->ctx, mask, c->depth_mm, mask, (uint8_t)0);
        const int ws = w + 8; // rows padded for score_span's 8-pixel steps
        std::vector<float> x((size_t)nf * ws, 0.f), score((size_t)K * ws);
        float *xp[NF];
        for (int k = 0; k < nf; k++) xp[k] = &x[(size_t)k * ws];
        for (int y = 0; y < h; y++) {
            uint16_t *o = out + (size_t)y * w;
            const uint8_t *mk = mask ? mask + (size_t)y * w : nullptr;
            // Only the span from the first to the last masked pixel of the row is classified.
            int x0 = 0, x1 = w;
            if (mk) {
                while (x0 < w && !mk[x0]) o[x0++] = 0;
                while (x1 > x0 && !mk[x1 - 1]) o[--x1] = 0;
            }
            const int n = x1 - x0;
            if (n <= 0) continue;
            F.row(y, x0, x1, nf, xp);
            score_span(c->gauss.data(), K, nf, xp, n, ws, score.data());
            add_depth_cost(c, F, y, x0, n, ws, score.data());
            for (int j = 0; j < n; j++) {
                if (mk && !mk[x0 + j]) {
                    o[x0 + j] = 0;
                    continue;
                }
                int best = 0;
                float sb = score[j];
                for (int k = 1; k < K; k++)
                    if (score[(size_t)k * ws + j] < sb) sb = score[(size_t)k * ws + j], best = k;
                const ClassModel &bc = c->cls[c->gauss[best].cls];
                uint16_t lab = bc.id;
                if (bc.threshold > 0.f) {
                    // the tissue's posterior: the likelihood of its Gaussians over all
                    float z = 0.f, mine = 0.f;
                    for (int k = 0; k < K; k++) {
                        float e = std::exp(sb - score[(size_t)k * ws + j]);
                        z += e;
                        if (c->gauss[k].cls == c->gauss[best].cls) mine += e;
                    }
                    if (mine / z < bc.threshold) lab = VP_SEG_UNSET;
                }
                o[x0 + j] = lab;
            }
        }
        return VP_OK;
    });
}

// The distance (pixels, eighths, up to 255) of every pixel to the pixels of `id` in the prior,
// within the tissue's bounding box plus radius (farther: 255).
static void prior_distance(const cv::Mat &P, uint16_t id, double radius, cv::Mat &d8)
{
    cv::Mat in = P == id;
    cv::Rect bb = cv::boundingRect(in);
    const int r = (int)std::ceil(radius) + 1;
    cv::Rect box(std::max(0, bb.x - r), std::max(0, bb.y - r), 0, 0);
    box.width = std::min(P.cols, bb.x + bb.width + r) - box.x;
    box.height = std::min(P.rows, bb.y + bb.height + r) - box.y;
    d8.create(P.size(), CV_8U);
    d8.setTo(255);
    cv::Mat dist;
    cv::distanceTransform(~in(box), dist, cv::DIST_L2, cv::DIST_MASK_5);
    cv::Mat sub = d8(box);
    dist.convertTo(sub, CV_8U, 8.0); // saturates at 255 (32 px)
}

vp_status vp_classifier_apply_prior(const vp_classifier *c, const vp_image *rgb, const uint8_t *mask,
                                    const uint16_t *prior, double radius_px, double cost_per_px, uint16_t *out)
{
    if (!c->trained) return vp_error_set(VP_ERR_ARG, "classifier: not trained");
    if (rgb->channels != 3 || rgb->bits != 8)
        return vp_error_set(VP_ERR_FORMAT, "classifier: needs an 8-bit colour image (got %d channel(s), %d bits)",
                            rgb->channels, rgb->bits);
    if (!(radius_px > 0 && radius_px < 31) || !(cost_per_px >= 0))
        return vp_error_set(VP_ERR_ARG, "classifier: prior radius %g px not in (0, 31)", radius_px);
    const int K = (int)c->gauss.size(), C = (int)c->cls.size(), w = rgb->w, h = rgb->h, nf = c->nf;
    return vp_bridge_guard("classifier", VP_ERR_INTERNAL, [&]() -> vp_status {
        const cv::Mat P(h, w, CV_16U, const_cast<uint16_t *>(prior));
        // the trained tissues of the prior and their distance maps
        std::vector<uint8_t> seen(65536, 0);
        for (size_t i = 0; i < (size_t)w * h; i++) seen[prior[i]] = 1;
        std::vector<int> present;
        std::vector<cv::Mat> dist(C);
        for (int k = 0; k < C; k++)
            if (seen[c->cls[k].id]) present.push_back(k), prior_distance(P, c->cls[k].id, radius_px, dist[k]);
        const int reach = (int)std::lround(8 * radius_px);
        Features &F = thread_features();
        F.load<uint8_t>(rgb, c->ctx, mask, c->depth_mm, mask, (uint8_t)0);
        const int ws = w + 8;
        std::vector<float> x((size_t)nf * ws, 0.f), score((size_t)K * ws), cs(C);
        float *xp[NF];
        for (int k = 0; k < nf; k++) xp[k] = &x[(size_t)k * ws];
        for (int y = 0; y < h; y++) {
            uint16_t *o = out + (size_t)y * w;
            const uint16_t *pr = prior + (size_t)y * w;
            const uint8_t *mk = mask ? mask + (size_t)y * w : nullptr;
            int x0 = 0, x1 = w;
            if (mk) {
                while (x0 < w && !mk[x0]) o[x0++] = 0;
                while (x1 > x0 && !mk[x1 - 1]) o[--x1] = 0;
            }
            const int n = x1 - x0;
            if (n <= 0) continue;
            F.row(y, x0, x1, nf, xp);
            score_span(c->gauss.data(), K, nf, xp, n, ws, score.data());
            add_depth_cost(c, F, y, x0, n, ws, score.data());
            for (int j = 0; j < n; j++) {
                const int xx = x0 + j;
                if (mk && !mk[xx]) {
                    o[xx] = 0;
                    continue;
                }
                // a tissue the classifier does not know keeps the prior's label
                if (c->slot[pr[xx]] < 0) {
                    o[xx] = pr[xx];
                    continue;
                }
                for (int k : present) cs[k] = 1e30f;
                for (int g = 0; g < K; g++) {
                    const int k = c->gauss[g].cls;
                    cs[k] = std::min(cs[k], score[(size_t)g * ws + j]);
                }
                int best = c->slot[pr[xx]];
                float sb = cs[best];
                for (int k : present) {
                    const int d = dist[k].at<uint8_t>(y, xx);
                    if (d > reach) continue;
                    const float v = cs[k] + (float)(cost_per_px * d / 8.0);
                    if (v < sb) sb = v, best = k;
                }
                o[xx] = c->cls[best].id;
            }
        }
        return VP_OK;
    });
}

} // extern "C"

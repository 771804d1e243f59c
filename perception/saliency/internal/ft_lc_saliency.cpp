// FT (Achanta et al. 2009) and LC (Zhai and Shah 2006): both reduce to a
// per-pixel table lookup after one statistic of the whole image (the mean
// Lab colour, the grey-level histogram), so they cost a few passes over the
// image. FTL, FT against local surrounds, costs a box filter and eight
// vectorisable passes per scale.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "perception/saliency/internal/saliency_methods.hpp"

namespace forager::perception::internal {

void FtSaliency::Compute(const cv::Mat& bgr, cv::Mat& out_u8) {
    // I_whc: the 5x5 binomial blur removes noise and fine texture (the paper's
    // high-frequency cut-off); OpenCV's 5-tap kernel for sigma 0 is [1 4 6 4 1]/16.
    int k = params_.ft_blur_kernel_px | 1;
    if (k < 3) {
        bgr.copyTo(blurred_);
    } else {
        cv::GaussianBlur(bgr, blurred_, cv::Size(k, k), 0.0, 0.0, cv::BORDER_REPLICATE);
    }
    // 8-bit Lab: L scaled by 255/100, a and b offset by 128 (OpenCV's tables, fast).
    cv::cvtColor(blurred_, lab_, cv::COLOR_BGR2Lab);
    // I_mu: the mean colour; the mean of the blurred image equals that of the
    // image up to the border.
    const cv::Scalar mu = cv::mean(lab_);
    // Squared distance per channel as tables, in Lab units.
    std::array<float, 256> dl{}, da{}, db{};
    for (int v = 0; v < 256; ++v) {
        const float l = (static_cast<float>(v) - static_cast<float>(mu[0])) * (100.0f / 255.0f);
        const float a = static_cast<float>(v) - static_cast<float>(mu[1]);
        const float b = static_cast<float>(v) - static_cast<float>(mu[2]);
        dl[static_cast<std::size_t>(v)] = l * l;
        da[static_cast<std::size_t>(v)] = a * a;
        db[static_cast<std::size_t>(v)] = b * b;
    }
    map_.create(bgr.size(), CV_32FC1);
    for (int y = 0; y < lab_.rows; ++y) {
        const std::uint8_t* p = lab_.ptr<std::uint8_t>(y);
        float* s = map_.ptr<float>(y);
        for (int x = 0; x < lab_.cols; ++x, p += 3) {
            s[x] = std::sqrt(dl[p[0]] + da[p[1]] + db[p[2]]);
        }
    }
    NormaliseToU8(map_, out_u8);
}

void LcSaliency::Compute(const cv::Mat& bgr, cv::Mat& out_u8) {
    cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
    std::array<double, 256> histogram{};
    for (int y = 0; y < grey_.rows; ++y) {
        const std::uint8_t* g = grey_.ptr<std::uint8_t>(y);
        for (int x = 0; x < grey_.cols; ++x) histogram[g[x]] += 1.0;
    }
    // S(I_k) = sum_n f_n |I_k - a_n| for each grey level; only levels that occur
    // take part in the normalisation.
    std::array<double, 256> saliency{};
    double lo = 0.0, hi = 0.0;
    bool first = true;
    for (int k = 0; k < 256; ++k) {
        double s = 0.0;
        for (int n = 0; n < 256; ++n) {
            s += histogram[static_cast<std::size_t>(n)] * std::abs(k - n);
        }
        saliency[static_cast<std::size_t>(k)] = s;
        if (histogram[static_cast<std::size_t>(k)] > 0.0) {
            if (first || s < lo) lo = s;
            if (first || s > hi) hi = s;
            first = false;
        }
    }
    lut_.create(1, 256, CV_8UC1);
    const double range = hi - lo;
    for (int k = 0; k < 256; ++k) {
        double v = 0.0;
        if (range > 1e-9 * std::max(hi, 1.0)) {
            v = std::clamp((saliency[static_cast<std::size_t>(k)] - lo) / range, 0.0, 1.0) * 255.0;
        }
        lut_.at<std::uint8_t>(0, k) = static_cast<std::uint8_t>(std::lround(v));
    }
    cv::LUT(grey_, lut_, out_u8);
}

}  // namespace forager::perception::internal

namespace forager::perception::internal {

void FtlSaliency::SurroundContrast(const cv::Mat* planes, cv::Mat* surround, cv::Mat& out_sq) {
    const int window = std::max(1, params_.ftl_window_px) | 1;
    const int rows = planes[0].rows, cols = planes[0].cols;
    const int off = std::min(std::max(1, params_.ftl_offset_px), std::max(1, cols / 2 - 1));
    // L in Lab units (8-bit L is L * 255 / 100), weighted against a and b;
    // applied to the pixel and to its surround means alike, so the distance
    // below is the weighted one without a multiply per offset.
    const float wl = static_cast<float>((100.0 / 255.0) * params_.ftl_luma_weight);
    // Each surround plane is `off` columns wider on both sides, the border
    // column replicated there: the mean at column x + dx is then read without
    // clamping (clamping x + dx to the row is exactly that replication).
    for (int c = 0; c < 3; ++c) {
        surround[c].create(rows, cols + 2 * off, CV_32FC1);
        cv::Mat inner = surround[c].colRange(off, off + cols);
        cv::boxFilter(planes[c], inner, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true,
                      cv::BORDER_REFLECT);
        if (c == 0) inner.convertTo(inner, CV_32F, wl);
        for (int y = 0; y < rows; ++y) {
            float* q = surround[c].ptr<float>(y);
            std::fill(q, q + off, q[off]);
            std::fill(q + off + cols, q + 2 * off + cols, q[off + cols - 1]);
        }
    }
    pixel_row_.resize(3 * static_cast<std::size_t>(cols));
    float* const pf[3] = {pixel_row_.data(), pixel_row_.data() + cols,
                          pixel_row_.data() + 2 * cols};
    const float plane_scale[3] = {wl, 1.0f, 1.0f};
    out_sq.create(planes[0].size(), CV_32FC1);
    for (int y = 0; y < rows; ++y) {
        for (int c = 0; c < 3; ++c) {
            const std::uint8_t* p = planes[c].ptr<std::uint8_t>(y);
            int x = 0;
#if CV_SIMD128
            const cv::v_float32x4 scale = cv::v_setall_f32(plane_scale[c]);
            for (; x + 4 <= cols; x += 4) {
                const cv::v_int32x4 v = cv::v_reinterpret_as_s32(cv::v_load_expand_q(p + x));
                cv::v_store(pf[c] + x, cv::v_cvt_f32(v) * scale);
            }
#endif
            for (; x < cols; ++x) pf[c][x] = plane_scale[c] * static_cast<float>(p[x]);
        }
        // The eight surround means of pixel x are at q[k][c] + x (k in compass order).
        const float* q[8][3];
        int k = 0;
        for (int oy = -1; oy <= 1; ++oy) {
            const int sy = std::clamp(y + oy * off, 0, rows - 1);
            for (int ox = -1; ox <= 1; ++ox) {
                if (ox == 0 && oy == 0) continue;  // the pixel's own window is no surround
                for (int c = 0; c < 3; ++c) q[k][c] = surround[c].ptr<float>(sy) + off + ox * off;
                ++k;
            }
        }
        float* s = out_sq.ptr<float>(y);
        int x = 0;
#if CV_SIMD128
        // All eight offsets per group of four pixels in registers: one pass
        // over the row instead of eight.
        for (; x + 4 <= cols; x += 4) {
            const cv::v_float32x4 p0 = cv::v_load(pf[0] + x);
            const cv::v_float32x4 p1 = cv::v_load(pf[1] + x);
            const cv::v_float32x4 p2 = cv::v_load(pf[2] + x);
            cv::v_float32x4 best = cv::v_setall_f32(std::numeric_limits<float>::max());
            for (int j = 0; j < 8; ++j) {
                const cv::v_float32x4 d0 = p0 - cv::v_load(q[j][0] + x);
                const cv::v_float32x4 d1 = p1 - cv::v_load(q[j][1] + x);
                const cv::v_float32x4 d2 = p2 - cv::v_load(q[j][2] + x);
                best = cv::v_min(best, cv::v_muladd(d0, d0, cv::v_muladd(d1, d1, d2 * d2)));
            }
            cv::v_store(s + x, best);
        }
#endif
        for (; x < cols; ++x) {
            float best = std::numeric_limits<float>::max();
            for (int j = 0; j < 8; ++j) {
                const float d0 = pf[0][x] - q[j][0][x];
                const float d1 = pf[1][x] - q[j][1][x];
                const float d2 = pf[2][x] - q[j][2][x];
                best = std::min(best, d0 * d0 + d1 * d1 + d2 * d2);
            }
            s[x] = best;
        }
    }
}

void FtlSaliency::Compute(const cv::Mat& bgr, cv::Mat& out_u8) {
    const int k = params_.ft_blur_kernel_px | 1;
    if (k < 3) {
        bgr.copyTo(blurred_);
    } else {
        cv::GaussianBlur(bgr, blurred_, cv::Size(k, k), 0.0, 0.0, cv::BORDER_REPLICATE);
    }
    cv::cvtColor(blurred_, lab_, cv::COLOR_BGR2Lab);
    cv::split(lab_, lab_u8_);
    // Lab units (8-bit L is L * 255 / 100), L weighted; one plane per channel
    // so that the per-offset passes below run over contiguous floats.
    // The planes stay 8-bit (half the memory traffic); the box means are float.
    for (int c = 0; c < 3; ++c) plane_[c] = lab_u8_[c];
    // Scale 0 at full resolution; each further scale on the image halved
    // again (a pyramid) with the same window and offset in its own pixels, so
    // a sample larger than the first offset keeps its inside salient at a
    // coarser scale, at a quarter of the cost per scale.
    // Every level keeps its own buffers: a buffer that changed size every
    // frame would be reallocated, and fresh pages cost more than the work.
    SurroundContrast(plane_, surround_[0], map_);
    const int scales = std::clamp(params_.ftl_scales, 1, kMaxScales);
    for (int scale = 1; scale < scales; ++scale) {
        const cv::Mat* from = scale == 1 ? plane_ : coarse_[scale - 1];
        if (from[0].cols < 4 || from[0].rows < 4) break;  // no coarser level worth it
        for (int c = 0; c < 3; ++c) cv::pyrDown(from[c], coarse_[scale][c]);
        SurroundContrast(coarse_[scale], surround_[scale], scale_map_[scale]);
        cv::resize(scale_map_[scale], scale_up_, map_.size(), 0, 0, cv::INTER_LINEAR);
        cv::max(map_, scale_up_, map_);
    }
    cv::sqrt(map_, map_);
    NormaliseToU8(map_, out_u8);
}

}  // namespace forager::perception::internal

// FT (Achanta et al. 2009) and LC (Zhai and Shah 2006): both reduce to a
// per-pixel table lookup after one statistic of the whole image (the mean
// Lab colour, the grey-level histogram), so they cost a few passes over the
// image. FTL, FT against local surrounds, costs a box filter and eight
// vectorisable passes per scale.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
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
    for (int c = 0; c < 3; ++c) {
        cv::boxFilter(planes[c], surround[c], CV_32F, cv::Size(window, window), cv::Point(-1, -1),
                      true, cv::BORDER_REFLECT);
    }
    const int rows = planes[0].rows, cols = planes[0].cols;
    // L in Lab units (8-bit L is L * 255 / 100), weighted against a and b.
    const float wl = static_cast<float>((100.0 / 255.0) * params_.ftl_luma_weight);
    const int off = std::min(std::max(1, params_.ftl_offset_px), std::max(1, cols / 2 - 1));
    out_sq.create(planes[0].size(), CV_32FC1);
    for (int y = 0; y < rows; ++y) {
        const std::uint8_t* p[3] = {planes[0].ptr<std::uint8_t>(y), planes[1].ptr<std::uint8_t>(y),
                                    planes[2].ptr<std::uint8_t>(y)};
        float* s = out_sq.ptr<float>(y);
        std::fill(s, s + cols, std::numeric_limits<float>::max());
        for (int oy = -1; oy <= 1; ++oy) {
            const int sy = std::clamp(y + oy * off, 0, rows - 1);
            const float* q[3] = {surround[0].ptr<float>(sy), surround[1].ptr<float>(sy),
                                 surround[2].ptr<float>(sy)};
            for (int ox = -1; ox <= 1; ++ox) {
                if (ox == 0 && oy == 0) continue;  // the pixel's own window is no surround
                const int dx = ox * off;
                // Columns whose surround column x + dx lies inside the row: a
                // constant shift (vectorises); the rest clamp to the border.
                const int x0 = std::max(0, -dx), x1 = std::min(cols, cols - dx);
                auto at = [&](int x) {
                    const int sx = std::clamp(x + dx, 0, cols - 1);
                    const float dl = wl * (static_cast<float>(p[0][x]) - q[0][sx]);
                    const float da = static_cast<float>(p[1][x]) - q[1][sx];
                    const float db = static_cast<float>(p[2][x]) - q[2][sx];
                    s[x] = std::min(s[x], dl * dl + da * da + db * db);
                };
                for (int x = 0; x < x0; ++x) at(x);
                const float* q0 = q[0] + dx;
                const float* q1 = q[1] + dx;
                const float* q2 = q[2] + dx;
                const std::uint8_t* p0 = p[0];
                const std::uint8_t* p1 = p[1];
                const std::uint8_t* p2 = p[2];
                for (int x = x0; x < x1; ++x) {
                    const float dl = wl * (static_cast<float>(p0[x]) - q0[x]);
                    const float da = static_cast<float>(p1[x]) - q1[x];
                    const float db = static_cast<float>(p2[x]) - q2[x];
                    s[x] = std::min(s[x], dl * dl + da * da + db * db);
                }
                for (int x = std::max(x1, x0); x < cols; ++x) at(x);
            }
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

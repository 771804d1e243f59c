#include "perception/saliency/saliency.hpp"

#include <cmath>
#include <optional>

#include "perception/saliency/internal/saliency_methods.hpp"

namespace forager::perception {

const char* ToString(SaliencyMethod method) {
    switch (method) {
        case SaliencyMethod::kFt:
            return "ft";
        case SaliencyMethod::kIt:
            return "it";
        case SaliencyMethod::kHc:
            return "hc";
        case SaliencyMethod::kRc:
            return "rc";
        case SaliencyMethod::kLc:
            return "lc";
        case SaliencyMethod::kSr:
            return "sr";
        case SaliencyMethod::kFtl:
            return "ftl";
    }
    return "?";
}

std::optional<SaliencyMethod> ParseSaliencyMethod(std::string_view name) {
    for (SaliencyMethod m : kAllSaliencyMethods) {
        if (name == ToString(m)) return m;
    }
    return std::nullopt;
}

// Only the chosen method's state is made, so a computer costs what its method needs.
struct SaliencyComputer::Buffers {
    std::optional<internal::FtSaliency> ft;
    std::optional<internal::ItSaliency> it;
    std::optional<internal::HcSaliency> hc;
    std::optional<internal::RcSaliency> rc;
    std::optional<internal::LcSaliency> lc;
    std::optional<internal::SrSaliency> sr;
    std::optional<internal::FtlSaliency> ftl;
};

SaliencyComputer::SaliencyComputer(SaliencyMethod method)
    : SaliencyComputer(method, SaliencyParams{}) {}

SaliencyComputer::SaliencyComputer(SaliencyMethod method, const SaliencyParams& params)
    : method_(method), buffers_(std::make_unique<Buffers>()) {
    switch (method) {
        case SaliencyMethod::kFt:
            buffers_->ft.emplace(params);
            break;
        case SaliencyMethod::kIt:
            buffers_->it.emplace(params);
            break;
        case SaliencyMethod::kHc:
            buffers_->hc.emplace(params);
            break;
        case SaliencyMethod::kRc:
            buffers_->rc.emplace(params);
            break;
        case SaliencyMethod::kLc:
            buffers_->lc.emplace();
            break;
        case SaliencyMethod::kSr:
            buffers_->sr.emplace(params);
            break;
        case SaliencyMethod::kFtl:
            buffers_->ftl.emplace(params);
            break;
    }
}

SaliencyComputer::~SaliencyComputer() = default;
SaliencyComputer::SaliencyComputer(SaliencyComputer&&) noexcept = default;
SaliencyComputer& SaliencyComputer::operator=(SaliencyComputer&&) noexcept = default;

void SaliencyComputer::Compute(const cv::Mat& bgr, cv::Mat& saliency_u8) {
    if (bgr.empty() || bgr.type() != CV_8UC3 || !buffers_) {
        saliency_u8.release();
        return;
    }
    switch (method_) {
        case SaliencyMethod::kFt:
            buffers_->ft->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kIt:
            buffers_->it->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kHc:
            buffers_->hc->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kRc:
            buffers_->rc->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kLc:
            buffers_->lc->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kSr:
            buffers_->sr->Compute(bgr, saliency_u8);
            break;
        case SaliencyMethod::kFtl:
            buffers_->ftl->Compute(bgr, saliency_u8);
            break;
    }
}

cv::Mat ComputeSaliency(const cv::Mat& bgr, SaliencyMethod method) {
    SaliencyComputer computer(method);
    cv::Mat out;
    computer.Compute(bgr, out);
    return out;
}

namespace internal {

void NormaliseToU8(cv::Mat& map_f32, cv::Mat& out_u8) {
    cv::patchNaNs(map_f32, 0.0);
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(map_f32, &lo, &hi);
    const double range = hi - lo;
    // Rounding noise of a flat map must not be stretched into a full-range pattern.
    const double magnitude = std::max(std::abs(hi), std::abs(lo));
    if (!std::isfinite(range) || range <= 1e-5 * magnitude || range <= 1e-30) {
        out_u8.create(map_f32.size(), CV_8UC1);
        out_u8.setTo(0);
        return;
    }
    const double scale = 255.0 / range;
    map_f32.convertTo(out_u8, CV_8U, scale, -lo * scale);
}

}  // namespace internal
}  // namespace forager::perception

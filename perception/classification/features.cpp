#include "perception/classification/features.hpp"

#include <algorithm>
#include <cmath>

namespace forager::perception {

std::array<double, kShapeFeatureCount> ShapeMetadata(const BlobShape& s) {
    std::array<double, kShapeFeatureCount> f{};
    f[static_cast<int>(ShapeFeature::kAreaOverPerimeter)] =
        s.perimeter_px > 0.0 ? s.area_px / s.perimeter_px : 0.0;
    f[static_cast<int>(ShapeFeature::kSolidity)] = s.solidity;
    f[static_cast<int>(ShapeFeature::kEccentricity)] = s.eccentricity;
    f[static_cast<int>(ShapeFeature::kAlbedo)] = s.albedo;
    f[static_cast<int>(ShapeFeature::kPerimeter)] = s.perimeter_px;
    f[static_cast<int>(ShapeFeature::kMajorAxisLength)] = s.major_axis_px;
    f[static_cast<int>(ShapeFeature::kExtent)] = s.extent;
    f[static_cast<int>(ShapeFeature::kVerticalSpread)] = s.vertical_spread;
    f[static_cast<int>(ShapeFeature::kLumaSpread)] = s.luma_spread;
    return f;
}

void ComputeFeatures(const BlobCandidate& candidate, const FeatureParams& params,
                     std::vector<float>* features) {
    const int bins = std::max(1, params.chroma_bins);
    features->assign(static_cast<std::size_t>(2 * bins + kShapeFeatureCount), 0.0f);
    const cv::Mat& ycc = candidate.ycrcb;
    const cv::Mat& mask = candidate.mask;
    if (!ycc.empty() && ycc.type() == CV_8UC3 && mask.type() == CV_8UC1 &&
        mask.size() == ycc.size()) {
        int count = 0;
        const bool soft = params.soft_binning;
        // Soft binning: linear interpolation between the two nearest bin
        // centres, so that a chroma shift of a fraction of a bin (another
        // ground, another light) moves the histogram smoothly instead of
        // flipping pixels between bins.
        const float bins_per_level = static_cast<float>(bins) / 256.0f;
        auto add_soft = [&](float* h, int v) {
            const float pos = (static_cast<float>(v) + 0.5f) * bins_per_level - 0.5f;
            const int lo = static_cast<int>(std::floor(pos));
            const float w = pos - static_cast<float>(lo);
            h[std::clamp(lo, 0, bins - 1)] += 1.0f - w;
            h[std::clamp(lo + 1, 0, bins - 1)] += w;
        };
        float* cb = features->data();
        float* cr = features->data() + bins;
        // Brightness gain of the chroma (chroma_reference_luma), from the blob's
        // mean luma, which the localizer measured as its albedo over the same mask.
        float gain = 1.0f;
        if (params.chroma_reference_luma > 0.0) {
            const double mean_luma = 255.0 * candidate.shape.albedo;
            gain = static_cast<float>(params.chroma_reference_luma / std::max(mean_luma, 8.0));
        }
        // A lookup per chroma level: the gain applied about neutral, clamped to 0..255.
        std::array<std::uint8_t, 256> level{};
        for (int v = 0; v < 256; ++v) {
            const float scaled = 128.0f + gain * static_cast<float>(v - 128);
            level[static_cast<std::size_t>(v)] =
                static_cast<std::uint8_t>(std::clamp(std::lround(scaled), 0L, 255L));
        }
        for (int y = 0; y < ycc.rows; ++y) {
            const cv::Vec3b* p = ycc.ptr<cv::Vec3b>(y);
            const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
            for (int x = 0; x < ycc.cols; ++x) {
                if (!m[x]) continue;
                // OpenCV's YCrCb order: channel 1 is Cr, channel 2 is Cb.
                const int cr_level = level[p[x][1]];
                const int cb_level = level[p[x][2]];
                if (soft) {
                    add_soft(cr, cr_level);
                    add_soft(cb, cb_level);
                } else {
                    cr[cr_level * bins / 256] += 1.0f;
                    cb[cb_level * bins / 256] += 1.0f;
                }
                ++count;
            }
        }
        if (count > 0) {
            // Histograms normalised by their pixel count (3.3.3), so blob size
            // does not enter the colour part.
            const float inv = 1.0f / static_cast<float>(count);
            for (int i = 0; i < 2 * bins; ++i) (*features)[static_cast<std::size_t>(i)] *= inv;
        }
    }
    auto shape = ShapeMetadata(candidate.shape);
    shape[static_cast<std::size_t>(ShapeFeature::kLengthMetres)] =
        candidate.shape.major_axis_px * candidate.metres_per_px;
    shape[static_cast<std::size_t>(ShapeFeature::kWidthMetres)] =
        candidate.shape.minor_axis_px * candidate.metres_per_px;
    for (int i = 0; i < kShapeFeatureCount; ++i) {
        (*features)[static_cast<std::size_t>(2 * bins + i)] =
            static_cast<float>(shape[static_cast<std::size_t>(i)]);
    }
}

}  // namespace forager::perception

#pragma once
// Features of a candidate blob for the classifier (the paper's section 3.2.3):
// separate Cb and Cr histograms of the blob's pixels and the paper's seven shape
// metadata features and four of ours, concatenated (early fusion).
//
// Raw layout (RawFeatures), before the classifier's normalisation:
//   [0, bins)            Cb histogram, counts / pixel count (sums to 1)
//   [bins, 2 bins)       Cr histogram, likewise
//   [2 bins, 2 bins + kShapeFeatureCount) shape metadata, in ShapeFeature
//                        order, raw units
// Pure computation; no I/O.

#include <array>
#include <vector>

#include "perception/localization/localization.hpp"

namespace forager::perception {

enum class ShapeFeature : int {
    kAreaOverPerimeter = 0,  // px
    kSolidity = 1,           // area / convex hull area
    kEccentricity = 2,       // of the fitted ellipse
    kAlbedo = 3,             // mean luma, [0, 1]
    kPerimeter = 4,          // px
    kMajorAxisLength = 5,    // px
    kExtent = 6,             // area / box area
    // Ours, not the paper's (BlobShape::vertical_spread), (0, 1). Without it
    // a standing white hook and a white flower had the same colour and
    // nearly the same seven values: hooks were the largest share of the
    // cascade's misses taken for background (bench-perception.json,
    // cascade.*.missed.background), and flowers its hook false positives.
    kVerticalSpread = 7,
    // Ours (BlobShape::luma_spread): shading, which a solid has and a petal not.
    kLumaSpread = 8,
    // Ours: the fitted ellipse's major and minor axes in metres (pixels times
    // BlobCandidate::metres_per_px, from the camera model): the samples'
    // sizes are known and a flower's or a sand patch's differ, while a size
    // in pixels varies eightfold over the 1-8 m the cameras see samples at.
    // With kLumaSpread, held-out cascade with presence detection at the
    // paper's 95 % PCA variance: precision / recall 0.946 / 0.766 -> 0.964 /
    // 0.780 (on the data set of free-pitch views, before rover views).
    kLengthMetres = 9,
    kWidthMetres = 10,
};
inline constexpr int kShapeFeatureCount = 11;

struct FeatureParams {
    // Per channel, over 0..255. The paper leaves the count open; 32 (with soft
    // binning) gave the best F1 in the inner leave-one-environment-out folds
    // of every training pair, against 12, 16, 48 and 64.
    int chroma_bins = 32;
    // Each pixel split between its two nearest bins by distance (soft
    // binning) instead of counted in one. Ours, not the paper's: with the
    // histogram-intersection kernel it raised the cascade's precision and
    // recall on environments not trained on (bench-perception.json, and the
    // inner leave-one-environment-out folds of the training environments).
    bool soft_binning = true;
    // Ours, not the paper's: Cb and Cr of the blob's pixels taken about
    // neutral (128) and scaled by reference_luma / the blob's mean luma
    // before binning. YCbCr chroma grows with brightness, so the same orange
    // tube in a tree's shadow had the chroma of a dull brown and was called
    // background; one gain per blob (not per pixel, which amplifies the noise
    // of dark pixels) takes the light out of the colour and leaves it to the
    // albedo feature. 0 turns it off (the paper's histograms). Held-out
    // cascade with presence detection: tubes taken for background 15 -> 7,
    // precision / recall 0.949 / 0.758 -> 0.946 / 0.766. 128 is mid-grey, not
    // tuned: 96 and 176 gave 0.947 / 0.770 and 0.958 / 0.770 on the same
    // folds, within their noise.
    double chroma_reference_luma = 128.0;
};

inline int FeatureDimension(const FeatureParams& p) { return 2 * p.chroma_bins + kShapeFeatureCount; }

std::array<double, kShapeFeatureCount> ShapeMetadata(const BlobShape& shape);

// The raw feature vector of a candidate (its YCrCb region and mask, its shape;
// shape.albedo also sets the chroma's brightness gain, chroma_reference_luma);
// `features` is resized to FeatureDimension(params). An empty mask gives zero histograms.
void ComputeFeatures(const BlobCandidate& candidate, const FeatureParams& params,
                     std::vector<float>* features);

}  // namespace forager::perception

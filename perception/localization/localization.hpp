#pragma once
// Localization, the cascade's second stage (the paper's section 3.2.2): from a
// saliency map to candidate object blobs with their masks and properties.
//
//   1. Binarise S into S_b at Delta = nu * S_max; saliency values under
//      ignore_fraction * S_max never count (3.3.2: objects were never seen there).
//   2. Connected components of S_b (8-connected), then non-maximum
//      suppression: a component whose box lies within nms_radius_px of a
//      component with a higher peak saliency is folded into it, so a salient
//      object split into fragments gives one candidate, not several.
//   3. Blobs with an area under A_low, or a box wider than B_Xmax or taller
//      than B_Ymax (fractions of the image), are dropped.
//   4. Per candidate, in a region of interest around its box: YCbCr, and
//      when edge_refinement is on (off by default, see the parameter):
//      bilateral filtering and sharpening of each channel, Canny on Y, Cb and
//      Cr combined by OR; the closed edge map is filled and the filled region
//      that overlaps the saliency blob most is the refined blob (the saliency
//      blob itself when the edges enclose nothing).
//   5. Blob properties of the refined mask (area, perimeter, convex hull,
//      fitted ellipse, albedo), the input of the classifier's shape metadata.
//
// Input: bgr CV_8UC3 and saliency CV_8UC1 of the same size (the
// SaliencyComputer's output: 0..255, normalised to the map's maximum). Pure
// computation: no I/O, no clock. A Localizer keeps working buffers between
// frames; not thread-safe, one per camera task.

#include <vector>

#include <opencv2/core.hpp>

#include "perception/detection.hpp"

namespace forager::perception {

struct LocalizationParams {
    // nu: binarisation threshold Delta = nu * S_max (3.3.2). The paper's 0.86
    // is its Figure 12 optimum for its saliency maps; ours is the optimum of
    // the same sweep for the FTL maps, chosen on the training environments
    // of each leave-one-environment-out fold (bench-perception.json).
    double nu = 0.4;
    double ignore_fraction = 0.3;   // saliency under 0.3 * S_max is never an object (3.3.2)
    int min_saliency_max = 8;       // S_max under this (a flat map, 0..255): no candidates
    int a_low_px = 5;               // A_low: minimum blob area (3.3.2)
    // B_Xmax, B_Ymax: the widest and tallest box, fractions of the image width
    // and height. The paper's 12 % x 30 % suit its cameras; ours look down
    // from 0.9 m at 0.6 rad and see the ground from 0.6 m ahead (1.08 m
    // slant), where the 0.2 m tube spans 111 px, 17 % of the width, and the
    // paper's limit dropped every sample nearer than about 1.6 m. 20 % x 40 %
    // raised the held-out cascade's precision and recall together
    // (bench-perception.json: 0.924 / 0.696 -> 0.939 / 0.716).
    double b_x_max_fraction = 0.20;
    double b_y_max_fraction = 0.40;
    int nms_radius_px = 6;          // fragments closer than this to a stronger blob join it
    int max_candidates = 12;        // strongest (by peak saliency) kept per frame
    // Step 4's edge refinement. Off by default, a deviation from the paper:
    // on our frames the closed Canny outlines around a sample of a few
    // hundred pixels take in its shadow and the neighbouring ground texture,
    // and the classifier sees their colours; the saliency blob itself
    // classifies better (cascade precision and recall both higher). Off, the
    // candidate's mask is the saliency blob and the bilateral/Canny work is skipped.
    bool edge_refinement = false;
    // Region of interest for refinement: the box grown by this fraction of
    // its size on each side, at least roi_min_margin_px.
    double roi_margin_fraction = 0.5;
    int roi_min_margin_px = 6;
    // Bilateral filter (Tomasi and Manduchi 1998) per channel.
    int bilateral_diameter_px = 5;
    double bilateral_sigma_colour = 25.0;  // in 8-bit grey levels
    double bilateral_sigma_space_px = 2.0;
    // Sharpening (unsharp mask): c + amount * (c - Gaussian(c)).
    double sharpen_amount = 1.0;
    double sharpen_sigma_px = 1.0;
    // Canny thresholds (gradient magnitude, 8-bit levels) on Y and on Cb/Cr.
    double canny_luma_low = 40.0;
    double canny_luma_high = 100.0;
    double canny_chroma_low = 12.0;
    double canny_chroma_high = 30.0;
    // A refined blob larger than this multiple of the saliency blob's area
    // (the edges leaked into the background) falls back to the saliency blob.
    double max_refined_growth = 6.0;
};

// Properties of a blob mask (pixels of its outer contour, holes filled).
struct BlobShape {
    double area_px = 0.0;         // pixel count of the refined mask
    double perimeter_px = 0.0;    // length of the outer contour
    double convex_area_px = 0.0;  // area of the contour's convex hull
    double solidity = 0.0;        // area / convex area, in (0, 1]
    double eccentricity = 0.0;    // of the ellipse with the blob's second moments, [0, 1)
    double major_axis_px = 0.0;   // full length of that ellipse's major axis
    double minor_axis_px = 0.0;
    double extent = 0.0;          // area / box area, in (0, 1]
    double albedo = 0.0;          // mean luma Y of the blob's pixels, in [0, 1]
    // Ours, not the paper's: the share of the blob's second moment that lies
    // along the image's vertical, in (0, 1): 0.5 for a disc, near 1 for an
    // upright stroke such as a standing hook, under 0.5 for a flat flower
    // seen from above at a slant.
    double vertical_spread = 0.5;
    // Ours: standard deviation of the blob's luma / 255, the shading across
    // a solid (a stone, a standing hook) against a flat petal's single tone.
    double luma_spread = 0.0;
};

struct BlobCandidate {
    BoxPx box;                  // refined blob's box, image pixels
    double centre_x_px = 0.0;   // refined blob's centroid
    double centre_y_px = 0.0;
    double peak_saliency = 0.0;  // largest S in the saliency blob / S_max, (0, 1]
    bool refined = false;       // false: the edges enclosed nothing, the saliency blob is used
    BlobShape shape;
    // The region of interest (image pixels), its YCrCb pixels (CV_8UC3, channel
    // order Y, Cr, Cb as OpenCV converts) and the blob's mask in it (CV_8UC1, 255 inside).
    cv::Rect roi;
    cv::Mat ycrcb;
    cv::Mat mask;
    // Ground sample distance at the blob's centre, metres per pixel, from the
    // camera model (MetresPerPixel in cascade.hpp); the localizer leaves it 0,
    // whoever knows the camera sets it before classification.
    double metres_per_px = 0.0;
};

class Localizer {
  public:
    explicit Localizer(const LocalizationParams& params = {});

    const LocalizationParams& params() const { return params_; }

    // Candidates of one frame, strongest first (by peak saliency), at most
    // max_candidates. `bgr` CV_8UC3 and `saliency` CV_8UC1 of the same size;
    // anything else gives no candidates. `candidates` is cleared first.
    void Localize(const cv::Mat& bgr, const cv::Mat& saliency,
                  std::vector<BlobCandidate>* candidates);

  private:
    struct Component {
        cv::Rect box;
        int area_px = 0;
        int peak = 0;
        std::vector<int> labels;  // connected-component labels folded into this one
        cv::Rect cells;           // the NMS index cells it is listed in (cell units)
    };

    bool Refine(const cv::Mat& bgr, const Component& component, BlobCandidate* candidate);
    // Centroid, box and shape of candidate->mask (in roi); false for an empty mask.
    bool Finish(const cv::Rect& roi, BlobCandidate* candidate);

    LocalizationParams params_;
    cv::Mat binary_;
    cv::Mat labels_;
    struct LabelStats {
        int x_min = 0, y_min = 0, x_max = 0, y_max = 0;  // inclusive
        int area_px = 0;
        int peak = 0;  // largest saliency of the label's pixels
    };
    std::vector<LabelStats> label_stats_;  // by connected-component label
    std::vector<Component> components_;
    // Non-maximum suppression's index: per cell of kNmsCellPx square, the
    // components whose grown box reaches it, in creation order. A frame of
    // grass texture holds thousands of labels; testing each against every
    // component was a fifth of the whole cascade's time.
    static constexpr int kNmsCellPx = 32;
    int nms_cols_ = 0;
    int nms_rows_ = 0;
    std::vector<std::vector<int>> nms_cells_;
    // Refinement scratch (region-of-interest sized).
    cv::Mat channel_[3];
    cv::Mat filtered_;
    cv::Mat blurred_;
    cv::Mat sharp_;
    cv::Mat edges_;
    cv::Mat edges_or_;
    cv::Mat fill_;
    cv::Mat region_labels_;
    cv::Mat saliency_mask_;
};

// Properties of a mask (CV_8UC1, non-zero inside) with the luma channel of the
// same region (CV_8UC1), for blobs from any source (tests, training).
BlobShape MeasureBlob(const cv::Mat& mask, const cv::Mat& luma);


}  // namespace forager::perception

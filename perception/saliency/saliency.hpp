#pragma once
// Saliency maps (the paper's section 3.2): the six methods it compares.
// Input: a BGR colour image (CV_8UC3, any size). Output: CV_8UC1 of the same
// size, the map normalised to [0, 1] and quantised to 256 levels (0..255), so
// that its 256-bin histogram is the presence detector's feature vector.

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string_view>

namespace forager::perception {

enum class SaliencyMethod {
    kFt,  // frequency-tuned, Achanta et al. 2009
    kIt,  // Itti, Koch and Niebur 1998
    kHc,  // histogram contrast, Cheng et al. 2011
    kRc,  // region contrast, Cheng et al. 2011
    kLc,  // luminance contrast, Zhai and Shah 2006
    kSr,  // spectral residual, Hou and Zhang 2007
    // FT with a local surround: the distance of each (blurred) pixel's Lab
    // colour to the nearest of eight surrounding window means instead of to
    // the one image mean. Ours, not the paper's: for samples of a few hundred
    // pixels on ground of several large patches under a sky, the image mean
    // is a colour no part of the image has (every patch and the sky become
    // salient and the sample does not); the nearest surround makes a pixel
    // salient only when it differs from its surroundings on every side, so
    // straight patch borders and the horizon (one side alike) drop out while
    // a blob smaller than the offset stays.
    kFtl,
};

inline constexpr SaliencyMethod kAllSaliencyMethods[] = {
    SaliencyMethod::kFt, SaliencyMethod::kIt, SaliencyMethod::kHc,
    SaliencyMethod::kRc, SaliencyMethod::kLc, SaliencyMethod::kSr, SaliencyMethod::kFtl,
};

// "ft", "it", "hc", "rc", "lc", "sr", "ftl" (lower case, as in config and bench keys).
const char* ToString(SaliencyMethod method);
std::optional<SaliencyMethod> ParseSaliencyMethod(std::string_view name);

// Method parameters, defaults as in the cited papers (or their authors' code
// where the paper leaves a value open). Pixel sizes refer to the input image
// unless a name says otherwise.
struct SaliencyParams {
    // FT (Achanta 2009): the 5x5 binomial blur of the paper.
    int ft_blur_kernel_px = 5;
    // FTL: the surround windows (ftl_window_px square, box means) centred
    // ftl_offset_px away from the pixel along the 8 compass directions; the
    // blur is FT's. A blob narrower than about 2 * offset - window keeps its
    // saliency; the defaults suit samples of 3 to 25 px across at 640x480.
    int ftl_window_px = 15;
    int ftl_offset_px = 14;
    // Weight of the L difference against a and b: below 1, a shadow (darker,
    // nearly the chroma of its ground) stands out less than a coloured sample.
    double ftl_luma_weight = 0.5;
    // Scales (1..4): levels of a Gaussian pyramid (each half the size of the
    // one before, same window and offset in its pixels, so twice the reach);
    // the map is the largest of the levels' maps, upsampled.
    int ftl_scales = 2;
    // HC/RC (Cheng 2011): 12 levels per RGB channel, the most frequent colours
    // covering 95 % of the pixels kept, each colour's saliency smoothed over
    // the nearest quarter of the kept colours.
    int hc_levels_per_channel = 12;
    double hc_colour_coverage = 0.95;
    double hc_smoothing_fraction = 0.25;
    // RC: Felzenszwalb graph segmentation (sigma, k, minimum region) run on
    // the image scaled by rc_working_scale (the segmentation dominates the
    // cost); spatial weight exp(-D_s / sigma_s^2) with D_s in image-normalised
    // coordinates, sigma_s^2 = 0.4.
    double rc_working_scale = 0.5;
    double rc_segmentation_sigma = 0.5;
    double rc_segmentation_k = 100.0;
    int rc_segmentation_min_size_px = 50;  // at the working scale
    double rc_spatial_sigma_sq = 0.4;
    // IT (Itti 1998): 9-level Gaussian pyramids, centre c in {2,3,4},
    // surround s = c + delta, delta in {3,4}; maps combined at scale 4.
    int it_gabor_kernel_px = 9;
    double it_gabor_wavelength_px = 4.0;
    double it_gabor_sigma_px = 1.6;
    // SR (Hou and Zhang 2007): longer side scaled to 64 px, 3x3 mean of the
    // log spectrum, Gaussian smoothing of the map (sigma at the 64-px scale,
    // as in the authors' code).
    int sr_working_size_px = 64;
    double sr_blur_sigma_px = 2.5;
};

// Reusable: keeps its working buffers between frames (no allocation per frame
// once the image size is stable). Not thread-safe; one per camera task.
class SaliencyComputer {
  public:
    explicit SaliencyComputer(SaliencyMethod method);
    SaliencyComputer(SaliencyMethod method, const SaliencyParams& params);
    ~SaliencyComputer();
    SaliencyComputer(SaliencyComputer&&) noexcept;
    SaliencyComputer& operator=(SaliencyComputer&&) noexcept;

    SaliencyMethod method() const { return method_; }

    // bgr: CV_8UC3, non-empty. saliency_u8: resized/reallocated as needed.
    // The map is min-max normalised: its maximum is 255 unless the map is flat
    // (a uniform image), which gives all zeros. An empty or non-CV_8UC3 input
    // gives an empty map.
    void Compute(const cv::Mat& bgr, cv::Mat& saliency_u8);

  private:
    struct Buffers;
    SaliencyMethod method_;
    std::unique_ptr<Buffers> buffers_;
};

// One-shot convenience over SaliencyComputer.
cv::Mat ComputeSaliency(const cv::Mat& bgr, SaliencyMethod method);

}  // namespace forager::perception

#pragma once
// The six saliency methods behind SaliencyComputer. Each keeps its working
// buffers between calls; Compute takes a non-empty CV_8UC3 BGR image and
// writes a CV_8UC1 map of the same size, min-max normalised to 0..255 (all
// zeros when the raw map is flat).

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/ximgproc/segmentation.hpp>
#include <vector>

#include "perception/saliency/saliency.hpp"

namespace forager::perception::internal {

// Min-max normalisation of a float map to 0..255 (rounded, so the maximum is
// exactly 255); a map whose range is negligible against its magnitude is
// flat and becomes 0. Non-finite values count as 0.
void NormaliseToU8(cv::Mat& map_f32, cv::Mat& out_u8);

// Frequency-tuned (Achanta et al. 2009): S(x, y) = || I_mu - I_whc(x, y) ||
// in CIE Lab, I_mu the mean image colour, I_whc the blurred image.
class FtSaliency {
  public:
    explicit FtSaliency(const SaliencyParams& p) : params_(p) {}
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    SaliencyParams params_;
    cv::Mat blurred_, lab_, map_;
};

// FT with a local surround (SaliencyMethod::kFtl): S(x, y) = min_k
// || I_whc(x, y) - B(x + o_k, y + o_k') || in Lab, B the box mean of I_whc
// over ftl_window_px, o the 8 compass offsets of ftl_offset_px (clamped to
// the image); with ftl_scales > 1 the largest of that at each level of a
// Gaussian pyramid (each level upsampled to the image).
class FtlSaliency {
  public:
    explicit FtlSaliency(const SaliencyParams& p) : params_(p) {}
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    // Squared distance to the nearest surround of three Lab planes, into out_sq.
    void SurroundContrast(const cv::Mat* planes, cv::Mat* surround, cv::Mat& out_sq);

    static constexpr int kMaxScales = 4;
    SaliencyParams params_;
    cv::Mat blurred_, lab_, lab_u8_[3], plane_[3], map_, scale_up_;
    cv::Mat coarse_[kMaxScales][3], surround_[kMaxScales][3], scale_map_[kMaxScales];
    std::vector<float> pixel_row_;  // one row of the three planes as float
};

// Luminance contrast (Zhai and Shah 2006): S(I_k) = sum_n f_n |I_k - a_n|
// over the grey-level histogram, evaluated once per grey level.
class LcSaliency {
  public:
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    cv::Mat grey_, lut_;
};

// Colour quantisation and per-colour Lab shared by HC and RC (Cheng et al.
// 2011): 12 levels per channel, rare colours merged into the nearest kept one.
class QuantisedColours {
  public:
    // Fills colour_index (CV_16UC1, index of the kept colour of each pixel),
    // lab (kept colours' mean Lab), frequency (share of the pixels) and the
    // pairwise Lab distance matrix.
    void Build(const cv::Mat& bgr, int levels, double coverage);

    cv::Mat colour_index;          // CV_16UC1
    std::vector<cv::Vec3f> lab;    // per kept colour
    std::vector<float> frequency;  // per kept colour, sums to 1
    std::vector<float> distance;   // n x n, row-major
    int count() const { return static_cast<int>(lab.size()); }

  private:
    cv::Mat bin_;  // CV_16UC1, quantised bin per pixel
    std::vector<int> bin_count_;
    std::vector<std::int64_t> bin_sum_;  // 3 per bin (B, G, R)
    std::vector<int> order_, bin_to_colour_;
    cv::Mat colour_bgr_, colour_lab_;
};

// Histogram contrast: S(c_l) = sum_j f_j D(c_l, c_j), smoothed over the
// m = n/4 nearest colours: S'(c) = 1/((m-1)T) sum_i (T - D(c, c_i)) S(c_i).
class HcSaliency {
  public:
    explicit HcSaliency(const SaliencyParams& p) : params_(p) {}
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    SaliencyParams params_;
    QuantisedColours colours_;
    std::vector<float> saliency_, smoothed_;
    std::vector<std::pair<float, int>> neighbours_;
    std::vector<std::uint8_t> lut_;
};

// Region contrast: S(r_k) = sum_{i != k} exp(-D_s(r_k, r_i) / sigma_s^2)
// w(r_i) D_r(r_k, r_i), D_r(r_1, r_2) = sum_i sum_j f(c_1,i) f(c_2,j) D(c_1,i, c_2,j)
// over graph-based segments.
class RcSaliency {
  public:
    explicit RcSaliency(const SaliencyParams& p);
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    SaliencyParams params_;
    cv::Ptr<cv::ximgproc::segmentation::GraphSegmentation> segmentation_;
    QuantisedColours colours_;
    cv::Mat small_, labels_, region_map_, map_;
    std::vector<int> region_pixels_;
    std::vector<double> region_x_, region_y_;
    std::vector<std::vector<std::pair<int, float>>> region_histogram_;
    std::vector<float> dense_;
    std::vector<double> region_saliency_;
};

// Itti, Koch and Niebur 1998: intensity, colour-opponency and orientation
// feature maps from centre-surround differences across 9-level Gaussian
// pyramids, each normalised by N(.), combined into conspicuity maps at scale
// 4 and averaged.
class ItSaliency {
  public:
    explicit ItSaliency(const SaliencyParams& p);
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    static constexpr int kLevels = 9;
    SaliencyParams params_;
    cv::Mat work_u8_, level2_u8_, level_f_[kLevels];
    cv::Mat intensity_[kLevels], rg_[kLevels], by_[kLevels], orient_[4][kLevels];
    cv::Mat gabor_[4];
    cv::Mat surround_, diff_, feature_, conspicuity_[3], sum_, tmp_, dilated_, map_, full_;
    // acc += sum over (c, s) of N(|F(c) - F(s)|), resampled to scale 4.
    void AddCentreSurround(const cv::Mat* feature, cv::Mat& acc);
    void Normalise(cv::Mat& m);  // the N(.) operator, in place
};

// Spectral residual (Hou and Zhang 2007): R(f) = L(f) - h_n * L(f) with L the
// log amplitude spectrum, S = g * |F^-1[exp(R(f) + i P(f))]|^2.
class SrSaliency {
  public:
    explicit SrSaliency(const SaliencyParams& p) : params_(p) {}
    void Compute(const cv::Mat& bgr, cv::Mat& out_u8);

  private:
    SaliencyParams params_;
    cv::Mat grey_, small_u8_, small_f_, planes_[2], complex_, spectrum_, amplitude_, log_amp_,
        mean_log_, inverse_, map_small_, map_;
};

}  // namespace forager::perception::internal

#pragma once
// Presence detection (the paper's section 3.2.1): does an image show an
// object of interest at all? The feature is the 256-bin histogram of the
// image's saliency map (eq. 8: x_j = p(s = j | Omega_i)), reduced by PCA to
// the d principal components that keep 95 % of the training variance
// (eq. 9-10; optionally of the log histogram, PresenceParams::log_histogram), and classified by a Gaussian Bayes classifier with the
// minimum-error-rate discriminant (eq. 11-13), Omega_w = object present,
// Omega_w-bar = background only.
//
// No I/O: models travel as YAML text (Serialize / Deserialize); mission/
// reads and writes the files.

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace forager::perception {

inline constexpr int kSaliencyHistogramBins = 256;  // m in the paper

struct PresenceParams {
    // Share of the PCA variance kept (picks d). The paper keeps 95 %; of the
    // log histogram (below) that drops components that tell a sample on an
    // unseen ground: the held-out cascade with presence detection had recall
    // 0.825 at 95 %, 0.829 at 99 % and 0.851 at 99.5 %, precision 0.973,
    // 0.973 and 0.968 (bench-perception.json, cascade.pd.*, one classifier).
    // The cost is within one environment: presence detection alone in the
    // 10-fold cross-validation of all three (Table 3, presence.ftl.f1) fell
    // from 0.867 (d = 6) to 0.856 (d = 138). The rover drives onto ground it
    // was not trained on.
    double retained_variance = 0.995;
    double prior_present = 0.5;       // P(Omega_w); P(Omega_w-bar) = 1 - P(Omega_w)
    // Added to each class covariance's diagonal, times the mean variance of the
    // projected training data: keeps Sigma_i invertible when a class is tight
    // along a component.
    double covariance_regularisation = 1e-3;
    // PCA and the Bayes classifier see ln(x_j + log_floor) instead of x_j: a
    // deviation from eq. 8-10. A sample of a few hundred pixels in a 640x480
    // frame moves only the sparse high-saliency bins, whose probabilities
    // are 1e-4 or less; on raw probabilities the 95 % of variance lies in the
    // dense low bins and PCA drops the bins that tell. The floor keeps empty
    // bins finite. Off gives the paper's feature exactly.
    bool log_histogram = true;
    double log_floor = 1e-5;
};

struct PresenceResult {
    bool present = false;       // g(Z) > 0
    double discriminant = 0.0;  // g(Z) = g_w(Z) - g_w-bar(Z) (eq. 12), natural-log units
    double posterior = 0.5;     // P(Omega_w | Z) = 1 / (1 + exp(-g))
};

// Eq. 8: the normalised 256-bin histogram of a CV_8UC1 saliency map, as a
// 1 x 256 CV_32F row (sums to 1; all zeros for an empty map).
void SaliencyHistogram(const cv::Mat& saliency_u8, cv::Mat& feature);

class PresenceDetector {
  public:
    PresenceDetector() = default;
    explicit PresenceDetector(const PresenceParams& params) : params_(params) {}

    // features: N x 256 CV_32F, one histogram (SaliencyHistogram) per row;
    // labels[i]: row i shows an object. Needs at least two rows of each class.
    // Returns false and says why in *error otherwise (the model stays as it was).
    bool Train(const cv::Mat& features, const std::vector<bool>& labels, std::string* error);

    bool trained() const { return trained_; }
    int components() const { return trained_ ? eigenvectors_.rows : 0; }  // d
    const PresenceParams& params() const { return params_; }
    // P(Omega_w) at prediction time (deployment may differ from training).
    void set_prior_present(double p) { params_.prior_present = p; }

    // feature: 1 x 256 CV_32F (or CV_64F). An untrained detector or a
    // malformed feature gives the neutral result (present, posterior 0.5),
    // since dropping an image is the costly mistake. No allocation.
    PresenceResult Predict(const cv::Mat& feature) const;
    // Histogram and Predict in one; uses an internal buffer (not thread-safe).
    PresenceResult PredictMap(const cv::Mat& saliency_u8);

    // YAML text (cv::FileStorage; format version 2, the PCA basis in float).
    // Deserialize reads versions 1 and 2 and checks every field (format tag,
    // version, matrix shapes, finite values, positive-definite covariances)
    // and says what is wrong in *error.
    std::string Serialize() const;
    static std::optional<PresenceDetector> Deserialize(const std::string& text, std::string* error);

  private:
    struct ClassModel {
        cv::Mat mean;          // 1 x d, CV_64F (mu_i)
        cv::Mat covariance;    // d x d, CV_64F, regularised (Sigma_i)
        cv::Mat inverse;       // Sigma_i^-1
        double log_det = 0.0;  // ln |Sigma_i|
    };
    // Inverse and log-determinant from the covariance; false if not positive definite.
    static bool Factor(ClassModel* model);
    // Eq. 13 for one class; z holds d values.
    static double Discriminant(const double* z, const ClassModel& model, double prior);

    PresenceParams params_;
    bool trained_ = false;
    cv::Mat pca_mean_;      // 1 x 256, CV_64F
    cv::Mat eigenvectors_;  // d x 256, CV_64F: P_d^T
    ClassModel present_, absent_;
    cv::Mat histogram_;  // PredictMap's buffer
};

}  // namespace forager::perception

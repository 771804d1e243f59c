#include "perception/presence/presence_detector.hpp"

#include <algorithm>
#include <cmath>

namespace forager::perception {
namespace {

constexpr const char* kFormatTag = "forager-presence-detector";
constexpr int kFormatVersion = 2;  // 1: no log_histogram fields, basis in double text

bool AllFinite(const cv::Mat& m) { return cv::checkRange(m, true, nullptr, -1e300, 1e300); }

}  // namespace

void SaliencyHistogram(const cv::Mat& saliency_u8, cv::Mat& feature) {
    feature.create(1, kSaliencyHistogramBins, CV_32F);
    feature.setTo(0);
    if (saliency_u8.empty() || saliency_u8.type() != CV_8UC1) return;
    // Four partial counts: most pixels of a map share a few low levels, and
    // one counter per level would make every increment wait for the last.
    std::array<std::array<int, kSaliencyHistogramBins>, 4> partial{};
    for (int y = 0; y < saliency_u8.rows; ++y) {
        const std::uint8_t* p = saliency_u8.ptr<std::uint8_t>(y);
        int x = 0;
        for (; x + 4 <= saliency_u8.cols; x += 4) {
            ++partial[0][p[x]];
            ++partial[1][p[x + 1]];
            ++partial[2][p[x + 2]];
            ++partial[3][p[x + 3]];
        }
        for (; x < saliency_u8.cols; ++x) ++partial[0][p[x]];
    }
    std::array<int, kSaliencyHistogramBins> counts{};
    for (const auto& part : partial) {
        for (int j = 0; j < kSaliencyHistogramBins; ++j) {
            counts[static_cast<std::size_t>(j)] += part[static_cast<std::size_t>(j)];
        }
    }
    const float inv = 1.0f / static_cast<float>(saliency_u8.total());
    float* f = feature.ptr<float>(0);
    for (int j = 0; j < kSaliencyHistogramBins; ++j) {
        f[j] = static_cast<float>(counts[static_cast<std::size_t>(j)]) * inv;
    }
}

bool PresenceDetector::Factor(ClassModel* model) {
    const cv::Mat& cov = model->covariance;
    if (cov.empty() || cov.rows != cov.cols || !AllFinite(cov)) return false;
    cv::Mat eigenvalues, eigenvectors;
    if (!cv::eigen(cov, eigenvalues, eigenvectors)) return false;
    double log_det = 0.0;
    cv::Mat inv_values(eigenvalues.rows, 1, CV_64F);
    for (int i = 0; i < eigenvalues.rows; ++i) {
        const double l = eigenvalues.at<double>(i);
        if (!(l > 0.0) || !std::isfinite(l)) return false;
        log_det += std::log(l);
        inv_values.at<double>(i) = 1.0 / l;
    }
    // Sigma^-1 = V^T diag(1/lambda) V (rows of V are the eigenvectors).
    model->inverse = eigenvectors.t() * cv::Mat::diag(inv_values) * eigenvectors;
    model->log_det = log_det;
    return std::isfinite(log_det);
}

bool PresenceDetector::Train(const cv::Mat& features, const std::vector<bool>& labels,
                             std::string* error) {
    auto fail = [&](const std::string& why) {
        if (error) *error = why;
        return false;
    };
    if (features.cols != kSaliencyHistogramBins || features.channels() != 1 ||
        (features.depth() != CV_32F && features.depth() != CV_64F)) {
        return fail("features must be N x 256 CV_32F or CV_64F rows");
    }
    if (static_cast<std::size_t>(features.rows) != labels.size()) {
        return fail("features has " + std::to_string(features.rows) + " rows but there are " +
                    std::to_string(labels.size()) + " labels");
    }
    const auto n_present = std::count(labels.begin(), labels.end(), true);
    const auto n_absent = static_cast<std::ptrdiff_t>(labels.size()) - n_present;
    if (n_present < 2 || n_absent < 2) {
        return fail("need at least two training rows of each class (have " +
                    std::to_string(n_present) + " present, " + std::to_string(n_absent) +
                    " absent)");
    }
    if (!(params_.retained_variance > 0.0 && params_.retained_variance <= 1.0)) {
        return fail("retained_variance must be in (0, 1]");
    }
    if (!(params_.prior_present > 0.0 && params_.prior_present < 1.0)) {
        return fail("prior_present must be in (0, 1)");
    }
    if (params_.log_histogram && !(params_.log_floor > 0.0)) return fail("log_floor must be > 0");
    cv::Mat m;  // eq. 9: the feature matrix M, one training vector per row
    features.convertTo(m, CV_64F);
    if (!AllFinite(m)) return fail("features hold non-finite values");
    if (params_.log_histogram) {
        m = cv::max(m, 0.0) + params_.log_floor;
        cv::log(m, m);
    }

    // Eq. 10: the d principal components holding retained_variance of the variance.
    cv::PCA pca(m, cv::noArray(), cv::PCA::DATA_AS_ROW, params_.retained_variance);
    if (pca.eigenvectors.empty()) return fail("the training features do not vary");
    cv::Mat z = pca.project(m);
    const int d = z.cols;

    ClassModel models[2];
    for (int c = 0; c < 2; ++c) {
        const bool present = c == 0;
        cv::Mat rows;
        for (int i = 0; i < z.rows; ++i) {
            if (labels[static_cast<std::size_t>(i)] == present) rows.push_back(z.row(i));
        }
        cv::calcCovarMatrix(rows, models[c].covariance, models[c].mean,
                            cv::COVAR_NORMAL | cv::COVAR_ROWS | cv::COVAR_SCALE, CV_64F);
    }
    // Regularisation scaled by the data's own spread, so it means the same for every method.
    double mean_variance = 0.0;
    for (int j = 0; j < d; ++j) mean_variance += pca.eigenvalues.at<double>(j);
    mean_variance /= d;
    const double ridge = std::max(params_.covariance_regularisation * mean_variance, 1e-18);
    for (ClassModel& model : models) {
        model.covariance += cv::Mat::eye(d, d, CV_64F) * ridge;
        if (!Factor(&model)) return fail("a class covariance is not positive definite");
    }
    pca_mean_ = pca.mean.clone();
    // Rounded to float as Serialize stores it, so a read-back model predicts exactly the same.
    cv::Mat basis;
    pca.eigenvectors.convertTo(basis, CV_32F);
    basis.convertTo(eigenvectors_, CV_64F);
    present_ = models[0];
    absent_ = models[1];
    trained_ = true;
    return true;
}

double PresenceDetector::Discriminant(const double* z, const ClassModel& model, double prior) {
    // Eq. 13, g_i(Z) = -1/2 (Z - mu_i)^T Sigma_i^-1 (Z - mu_i) - 1/2 ln|Sigma_i| + ln P(Omega_i).
    // The -d/2 ln(2 pi) term is common to both classes and dropped; the paper
    // prints d/2 ln det Sigma_i, the Gaussian density (eq. 11, Duda et al.) has 1/2.
    const int d = model.mean.cols;
    const double* mu = model.mean.ptr<double>(0);
    std::array<double, kSaliencyHistogramBins> diff{};
    for (int j = 0; j < d; ++j) diff[static_cast<std::size_t>(j)] = z[j] - mu[j];
    double q = 0.0;
    for (int r = 0; r < d; ++r) {
        const double* row = model.inverse.ptr<double>(r);
        double acc = 0.0;
        for (int c = 0; c < d; ++c) acc += row[c] * diff[static_cast<std::size_t>(c)];
        q += diff[static_cast<std::size_t>(r)] * acc;
    }
    return -0.5 * q - 0.5 * model.log_det + std::log(prior);
}

PresenceResult PresenceDetector::Predict(const cv::Mat& feature) const {
    PresenceResult neutral;
    neutral.present = true;
    if (!trained_ || feature.total() != static_cast<std::size_t>(kSaliencyHistogramBins) ||
        feature.channels() != 1 || (feature.depth() != CV_32F && feature.depth() != CV_64F) ||
        !feature.isContinuous()) {
        return neutral;
    }
    const int d = eigenvectors_.rows;
    const double* mean = pca_mean_.ptr<double>(0);
    std::array<double, kSaliencyHistogramBins> centred{};
    for (int j = 0; j < kSaliencyHistogramBins; ++j) {
        const double x =
            feature.depth() == CV_32F ? feature.ptr<float>()[j] : feature.ptr<double>()[j];
        if (!std::isfinite(x)) return neutral;
        const double v = params_.log_histogram ? std::log(std::max(x, 0.0) + params_.log_floor) : x;
        centred[static_cast<std::size_t>(j)] = v - mean[j];
    }
    // Eq. 10: Z = P_d^T (X - mean).
    std::array<double, kSaliencyHistogramBins> z{};
    for (int k = 0; k < d; ++k) {
        const double* e = eigenvectors_.ptr<double>(k);
        double acc = 0.0;
        for (int j = 0; j < kSaliencyHistogramBins; ++j) {
            acc += e[j] * centred[static_cast<std::size_t>(j)];
        }
        z[static_cast<std::size_t>(k)] = acc;
    }
    PresenceResult r;
    // Eq. 12: g = g_w - g_w-bar.
    r.discriminant = Discriminant(z.data(), present_, params_.prior_present) -
                     Discriminant(z.data(), absent_, 1.0 - params_.prior_present);
    r.present = r.discriminant > 0.0;
    r.posterior = 1.0 / (1.0 + std::exp(-std::clamp(r.discriminant, -700.0, 700.0)));
    return r;
}

PresenceResult PresenceDetector::PredictMap(const cv::Mat& saliency_u8) {
    SaliencyHistogram(saliency_u8, histogram_);
    return Predict(histogram_);
}

std::string PresenceDetector::Serialize() const {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "format" << kFormatTag;
    fs << "version" << kFormatVersion;
    fs << "trained" << (trained_ ? 1 : 0);
    fs << "retained_variance" << params_.retained_variance;
    fs << "prior_present" << params_.prior_present;
    fs << "covariance_regularisation" << params_.covariance_regularisation;
    fs << "log_histogram" << (params_.log_histogram ? 1 : 0);
    fs << "log_floor" << params_.log_floor;
    if (trained_) {
        fs << "pca_mean" << pca_mean_;
        // The basis is most of the model: float text (9 digits) halves it, and
        // is plenty for unit basis vectors (projections good to 1e-7 relative);
        // the class statistics stay double, the covariances are checked for symmetry on reading.
        cv::Mat basis;
        eigenvectors_.convertTo(basis, CV_32F);
        fs << "pca_eigenvectors" << basis;
        fs << "present_mean" << present_.mean;
        fs << "present_covariance" << present_.covariance;
        fs << "absent_mean" << absent_.mean;
        fs << "absent_covariance" << absent_.covariance;
    }
    return fs.releaseAndGetString();
}

std::optional<PresenceDetector> PresenceDetector::Deserialize(const std::string& text,
                                                              std::string* error) {
    auto fail = [&](const std::string& why) -> std::optional<PresenceDetector> {
        if (error) *error = "presence model: " + why;
        return std::nullopt;
    };
    if (text.empty()) return fail("empty text");
    try {
        cv::FileStorage fs(
            text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
        if (!fs.isOpened()) return fail("not a YAML document");
        const cv::FileNode root = fs.root();
        if (!root.isMap()) return fail("not a YAML mapping");
        auto read_string = [&](const char* key, std::string* out) {
            const cv::FileNode node = fs[key];
            if (!node.isString()) return false;
            *out = static_cast<std::string>(node);
            return true;
        };
        auto read_real = [&](const char* key, double* out) {
            const cv::FileNode node = fs[key];
            if (!node.isReal() && !node.isInt()) return false;
            *out = static_cast<double>(node);
            return std::isfinite(*out);
        };
        std::string format;
        if (!read_string("format", &format) || format != kFormatTag) {
            return fail(std::string("missing or wrong 'format' (expected ") + kFormatTag + ")");
        }
        double version = 0.0, trained = 0.0;
        if (!read_real("version", &version) || (version != 1.0 && version != kFormatVersion)) {
            return fail("unsupported 'version' (expected 1 or " + std::to_string(kFormatVersion) +
                        ")");
        }
        PresenceParams params;
        if (!read_real("retained_variance", &params.retained_variance) ||
            !(params.retained_variance > 0.0 && params.retained_variance <= 1.0)) {
            return fail("'retained_variance' missing or outside (0, 1]");
        }
        if (!read_real("prior_present", &params.prior_present) ||
            !(params.prior_present > 0.0 && params.prior_present < 1.0)) {
            return fail("'prior_present' missing or outside (0, 1)");
        }
        if (!read_real("covariance_regularisation", &params.covariance_regularisation) ||
            params.covariance_regularisation < 0.0) {
            return fail("'covariance_regularisation' missing or negative");
        }
        if (version == 1.0) {
            params.log_histogram = false;  // version 1 models are of the raw histogram
        } else {
            double log_histogram = 0.0;
            if (!read_real("log_histogram", &log_histogram) ||
                (log_histogram != 0.0 && log_histogram != 1.0)) {
                return fail("'log_histogram' missing or not 0/1");
            }
            params.log_histogram = log_histogram == 1.0;
            if (!read_real("log_floor", &params.log_floor) || !(params.log_floor > 0.0)) {
                return fail("'log_floor' missing or not positive");
            }
        }
        if (!read_real("trained", &trained) || (trained != 0.0 && trained != 1.0)) {
            return fail("'trained' missing or not 0/1");
        }
        PresenceDetector detector(params);
        if (trained == 0.0) return detector;

        auto read_matrix = [&](const char* key, int rows, int cols, cv::Mat* out,
                               std::string* why) {
            const cv::FileNode node = fs[key];
            if (node.empty() || !node.isMap()) {
                *why = std::string("'") + key + "' missing or not a matrix";
                return false;
            }
            cv::Mat m;
            node >> m;
            if (m.empty() || m.channels() != 1) {
                *why = std::string("'") + key + "' is not a single-channel matrix";
                return false;
            }
            m.convertTo(m, CV_64F);
            if ((rows > 0 && m.rows != rows) || (cols > 0 && m.cols != cols)) {
                *why = std::string("'") + key + "' is " + std::to_string(m.rows) + " x " +
                       std::to_string(m.cols) + ", expected " +
                       (rows > 0 ? std::to_string(rows) : std::string("d")) + " x " +
                       (cols > 0 ? std::to_string(cols) : std::string("d"));
                return false;
            }
            if (!AllFinite(m)) {
                *why = std::string("'") + key + "' holds non-finite values";
                return false;
            }
            *out = m;
            return true;
        };
        std::string why;
        if (!read_matrix("pca_mean", 1, kSaliencyHistogramBins, &detector.pca_mean_, &why) ||
            !read_matrix("pca_eigenvectors", -1, kSaliencyHistogramBins, &detector.eigenvectors_,
                         &why)) {
            return fail(why);
        }
        const int d = detector.eigenvectors_.rows;
        if (d < 1 || d > kSaliencyHistogramBins) return fail("'pca_eigenvectors' has no rows");
        if (!read_matrix("present_mean", 1, d, &detector.present_.mean, &why) ||
            !read_matrix("present_covariance", d, d, &detector.present_.covariance, &why) ||
            !read_matrix("absent_mean", 1, d, &detector.absent_.mean, &why) ||
            !read_matrix("absent_covariance", d, d, &detector.absent_.covariance, &why)) {
            return fail(why);
        }
        for (ClassModel* model : {&detector.present_, &detector.absent_}) {
            const cv::Mat& c = model->covariance;
            if (cv::norm(c - c.t(), cv::NORM_INF) >
                1e-9 * std::max(1e-300, cv::norm(c, cv::NORM_INF))) {
                return fail("a class covariance is not symmetric");
            }
            if (!Factor(model)) return fail("a class covariance is not positive definite");
        }
        detector.trained_ = true;
        return detector;
    } catch (const cv::Exception& e) {
        return fail(std::string("unreadable YAML (") + e.err + ")");
    }
}

}  // namespace forager::perception

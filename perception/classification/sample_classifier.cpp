#include "perception/classification/sample_classifier.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <utility>

#include <opencv2/ml.hpp>

#include "perception/classification/probability.hpp"

namespace forager::perception {

namespace {

constexpr const char* kFormatName = "forager-sample-classifier";
// 3: eleven shape features (the paper's seven, vertical spread, luma spread,
// length and width in metres); 2 had eight, 1 seven.
constexpr int kFormatVersion = 3;

// A trained one-vs-one SVM in the stored form.
struct OvoModel {
    std::vector<int> classes;  // DetectionClass values, ascending
    cv::Mat sv;                // CV_32F rows
    std::vector<OneVsOnePair> pairs;
};

void KernelRow(const float* x, const cv::Mat& sv, std::vector<double>* k) {
    k->resize(static_cast<std::size_t>(sv.rows));
    for (int r = 0; r < sv.rows; ++r) {
        const float* s = sv.ptr<float>(r);
        double sum = 0.0;
        for (int d = 0; d < sv.cols; ++d) sum += std::min(x[d], s[d]);  // eq. 14
        (*k)[static_cast<std::size_t>(r)] = sum;
    }
}

void PairDecisions(const std::vector<OneVsOnePair>& pairs, const std::vector<double>& k,
                   std::vector<double>* decision) {
    decision->resize(pairs.size());
    for (std::size_t p = 0; p < pairs.size(); ++p) {
        const OneVsOnePair& f = pairs[p];
        double sum = -f.rho;
        for (std::size_t a = 0; a < f.alpha.size(); ++a) {
            sum += f.alpha[a] * k[static_cast<std::size_t>(f.sv_index[a])];
        }
        (*decision)[p] = sum;
    }
}

int VoteIndex(const std::vector<OneVsOnePair>& pairs, const std::vector<double>& decision,
              std::size_t class_count) {
    std::vector<int> votes(class_count, 0);
    for (std::size_t p = 0; p < pairs.size(); ++p) {
        ++votes[static_cast<std::size_t>(decision[p] > 0.0 ? pairs[p].i : pairs[p].j)];
    }
    // Ties go to the lower index, as OpenCV's predict does.
    return static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
}

bool TrainOvo(const cv::Mat& x, const std::vector<int>& y, const std::vector<int>& rows, double c,
              const ClassifierParams& params, OvoModel* model, std::string* error,
              cv::Ptr<cv::ml::SVM>* svm_out = nullptr) {
    cv::Mat xs(static_cast<int>(rows.size()), x.cols, CV_32F);
    cv::Mat ys(static_cast<int>(rows.size()), 1, CV_32S);
    std::vector<int> classes;
    for (std::size_t r = 0; r < rows.size(); ++r) {
        x.row(rows[r]).copyTo(xs.row(static_cast<int>(r)));
        ys.at<int>(static_cast<int>(r)) = y[static_cast<std::size_t>(rows[r])];
        classes.push_back(y[static_cast<std::size_t>(rows[r])]);
    }
    std::sort(classes.begin(), classes.end());
    classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
    if (classes.size() < 2) {
        *error = "training needs samples of at least two classes";
        return false;
    }
    try {
        cv::Ptr<cv::ml::SVM> svm = cv::ml::SVM::create();
        svm->setType(cv::ml::SVM::C_SVC);
        svm->setKernel(cv::ml::SVM::INTER);
        svm->setC(c);
        svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS,
                                              params.max_iterations, params.epsilon));
        if (params.background_weight != 1.0) {
            cv::Mat weights(static_cast<int>(classes.size()), 1, CV_64F, cv::Scalar(1.0));
            for (std::size_t i = 0; i < classes.size(); ++i) {
                if (classes[i] == static_cast<int>(DetectionClass::kBackground)) {
                    weights.at<double>(static_cast<int>(i)) = params.background_weight;
                }
            }
            svm->setClassWeights(weights);
        }
        if (!svm->train(xs, cv::ml::ROW_SAMPLE, ys)) {
            *error = "the SVM did not train";
            return false;
        }
        model->classes = classes;
        model->sv = svm->getSupportVectors().clone();
        model->pairs.clear();
        int dfi = 0;
        for (int i = 0; i < static_cast<int>(classes.size()); ++i) {
            for (int j = i + 1; j < static_cast<int>(classes.size()); ++j, ++dfi) {
                cv::Mat alpha, index;
                OneVsOnePair f;
                f.i = i;
                f.j = j;
                f.rho = svm->getDecisionFunction(dfi, alpha, index);
                alpha.convertTo(alpha, CV_64F);
                index.convertTo(index, CV_32S);
                f.alpha.assign(alpha.ptr<double>(), alpha.ptr<double>() + alpha.total());
                f.sv_index.assign(index.ptr<int>(), index.ptr<int>() + index.total());
                model->pairs.push_back(std::move(f));
            }
        }
        if (svm_out) *svm_out = svm;
    } catch (const cv::Exception& e) {
        *error = std::string("the SVM did not train: ") + e.what();
        return false;
    }
    return true;
}

// Object-detection F1: an object predicted as its own class is a true
// positive, an object label given to anything else a false positive, a
// missed or mislabelled object a false negative.
double ObjectF1(const std::vector<int>& truth, const std::vector<int>& predicted) {
    const int bg = static_cast<int>(DetectionClass::kBackground);
    double tp = 0, fp = 0, fn = 0;
    for (std::size_t s = 0; s < truth.size(); ++s) {
        if (truth[s] != bg && predicted[s] == truth[s]) {
            ++tp;
        } else {
            if (predicted[s] != bg) ++fp;
            if (truth[s] != bg) ++fn;
        }
    }
    return tp > 0 ? 2 * tp / (2 * tp + fp + fn) : 0.0;
}

double Percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const double pos = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

bool AllFinite(const cv::Mat& m) {
    if (m.empty()) return true;
    cv::Mat d;
    m.convertTo(d, CV_64F);
    return cv::checkRange(d);
}

}  // namespace

void SampleClassifier::Normalise(const std::vector<float>& raw, float* out) const {
    const int bins = feature_params_.chroma_bins;
    for (int i = 0; i < 2 * bins; ++i) out[i] = raw[static_cast<std::size_t>(i)];
    std::array<double, kShapeFeatureCount> z{};
    double row_mean = 0.0;
    for (int j = 0; j < kShapeFeatureCount; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        const double span = shape_hi_[ju] - shape_lo_[ju];
        const double v = raw[static_cast<std::size_t>(2 * bins + j)];
        z[ju] = span > 0.0 ? std::clamp((v - shape_lo_[ju]) / span, 0.0, 1.0) : 0.5;
        if (!std::isfinite(z[ju])) z[ju] = 0.5;
        row_mean += z[ju] / kShapeFeatureCount;
    }
    for (int j = 0; j < kShapeFeatureCount; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        double v = z[ju];
        if (shape_normalisation_ == ShapeNormalisation::kDoubleCentre) {
            // Double centring (3.3.3); +1 keeps HIK's arguments non-negative.
            v = std::max(0.0, v - row_mean - shape_mean_[ju] + grand_mean_ + 1.0);
        }
        out[2 * bins + j] = static_cast<float>(shape_weight_ * v);
    }
}

void SampleClassifier::Decisions(const float* x, std::vector<double>* decision) const {
    KernelRow(x, sv_, &k_scratch_);
    PairDecisions(pairs_, k_scratch_, decision);
}

std::optional<SampleClassifier> SampleClassifier::Train(const std::vector<TrainingSample>& samples,
                                                        const ClassifierParams& params,
                                                        std::string* error,
                                                        ClassifierTrainingReport* report) {
    std::string scratch_error;
    if (!error) error = &scratch_error;
    if (params.features.chroma_bins < 1 || params.features.chroma_bins > 256) {
        *error = "chroma_bins must be 1..256";
        return std::nullopt;
    }
    const int dim = FeatureDimension(params.features);
    const int bins = params.features.chroma_bins;
    for (const auto& s : samples) {
        if (static_cast<int>(s.features.size()) != dim) {
            *error = "a training sample has " + std::to_string(s.features.size()) +
                     " features, expected " + std::to_string(dim);
            return std::nullopt;
        }
        for (float v : s.features) {
            if (!std::isfinite(v)) {
                *error = "a training sample has a non-finite feature";
                return std::nullopt;
            }
        }
    }
    SampleClassifier c;
    c.feature_params_ = params.features;
    c.shape_normalisation_ = params.shape_normalisation;
    c.shape_weight_ = params.shape_weight;
    // Shape ranges from the 2nd to the 98th percentile: one huge blob does
    // not squeeze every other value into a corner of [0, 1].
    for (int j = 0; j < kShapeFeatureCount; ++j) {
        std::vector<double> column;
        column.reserve(samples.size());
        for (const auto& s : samples) column.push_back(s.features[static_cast<std::size_t>(2 * bins + j)]);
        c.shape_lo_[static_cast<std::size_t>(j)] = Percentile(column, 0.02);
        c.shape_hi_[static_cast<std::size_t>(j)] = Percentile(column, 0.98);
    }
    // Column means of the scaled values (the normaliser needs them first).
    c.shape_mean_.fill(0.0);
    c.grand_mean_ = 0.0;
    {
        SampleClassifier scaled = c;
        scaled.shape_normalisation_ = ShapeNormalisation::kMinMax;
        scaled.shape_weight_ = 1.0;
        std::vector<float> row(static_cast<std::size_t>(dim));
        for (const auto& s : samples) {
            scaled.Normalise(s.features, row.data());
            for (int j = 0; j < kShapeFeatureCount; ++j) {
                c.shape_mean_[static_cast<std::size_t>(j)] +=
                    row[static_cast<std::size_t>(2 * bins + j)] /
                    static_cast<double>(samples.size());
            }
        }
        for (double m : c.shape_mean_) c.grand_mean_ += m / kShapeFeatureCount;
    }

    const int n = static_cast<int>(samples.size());
    cv::Mat x(n, dim, CV_32F);
    std::vector<int> y(static_cast<std::size_t>(n));
    ClassifierTrainingReport rep;
    rep.samples = n;
    std::vector<float> raw;
    for (int s = 0; s < n; ++s) {
        c.Normalise(samples[static_cast<std::size_t>(s)].features, x.ptr<float>(s));
        y[static_cast<std::size_t>(s)] = static_cast<int>(samples[static_cast<std::size_t>(s)].label);
        const int label = y[static_cast<std::size_t>(s)];
        if (label < 0 || label >= kDetectionClassCount) {
            *error = "a training sample has an unknown class";
            return std::nullopt;
        }
        ++rep.samples_per_class[static_cast<std::size_t>(label)];
    }

    // Stratified folds.
    const int folds = std::max(params.cv_folds, 1);
    std::vector<int> fold(static_cast<std::size_t>(n), 0);
    {
        std::mt19937_64 rng(params.seed);
        for (int label = 0; label < kDetectionClassCount; ++label) {
            std::vector<int> members;
            for (int s = 0; s < n; ++s) {
                if (y[static_cast<std::size_t>(s)] == label) members.push_back(s);
            }
            std::shuffle(members.begin(), members.end(), rng);
            for (std::size_t m = 0; m < members.size(); ++m) {
                fold[static_cast<std::size_t>(members[m])] = static_cast<int>(m % static_cast<std::size_t>(folds));
            }
        }
    }

    std::vector<double> grid = params.c_grid;
    if (grid.empty()) grid.push_back(1.0);
    double best_c = grid[grid.size() / 2];
    double best_f1 = -1.0;
    // Held-out decision values per class pair (class values), at the best C.
    using PairKey = std::pair<int, int>;
    std::map<PairKey, std::pair<std::vector<double>, std::vector<bool>>> best_held_out;
    const bool cross_validate = folds >= 2 && n >= 2 * folds;
    if (cross_validate) {
        for (double cost : grid) {
            std::vector<int> predicted(static_cast<std::size_t>(n), static_cast<int>(DetectionClass::kBackground));
            std::map<PairKey, std::pair<std::vector<double>, std::vector<bool>>> held_out;
            bool trained_all = true;
            for (int f = 0; f < folds; ++f) {
                std::vector<int> train_rows, test_rows;
                for (int s = 0; s < n; ++s) {
                    (fold[static_cast<std::size_t>(s)] == f ? test_rows : train_rows).push_back(s);
                }
                OvoModel m;
                std::string fold_error;
                if (!TrainOvo(x, y, train_rows, cost, params, &m, &fold_error)) {
                    trained_all = false;
                    break;
                }
                std::vector<double> k, d;
                for (int s : test_rows) {
                    KernelRow(x.ptr<float>(s), m.sv, &k);
                    PairDecisions(m.pairs, k, &d);
                    predicted[static_cast<std::size_t>(s)] =
                        m.classes[static_cast<std::size_t>(VoteIndex(m.pairs, d, m.classes.size()))];
                    const int label = y[static_cast<std::size_t>(s)];
                    for (std::size_t p = 0; p < m.pairs.size(); ++p) {
                        const int ci = m.classes[static_cast<std::size_t>(m.pairs[p].i)];
                        const int cj = m.classes[static_cast<std::size_t>(m.pairs[p].j)];
                        if (label != ci && label != cj) continue;
                        auto& entry = held_out[{ci, cj}];
                        entry.first.push_back(d[p]);
                        entry.second.push_back(label == ci);
                    }
                }
            }
            if (!trained_all) continue;
            const double f1 = ObjectF1(y, predicted);
            if (f1 > best_f1) {
                best_f1 = f1;
                best_c = cost;
                best_held_out = std::move(held_out);
            }
        }
    }

    OvoModel final_model;
    std::vector<int> all(static_cast<std::size_t>(n));
    std::iota(all.begin(), all.end(), 0);
    cv::Ptr<cv::ml::SVM> svm;
    if (!TrainOvo(x, y, all, best_c, params, &final_model, error, &svm)) return std::nullopt;
    c.classes_ = final_model.classes;
    c.sv_ = final_model.sv;
    c.pairs_ = std::move(final_model.pairs);
    for (auto& p : c.pairs_) {
        const PairKey key{c.classes_[static_cast<std::size_t>(p.i)], c.classes_[static_cast<std::size_t>(p.j)]};
        const auto it = best_held_out.find(key);
        Sigmoid s;
        if (it != best_held_out.end()) s = FitSigmoid(it->second.first, it->second.second);
        p.sigmoid_a = s.a;
        p.sigmoid_b = s.b;
    }

    // The stored decision functions must vote as OpenCV's own predict.
    int agree = 0;
    std::vector<double> d;
    for (int s = 0; s < n; ++s) {
        c.Decisions(x.ptr<float>(s), &d);
        const int mine = c.classes_[static_cast<std::size_t>(VoteIndex(c.pairs_, d, c.classes_.size()))];
        const int theirs = static_cast<int>(std::lround(svm->predict(x.row(s))));
        agree += mine == theirs ? 1 : 0;
    }
    rep.vote_agreement = n > 0 ? static_cast<double>(agree) / n : 0.0;
    rep.chosen_c = best_c;
    rep.cv_f1 = std::max(best_f1, 0.0);
    rep.support_vectors = c.sv_.rows;
    if (report) *report = rep;
    return c;
}

ClassProbabilities SampleClassifier::Classify(const std::vector<float>& raw) const {
    ClassProbabilities out;
    const auto background = static_cast<std::size_t>(DetectionClass::kBackground);
    if (static_cast<int>(raw.size()) != FeatureDimension(feature_params_) || classes_.empty()) {
        out.p[background] = 1.0;
        out.best = DetectionClass::kBackground;
        out.best_probability = 1.0;
        return out;
    }
    x_scratch_.resize(raw.size());
    Normalise(raw, x_scratch_.data());
    Decisions(x_scratch_.data(), &d_scratch_);
    const int k = static_cast<int>(classes_.size());
    const auto ku = static_cast<std::size_t>(k);
    std::vector<double> r(ku * ku, 0.0);
    constexpr double kMinP = 1e-7;  // keeps the coupling away from 0 and 1
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
        const Sigmoid s{pairs_[p].sigmoid_a, pairs_[p].sigmoid_b};
        const double rij = std::clamp(s(d_scratch_[p]), kMinP, 1.0 - kMinP);
        const auto i = static_cast<std::size_t>(pairs_[p].i);
        const auto j = static_cast<std::size_t>(pairs_[p].j);
        r[i * ku + j] = rij;
        r[j * ku + i] = 1.0 - rij;
    }
    const std::vector<double> p = CouplePairwise(r, k);
    for (std::size_t i = 0; i < ku; ++i) out.p[static_cast<std::size_t>(classes_[i])] = p[i];
    const auto best = static_cast<std::size_t>(std::max_element(out.p.begin(), out.p.end()) - out.p.begin());
    out.best = static_cast<DetectionClass>(best);
    out.best_probability = out.p[best];
    return out;
}

DetectionClass SampleClassifier::Vote(const std::vector<float>& raw) const {
    if (static_cast<int>(raw.size()) != FeatureDimension(feature_params_) || classes_.empty()) {
        return DetectionClass::kBackground;
    }
    x_scratch_.resize(raw.size());
    Normalise(raw, x_scratch_.data());
    Decisions(x_scratch_.data(), &d_scratch_);
    return static_cast<DetectionClass>(
        classes_[static_cast<std::size_t>(VoteIndex(pairs_, d_scratch_, classes_.size()))]);
}

std::string SampleClassifier::Serialise() const {
    cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                   cv::FileStorage::FORMAT_YAML | cv::FileStorage::WRITE_BASE64);
    fs << "format" << kFormatName;
    fs << "version" << kFormatVersion;
    fs << "chroma_bins" << feature_params_.chroma_bins;
    fs << "chroma_soft_binning" << (feature_params_.soft_binning ? 1 : 0);
    fs << "chroma_reference_luma" << feature_params_.chroma_reference_luma;
    fs << "shape_normalisation"
       << (shape_normalisation_ == ShapeNormalisation::kDoubleCentre ? "double_centre" : "min_max");
    fs << "shape_weight" << shape_weight_;
    auto write_array = [&](const char* name, const std::array<double, kShapeFeatureCount>& a) {
        fs << name << "[:";
        for (double v : a) fs << v;
        fs << "]";
    };
    write_array("shape_lo", shape_lo_);
    write_array("shape_hi", shape_hi_);
    write_array("shape_mean", shape_mean_);
    fs << "grand_mean" << grand_mean_;
    fs << "classes" << "[:";
    for (int cl : classes_) fs << ToString(static_cast<DetectionClass>(cl));
    fs << "]";
    // Matrices in base64 (WRITE_BASE64): a third of the size of decimal text.
    fs << "support_vectors" << sv_;
    fs << "pairs" << "[";
    for (const auto& p : pairs_) {
        fs << "{";
        fs << "i" << p.i << "j" << p.j << "rho" << p.rho;
        fs << "sigmoid_a" << p.sigmoid_a << "sigmoid_b" << p.sigmoid_b;
        fs << "sv_index" << cv::Mat(p.sv_index, false).reshape(1, 1);
        fs << "alpha" << cv::Mat(p.alpha, false).reshape(1, 1);
        fs << "}";
    }
    fs << "]";
    return fs.releaseAndGetString();
}

std::optional<SampleClassifier> SampleClassifier::Parse(const std::string& text,
                                                        std::string* error) {
    std::string scratch_error;
    if (!error) error = &scratch_error;
    if (text.empty()) {
        *error = "the classifier model is empty";
        return std::nullopt;
    }
    SampleClassifier c;
    try {
        cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
        if (!fs.isOpened()) {
            *error = "the classifier model is not YAML";
            return std::nullopt;
        }
        auto fail = [&](const std::string& why) {
            *error = "classifier model: " + why;
            return std::nullopt;
        };
        const cv::FileNode root = fs.root();
        if (!root["format"].isString() || root["format"].string() != kFormatName) {
            return fail(std::string("no 'format: ") + kFormatName + "'");
        }
        if (!root["version"].isInt() || static_cast<int>(root["version"]) != kFormatVersion) {
            return fail("unsupported version (this build reads " + std::to_string(kFormatVersion) + ")");
        }
        if (!root["chroma_bins"].isInt()) return fail("chroma_bins missing");
        c.feature_params_.chroma_bins = static_cast<int>(root["chroma_bins"]);
        if (c.feature_params_.chroma_bins < 1 || c.feature_params_.chroma_bins > 256) {
            return fail("chroma_bins out of 1..256");
        }
        // Absent in the models written before it existed, which counted hard.
        const cv::FileNode soft = root["chroma_soft_binning"];
        if (soft.empty() || soft.isNone()) {
            c.feature_params_.soft_binning = false;
        } else if (soft.isInt() && (static_cast<int>(soft) == 0 || static_cast<int>(soft) == 1)) {
            c.feature_params_.soft_binning = static_cast<int>(soft) == 1;
        } else {
            return fail("chroma_soft_binning must be 0 or 1");
        }
        // Absent in the models written before it existed, whose chroma was not normalised.
        const cv::FileNode reference = root["chroma_reference_luma"];
        if (reference.empty() || reference.isNone()) {
            c.feature_params_.chroma_reference_luma = 0.0;
        } else if (reference.isReal() || reference.isInt()) {
            c.feature_params_.chroma_reference_luma = static_cast<double>(reference);
            if (!(c.feature_params_.chroma_reference_luma >= 0.0 &&
                  c.feature_params_.chroma_reference_luma <= 255.0)) {
                return fail("chroma_reference_luma out of 0..255");
            }
        } else {
            return fail("chroma_reference_luma is not a number");
        }
        if (!root["shape_normalisation"].isString()) return fail("shape_normalisation missing");
        const std::string norm = root["shape_normalisation"].string();
        if (norm == "double_centre") {
            c.shape_normalisation_ = ShapeNormalisation::kDoubleCentre;
        } else if (norm == "min_max") {
            c.shape_normalisation_ = ShapeNormalisation::kMinMax;
        } else {
            return fail("unknown shape_normalisation '" + norm + "'");
        }
        if (!root["shape_weight"].isReal() && !root["shape_weight"].isInt()) {
            return fail("shape_weight missing");
        }
        c.shape_weight_ = static_cast<double>(root["shape_weight"]);
        auto read_array = [&](const char* name, std::array<double, kShapeFeatureCount>* a) {
            const cv::FileNode node = root[name];
            if (!node.isSeq() || node.size() != kShapeFeatureCount) return false;
            for (int j = 0; j < kShapeFeatureCount; ++j) {
                if (!node[j].isReal() && !node[j].isInt()) return false;
                (*a)[static_cast<std::size_t>(j)] = static_cast<double>(node[j]);
                if (!std::isfinite((*a)[static_cast<std::size_t>(j)])) return false;
            }
            return true;
        };
        if (!read_array("shape_lo", &c.shape_lo_) || !read_array("shape_hi", &c.shape_hi_) ||
            !read_array("shape_mean", &c.shape_mean_)) {
            return fail("shape_lo, shape_hi and shape_mean need 7 finite numbers each");
        }
        c.grand_mean_ = static_cast<double>(root["grand_mean"]);
        if (!std::isfinite(c.shape_weight_) || !std::isfinite(c.grand_mean_)) {
            return fail("non-finite shape_weight or grand_mean");
        }
        const cv::FileNode classes = root["classes"];
        if (!classes.isSeq() || classes.size() < 2 || classes.size() > kDetectionClassCount) {
            return fail("classes: a list of 2 to 6 class names");
        }
        for (const auto& node : classes) {
            const auto cl = node.isString() ? ParseDetectionClass(node.string()) : std::nullopt;
            if (!cl) return fail("unknown class in 'classes'");
            const int v = static_cast<int>(*cl);
            if (!c.classes_.empty() && v <= c.classes_.back()) {
                return fail("classes must be listed once each, in the order hook, ball, tube, "
                            "stone, wood, background");
            }
            c.classes_.push_back(v);
        }
        if (!root["support_vectors"].isMap()) return fail("support_vectors missing");
        cv::read(root["support_vectors"], c.sv_);
        const int rows = c.sv_.rows;
        const int cols = c.sv_.cols;
        if (c.sv_.type() != CV_32F || rows < 1) return fail("support_vectors: a float matrix");
        if (cols != FeatureDimension(c.feature_params_)) {
            return fail("support vectors have " + std::to_string(cols) + " columns, chroma_bins " +
                        std::to_string(c.feature_params_.chroma_bins) + " needs " +
                        std::to_string(FeatureDimension(c.feature_params_)));
        }
        if (!AllFinite(c.sv_)) return fail("non-finite support vector");

        const cv::FileNode pairs = root["pairs"];
        const std::size_t k = c.classes_.size();
        if (!pairs.isSeq() || pairs.size() != k * (k - 1) / 2) {
            return fail("pairs: one per class pair (" + std::to_string(k * (k - 1) / 2) + ")");
        }
        int ei = 0, ej = 1;
        for (const auto& node : pairs) {
            OneVsOnePair p;
            if (!node.isMap()) return fail("a pair is not a map");
            p.i = static_cast<int>(node["i"]);
            p.j = static_cast<int>(node["j"]);
            if (p.i != ei || p.j != ej) return fail("pairs out of order");
            if (++ej >= static_cast<int>(k)) {
                ++ei;
                ej = ei + 1;
            }
            p.rho = static_cast<double>(node["rho"]);
            p.sigmoid_a = static_cast<double>(node["sigmoid_a"]);
            p.sigmoid_b = static_cast<double>(node["sigmoid_b"]);
            if (!std::isfinite(p.rho) || !std::isfinite(p.sigmoid_a) || !std::isfinite(p.sigmoid_b)) {
                return fail("non-finite rho or sigmoid");
            }
            if (!node["sv_index"].isMap() || !node["alpha"].isMap()) {
                return fail("a pair lacks sv_index or alpha");
            }
            cv::Mat index, alpha;
            cv::read(node["sv_index"], index);
            cv::read(node["alpha"], alpha);
            if (index.type() != CV_32S || alpha.type() != CV_64F || index.total() != alpha.total() ||
                index.total() > static_cast<std::size_t>(rows)) {
                return fail("a pair's sv_index and alpha differ in length or type");
            }
            for (std::size_t a = 0; a < index.total(); ++a) {
                const int sv_i = index.ptr<int>()[a];
                const double al = alpha.ptr<double>()[a];
                if (sv_i < 0 || sv_i >= rows) return fail("sv_index out of range");
                if (!std::isfinite(al)) return fail("non-finite alpha");
                p.sv_index.push_back(sv_i);
                p.alpha.push_back(al);
            }
            c.pairs_.push_back(std::move(p));
        }
    } catch (const cv::Exception& e) {
        *error = std::string("classifier model does not parse: ") + e.what();
        return std::nullopt;
    }
    return c;
}

}  // namespace forager::perception

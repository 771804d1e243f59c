// Classification (3.2.3): features of a blob, Platt sigmoids, pairwise
// coupling, the HIK SVM with probabilities, and its model text.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "perception/classification/features.hpp"
#include "perception/classification/probability.hpp"
#include "perception/classification/sample_classifier.hpp"

namespace {

using namespace forager::perception;

TEST(Features, GivenAOneColourBlobWhenComputedThenEachHistogramHasOneFullBin) {
    BlobCandidate c;
    c.ycrcb = cv::Mat(10, 10, CV_8UC3, cv::Scalar(100, 200, 40));  // Y, Cr, Cb
    c.mask = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
    c.mask(cv::Rect(2, 2, 5, 5)).setTo(255);
    c.shape.area_px = 25;
    c.shape.perimeter_px = 20;
    c.shape.solidity = 1.0;
    FeatureParams p;
    p.chroma_bins = 16;
    p.soft_binning = false;
    p.chroma_reference_luma = 0.0;  // the paper's histograms, chroma as it is
    std::vector<float> f;
    ComputeFeatures(c, p, &f);
    ASSERT_EQ(static_cast<int>(f.size()), FeatureDimension(p));
    EXPECT_FLOAT_EQ(f[40 * 16 / 256], 1.0f);        // Cb = 40
    EXPECT_FLOAT_EQ(f[16 + 200 * 16 / 256], 1.0f);  // Cr = 200
    double sum = 0;
    for (int i = 0; i < 32; ++i) sum += f[static_cast<std::size_t>(i)];
    EXPECT_NEAR(sum, 2.0, 1e-6);
    EXPECT_FLOAT_EQ(f[32 + static_cast<int>(ShapeFeature::kAreaOverPerimeter)], 1.25f);
    EXPECT_FLOAT_EQ(f[32 + static_cast<int>(ShapeFeature::kSolidity)], 1.0f);
}

// One-colour blob's histogram intersection with the same blob shifted by `shift` chroma levels.
double ShiftedIntersection(const FeatureParams& p, int cb, int shift) {
    BlobCandidate a, b;
    a.ycrcb = cv::Mat(6, 6, CV_8UC3, cv::Scalar(100, 128, cb));
    b.ycrcb = cv::Mat(6, 6, CV_8UC3, cv::Scalar(100, 128, cb + shift));
    a.mask = b.mask = cv::Mat(6, 6, CV_8UC1, cv::Scalar(255));
    std::vector<float> fa, fb;
    ComputeFeatures(a, p, &fa);
    ComputeFeatures(b, p, &fb);
    double k = 0.0;
    for (int i = 0; i < p.chroma_bins; ++i) {
        k += std::min(fa[static_cast<std::size_t>(i)], fb[static_cast<std::size_t>(i)]);
    }
    return k;
}

// A blob of one colour (BGR), as the localizer hands it over: YCrCb pixels and a full mask.
BlobCandidate OneColourBlob(const cv::Scalar& bgr) {
    BlobCandidate c;
    const cv::Mat pixels(8, 8, CV_8UC3, bgr);
    cv::cvtColor(pixels, c.ycrcb, cv::COLOR_BGR2YCrCb);
    c.mask = cv::Mat(8, 8, CV_8UC1, cv::Scalar(255));
    cv::Mat luma;
    cv::extractChannel(c.ycrcb, luma, 0);
    c.shape = MeasureBlob(c.mask, luma);
    return c;
}

double ChromaIntersection(const std::vector<float>& a, const std::vector<float>& b, int bins) {
    double k = 0.0;
    for (int i = 0; i < 2 * bins; ++i) {
        k += std::min(a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)]);
    }
    return k;
}

TEST(Features, GivenAGroundSampleDistanceWhenComputedThenTheBlobsSizeIsInMetres) {
    BlobCandidate c;
    c.ycrcb = cv::Mat(10, 10, CV_8UC3, cv::Scalar(100, 200, 40));
    c.mask = cv::Mat(10, 10, CV_8UC1, cv::Scalar(255));
    c.shape.major_axis_px = 50.0;
    c.shape.minor_axis_px = 20.0;
    c.shape.luma_spread = 0.2;
    c.metres_per_px = 0.002;  // 1.2 m from a 600 px focal length
    FeatureParams p;
    std::vector<float> f;
    ComputeFeatures(c, p, &f);
    const int shape = 2 * p.chroma_bins;
    EXPECT_NEAR(f[static_cast<std::size_t>(shape + static_cast<int>(ShapeFeature::kLengthMetres))], 0.10, 1e-6);
    EXPECT_NEAR(f[static_cast<std::size_t>(shape + static_cast<int>(ShapeFeature::kWidthMetres))], 0.04, 1e-6);
    EXPECT_NEAR(f[static_cast<std::size_t>(shape + static_cast<int>(ShapeFeature::kLumaSpread))], 0.2, 1e-6);
    // The same blob in pixels twice as far away is twice as large.
    c.metres_per_px = 0.004;
    ComputeFeatures(c, p, &f);
    EXPECT_NEAR(f[static_cast<std::size_t>(shape + static_cast<int>(ShapeFeature::kLengthMetres))], 0.20, 1e-6);
    EXPECT_FLOAT_EQ(f[static_cast<std::size_t>(shape + static_cast<int>(ShapeFeature::kMajorAxisLength))], 50.0f);
}

TEST(Features, GivenTheSameColourInSunAndInShadeWhenNormalisedThenTheChromaHistogramsAgree) {
    // The orange tube lit, and at 40 % of that light under a tree.
    const BlobCandidate sun = OneColourBlob(cv::Scalar(20, 105, 255));
    const BlobCandidate shade = OneColourBlob(cv::Scalar(8, 42, 102));
    FeatureParams normalised;
    ASSERT_GT(normalised.chroma_reference_luma, 0.0);  // on by default
    FeatureParams raw = normalised;
    raw.chroma_reference_luma = 0.0;
    std::vector<float> a, b;
    ComputeFeatures(sun, raw, &a);
    ComputeFeatures(shade, raw, &b);
    const double raw_k = ChromaIntersection(a, b, raw.chroma_bins);
    ComputeFeatures(sun, normalised, &a);
    ComputeFeatures(shade, normalised, &b);
    const double normalised_k = ChromaIntersection(a, b, normalised.chroma_bins);
    EXPECT_LT(raw_k, 0.5);         // of 2: shade moves the chroma several bins toward grey
    EXPECT_GT(normalised_k, 1.6);  // the same colour, whatever the light
    // A grey blob stays grey at any gain.
    ComputeFeatures(OneColourBlob(cv::Scalar(60, 60, 60)), normalised, &a);
    ComputeFeatures(OneColourBlob(cv::Scalar(200, 200, 200)), normalised, &b);
    EXPECT_GT(ChromaIntersection(a, b, normalised.chroma_bins), 1.9);
}

TEST(Features, GivenSoftBinningWhenTheChromaShiftsByOneLevelThenTheHistogramBarelyChanges) {
    FeatureParams soft;  // soft binning is the default
    ASSERT_TRUE(soft.soft_binning);
    soft.chroma_bins = 16;
    soft.chroma_reference_luma = 0.0;  // chroma levels as they are
    FeatureParams hard = soft;
    hard.soft_binning = false;
    // 47 -> 48 crosses a bin border of the 16 hard bins (16 levels each).
    EXPECT_DOUBLE_EQ(ShiftedIntersection(hard, 47, 1), 0.0);
    EXPECT_GT(ShiftedIntersection(soft, 47, 1), 0.9);
    // Each histogram still sums to one, split over the two nearest bins.
    BlobCandidate c;
    c.ycrcb = cv::Mat(4, 4, CV_8UC3, cv::Scalar(100, 200, 40));
    c.mask = cv::Mat(4, 4, CV_8UC1, cv::Scalar(255));
    std::vector<float> f;
    ComputeFeatures(c, soft, &f);
    double cb_sum = 0.0;
    int cb_used = 0;
    for (int i = 0; i < soft.chroma_bins; ++i) {
        cb_sum += f[static_cast<std::size_t>(i)];
        cb_used += f[static_cast<std::size_t>(i)] > 0.0f ? 1 : 0;
    }
    EXPECT_NEAR(cb_sum, 1.0, 1e-6);
    EXPECT_EQ(cb_used, 2);
    EXPECT_GT(f[40 * 16 / 256], 0.9f);  // Cb = 40 lies near the centre of bin 2
}

TEST(Probability, GivenSamplesFromAKnownSigmoidWhenFittedThenItIsRecovered) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-4.0, 4.0), coin(0.0, 1.0);
    const Sigmoid truth{-1.5, 0.4};
    std::vector<double> f;
    std::vector<bool> y;
    for (int i = 0; i < 20000; ++i) {
        f.push_back(u(rng));
        y.push_back(coin(rng) < truth(f.back()));
    }
    const Sigmoid fit = FitSigmoid(f, y);
    EXPECT_NEAR(fit.a, truth.a, 0.1);
    EXPECT_NEAR(fit.b, truth.b, 0.1);
    // One class only: the default.
    const Sigmoid none = FitSigmoid({1.0, 2.0}, {true, true});
    EXPECT_DOUBLE_EQ(none.a, -1.0);
}

TEST(Probability, GivenConsistentPairwiseProbabilitiesWhenCoupledThenTheTrueDistributionComesBack) {
    const std::vector<double> truth = {0.5, 0.3, 0.15, 0.05};
    const int k = 4;
    std::vector<double> r(16, 0.0);
    for (int i = 0; i < k; ++i) {
        for (int j = 0; j < k; ++j) {
            if (i != j) r[static_cast<std::size_t>(i * k + j)] = truth[i] / (truth[i] + truth[j]);
        }
    }
    const auto p = CouplePairwise(r, k);
    ASSERT_EQ(p.size(), 4u);
    for (int i = 0; i < k; ++i) EXPECT_NEAR(p[i], truth[i], 0.01);
}

// Synthetic blobs: each class a colour (one Cb/Cr bin pair) with jitter and a shape.
// The synthetic samples below have 16 bins per chroma histogram.
ClassifierParams Params16() {
    ClassifierParams p;
    p.features.chroma_bins = 16;
    return p;
}

std::vector<TrainingSample> Synthetic(int per_class, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    const int bins = 16;
    const int cb_bin[6] = {8, 10, 5, 3, 6, 7};
    const int cr_bin[6] = {8, 12, 13, 9, 10, 7};
    const double elong[6] = {0.9, 0.2, 0.95, 0.4, 0.3, 0.6};
    std::vector<TrainingSample> out;
    for (int c = 0; c < 6; ++c) {
        for (int n = 0; n < per_class; ++n) {
            TrainingSample s;
            s.label = static_cast<DetectionClass>(c);
            s.features.assign(2 * bins + kShapeFeatureCount, 0.0f);
            const int cb = std::clamp(cb_bin[c] + static_cast<int>(std::lround(0.4 * noise(rng))), 0, 15);
            const int cr = std::clamp(cr_bin[c] + static_cast<int>(std::lround(0.4 * noise(rng))), 0, 15);
            s.features[static_cast<std::size_t>(cb)] = 0.8f;
            s.features[static_cast<std::size_t>(std::min(cb + 1, 15))] += 0.2f;
            s.features[static_cast<std::size_t>(bins + cr)] = 1.0f;
            const double area = 50 + 20 * std::fabs(noise(rng));
            s.features[32 + 0] = static_cast<float>(area / 30.0);
            s.features[32 + 1] = static_cast<float>(0.9 + 0.03 * noise(rng));
            s.features[32 + 2] = static_cast<float>(std::clamp(elong[c] + 0.05 * noise(rng), 0.0, 0.99));
            s.features[32 + 3] = static_cast<float>(0.5 + 0.1 * noise(rng));
            s.features[32 + 4] = 30.0f;
            s.features[32 + 5] = static_cast<float>(12 + 2 * noise(rng));
            s.features[32 + 6] = static_cast<float>(0.7 + 0.05 * noise(rng));
            // Vertical spread: the elongated classes stand upright.
            s.features[32 + 7] = static_cast<float>(std::clamp(0.5 + 0.4 * (elong[c] - 0.5) +
                                                                   0.05 * noise(rng), 0.05, 0.95));
            out.push_back(std::move(s));
        }
    }
    return out;
}

TEST(SampleClassifier, GivenSeparableClassesWhenTrainedThenHeldOutBlobsAreClassifiedWithCalibratedProbabilities) {
    ClassifierParams params = Params16();
    std::string error;
    ClassifierTrainingReport report;
    const auto c = SampleClassifier::Train(Synthetic(30, 1), params, &error, &report);
    ASSERT_TRUE(c) << error;
    EXPECT_EQ(c->class_count(), 6);
    EXPECT_DOUBLE_EQ(report.vote_agreement, 1.0);  // our decision functions are OpenCV's
    EXPECT_GT(report.cv_f1, 0.9);
    int correct = 0, total = 0;
    for (const auto& s : Synthetic(10, 2)) {
        const auto p = c->Classify(s.features);
        double sum = 0;
        for (double v : p.p) sum += v;
        EXPECT_NEAR(sum, 1.0, 1e-6);
        correct += p.best == s.label ? 1 : 0;
        ++total;
    }
    EXPECT_GE(correct, total * 9 / 10);
    // A vector of the wrong size is background.
    EXPECT_EQ(c->Classify(std::vector<float>(5, 0.0f)).best, DetectionClass::kBackground);
}

TEST(SampleClassifier, GivenATrainedModelWhenSerialisedAndParsedThenItClassifiesIdentically) {
    std::string error;
    const auto c = SampleClassifier::Train(Synthetic(15, 4), Params16(), &error);
    ASSERT_TRUE(c) << error;
    const std::string text = c->Serialise();
    const auto back = SampleClassifier::Parse(text, &error);
    ASSERT_TRUE(back) << error;
    EXPECT_EQ(back->feature_params().soft_binning, c->feature_params().soft_binning);
    EXPECT_DOUBLE_EQ(back->feature_params().chroma_reference_luma,
                     c->feature_params().chroma_reference_luma);
    // A model written before soft binning existed was trained on hard bins.
    std::string old_text = text;
    const auto at = old_text.find("chroma_soft_binning");
    ASSERT_NE(at, std::string::npos);
    old_text.erase(at, old_text.find('\n', at) - at + 1);
    const auto old_model = SampleClassifier::Parse(old_text, &error);
    ASSERT_TRUE(old_model) << error;
    EXPECT_FALSE(old_model->feature_params().soft_binning);
    for (const auto& s : Synthetic(3, 5)) {
        const auto a = c->Classify(s.features);
        const auto b = back->Classify(s.features);
        EXPECT_EQ(a.best, b.best);
        for (int i = 0; i < kDetectionClassCount; ++i) {
            EXPECT_NEAR(a.p[static_cast<std::size_t>(i)], b.p[static_cast<std::size_t>(i)], 1e-6);
        }
    }
}

TEST(SampleClassifier, GivenHostileModelTextWhenParsedThenItIsRefusedWithAReason) {
    std::string error;
    EXPECT_FALSE(SampleClassifier::Parse("", &error));
    EXPECT_FALSE(error.empty());
    EXPECT_FALSE(SampleClassifier::Parse("%YAML:1.0\nformat: something-else\n", &error));
    EXPECT_NE(error.find("format"), std::string::npos) << error;
    EXPECT_FALSE(SampleClassifier::Parse("\x01\x02garbage{{{[[[", &error));
    const auto c = SampleClassifier::Train(Synthetic(8, 6), Params16(), &error);
    ASSERT_TRUE(c) << error;
    const std::string text = c->Serialise();
    // Truncated at many places: refused or, where still whole, a working model; never a crash.
    for (std::size_t cut = 0; cut < text.size(); cut += std::max<std::size_t>(1, text.size() / 97)) {
        const auto m = SampleClassifier::Parse(text.substr(0, cut), &error);
        if (m) m->Classify(std::vector<float>(FeatureDimension(m->feature_params()), 0.1f));
    }
    std::string wrong = text;
    const auto at = wrong.find("chroma_bins: 16");
    ASSERT_NE(at, std::string::npos);
    wrong.replace(at, 15, "chroma_bins: 12");
    EXPECT_FALSE(SampleClassifier::Parse(wrong, &error));
    EXPECT_NE(error.find("columns"), std::string::npos) << error;
}

TEST(SampleClassifier, GivenOneClassOrBadSamplesWhenTrainedThenItFailsWithAReason) {
    std::string error;
    auto one = Synthetic(5, 7);
    one.resize(5);  // hooks only
    EXPECT_FALSE(SampleClassifier::Train(one, Params16(), &error));
    EXPECT_NE(error.find("two classes"), std::string::npos) << error;
    auto bad = Synthetic(5, 8);
    bad[3].features.pop_back();
    EXPECT_FALSE(SampleClassifier::Train(bad, Params16(), &error));
    bad = Synthetic(5, 8);
    bad[3].features[2] = std::nanf("");
    EXPECT_FALSE(SampleClassifier::Train(bad, Params16(), &error));
}

}  // namespace

// Presence detection: trained on a few synthetic grass images with and
// without a coloured disc, it separates held-out images; the model survives
// a YAML round trip; bad model text is refused with a reason.

#include "perception/presence/presence_detector.hpp"

#include <gtest/gtest.h>

#include "perception/saliency/saliency.hpp"
#include "tests/unit/perception/synthetic_grass.hpp"

namespace forager::perception {
namespace {

using test_images::Disc;
using test_images::GrassImage;

cv::Mat Feature(SaliencyComputer& computer, const cv::Mat& image) {
    cv::Mat map, feature;
    computer.Compute(image, map);
    SaliencyHistogram(map, feature);
    return feature;
}

cv::Mat SceneImage(std::uint64_t seed, bool with_disc) {
    cv::RNG rng(seed * 7919 + 1);
    Disc disc;
    if (with_disc) {
        disc.centre = {rng.uniform(30, 130), rng.uniform(30, 90)};
        disc.radius_px = rng.uniform(6, 12);
    }
    return GrassImage({160, 120}, seed, disc);
}

struct TrainingSet {
    cv::Mat features;
    std::vector<bool> labels;
};

TrainingSet MakeSet(SaliencyComputer& computer, std::uint64_t first_seed, int per_class) {
    TrainingSet set;
    for (int i = 0; i < per_class; ++i) {
        for (bool present : {true, false}) {
            set.features.push_back(Feature(
                computer,
                SceneImage(first_seed + static_cast<std::uint64_t>(2 * i) + (present ? 0 : 1),
                           present)));
            set.labels.push_back(present);
        }
    }
    return set;
}

TEST(SaliencyHistogram, IsNormalisedAndCountsLevels) {
    cv::Mat map(10, 10, CV_8UC1, cv::Scalar(0));
    map.rowRange(0, 3).setTo(255);
    cv::Mat f;
    SaliencyHistogram(map, f);
    ASSERT_EQ(f.cols, 256);
    EXPECT_FLOAT_EQ(f.at<float>(0), 0.7f);
    EXPECT_FLOAT_EQ(f.at<float>(255), 0.3f);
    EXPECT_NEAR(cv::sum(f)[0], 1.0, 1e-6);
}

TEST(PresenceDetector, SeparatesHeldOutDiscAndGrassImages) {
    // Given a detector trained on 12 + 12 FT-saliency histograms
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 100, 12);
    PresenceDetector detector;
    std::string error;
    ASSERT_TRUE(detector.Train(train.features, train.labels, &error)) << error;
    EXPECT_GE(detector.components(), 1);
    EXPECT_LT(detector.components(), 256);
    // When it sees 8 + 8 images it has not seen
    const TrainingSet test = MakeSet(ft, 1000, 8);
    int correct = 0;
    for (int i = 0; i < test.features.rows; ++i) {
        const PresenceResult r = detector.Predict(test.features.row(i));
        if (r.present == test.labels[static_cast<std::size_t>(i)]) ++correct;
        EXPECT_GE(r.posterior, 0.0);
        EXPECT_LE(r.posterior, 1.0);
        EXPECT_EQ(r.present, r.posterior > 0.5);
    }
    // Then (nearly) all are classified right
    EXPECT_GE(correct, test.features.rows - 1) << correct << " of " << test.features.rows;
}

TEST(PresenceDetector, PredictMapEqualsHistogramThenPredict) {
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 200, 6);
    PresenceDetector detector;
    ASSERT_TRUE(detector.Train(train.features, train.labels, nullptr));
    cv::Mat map;
    ft.Compute(SceneImage(999, true), map);
    cv::Mat f;
    SaliencyHistogram(map, f);
    EXPECT_DOUBLE_EQ(detector.PredictMap(map).discriminant, detector.Predict(f).discriminant);
}

TEST(PresenceDetector, PriorShiftsTheDecision) {
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 300, 6);
    PresenceDetector detector;
    ASSERT_TRUE(detector.Train(train.features, train.labels, nullptr));
    const cv::Mat f = train.features.row(0);
    const double g_equal = detector.Predict(f).discriminant;
    detector.set_prior_present(0.9);
    // ln(0.9/0.1) added to g (eq. 12)
    EXPECT_NEAR(detector.Predict(f).discriminant - g_equal, std::log(9.0), 1e-9);
}

TEST(PresenceDetector, RefusesUntrainableSets) {
    PresenceDetector detector;
    std::string error;
    cv::Mat one_class(4, 256, CV_32F, cv::Scalar(1.0f / 256));
    EXPECT_FALSE(detector.Train(one_class, {true, true, true, true}, &error));
    EXPECT_NE(error.find("two training rows"), std::string::npos) << error;
    EXPECT_FALSE(detector.Train(cv::Mat(4, 10, CV_32F), {true, true, false, false}, &error));
    EXPECT_FALSE(detector.Train(one_class, {true, false}, &error));
    EXPECT_FALSE(detector.trained());
    // An untrained detector keeps every image (the safe answer)
    EXPECT_TRUE(detector.Predict(one_class.row(0)).present);
}

TEST(PresenceDetector, SerialisationRoundTripGivesSameDecisions) {
    // Given a trained detector
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 400, 8);
    PresenceDetector detector;
    ASSERT_TRUE(detector.Train(train.features, train.labels, nullptr));
    // When written to text and read back
    const std::string text = detector.Serialize();
    std::string error;
    const std::optional<PresenceDetector> loaded = PresenceDetector::Deserialize(text, &error);
    // Then it is the same model
    ASSERT_TRUE(loaded.has_value()) << error;
    EXPECT_TRUE(loaded->trained());
    EXPECT_EQ(loaded->components(), detector.components());
    EXPECT_EQ(loaded->Serialize(), text);
    for (int i = 0; i < train.features.rows; ++i) {
        EXPECT_NEAR(loaded->Predict(train.features.row(i)).discriminant,
                    detector.Predict(train.features.row(i)).discriminant, 1e-9);
    }
}

TEST(PresenceDetector, UntrainedModelRoundTrips) {
    PresenceParams p;
    p.prior_present = 0.3;
    const std::string text = PresenceDetector(p).Serialize();
    std::string error;
    const auto loaded = PresenceDetector::Deserialize(text, &error);
    ASSERT_TRUE(loaded.has_value()) << error;
    EXPECT_FALSE(loaded->trained());
    EXPECT_DOUBLE_EQ(loaded->params().prior_present, 0.3);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
    return text;
}

TEST(PresenceDetector, CorruptedModelTextIsAnError) {
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 500, 6);
    PresenceDetector detector;
    ASSERT_TRUE(detector.Train(train.features, train.labels, nullptr));
    const std::string good = detector.Serialize();
    ASSERT_TRUE(PresenceDetector::Deserialize(good, nullptr).has_value());

    const std::vector<std::pair<std::string, std::string>> bad = {
        {"", "empty"},
        {"this is: [not: a model", "garbage"},
        {"%YAML:1.0\n---\nformat: something-else\n", "format"},
        {Replace(good, "version: 2", "version: 7"), "version"},
        {Replace(good, "log_histogram: 1", "log_histogram: 3"), "log_histogram"},
        {Replace(good, "prior_present: 5.0000000000000000e-01", "prior_present: 1.5"), "prior"},
        {Replace(good, "absent_covariance", "absent_covarianceX"), "absent_covariance"},
        {good.substr(0, good.size() / 2), "truncated"},
        {Replace(good, "pca_mean: !!opencv-matrix\n   rows: 1\n   cols: 256",
                 "pca_mean: !!opencv-matrix\n   rows: 1\n   cols: 255"),
         "pca_mean shape"},
    };
    for (const auto& [text, what] : bad) {
        std::string error;
        const auto loaded = PresenceDetector::Deserialize(text, &error);
        EXPECT_FALSE(loaded.has_value()) << what;
        EXPECT_NE(error.find("presence model"), std::string::npos) << what << ": " << error;
    }
}

TEST(PresenceDetector, NegativeDefiniteCovarianceIsRefused) {
    SaliencyComputer ft(SaliencyMethod::kFt);
    const TrainingSet train = MakeSet(ft, 600, 6);
    PresenceDetector detector;
    ASSERT_TRUE(detector.Train(train.features, train.labels, nullptr));
    std::string text = detector.Serialize();
    // Flip the sign of the first covariance entry's mantissa: no longer positive definite.
    const auto key = text.find("present_covariance");
    ASSERT_NE(key, std::string::npos);
    const auto data = text.find("data: [", key);
    ASSERT_NE(data, std::string::npos);
    text.insert(data + 8, "-");
    std::string error;
    EXPECT_FALSE(PresenceDetector::Deserialize(text, &error).has_value());
    EXPECT_NE(error.find("presence model"), std::string::npos) << error;
}

}  // namespace
}  // namespace forager::perception

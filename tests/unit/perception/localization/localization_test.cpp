// Localization (3.2.2) on synthetic frames whose saliency map is given, so
// each rule of the stage is seen on its own.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "perception/localization/localization.hpp"

namespace {

using forager::perception::BlobCandidate;
using forager::perception::Localizer;
using forager::perception::LocalizationParams;
using forager::perception::MeasureBlob;

// A grass-green frame with a pink disc, and a saliency map that is high on the disc.
struct Scene {
    cv::Mat bgr{480, 640, CV_8UC3, cv::Scalar(40, 120, 60)};
    cv::Mat saliency{480, 640, CV_8UC1, cv::Scalar(30)};

    void Disc(cv::Point centre, int radius, int saliency_value) {
        cv::circle(bgr, centre, radius, cv::Scalar(180, 90, 230), cv::FILLED);
        cv::circle(saliency, centre, radius, cv::Scalar(saliency_value), cv::FILLED);
    }
};

TEST(Localization, GivenOneSalientDiscWhenLocalizedThenOneCandidateAtItsCentre) {
    Scene s;
    s.Disc({300, 200}, 8, 255);
    LocalizationParams params;
    params.edge_refinement = true;  // the paper's step 4
    Localizer localizer(params);
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_NEAR(c[0].centre_x_px, 300.0, 1.0);
    EXPECT_NEAR(c[0].centre_y_px, 200.0, 1.0);
    // The refined mask holds the disc and its edge outline (Canny pixels, closed by one
    // dilation): at most two pixels beyond the radius.
    EXPECT_GE(c[0].shape.area_px, M_PI * 8 * 8);
    EXPECT_LE(c[0].shape.area_px, M_PI * 10 * 10);
    EXPECT_GT(c[0].shape.solidity, 0.85);
    EXPECT_LT(c[0].shape.eccentricity, 0.4);
    EXPECT_NEAR(c[0].shape.major_axis_px, 18.0, 3.0);
    EXPECT_EQ(c[0].mask.size(), c[0].roi.size());
    EXPECT_EQ(c[0].ycrcb.size(), c[0].roi.size());
}

TEST(Localization, GivenNoEdgeRefinementWhenLocalizedThenTheMaskIsTheSaliencyBlob) {
    Scene s;
    s.Disc({300, 200}, 8, 255);
    Localizer localizer;  // defaults: edge_refinement off
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_FALSE(c[0].refined);
    EXPECT_NEAR(c[0].centre_x_px, 300.0, 0.5);
    EXPECT_NEAR(c[0].centre_y_px, 200.0, 0.5);
    EXPECT_EQ(c[0].shape.area_px, static_cast<double>(cv::countNonZero(s.saliency == 255)));
    EXPECT_EQ(c[0].mask.size(), c[0].roi.size());
}

TEST(Localization, GivenBlobsUnderNuTimesTheMaximumWhenLocalizedThenOnlyTheStrongOnesCount) {
    Scene s;
    s.Disc({100, 100}, 6, 255);
    s.Disc({400, 300}, 6, 204);     // under nu = 0.86
    s.Disc({500, 100}, 6, 230);     // over it
    LocalizationParams paper;
    paper.nu = 0.86;  // the paper's value
    Localizer localizer(paper);
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_EQ(c.size(), 2u);
    // Strongest first.
    EXPECT_NEAR(c[0].centre_x_px, 100.0, 1.5);
    EXPECT_NEAR(c[1].centre_x_px, 500.0, 1.5);

    LocalizationParams low;
    low.nu = 0.1;  // below the ignore fraction, which then rules: 0.3 S_max
    Localizer permissive(low);
    s.Disc({250, 400}, 6, 51);    // under 0.3 S_max: never an object
    permissive.Localize(s.bgr, s.saliency, &c);
    EXPECT_EQ(c.size(), 3u);
}

TEST(Localization, GivenTooSmallOrTooLargeBlobsWhenLocalizedThenTheyAreDropped) {
    Scene s;
    s.saliency.at<std::uint8_t>(50, 50) = 255;  // 4 pixels < A_low = 5
    s.saliency.at<std::uint8_t>(50, 51) = 255;
    s.saliency.at<std::uint8_t>(51, 50) = 255;
    s.saliency.at<std::uint8_t>(51, 51) = 255;
    // Wider than B_Xmax = 20 % of 640 px.
    cv::rectangle(s.saliency, cv::Rect(200, 300, 140, 20), cv::Scalar(255), cv::FILLED);
    // Taller than B_Ymax = 40 % of 480 px.
    cv::rectangle(s.saliency, cv::Rect(500, 20, 10, 210), cv::Scalar(255), cv::FILLED);
    Localizer localizer;
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    EXPECT_TRUE(c.empty());

    s.Disc({400, 400}, 3, 255);  // 29 px: kept
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_NEAR(c[0].centre_y_px, 400.0, 1.5);

    // The 0.2 m tube at the nearest ground the camera sees (111 px wide) is a candidate.
    Scene near;
    cv::rectangle(near.saliency, cv::Rect(100, 400, 111, 12), cv::Scalar(255), cv::FILLED);
    localizer.Localize(near.bgr, near.saliency, &c);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_NEAR(c[0].centre_x_px, 155.0, 1.5);
}

TEST(Localization, GivenAnObjectSplitIntoFragmentsWhenLocalizedThenOneCandidateCoversIt) {
    Scene s;
    cv::rectangle(s.bgr, cv::Rect(300, 200, 12, 30), cv::Scalar(20, 140, 250), cv::FILLED);
    // The saliency blob has two pieces, 3 px apart.
    cv::rectangle(s.saliency, cv::Rect(300, 200, 12, 12), cv::Scalar(255), cv::FILLED);
    cv::rectangle(s.saliency, cv::Rect(300, 215, 12, 15), cv::Scalar(240), cv::FILLED);
    Localizer localizer;
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_NEAR(c[0].centre_x_px, 305.5, 2.0);
    EXPECT_NEAR(c[0].centre_y_px, 214.5, 3.0);
    EXPECT_GT(c[0].shape.eccentricity, 0.8);  // a tall bar
}

TEST(Localization, GivenAChainOfFragmentsAcrossTheImageWhenLocalizedThenTheyJoinThroughTheGrowingBox) {
    // Four pieces of one bar, strongest first from the left, each 4 px from
    // the one before: the third is 12 px from the first, beyond the 6 px
    // radius, and joins only once the second has grown the box. The bar
    // crosses columns 128 and 160 (the suppression index's cells are 32 px).
    Scene s;
    cv::rectangle(s.bgr, cv::Rect(120, 300, 56, 8), cv::Scalar(20, 140, 250), cv::FILLED);
    const int values[] = {255, 250, 245, 240};
    for (int k = 0; k < 4; ++k) {
        cv::rectangle(s.saliency, cv::Rect(120 + 15 * k, 300, 11, 8), cv::Scalar(values[k]),
                      cv::FILLED);
    }
    // And a field of one-pixel specks far off, too weak to count alone but
    // each a label of its own for the suppression to sort.
    for (int y = 20; y < 200; y += 3) {
        for (int x = 300; x < 620; x += 3) s.saliency.at<std::uint8_t>(y, x) = 120;
    }
    LocalizationParams params;
    params.nu = 0.4;
    Localizer localizer(params);
    std::vector<BlobCandidate> c;
    localizer.Localize(s.bgr, s.saliency, &c);
    ASSERT_GE(c.size(), 1u);
    // The strongest candidate is the whole bar.
    EXPECT_EQ(c[0].box.x_min, 120);
    EXPECT_EQ(c[0].box.x_max, 175);
    EXPECT_NEAR(c[0].centre_x_px, 147.5, 1.5);
    for (std::size_t i = 1; i < c.size(); ++i) {
        EXPECT_GE(c[i].centre_y_px, 15.0);
        EXPECT_LE(c[i].centre_y_px, 205.0) << "candidate " << i << " is not in the speck field";
    }
}

TEST(Localization, GivenAFlatOrMismatchedMapWhenLocalizedThenNoCandidates) {
    Scene s;
    Localizer localizer;
    std::vector<BlobCandidate> c(3);
    localizer.Localize(s.bgr, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), &c);
    EXPECT_TRUE(c.empty());
    localizer.Localize(s.bgr, cv::Mat(240, 320, CV_8UC1, cv::Scalar(255)), &c);
    EXPECT_TRUE(c.empty());
    localizer.Localize(cv::Mat(), s.saliency, &c);
    EXPECT_TRUE(c.empty());
}

TEST(Localization, GivenAFilledRectangleWhenMeasuredThenItsPropertiesAreExact) {
    cv::Mat mask(40, 40, CV_8UC1, cv::Scalar(0));
    cv::rectangle(mask, cv::Rect(10, 5, 8, 20), cv::Scalar(255), cv::FILLED);
    const cv::Mat luma(40, 40, CV_8UC1, cv::Scalar(204));
    const auto s = MeasureBlob(mask, luma);
    EXPECT_DOUBLE_EQ(s.area_px, 160.0);
    EXPECT_NEAR(s.perimeter_px, 56.0, 1e-9);
    EXPECT_NEAR(s.solidity, 1.0, 1e-9);
    EXPECT_NEAR(s.extent, 1.0, 1e-9);
    EXPECT_NEAR(s.albedo, 0.8, 1e-9);
    // The ellipse of equal second moments (as MATLAB's regionprops): 2 L / sqrt(3).
    EXPECT_NEAR(s.major_axis_px, 2.0 * 20.0 / std::sqrt(3.0), 1e-6);
    EXPECT_NEAR(s.minor_axis_px, 2.0 * 8.0 / std::sqrt(3.0), 1e-6);
    EXPECT_GT(s.eccentricity, 0.9);
    // Pixel-square variances L^2 / 12 along each axis: 400 / (400 + 64).
    EXPECT_NEAR(s.vertical_spread, 400.0 / 464.0, 1e-9);
    EXPECT_NEAR(s.luma_spread, 0.0, 1e-9);  // one tone: no shading
}

TEST(Localization, GivenAShadedAndAFlatBlobWhenMeasuredThenLumaSpreadIsTheShading) {
    cv::Mat mask(40, 40, CV_8UC1, cv::Scalar(0));
    cv::rectangle(mask, cv::Rect(10, 10, 20, 20), cv::Scalar(255), cv::FILLED);
    // A lit and a shaded half (100 and 200 grey levels), and ground outside the mask.
    cv::Mat shaded(40, 40, CV_8UC1, cv::Scalar(30));
    shaded(cv::Rect(10, 10, 10, 20)).setTo(100);
    shaded(cv::Rect(20, 10, 10, 20)).setTo(200);
    const auto s = MeasureBlob(mask, shaded);
    EXPECT_NEAR(s.albedo, 150.0 / 255.0, 1e-9);
    EXPECT_NEAR(s.luma_spread, 50.0 / 255.0, 1e-9);  // half at -50, half at +50
    const cv::Mat flat(40, 40, CV_8UC1, cv::Scalar(150));
    EXPECT_NEAR(MeasureBlob(mask, flat).luma_spread, 0.0, 1e-9);
}

TEST(Localization, GivenAStandingAndALyingStrokeAndADiscWhenMeasuredThenVerticalSpreadTellsThemApart) {
    const cv::Mat luma(60, 60, CV_8UC1, cv::Scalar(128));
    cv::Mat standing(60, 60, CV_8UC1, cv::Scalar(0));
    cv::rectangle(standing, cv::Rect(28, 10, 4, 30), cv::Scalar(255), cv::FILLED);
    cv::Mat lying(60, 60, CV_8UC1, cv::Scalar(0));
    cv::ellipse(lying, cv::Point(30, 30), cv::Size(15, 4), 0.0, 0.0, 360.0, cv::Scalar(255), cv::FILLED);
    cv::Mat disc(60, 60, CV_8UC1, cv::Scalar(0));
    cv::circle(disc, cv::Point(30, 30), 10, cv::Scalar(255), cv::FILLED);
    EXPECT_GT(MeasureBlob(standing, luma).vertical_spread, 0.95);
    EXPECT_LT(MeasureBlob(lying, luma).vertical_spread, 0.1);
    EXPECT_NEAR(MeasureBlob(disc, luma).vertical_spread, 0.5, 0.01);
    // Turned a quarter, a stroke is no longer upright, however elongated.
    cv::Mat turned;
    cv::transpose(standing, turned);
    EXPECT_LT(MeasureBlob(turned, luma).vertical_spread, 0.05);
    EXPECT_NEAR(MeasureBlob(turned, luma).eccentricity, MeasureBlob(standing, luma).eccentricity, 1e-9);
}

}  // namespace

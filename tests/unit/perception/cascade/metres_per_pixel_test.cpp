// MetresPerPixel: the ground sample distance that turns a blob's size in
// pixels into metres for the classifier, from the camera model.
#include <gtest/gtest.h>

#include <cmath>

#include "perception/cascade.hpp"

namespace {

using namespace forager;

// 600 px focal length, 0.9 m above the ground, pitched 0.6 rad down (config/rover.yaml's front camera).
drivers::camera::CameraModel FrontCamera() {
    drivers::camera::Intrinsics in;
    in.cx_px = 319.5;
    in.cy_px = 239.5;
    return drivers::camera::CameraModel(in, {0.3, 0.0, 0.9, 0.0, 0.6, 0.0});
}

TEST(MetresPerPixel, GivenTheImageCentreWhenMeasuredThenItIsTheSlantDistanceOverTheFocalLength) {
    const auto camera = FrontCamera();
    const double slant_m = 0.9 / std::sin(0.6);  // the optical axis to the ground
    EXPECT_NEAR(perception::MetresPerPixel(camera, {640, 480}, {319.5, 239.5}, 0.0, 200.0),
                slant_m / 600.0, 1e-9);
}

TEST(MetresPerPixel, GivenRowsNearerTheHorizonWhenMeasuredThenAPixelSpansMoreGround) {
    const auto camera = FrontCamera();
    const double near = perception::MetresPerPixel(camera, {640, 480}, {319.5, 400.0}, 0.0, 200.0);
    const double centre = perception::MetresPerPixel(camera, {640, 480}, {319.5, 239.5}, 0.0, 200.0);
    const double far = perception::MetresPerPixel(camera, {640, 480}, {319.5, 10.0}, 0.0, 200.0);
    EXPECT_LT(near, centre);
    EXPECT_LT(centre, far);
}

TEST(MetresPerPixel, GivenARayAboveTheHorizonWhenMeasuredThenItCountsAtTheLargestDistance) {
    drivers::camera::Intrinsics in;
    const drivers::camera::CameraModel level(in, {0.0, 0.0, 0.9, 0.0, 0.0, 0.0});
    // Row 100 of a level camera looks up.
    EXPECT_NEAR(perception::MetresPerPixel(level, {640, 480}, {319.5, 100.0}, 0.0, 200.0),
                200.0 / 600.0, 1e-12);
}

TEST(MetresPerPixel, GivenAFrameAtHalfTheCameraResolutionWhenMeasuredThenAPixelSpansTwice) {
    const auto camera = FrontCamera();
    const double full = perception::MetresPerPixel(camera, {640, 480}, {319.5, 239.5}, 0.0, 200.0);
    // The same ray in a 320 x 240 frame (pixel edges scale, centres at integers).
    const double half = perception::MetresPerPixel(camera, {320, 240}, {159.5, 119.5}, 0.0, 200.0);
    EXPECT_NEAR(half, 2.0 * full, 1e-9);
}

}  // namespace

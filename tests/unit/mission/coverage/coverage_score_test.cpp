// The run report's coverage against ground truth: what the cameras saw and
// what passed within pitch/2 of the path, over the true free cells.
#include "mission/coverage_score.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace forager::mission {
namespace {

// A forward camera 0.9 m up, pitched down, as on the rover.
drivers::camera::CameraModel FrontCamera() {
    drivers::camera::Intrinsics in;
    drivers::camera::CameraMount mount;
    mount.x_m = 0.3;
    mount.z_m = 0.9;
    mount.pitch_rad = 0.6;
    return drivers::camera::CameraModel(in, mount);
}

planning::OccupancyGrid OpenField(double size_m, double resolution_m) {
    planning::OccupancyGrid grid;
    grid.resolution_m = resolution_m;
    const int n = static_cast<int>(std::lround(size_m / resolution_m));
    grid.free = cv::Mat(n, n, CV_8UC1, cv::Scalar(255));
    return grid;
}

TEST(CameraGroundFootprint, HoldsTheGroundAheadWithinRangeOnly) {
    const auto points = CameraGroundFootprint({FrontCamera()}, 4.0, 0.1);
    ASSERT_GT(points.size(), 100u);
    double y_min = 0, y_max = 0;
    for (const auto& p : points) {
        EXPECT_GT(p.x(), 0.0) << "a forward camera sees nothing behind the rover";
        EXPECT_LE(p.norm(), 4.0 + 1e-9);
        y_min = std::min(y_min, p.y());
        y_max = std::max(y_max, p.y());
    }
    // 640 px at 600 px focal length: about 56 degrees across, symmetric.
    EXPECT_NEAR(y_max, -y_min, 0.11);
    EXPECT_GT(y_max - y_min, 2.0);
}

TEST(CoverageScore, AStraightDriveCoversABandOfThePitchWidth) {
    // Given a 20 m x 20 m open field and a 6 m pitch
    CoverageScore score(OpenField(20.0, 0.25), CameraGroundFootprint({FrontCamera()}, 4.0, 0.1),
                        6.0);
    EXPECT_DOUBLE_EQ(score.pitch_disc_pct(), 0.0);
    // When the rover drives along y = 10 m from x = 0 to x = 20 m
    for (double x = 0.0; x <= 20.0; x += 0.1) score.Observe(x, 10.0, 0.0);
    // Then the pitch disc covered the 6 m band (30 % of the field)
    EXPECT_NEAR(score.pitch_disc_pct(), 30.0, 1.5);
    // And the cameras their own band, narrower than the field, never behind the start
    EXPECT_GT(score.camera_pct(), 5.0);
    EXPECT_LT(score.camera_pct(), 30.0);
}

TEST(CoverageScore, CountsOnlyFreeCellsAndEachOnce) {
    planning::OccupancyGrid grid = OpenField(10.0, 0.5);
    grid.free.colRange(0, 10).setTo(0);  // the west half is obstacle
    CoverageScore score(grid, {}, 100.0);
    score.Observe(5.0, 5.0, 0.0);
    score.Observe(5.0, 5.0, 1.0);
    EXPECT_NEAR(score.pitch_disc_pct(), 100.0, 1e-9) << "all free cells, none twice";
    EXPECT_DOUBLE_EQ(score.camera_pct(), 0.0) << "no camera, nothing seen";
}

TEST(CoverageScore, MapObstaclesOnTrueObstaclesAreRightAndOnOpenGroundFalse) {
    // Given a 20 m field at 0.25 m with a true 2 m x 2 m rock at (4..6, 4..6) m
    planning::OccupancyGrid truth = OpenField(20.0, 0.25);
    truth.free(cv::Rect(16, 16, 8, 8)).setTo(0);
    const CoverageScore score(truth, {}, 6.0);
    // and the rover's 0.5 m map, origin (0, 0), holding the rock grown by one cell,
    // and a 3 m x 1 m streak of obstacle cells on open ground at (12..15, 12..13) m
    cv::Mat occupied = cv::Mat::zeros(40, 40, CV_8UC1);
    occupied(cv::Rect(7, 7, 6, 6)).setTo(255);
    occupied(cv::Rect(24, 24, 6, 2)).setTo(255);
    // When scored with a 1 m margin round true obstacles
    const MapObstacleScore s = score.ScoreObstacles(occupied, 0.5, {0.0, 0.0}, 1.0);
    // Then only the streak is false: 3 m2 of the 396 m2 of free ground
    EXPECT_NEAR(s.false_obstacle_m2, 3.0, 1e-9);
    EXPECT_NEAR(s.false_obstacle_pct, 100.0 * 3.0 / 396.0, 1e-9);
    // and a map shifted by half a kilometre overlaps nothing
    EXPECT_DOUBLE_EQ(score.ScoreObstacles(occupied, 0.5, {500.0, 0.0}, 1.0).false_obstacle_m2,
                     0.0);
}

}  // namespace
}  // namespace forager::mission

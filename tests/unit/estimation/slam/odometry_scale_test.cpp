// SPC-SLAM's learnt wheel scale (OdometryScaleParams): wheels that claim more
// motion than the rover made are measured against accepted registrations, and
// the prior keeps nearer the truth where nothing can be registered.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "estimation/slam/spc_slam.hpp"
#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

using testing::DriftedOdometry;
using testing::MakeForestWorld;
using testing::SamplePath;
using testing::SimulateScan;

struct Drive {
    double scale = 1.0;
    int measurements = 0;
    double error_at_gap_end_m = 0.0;
};

// Drives straight along y = 40 from x = 8 to x = 66 with wheels that claim 6 % too much:
// through a forest up to x = 50, then 16 m over open ground with nothing to register on.
Drive DriveIntoOpenGround(bool learn_scale) {
    const std::vector<Eigen::Vector2d> line = {{8.0, 40.0}, {66.0, 40.0}};
    const hal::sim::World forest = MakeForestWorld(41, 80.0, line, 3.0, 70);
    const hal::sim::World open = MakeForestWorld(41, 80.0, line, 3.0, 0);
    const hal::sim::RayCaster forest_caster(forest), open_caster(open);
    const std::vector<Pose2> truth = SamplePath(line, 0.2);
    const std::vector<Pose2> wheels = DriftedOdometry(truth, 0.06, 0.0);
    SpcSlamParams params;
    params.odometry_scale.enabled = learn_scale;
    SpcSlam slam(params);
    std::mt19937 rng(10);
    Drive drive;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const bool in_forest = truth[i].x_m < 50.0;
        const SlamStepResult r =
            slam.Process(SimulateScan(in_forest ? forest_caster : open_caster, truth[i],
                                      static_cast<std::uint64_t>(i), rng),
                         wheels[i]);
        drive.error_at_gap_end_m = Se2Distance(r.pose, truth[i]);
    }
    drive.scale = slam.odometry_scale();
    drive.measurements = slam.odometry_scale_measurements();
    return drive;
}

TEST(SpcSlamOdometryScale, WheelsThatClaimTooMuchAreScaledDownAndThePriorHoldsOverOpenGround) {
    // Given wheels claiming 6 % more than the rover drove, learnt along 42 m of forest
    const Drive learnt = DriveIntoOpenGround(true);
    // Then the scale comes out near 1 / 1.06 from at least two baselines,
    EXPECT_GE(learnt.measurements, 2);
    EXPECT_NEAR(learnt.scale, 1.0 / 1.06, 0.02);
    // and after 16 m of open ground the pose is off by a fraction of the 0.96 m the wheels'
    // claim adds there (the rule off: the scale stays 1 and the error is all of it).
    const Drive unlearnt = DriveIntoOpenGround(false);
    EXPECT_EQ(unlearnt.scale, 1.0);
    EXPECT_GT(unlearnt.error_at_gap_end_m, 0.8);
    EXPECT_LT(learnt.error_at_gap_end_m, 0.35);
}

TEST(SpcSlamOdometryScale, StandingStillWithSpinningWheelsTeachesNoScale) {
    // Given a rover held against an obstacle in a forest, wheels claiming 0.1 m per
    // revolution for 30 m in all
    const std::vector<Eigen::Vector2d> path = {{40.0, 40.0}, {45.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(42, 80.0, path, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(11);
    const Pose2 truth{40.0, 40.0, 0.0};
    SpcSlam slam;
    for (int i = 0; i < 300; ++i) {
        slam.Process(SimulateScan(caster, truth, static_cast<std::uint64_t>(i), rng),
                     Pose2{40.0 + 0.1 * i, 40.0, 0.0});
    }
    // Then the slip check takes the lidar's motion, and the scale is not dragged to nothing.
    EXPECT_GT(slam.wheel_slip_revolutions(), 0u);
    EXPECT_GT(slam.odometry_scale(), 0.9);
}

}  // namespace
}  // namespace forager::estimation::slam

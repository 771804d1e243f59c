// SPC-SLAM's odometry consistency bound on accepted registrations
// (SpcSlamParams::odometry_slip_fraction): a stalled rover's spinning wheels
// are still corrected every revolution, a correction the odometry cannot
// explain is refused; and a registration on too few correspondences is not taken
// (SpcSlamParams::min_registration_correspondences).

#include <gtest/gtest.h>

#include <random>

#include "estimation/slam/spc_slam.hpp"
#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

using testing::MakeForestWorld;
using testing::SimulateScan;

const Pose2 kStart{40.0, 40.0, 0.0};

// A wood of `trees` trunks round kStart (seeded by `world_seed`); the rover maps two
// revolutions at kStart, then its third scan is taken at `moved` while the odometry still
// reports kStart. Returns SLAM's step for that third scan.
SlamStepResult ThirdScanFromElsewhere(std::uint64_t world_seed, int trees, const Pose2& moved,
                                      unsigned scan_seed, const SpcSlamParams& params) {
    const std::vector<Eigen::Vector2d> path = {{40.0, 40.0}, {45.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(world_seed, 80.0, path, 3.0, trees);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(scan_seed);
    SpcSlam slam(params);
    slam.Process(SimulateScan(caster, kStart, 0, rng), kStart);
    slam.Process(SimulateScan(caster, kStart, 1, rng), kStart);
    return slam.Process(SimulateScan(caster, moved, 2, rng), kStart);
}

TEST(SpcSlamOdometryBound, StalledRoverWithSpinningWheelsStaysOnTheTruth) {
    // Given a rover standing still in a forest while its wheel odometry claims
    // 0.1 m of forward motion per revolution (1 m/s against an obstacle)
    const std::vector<Eigen::Vector2d> path = {{40.0, 40.0}, {45.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(21, 80.0, path, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(7);
    const Pose2 truth{40.0, 40.0, 0.0};
    SpcSlam slam;
    int accepted = 0;
    double worst_m = 0.0;
    for (int i = 0; i < 30; ++i) {
        const Pose2 odometry{40.0 + 0.1 * i, 40.0, 0.0};
        const SlamStepResult r = slam.Process(
            SimulateScan(caster, truth, static_cast<std::uint64_t>(i), rng), odometry);
        accepted += r.registration_accepted;
        worst_m = std::max(worst_m, Se2Distance(r.pose, truth));
    }
    // Then every registration is taken and the pose stays where the rover is.
    EXPECT_EQ(accepted, 30);
    EXPECT_LT(worst_m, 0.1);
}

TEST(SpcSlamOdometryBound, CorrectionTheOdometryCannotExplainIsRefused) {
    // Given a rover mapped at one place whose scans then come from 0.5 m to its
    // left while the odometry reports no motion at all
    const Pose2 moved{40.0, 40.5, 0.0};
    auto run = [&](double slip_fraction) {
        SpcSlamParams params;
        params.odometry_slip_fraction = slip_fraction;
        params.confirm_revolutions = 0;  // the bound alone (the confirmation has tests of its own)
        return ThirdScanFromElsewhere(22, 60, moved, 8, params);
    };
    // When the bound is on, the 0.5 m registration is refused and the pose is the prior;
    const SlamStepResult bounded = run(1.0);
    EXPECT_FALSE(bounded.registration_accepted);
    EXPECT_NEAR(Se2Distance(bounded.pose, kStart), 0.0, 0.05);
    // without it (the paper's 2 m bound only) the same scan is registered to where it was taken.
    const SlamStepResult unbounded = run(0.0);
    EXPECT_TRUE(unbounded.registration_accepted);
    EXPECT_LT(Se2Distance(unbounded.pose, moved), 0.05);
}

TEST(SpcSlamOdometryBound, RegistrationOnTooFewCorrespondencesKeepsThePrior) {
    // Given a rover mapped at one place whose next scan comes from 0.3 m to its left while the
    // odometry reports no motion, in a sparse wood (a few trunks in reach)
    const Pose2 moved{40.0, 40.3, 0.0};
    auto run = [&](int min_correspondences) {
        SpcSlamParams params;
        params.odometry_slip_fraction = 0.0;  // the minimum alone
        params.min_registration_correspondences = min_correspondences;
        return ThirdScanFromElsewhere(23, 12, moved, 9, params);
    };
    // When the minimum is CC-ICP's own, the scan is registered to where it was taken;
    const SlamStepResult taken = run(1);
    ASSERT_TRUE(taken.registration_accepted);
    EXPECT_LT(Se2Distance(taken.pose, moved), 0.1);  // of the 0.3 m the prior is off
    const int found = taken.icp.correspondences;
    std::printf("registration on %d correspondences\n", found);
    // when it asks for one correspondence more than the registration found, the pose is the
    // prior and the verdict says why.
    const SlamStepResult refused = run(found + 1);
    EXPECT_FALSE(refused.registration_accepted);
    EXPECT_EQ(refused.verdict, RegistrationVerdict::kTooFewCorrespondences);
    EXPECT_LT(Se2Distance(refused.pose, kStart), 0.01);  // the prior, as the last correction left it
    EXPECT_TRUE(run(found).registration_accepted);
}

}  // namespace
}  // namespace forager::estimation::slam

// SPC-SLAM on simulated HDL-32E revolutions in a forest world: CC-ICP
// accuracy, keyframe rules, loop closure on a drifted square.

#include "estimation/slam/spc_slam.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

using testing::DriftedOdometry;
using testing::MakeForestWorld;
using testing::SamplePath;
using testing::SimulateScan;

double AngleDeg(double rad) { return std::abs(WrapAngle(rad)) * 180.0 / M_PI; }

TEST(CcIcpSim, RecoversAKnownOffsetBetweenTwoScans) {
    // Given a forest world and two revolutions taken 0.8 m and 4 deg apart
    const std::vector<Eigen::Vector2d> path = {{30.0, 40.0}, {50.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(7, 80.0, path);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(1);
    const Pose2 a{38.0, 40.0, 0.1};
    const Pose2 b{38.7, 40.35, 0.1 + 4.0 * M_PI / 180.0};
    LocalMap local;
    const ScanCloud scan_a = local.Prepare(SimulateScan(caster, a, 1, rng));
    const ScanCloud scan_b = local.Prepare(SimulateScan(caster, b, 2, rng));
    ASSERT_GT(scan_a.obstacles.size(), 500u);
    // When b is registered to a's cell model from a prior 0.3 m and 2 deg off
    const ScanGridModel model(scan_a, GlobalMapParams{});
    SpcSlam slam;
    const Pose2 truth = Se2Between(a, b);
    const Pose2 prior = Se2Compose(truth, Pose2{0.25, -0.18, 2.0 * M_PI / 180.0});
    const CcIcpResult r = CcIcp().Register(model.model(), slam.IcpScene(scan_b), prior);
    // Then CC-ICP recovers the offset within 2 cm and 0.2 deg
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.converged);
    const Pose2 error = Se2Between(truth, r.transform);
    EXPECT_LT(std::hypot(error.x_m, error.y_m), 0.02)
        << error.x_m << " " << error.y_m << " after " << r.iterations << " iterations";
    EXPECT_LT(AngleDeg(error.theta_rad), 0.2);
    EXPECT_GT(r.correspondences, 100);
    // and the registered scan scores well against the model (eq. 7).
    const ScanScores s = ScoreScan(model.Lookup(), ToMapVoxels(scan_b, r.transform),
                                   model.cell_size_m(), ScoreParams{});
    const ScanScores bad =
        ScoreScan(model.Lookup(), ToMapVoxels(scan_b, prior), model.cell_size_m(), ScoreParams{});
    std::printf("eq.7 registered %.3f (residual %.3f height %.3f, N_o %d N_n %d), prior %.3f\n",
                s.registration_uncertainty, s.residual_term, s.height_term, s.n_o, s.n_n,
                bad.registration_uncertainty);
    EXPECT_LT(s.registration_uncertainty, bad.registration_uncertainty);
}

TEST(SpcSlamSim, KeyframeRulesFollowDeltaMinAndDeltaMax) {
    // Given a drive 70 m east and back west, 1 m per revolution
    const std::vector<Eigen::Vector2d> path = {{15.0, 40.0}, {85.0, 40.0}, {15.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(11, 100.0, path, 3.0, 90);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(2);
    const std::vector<Pose2> truth = SamplePath(path, 1.0);
    SpcSlam slam;
    std::vector<std::size_t> keyframe_steps;
    int accepted = 0, forced = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const SlamStepResult r = slam.Process(SimulateScan(caster, truth[i], i, rng), truth[i]);
        accepted += r.registration_accepted;
        if (std::getenv("SLAM_DEBUG")) std::printf("%zu valid %d corr %d it %d score %.3f (%.3f+%.3f) No %d Nn %d mu %.2f kf %d err %.3f\n", i, r.icp.valid, r.icp.correspondences, r.icp.iterations, r.scores.registration_uncertainty, r.scores.residual_term, r.scores.height_term, r.scores.n_o, r.scores.n_n, r.scores.map_uncertainty, r.keyframe_added, Se2Distance(r.pose, truth[i]));
        if (r.keyframe_added) keyframe_steps.push_back(i);
        forced += r.keyframe_forced;
    }
    std::printf("%zu revolutions, %d registrations accepted, %zu keyframes (%d forced)\n",
                truth.size(), accepted, keyframe_steps.size(), forced);
    const std::vector<Keyframe>& kfs = slam.keyframes();
    ASSERT_GE(kfs.size(), 4u);
    // Then no two keyframes are closer than delta_min,
    for (std::size_t i = 0; i < kfs.size(); ++i) {
        for (std::size_t j = i + 1; j < kfs.size(); ++j) {
            // (a loop closure's optimisation may have moved them by centimetres since)
            EXPECT_GE(Se2Distance(kfs[i].pose, kfs[j].pose), 10.0 - 0.05) << i << " " << j;
        }
    }
    // on the way out no more than delta_max (+ one step) is travelled without one,
    for (std::size_t k = 1; k < kfs.size(); ++k) {
        if (kfs[k].path_m > 70.0) break;
        EXPECT_LE(kfs[k].path_m - kfs[k - 1].path_m, 20.0 + 1.0 + 1e-9);
    }
    // and on the way back, over mapped ground, no keyframe is added at all.
    for (const Keyframe& kf : kfs) EXPECT_LT(kf.path_m, 70.0 + 10.0);
    EXPECT_GT(accepted, static_cast<int>(truth.size()) * 8 / 10);
    // Tracking stays on the truth.
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        worst = std::max(worst, Se2Distance(slam.trajectory()[i].pose, truth[i]));
    }
    EXPECT_LT(worst, 0.3);
}

TEST(SpcSlamSim, LoopClosureReducesTheLoopErrorOfADriftedSquare) {
    // Given a 40 m square driven once plus 12 m, 1 m per revolution, with odometry
    // that drifts (1 % scale, 0.017 deg per metre of heading), and the
    // tracking registration switched off (epsilon_o < 0 never passes) so that
    // the poses are dead reckoning and only keyframe edges can correct them
    const std::vector<Eigen::Vector2d> square = {{20.0, 20.0}, {60.0, 20.0}, {60.0, 60.0},
                                                 {20.0, 60.0}, {20.0, 20.0}, {32.0, 20.0}};
    const hal::sim::World world = MakeForestWorld(5, 80.0, square, 3.0, 80);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(3);
    const std::vector<Pose2> truth = SamplePath(square, 1.0);
    const std::vector<Pose2> odometry = DriftedOdometry(truth, 0.01, 3e-4);
    SpcSlamParams params;
    params.scores.epsilon_o = -1.0;
    
    SpcSlam slam(params);
    double error_before = -1.0, error_after = -1.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const SlamStepResult r = slam.MapScan(SimulateScan(caster, truth[i], i, rng), odometry[i]);
        if (slam.optimisation_pending() && error_before < 0.0) {
            ASSERT_TRUE(r.loop_closed);
            error_before = Se2Distance(r.pose, truth[i]);
            const OptimisationResult o = slam.OptimiseIfPending();
            ASSERT_TRUE(o.ran);
            EXPECT_TRUE(o.summary.solved) << o.summary.message;
            error_after = Se2Distance(slam.pose(), truth[i]);
            std::printf(
                "loop closed at revolution %zu: error %.2f m -> %.2f m (%zu keyframes, "
                "%zu edges)\n",
                i, error_before, error_after, slam.keyframes().size(),
                slam.pose_graph().edges().size());
        } else if (slam.optimisation_pending()) {
            slam.OptimiseIfPending();
        }
    }
    // Then a loop closure was found, and it cut the error of the pose
    ASSERT_GE(slam.loop_closures(), 1);
    EXPECT_LT(error_after, 0.5 * error_before);
    EXPECT_LT(error_after, 0.5);
    // and every keyframe is near its true pose after the optimisation.
    for (const Keyframe& kf : slam.keyframes()) {
        const std::size_t i = kf.scan.sequence;
        ASSERT_LT(i, truth.size());
        EXPECT_LT(Se2Distance(kf.pose, truth[i]), 0.6) << "keyframe " << kf.id;
    }
}

TEST(SpcSlamSim, OdometryAloneKeepsThePriorAndClosesNoLoop) {
    // Given a 30 m square driven once, with drifting odometry, and the
    // registrations switched off (the odometry ablation)
    const std::vector<Eigen::Vector2d> square = {{25.0, 25.0}, {55.0, 25.0}, {55.0, 55.0},
                                                 {25.0, 55.0}, {25.0, 25.0}};
    const hal::sim::World world = MakeForestWorld(8, 80.0, square, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(4);
    const std::vector<Pose2> truth = SamplePath(square, 2.0);
    const std::vector<Pose2> odometry = DriftedOdometry(truth, 0.01, 3e-4);
    SpcSlamParams params;
    params.apply_registrations = false;
    SpcSlam slam(params);
    int forced = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const SlamStepResult r = slam.Process(SimulateScan(caster, truth[i], i, rng), odometry[i]);
        worst = std::max(worst, Se2Distance(r.pose, truth[i]));
        // Then every pose is the odometry's,
        EXPECT_NEAR(r.pose.x_m, odometry[i].x_m, 1e-9);
        EXPECT_NEAR(r.pose.y_m, odometry[i].y_m, 1e-9);
        EXPECT_FALSE(r.loop_closed);
        forced += r.keyframe_forced;
    }
    // keyframes come from the travelled distance only, chained, and nothing optimises.
    EXPECT_GE(slam.keyframes().size(), 5u);
    EXPECT_EQ(forced, static_cast<int>(slam.keyframes().size()) - 1);
    EXPECT_EQ(slam.pose_graph().edges().size(), slam.keyframes().size() - 1);
    EXPECT_EQ(slam.loop_closures(), 0);
    EXPECT_EQ(slam.optimisations(), 0);
    EXPECT_GT(worst, 0.3) << "the drift is left uncorrected";
}

// The HDL-32E's azimuth step at 10 Hz: the check compares scans taken tenths of a metre
// apart, which the default 0.8 deg samples too coarsely (see ScanOdometryParams).
testing::ScanSimParams HdlAzimuths() {
    testing::ScanSimParams p;
    p.azimuth_step_deg = 0.16;
    return p;
}

// A rover driven 2 m east at 1 m/s (0.1 m per revolution), then held by a rock for 4 s
// while its wheels keep turning: the odometry claims 0.1 m per revolution throughout.
struct StallRun {
    double worst_error_m = 0.0;  // while held
    std::uint64_t slip_revolutions = 0;
    std::uint64_t slip_while_driving = 0;
};
StallRun DriveIntoAStall(const ScanOdometryParams& scan_odometry) {
    const std::vector<Eigen::Vector2d> path = {{30.0, 40.0}, {34.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(21, 80.0, path, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(9);
    SpcSlamParams params;
    params.scan_odometry = scan_odometry;
    params.scores.epsilon_o = -1.0;  // no registration against the map is ever accepted
    SpcSlam slam(params);
    StallRun run;
    Pose2 truth{30.0, 40.0, 0.05};
    for (int i = 0; i < 60; ++i) {
        const Pose2 odometry{30.0 + 0.1 * i * std::cos(0.05), 40.0 + 0.1 * i * std::sin(0.05),
                             0.05};
        if (i <= 20) truth = odometry;
        const SlamStepResult r = slam.MapScan(
            SimulateScan(caster, truth, static_cast<std::uint64_t>(i), rng, HdlAzimuths()), odometry);
        if (i <= 20) run.slip_while_driving += r.wheel_slip;
        if (i > 20) run.worst_error_m = std::max(run.worst_error_m, Se2Distance(r.pose, truth));
    }
    run.slip_revolutions = slam.wheel_slip_revolutions();
    return run;
}

TEST(SpcSlamSim, AStalledRoverStaysPutWhileItsWheelsSpin) {
    // Given the stall above, with nothing but the scan-to-scan check to tell
    const StallRun checked = DriveIntoAStall(ScanOdometryParams{});
    ScanOdometryParams off;
    off.enabled = false;
    const StallRun unchecked = DriveIntoAStall(off);
    std::printf("stall: worst error %.3f m with the check (%llu slipping revolutions), %.3f m "
                "without\n",
                checked.worst_error_m, static_cast<unsigned long long>(checked.slip_revolutions),
                unchecked.worst_error_m);
    // Then the pose stays at the rock, where the odometry alone runs 3.9 m past it,
    EXPECT_GT(unchecked.worst_error_m, 3.5);
    EXPECT_LT(checked.worst_error_m, 0.25);
    // half the held revolutions or more were seen to slip (the others lie within the
    // check's tolerance of the last correction), and none of the honest drive before it.
    EXPECT_GE(checked.slip_revolutions, 15u);
    EXPECT_EQ(checked.slip_while_driving, 0u);
}

TEST(SpcSlamSim, SlipTakesTheLidarStepAndHonestWheelsAreKept) {
    // Given a curved drive at 0.15 m per revolution whose wheels report it
    // exactly, then a stretch where they claim twice what the rover moves
    // (spinning on a slope), with no registration against the map accepted
    const std::vector<Eigen::Vector2d> path = {{20.0, 30.0}, {35.0, 38.0}, {45.0, 50.0}};
    const hal::sim::World world = MakeForestWorld(22, 80.0, path, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(10);
    const std::vector<Pose2> truth = SamplePath(path, 0.15);
    SpcSlamParams params;
    params.scores.epsilon_o = -1.0;
    SpcSlam slam(params);
    Pose2 odometry = truth.front();
    const std::size_t slip_from = truth.size() / 2, slip_to = slip_from + 40;
    std::uint64_t slip_honest = 0, slip_slipping = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        if (i > 0) {
            const Pose2 step = Se2Between(truth[i - 1], truth[i]);
            const double scale = i > slip_from && i <= slip_to ? 2.0 : 1.0;
            odometry = Se2Compose(odometry, Pose2{scale * step.x_m, scale * step.y_m, step.theta_rad});
        }
        const SlamStepResult r =
            slam.MapScan(SimulateScan(caster, truth[i], i, rng, HdlAzimuths()), odometry);
        (i > slip_from && i <= slip_to ? slip_slipping : slip_honest) += r.wheel_slip;
        worst = std::max(worst, Se2Distance(r.pose, truth[i]));
    }
    std::printf("%zu revolutions: %llu honest ones taken for slip, %llu of 40 slipping ones seen, "
                "worst error %.3f m (the wheels alone: %.2f m)\n",
                truth.size(), static_cast<unsigned long long>(slip_honest),
                static_cast<unsigned long long>(slip_slipping), worst,
                Se2Distance(odometry, truth.back()));
    // Then no honest wheel step is overruled, the slipping ones are, and the pose
    // ends near the truth where the wheels alone are 6 m off.
    EXPECT_EQ(slip_honest, 0u);
    EXPECT_GE(slip_slipping, 36u);
    EXPECT_GT(Se2Distance(odometry, truth.back()), 5.0);
    EXPECT_LT(worst, 0.5);
}

// Open ground with one shrub and a low rock in reach, as on much of the challenge field: the
// rover drives 40 m past them at 0.19 m per revolution (1.9 m/s) with honest wheels, and no
// registration against the map is accepted.
struct SparseRun {
    std::uint64_t slip_revolutions = 0;
    double worst_error_m = 0.0;
};
SparseRun DrivePastAShrub(const ScanOdometryParams& scan_odometry) {
    hal::sim::WorldConfig c = testing::FlatWorldConfig("sparse", 80.0, 80.0);
    c.seed = 5;
    hal::sim::World world = hal::sim::GenerateWorld(c);
    world.AddShrub(44.0, 44.0, 0.55, 1.1);
    world.AddRock(30.0, 28.0, 0.55, 0.3);
    world.Finalize();
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(3);
    const std::vector<Pose2> truth = SamplePath({{20.0, 40.0}, {60.0, 40.0}}, 0.19);
    SpcSlamParams params;
    params.scan_odometry = scan_odometry;
    params.scores.epsilon_o = -1.0;
    SpcSlam slam(params);
    SparseRun run;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const SlamStepResult r =
            slam.MapScan(SimulateScan(caster, truth[i], i, rng, HdlAzimuths()), truth[i]);
        run.slip_revolutions += r.wheel_slip;
        run.worst_error_m = std::max(run.worst_error_m, Se2Distance(r.pose, truth[i]));
    }
    return run;
}

TEST(SpcSlamSim, HonestWheelsPastALoneShrubAreNotTakenForSlip) {
    // Given the drive above, with the scan-to-scan registration from the wheels' motion alone
    ScanOdometryParams one_start;
    one_start.max_start_disagreement_m = 0.0;
    const SparseRun unchecked = DrivePastAShrub(one_start);
    const SparseRun checked = DrivePastAShrub(ScanOdometryParams{});
    std::printf("lone shrub: from one start %llu revolutions taken for slip, pose %.2f m behind; "
                "from two %llu, %.3f m\n",
                static_cast<unsigned long long>(unchecked.slip_revolutions),
                unchecked.worst_error_m,
                static_cast<unsigned long long>(checked.slip_revolutions), checked.worst_error_m);
    // Then from one start the seen side of the shrub, turning with the viewpoint, holds the
    // lidar's motion short and honest steps are taken for slip: the pose falls behind;
    EXPECT_GE(unchecked.slip_revolutions, 5u);
    EXPECT_GT(unchecked.worst_error_m, 1.0);
    // registered from no motion as well, the two disagree there and the wheels stand.
    EXPECT_EQ(checked.slip_revolutions, 0u);
    EXPECT_LT(checked.worst_error_m, 0.05);
}

TEST(SpcSlamSim, PriorInTheMapFrameLeavesTheCorrectionToTheCaller) {
    // Given a straight drive whose prior is off by a growing offset, the caller
    // taking the registered pose as the next prior (an EKF the registrations correct)
    const std::vector<Eigen::Vector2d> path = {{20.0, 40.0}, {50.0, 40.0}};
    const hal::sim::World world = MakeForestWorld(12, 80.0, path, 3.0, 60);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(5);
    const std::vector<Pose2> truth = SamplePath(path, 1.0);
    SpcSlamParams params;
    params.prior_in_map_frame = true;
    SpcSlam slam(params);
    Pose2 corrected = truth.front();
    int accepted = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        // Odometry: the true step, 3 % too long.
        if (i > 0) {
            const Pose2 step = Se2Between(truth[i - 1], truth[i]);
            corrected = Se2Compose(corrected, Pose2{1.03 * step.x_m, step.y_m, step.theta_rad});
        }
        const SlamStepResult r = slam.Process(SimulateScan(caster, truth[i], i, rng), corrected);
        // Then map_from_odom stays the identity: the prior already is a map pose,
        const Pose2 c = slam.map_from_odom();
        EXPECT_EQ(c.x_m, 0.0);
        EXPECT_EQ(c.y_m, 0.0);
        EXPECT_EQ(c.theta_rad, 0.0);
        EXPECT_NEAR(r.prior_in_map.x_m, corrected.x_m, 1e-12);
        if (r.registration_accepted) {
            ++accepted;
            corrected = r.pose;
        }
        worst = std::max(worst, Se2Distance(r.pose, truth[i]));
    }
    // and the registrations, fed back, keep the pose on the truth.
    EXPECT_GT(accepted, static_cast<int>(truth.size()) * 8 / 10);
    EXPECT_LT(worst, 0.2);
    EXPECT_GT(slam.RegistrationCovariance()(0, 0), 0.0);
}

TEST(SpcSlamSim, DrivabilityMapShowsTreesAsOverhangAndTrunksAsObstacles) {
    const std::vector<Eigen::Vector2d> path = {{20.0, 40.0}, {40.0, 40.0}};
    hal::sim::World world = MakeForestWorld(3, 80.0, path, 3.0, 0);
    world.AddTree(30.0, 44.0, 0.25, 2.5, 2.5, 2.0);  // canopy 2.5 .. 4.5 m, radius 2.5 m
    world.Finalize();
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(4);
    SpcSlam slam;
    for (int i = 0; i <= 20; ++i) {
        const Pose2 p{20.0 + i, 40.0, 0.0};
        slam.Process(SimulateScan(caster, p, static_cast<std::uint64_t>(i), rng), p);
    }
    // Then the trunk is an obstacle, the canopy's cells are overhangs (grey) and
    // none outside the canopy is, the open ground is free and far away is unknown.
    const DrivabilityMap& map = slam.drivability_map();
    EXPECT_EQ(map.StateAt(30.0, 44.0), Drivability::kOccupied);
    int overhang_inside = 0, overhang_outside = 0;
    for (double y = 38.0; y < 50.0; y += 0.5) {
        for (double x = 24.0; x < 36.0; x += 0.5) {
            if (map.StateAt(x + 0.25, y + 0.25) != Drivability::kOverhang) continue;
            (std::hypot(x + 0.25 - 30.0, y + 0.25 - 44.0) < 2.5 + 0.75 ? overhang_inside
                                                                        : overhang_outside)++;
        }
    }
    EXPECT_GE(overhang_inside, 5);
    EXPECT_EQ(overhang_outside, 0);
    EXPECT_EQ(map.StateAt(25.0, 39.0), Drivability::kFree);
    EXPECT_EQ(map.StateAt(-60.0, -60.0), Drivability::kUnknown);
}

}  // namespace
}  // namespace forager::estimation::slam

// SPC-SLAM's loop search beyond the tracked pose's error
// (KeyframeParams::loop_search_*): a rover that comes back to mapped ground
// with its pose metres off closes the loop all the same, and a scene that
// fits two places closes nothing.

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "estimation/slam/spc_slam.hpp"
#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

using testing::FlatWorldConfig;
using testing::MakeForestWorld;
using testing::SamplePath;
using testing::SimulateScan;

struct SweepRun {
    double error_at_return_m = 0.0;  // the tracked pose, half-way back
    double worst_after_m = 0.0;      // of the keyframes on the way back, after optimisation
    int loop_closures = 0;
    int searched_loop_closures = 0;
};

// Two sweeps 6 m apart through a wood, out along y = 30 m and back along y = 36 m, 1 m per
// revolution, on odometry that is right until the turn and then `jump` off (a few wrong
// registrations on open ground: the pose put metres and degrees away from the truth at
// once), with the tracking registration off (epsilon_o < 0 never passes) so that only
// keyframe edges can correct the poses.
SweepRun DriveTwoSweeps(const Pose2& jump, double search_radius_m) {
    const std::vector<Eigen::Vector2d> sweeps = {{10.0, 30.0}, {70.0, 30.0}, {70.0, 36.0},
                                                 {10.0, 36.0}};
    const hal::sim::World world = MakeForestWorld(5, 80.0, sweeps, 2.0, 90);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(3);
    const std::vector<Pose2> truth = SamplePath(sweeps, 1.0);
    SpcSlamParams params;
    params.scores.epsilon_o = -1.0;
    params.keyframes.loop_search_radius_m = search_radius_m;
    SpcSlam slam(params);
    SweepRun run;
    const std::size_t turn = 61, halfway = 97;
    std::vector<std::size_t> back_keyframes;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const Pose2 odometry = i < turn ? truth[i] : Se2Compose(jump, truth[i]);
        const SlamStepResult r = slam.MapScan(SimulateScan(caster, truth[i], i, rng), odometry);
        if (i == halfway) run.error_at_return_m = Se2Distance(r.pose, truth[i]);
        if (slam.optimisation_pending()) slam.OptimiseIfPending();
    }
    for (const Keyframe& kf : slam.keyframes()) {
        if (kf.scan.sequence < turn + 6) continue;  // out along the first sweep, or turning
        run.worst_after_m =
            std::max(run.worst_after_m, Se2Distance(kf.pose, truth[kf.scan.sequence]));
    }
    run.loop_closures = slam.loop_closures();
    run.searched_loop_closures = slam.searched_loop_closures();
    std::printf("search radius %.0f m: error half-way back %.2f m, worst keyframe back %.2f m, "
                "%d loop closures (%d by the search)\n",
                search_radius_m, run.error_at_return_m, run.worst_after_m, run.loop_closures,
                run.searched_loop_closures);
    return run;
}

TEST(SpcSlamLoopSearch, ARoverMetresOffItsMapClosesTheLoopByTheSearch) {
    // Given a pose put 4-4.5 m and 1.7 deg off from the end of the first sweep on
    const Pose2 jump{-2.5, 1.0, 0.03};
    // When only the paper's K-nearest edges look for the loop, from the tracked poses, the
    // keyframes of the second sweep stay metres off (what loops they close fit the wrong copy);
    const SweepRun plain = DriveTwoSweeps(jump, 0.0);
    EXPECT_GT(plain.error_at_return_m, 3.0) << "the jump must outgrow CC-ICP's reach";
    EXPECT_GT(plain.worst_after_m, 3.0);
    // when the search reaches 6 m round the tracked pose, it closes the loop and the
    // optimisation puts the second sweep's keyframes back near their true poses.
    const SweepRun searched = DriveTwoSweeps(jump, 6.0);
    EXPECT_GE(searched.searched_loop_closures, 1);
    EXPECT_LT(searched.error_at_return_m, 0.3);
    EXPECT_LT(searched.worst_after_m, 0.3);
}

TEST(SpcSlamLoopSearch, ACorridorThatFitsEveryPlaceAlongItClosesNothing) {
    // Given a corridor between two straight hedges 160 m long and nothing else, and a rover
    // that drives 40 m along it and back, tracked 4 m short on the way back: along the
    // corridor its scans fit every place alike
    hal::sim::World world = hal::sim::GenerateWorld(FlatWorldConfig("corridor", 160.0, 80.0));
    world.AddHedge(80.0, 36.0, 0.0, 160.0, 0.8, 1.2);
    world.AddHedge(80.0, 44.0, 0.0, 160.0, 0.8, 1.2);
    world.Finalize();
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(4);
    SpcSlamParams params;
    params.scores.epsilon_o = -1.0;
    params.keyframes.loop_search_radius_m = 6.0;
    params.keyframes.loop_min_path_m = 30.0;
    params.keyframes.delta_min_m = 3.0;
    params.keyframes.delta_max_m = 40.0;
    params.keyframes.max_edge_distance_m = 10.0;
    params.keyframes.k_nearest = 0;  // the search alone looks for the loop
    SpcSlam slam(params);
    slam.MapScan(SimulateScan(caster, Pose2{60.0, 40.0, 0.0}, 0, rng), Pose2{60.0, 40.0, 0.0});
    for (int i = 1; i <= 40; ++i) {
        const Pose2 truth{60.0 + 0.5 * i, 40.0, 0.0};
        slam.MapScan(SimulateScan(caster, truth, static_cast<std::uint64_t>(i), rng), truth);
    }
    SlamStepResult back;
    for (int i = 1; i <= 40; ++i) {
        const Pose2 truth{80.0 - 0.5 * i, 40.0, M_PI};
        const Pose2 tracked{truth.x_m - 4.0, truth.y_m, truth.theta_rad};
        back = slam.MapScan(SimulateScan(caster, truth, static_cast<std::uint64_t>(40 + i), rng),
                            tracked);
        if (back.keyframe_added) break;
    }
    // Then the returning keyframe searched the older one, and found no place it could trust.
    ASSERT_TRUE(back.keyframe_added);
    EXPECT_GE(back.loop_searches, 1);
    EXPECT_EQ(back.loop_search_edges, 0);
    EXPECT_EQ(slam.searched_loop_closures(), 0);
}

}  // namespace
}  // namespace forager::estimation::slam

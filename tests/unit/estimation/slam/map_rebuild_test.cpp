// The maps of a pose-graph optimisation rebuilt a few keyframes per call
// (SpcSlamParams::map_rebuild_keyframes_per_call), as the rover's 100 ms lidar
// group runs it: nothing moves until the rebuilt maps are complete, and then
// the result is the one of the optimisation done at once.

#include <gtest/gtest.h>

#include <cmath>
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

// The drifted 40 m square of the loop-closure test: dead reckoning (no tracking
// registration), so only the optimisation of the keyframe edges corrects the pose.
struct DriftedSquare {
    std::vector<Eigen::Vector2d> corners = {{20.0, 20.0}, {60.0, 20.0}, {60.0, 60.0},
                                            {20.0, 60.0}, {20.0, 20.0}, {32.0, 20.0}};
    hal::sim::World world = MakeForestWorld(5, 80.0, corners, 3.0, 80);
    hal::sim::RayCaster caster{world};
    std::vector<Pose2> truth = SamplePath(corners, 1.0);
    std::vector<Pose2> odometry = DriftedOdometry(truth, 0.01, 3e-4);
};

SpcSlamParams DeadReckoning(int keyframes_per_call) {
    SpcSlamParams params;
    params.scores.epsilon_o = -1.0;
    params.map_rebuild_keyframes_per_call = keyframes_per_call;
    return params;
}

TEST(MapRebuild, SpreadOverCallsItEndsWhereTheOptimisationAtOnceEnds) {
    // Given the same revolutions fed to a SLAM that rebuilds at once and to
    // one that rebuilds two keyframes per call, up to the first loop closure
    DriftedSquare square;
    std::mt19937 rng(3);
    SpcSlam at_once(DeadReckoning(0));
    SpcSlam spread(DeadReckoning(2));
    std::size_t i = 0;
    for (; i < square.truth.size() && !at_once.optimisation_pending(); ++i) {
        const LabelledCloud cloud = SimulateScan(square.caster, square.truth[i], i, rng);
        at_once.MapScan(cloud, square.odometry[i]);
        spread.MapScan(cloud, square.odometry[i]);
    }
    ASSERT_TRUE(at_once.optimisation_pending()) << "the square closed no loop";
    ASSERT_TRUE(spread.optimisation_pending());
    const OptimisationResult once = at_once.OptimiseIfPending();
    ASSERT_TRUE(once.ran && once.applied);

    // When the spread one is called until its maps are complete
    const Pose2 pose_before = spread.pose();
    const int width_before = spread.global_map().grid().width();
    const int height_before = spread.global_map().grid().height();
    const std::uint64_t revision_before = spread.map_revision();
    OptimisationResult first = spread.OptimiseIfPending();
    ASSERT_TRUE(first.ran);
    ASSERT_TRUE(first.summary.solved);
    // then the first call optimised but moved nothing: the pose, the keyframes
    // and the maps stay those the next revolutions are registered against,
    EXPECT_TRUE(first.rebuilding);
    EXPECT_FALSE(first.applied);
    EXPECT_EQ(Se2Distance(spread.pose(), pose_before), 0.0);
    EXPECT_EQ(spread.map_revision(), revision_before);
    int calls = 1;
    OptimisationResult r = first;
    while (!r.applied && calls < 1000) {
        r = spread.OptimiseIfPending();
        EXPECT_FALSE(r.ran) << "one optimisation at a time";
        ++calls;
    }
    ASSERT_TRUE(r.applied);
    EXPECT_FALSE(spread.rebuilding());
    // it took one call per two integrated keyframes,
    int integrated = 0;
    for (const Keyframe& kf : spread.keyframes()) integrated += kf.integrated;
    EXPECT_EQ(calls, (integrated + 1) / 2);
    // and it ends exactly where the optimisation at once ended.
    EXPECT_EQ(r.keyframes_regenerated, once.keyframes_regenerated);
    EXPECT_DOUBLE_EQ(r.largest_vertex_shift_m, once.largest_vertex_shift_m);
    EXPECT_GT(r.largest_vertex_shift_m, 0.1) << "the optimisation corrected the drift";
    EXPECT_LT(Se2Distance(spread.pose(), at_once.pose()), 1e-12);
    ASSERT_EQ(spread.keyframes().size(), at_once.keyframes().size());
    for (std::size_t k = 0; k < spread.keyframes().size(); ++k) {
        EXPECT_LT(Se2Distance(spread.keyframes()[k].pose, at_once.keyframes()[k].pose), 1e-12);
    }
    const DrivabilityImage a = at_once.DrivabilityRaster();
    const DrivabilityImage b = spread.DrivabilityRaster();
    ASSERT_EQ(a.image.size(), b.image.size());
    EXPECT_EQ(a.origin_x_m, b.origin_x_m);
    EXPECT_EQ(a.origin_y_m, b.origin_y_m);
    EXPECT_EQ(cv::countNonZero(a.image != b.image), 0) << "the same drivability map";
    EXPECT_EQ(spread.global_map().obstacle_cells(), at_once.global_map().obstacle_cells());
    // The rebuilt map has the extent of the one it replaced (allocated in one step, never
    // grown scan by scan from nothing).
    EXPECT_EQ(spread.global_map().grid().width(), width_before);
    EXPECT_EQ(spread.global_map().grid().height(), height_before);
}

TEST(MapRebuild, KeyframesTakenDuringTheRebuildMoveWithTheOptimisedOnes) {
    // Given the whole drifted square with the maps rebuilt one keyframe per
    // revolution, the driving going on meanwhile
    DriftedSquare square;
    std::mt19937 rng(3);
    SpcSlam slam(DeadReckoning(1));
    int applied = 0, revolutions_rebuilding = 0;
    std::size_t first_loop = square.truth.size();
    for (std::size_t i = 0; i < square.truth.size(); ++i) {
        slam.MapScan(SimulateScan(square.caster, square.truth[i], i, rng), square.odometry[i]);
        if (slam.optimisation_pending() && first_loop == square.truth.size()) first_loop = i;
        const OptimisationResult r = slam.OptimiseIfPending();
        applied += r.applied;
        revolutions_rebuilding += slam.rebuilding();
    }
    while (slam.rebuilding()) applied += slam.OptimiseIfPending().applied;
    // Then the optimisations took effect after revolutions of rebuilding
    ASSERT_LT(first_loop, square.truth.size()) << "the square closed no loop";
    EXPECT_GE(applied, 1);
    EXPECT_GT(revolutions_rebuilding, 3);
    // and every keyframe, those taken while the maps were rebuilt too, is near
    // its true pose, as when the optimisation is done at once.
    for (const Keyframe& kf : slam.keyframes()) {
        const std::size_t i = kf.scan.sequence;
        ASSERT_LT(i, square.truth.size());
        EXPECT_LT(Se2Distance(kf.pose, square.truth[i]), 0.6) << "keyframe " << kf.id;
    }
    const std::size_t last = square.truth.size() - 1;
    EXPECT_LT(Se2Distance(slam.pose(), square.truth[last]), 0.6);
}

}  // namespace
}  // namespace forager::estimation::slam

namespace forager::estimation::slam {
namespace {

TEST(MapRebuild, AReservedExtentIsAllocatedOnceAndKeptThroughRebuilds) {
    // Given the maps reserved over the square's field and 60 m beyond it
    DriftedSquare square;
    std::mt19937 rng(3);
    SpcSlam slam(DeadReckoning(3));
    ASSERT_TRUE(slam.ReserveMapExtent(-60.0, -60.0, 140.0, 140.0));
    const auto& grid = slam.global_map().grid();
    const int x0 = grid.x0(), y0 = grid.y0(), width = grid.width(), height = grid.height();
    EXPECT_GE(width * 0.5, 200.0);
    const cv::Size raster = slam.DrivabilityRaster().image.size();
    // When the whole square is driven, its loops closed and the maps rebuilt
    int applied = 0;
    for (std::size_t i = 0; i < square.truth.size(); ++i) {
        slam.MapScan(SimulateScan(square.caster, square.truth[i], i, rng), square.odometry[i]);
        applied += slam.OptimiseIfPending().applied;
    }
    while (slam.rebuilding()) applied += slam.OptimiseIfPending().applied;
    ASSERT_GE(applied, 1);
    // then neither map ever grew: the cells were allocated before the first revolution,
    const auto& after = slam.global_map().grid();
    EXPECT_EQ(after.x0(), x0);
    EXPECT_EQ(after.y0(), y0);
    EXPECT_EQ(after.width(), width);
    EXPECT_EQ(after.height(), height);
    EXPECT_EQ(slam.DrivabilityRaster().image.size(), raster);
    // and the maps hold what the rover saw.
    EXPECT_GT(slam.global_map().obstacle_cells(), 100u);
}

TEST(MapRebuild, AnExtentOverTheSideCapIsRefusedAndNothingReserved) {
    SpcSlam slam;
    const double side_m = slam.params().global_map.max_cells_per_side * slam.params().global_map.cell_size_m;
    EXPECT_FALSE(slam.ReserveMapExtent(0.0, 0.0, side_m + 1.0, 10.0));
    EXPECT_TRUE(slam.global_map().grid().empty());
    EXPECT_FALSE(slam.ReserveMapExtent(10.0, 0.0, 0.0, 10.0)) << "an empty box";
}

}  // namespace
}  // namespace forager::estimation::slam

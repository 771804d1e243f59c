// SPC-SLAM timing on simulated HDL-32E revolutions (forest world, 1 m per
// revolution, two laps of a 40 m square with drifting odometry):
//   global_mapping_ms_*       MapScan: local map, CC-ICP, eq. 4-7, keyframe,
//                             integration, edge registrations
//   graph_optimisation_ms_*   OptimiseIfPending(force): optimise + regenerate,
//                             timed after every keyframe so there are enough
//                             samples (the rover runs it on loop closures only)
// Written with BenchJson::Merge into bench-slam.json under "synthetic." (the
// unprefixed keys are the whole-stack run's, tests/bench/estimation/slam_sim).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include "estimation/slam/spc_slam.hpp"
#include "tests/bench/bench_json.hpp"
#include "tests/unit/estimation/slam/slam_test_support.hpp"

namespace forager::estimation::slam {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

TEST(SlamBench, GlobalMappingAndGraphOptimisation) {
    const std::vector<Eigen::Vector2d> square = {{20.0, 20.0}, {60.0, 20.0}, {60.0, 60.0},
                                                 {20.0, 60.0}, {20.0, 20.0}, {60.0, 20.0},
                                                 {60.0, 60.0}, {20.0, 60.0}, {20.0, 20.0}};
    const hal::sim::World world = testing::MakeForestWorld(21, 80.0, square, 3.0, 90);
    const hal::sim::RayCaster caster(world);
    std::mt19937 rng(9);
    const std::vector<Pose2> truth = testing::SamplePath(square, 1.0);
    const std::vector<Pose2> odometry = testing::DriftedOdometry(truth, 0.005, 1e-4);
    // Scans first, so the timings hold SLAM work only.
    std::vector<LabelledCloud> clouds;
    clouds.reserve(truth.size());
    std::size_t points = 0;
    testing::ScanSimParams scan_params;
    scan_params.azimuth_step_deg = 0.2;  // the HDL-32E's ~1800 firings per revolution at 10 Hz
    for (std::size_t i = 0; i < truth.size(); ++i) {
        clouds.push_back(testing::SimulateScan(caster, truth[i], i, rng, scan_params));
        points += clouds.back().points.size();
    }
    SpcSlam slam;
    std::vector<double> mapping_ms, optimisation_ms, total_ms, keyframe_ms;
    int accepted = 0, keyframes = 0;
    double worst_error_m = 0.0;
    for (std::size_t i = 0; i < clouds.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        const SlamStepResult r = slam.MapScan(clouds[i], odometry[i]);
        const double map_ms = MsSince(t0);
        mapping_ms.push_back(map_ms);
        if (r.keyframe_added) keyframe_ms.push_back(map_ms);
        double opt_ms = 0.0;
        if (r.keyframe_added && slam.keyframes().size() > 1) {
            const auto t1 = std::chrono::steady_clock::now();
            slam.OptimiseIfPending(true);
            opt_ms = MsSince(t1);
            optimisation_ms.push_back(opt_ms);
        }
        total_ms.push_back(map_ms + opt_ms);
        accepted += r.registration_accepted;
        keyframes += r.keyframe_added;
        worst_error_m = std::max(worst_error_m, Se2Distance(slam.pose(), truth[i]));
    }
    forager::bench::BenchJson json("slam");
    json.Set("synthetic.global_mapping_ms_median", forager::bench::Median(mapping_ms));
    json.Set("synthetic.global_mapping_ms_p99", forager::bench::Percentile(mapping_ms, 0.99));
    json.Set("synthetic.graph_optimisation_ms_median", forager::bench::Median(optimisation_ms));
    json.Set("synthetic.graph_optimisation_ms_p99", forager::bench::Percentile(optimisation_ms, 0.99));
    json.Merge();
    std::printf("%zu revolutions (%.0f points each), %d accepted, %d keyframes, %d loop closures; "
                "global mapping median %.2f ms p99 %.2f ms max %.2f ms; optimisation median "
                "%.2f ms p99 %.2f ms; both stages p99 %.2f ms; keyframe revolutions max %.2f ms; worst "
                "pose error %.2f m\n",
                clouds.size(), static_cast<double>(points) / static_cast<double>(clouds.size()), accepted, keyframes,
                slam.loop_closures(), forager::bench::Median(mapping_ms),
                forager::bench::Percentile(mapping_ms, 0.99),
                *std::max_element(mapping_ms.begin(), mapping_ms.end()),
                forager::bench::Median(optimisation_ms),
                forager::bench::Percentile(optimisation_ms, 0.99),
                forager::bench::Percentile(total_ms, 0.99),
                *std::max_element(keyframe_ms.begin(), keyframe_ms.end()), worst_error_m);
    EXPECT_GT(accepted, static_cast<int>(clouds.size()) / 2);
}

}  // namespace
}  // namespace forager::estimation::slam

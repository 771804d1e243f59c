// SPC-SLAM on the simulated Waterloo Park field (the paper's section 2.8
// experiment), everything as `forager run --world waterloo-park --no-cameras`
// flies it: the sim HAL with the simulator's sensor noise, the real lidar,
// IMU and motor drivers, the autonomy on the static schedule (EKF, local
// mapping, global mapping, graph optimisation, path tracking), but driving a
// given path at 1 m/s instead of the coverage plan:
//   sweep  a lawnmower over the open field inside the perimeter trees (the
//          paper's test case, ~400 m), then the mission's way home to the start;
//   loop   one lap around the field, then home to the start (loop closure).
// Scored against the simulator's ground truth:
//   ate_mean_m, ate_max_m       sweep: per-revolution SLAM pose vs truth (run report)
//   loop_error_m                loop: SLAM pose vs truth when the rover is back at
//                               the start (the paper's "final loop error")
//   *_ms_median / *_p99         sweep: thread-CPU time of each stage per revolution
//                               that did work (graph optimisation: per optimisation)
//   keyframes, loop_closures    sweep
//   ablation.plain_icp.*        sweep with ICP without classes or height gating
//   ablation.odometry.*         sweep with wheel + IMU odometry alone
//   ablation.no_odometry_scale.* sweep without the learnt wheel slip (OdometryScaleParams)
//   with_confirmation.*         sweep holding large corrections for two agreeing registrations
//   ekf_corrected.*             sweep with the EKF corrected by the registrations
// Each test merges its keys into bench-slam.json (BenchJson::Merge).

#include <gtest/gtest.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hal/log.hpp"
#include "mission/autonomy.hpp"
#include "mission/config/config_schema.hpp"
#include "mission/config/rover_config.hpp"
#include "mission/hal_factory.hpp"
#include "mission/rover.hpp"
#include "mission/run_report.hpp"
#include "mission/schedule_table.hpp"
#include "mission/sim_truth.hpp"
#include "tests/bench/bench_json.hpp"

namespace forager::mission {
namespace {

using estimation::slam::SpcSlamParams;
using Path = std::vector<Eigen::Vector2d>;

constexpr const char* kWorld = "waterloo-park";
constexpr double kInset_m = 10.0;      // perimeter trees and shrubs reach 8 m inside
constexpr double kSweepPitch_m = 6.0;  // lanes at most this far apart
constexpr double kClearance_m = 1.2;   // rover half-width and a margin
constexpr double kLapShortfall_m = 4.0;

double ThreadCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// ------------------------------------------------------------------ paths (world frame)

bool SegmentClear(const hal::sim::World& world, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b) {
    const double length = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(length / 0.25)));
    for (int i = 0; i <= steps; ++i) {
        const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / steps);
        if (world.Collides(p.x(), p.y(), kClearance_m) || !world.InsideBoundary(p.x(), p.y())) {
            return false;
        }
    }
    return true;
}

// The offset along `normal` (0, +1, -1, +2, ... m up to 4 m) that makes a -> b drivable.
std::optional<double> ClearOffset(const hal::sim::World& world, const Eigen::Vector2d& a,
                                  const Eigen::Vector2d& b, const Eigen::Vector2d& normal) {
    for (int k = 0; k <= 8; ++k) {
        const double offset = (k % 2 ? 1.0 : -1.0) * std::ceil(k / 2.0);
        if (SegmentClear(world, a + offset * normal, b + offset * normal)) return offset;
    }
    return std::nullopt;
}

struct Field {
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // the inset rectangle, world frame
    Eigen::Vector2d start = Eigen::Vector2d::Zero();
    bool flip_x = false, flip_y = false;   // the start is nearest (x1 | x0, y1 | y0)
};

Field FieldOf(const hal::sim::World& world) {
    Eigen::Vector2d lo = world.boundary().vertices().front(), hi = lo;
    for (const auto& v : world.boundary().vertices()) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    Field f;
    f.x0 = lo.x() + kInset_m;
    f.x1 = hi.x() - kInset_m;
    f.y0 = lo.y() + kInset_m;
    f.y1 = hi.y() - kInset_m;
    f.start = Eigen::Vector2d(world.start_pose().x_m, world.start_pose().y_m);
    f.flip_x = std::abs(f.start.x() - f.x1) < std::abs(f.start.x() - f.x0);
    f.flip_y = std::abs(f.start.y() - f.y1) < std::abs(f.start.y() - f.y0);
    return f;
}

// Lanes along x from the corner nearest the start; the mission's way home brings the rover
// back to the start.
std::optional<Path> SweepPath(const hal::sim::World& world, std::string* why) {
    const Field f = FieldOf(world);
    const int lanes =
        static_cast<int>(std::ceil((f.y1 - f.y0) / kSweepPitch_m - 1e-9)) + 1;
    Path path = {f.start};
    for (int k = 0; k < lanes; ++k) {
        const double u = static_cast<double>(k) / (lanes - 1);
        const double y = f.flip_y ? f.y1 - u * (f.y1 - f.y0) : f.y0 + u * (f.y1 - f.y0);
        const bool forward = (k % 2 == 0) != f.flip_x;
        Eigen::Vector2d a(forward ? f.x0 : f.x1, y), b(forward ? f.x1 : f.x0, y);
        const auto offset = ClearOffset(world, a, b, Eigen::Vector2d::UnitY());
        if (!offset) {
            *why = "sweep lane " + std::to_string(k) + " is blocked";
            return std::nullopt;
        }
        a.y() += *offset;
        b.y() += *offset;
        if (!SegmentClear(world, path.back(), a)) {
            *why = "transit to sweep lane " + std::to_string(k) + " is blocked";
            return std::nullopt;
        }
        path.push_back(a);
        path.push_back(b);
    }
    return path;
}

// One lap of the inset rectangle from the corner nearest the start.
std::optional<Path> LoopPath(const hal::sim::World& world, std::string* why) {
    Field f = FieldOf(world);
    // Each side may move inwards or outwards by whole metres to clear an obstacle.
    const auto side = [&](double* fixed, bool along_x, double lo, double hi) {
        const Eigen::Vector2d a = along_x ? Eigen::Vector2d(lo, *fixed) : Eigen::Vector2d(*fixed, lo);
        const Eigen::Vector2d b = along_x ? Eigen::Vector2d(hi, *fixed) : Eigen::Vector2d(*fixed, hi);
        const auto offset =
            ClearOffset(world, a, b, along_x ? Eigen::Vector2d::UnitY() : Eigen::Vector2d::UnitX());
        if (!offset) return false;
        *fixed += *offset;
        return true;
    };
    if (!side(&f.y0, true, f.x0, f.x1) || !side(&f.y1, true, f.x0, f.x1) ||
        !side(&f.x0, false, f.y0, f.y1) || !side(&f.x1, false, f.y0, f.y1)) {
        *why = "a side of the loop is blocked";
        return std::nullopt;
    }
    const double xs = f.flip_x ? f.x1 : f.x0, xo = f.flip_x ? f.x0 : f.x1;
    const double ys = f.flip_y ? f.y1 : f.y0, yo = f.flip_y ? f.y0 : f.y1;
    // The lap ends short of its first corner (a path whose end it passes earlier would be
    // "arrived" at once); the mission's way home closes it at the start.
    const Eigen::Vector2d first(xs, ys), last(xs, yo);
    const Eigen::Vector2d end = first + kLapShortfall_m * (last - first).normalized();
    Path path = {f.start, first, {xo, ys}, {xo, yo}, last, end};
    for (std::size_t i = 1; i < path.size(); ++i) {
        if (!SegmentClear(world, path[i - 1], path[i])) {
            *why = "loop leg " + std::to_string(i) + " is blocked";
            return std::nullopt;
        }
    }
    return path;
}

// ------------------------------------------------------------------ one run

struct RunResult {
    bool ok = false;
    std::string error;
    RunSummary summary;
    double final_error_m = std::nan("");  // last SLAM pose vs truth at its time
    double path_length_m = 0.0;
    double mission_s = 0.0;
    double wall_s = 0.0;
    std::string final_state;
    std::vector<double> local_ms, global_ms, optimisation_ms;
    std::uint64_t keyframes = 0, loop_closures = 0;
    std::size_t revolutions = 0, accepted = 0;
};

std::optional<Eigen::Vector2d> Interpolate(const std::vector<StampedPose>& truth, double t) {
    // The truth trace is sampled every 0.5 s: up to one period past its end is its end.
    if (truth.empty() || t < truth.front().t_s || t > truth.back().t_s + 0.5) return std::nullopt;
    if (t >= truth.back().t_s) return Eigen::Vector2d(truth.back().x_m, truth.back().y_m);
    auto it = std::lower_bound(truth.begin(), truth.end(), t,
                               [](const StampedPose& p, double v) { return p.t_s < v; });
    if (it == truth.begin()) return Eigen::Vector2d(it->x_m, it->y_m);
    const StampedPose& b = *it;
    const StampedPose& a = *(it - 1);
    const double u = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 0.0;
    return Eigen::Vector2d(a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m));
}

enum class Route { kSweep, kLoop };

// `tune` adjusts the SLAM parameters the configuration gives (the ablations).
RunResult RunOnce(Route route, const std::function<void(SpcSlamParams*)>& tune) {
    RunResult out;
    RoverConfig config;
    ConfigSchema schema;
    BindRoverConfig(&config, &schema);
    schema.ApplyFile(std::string(FORAGER_SOURCE_DIR) + "/config/rover.yaml");
    schema.ApplyOverrides({"hal.backend=sim", std::string("sim.world=") + kWorld});
    if (const auto problems = CheckRoverConfig(config); !problems.empty()) {
        out.error = "configuration: " + problems.front();
        return out;
    }
    SimBackendOptions sim_options;
    sim_options.render_cameras = false;
    std::unique_ptr<Backend> backend = MakeSimBackend(config, sim_options);
    hal::Hal* hal = &backend->hal();
    hal::Logger log(hal->clock.get(), std::getenv("SLAM_SIM_INFO") ? hal::LogLevel::kInfo : hal::LogLevel::kWarning);

    const hal::sim::World& world = backend->world->world();
    const std::optional<Path> world_path =
        route == Route::kSweep ? SweepPath(world, &out.error) : LoopPath(world, &out.error);
    if (!world_path) return out;
    Rover rover(config, hal, &log);
    SimTruth truth(backend->world.get());
    AutonomyOptions options;
    options.truth = &truth;
    options.boundary = truth.Boundary();
    options.expected_samples = std::min(config.mission.expected_samples, truth.SampleCount());
    for (const Eigen::Vector2d& p : *world_path) options.scripted_path.push_back(truth.ToMap(p));
    for (std::size_t i = 1; i < options.scripted_path.size(); ++i) {
        out.path_length_m += (options.scripted_path[i] - options.scripted_path[i - 1]).norm();
    }
    SpcSlamParams slam = SlamParamsFromConfig(config);
    if (tune) tune(&slam);
    options.slam = slam;

    Autonomy autonomy(config, options, &rover, &log);
    rover.SetListener(&autonomy);
    if (const hal::Status s = autonomy.Open(); !s.ok()) {
        out.error = s.message();
        return out;
    }
    if (const hal::Status s = rover.Open(); !s.ok()) {
        out.error = s.message();
        return out;
    }
    hal::Schedule schedule(RoverRateGroups(), RoverTasks(rover.CameraNames(), true));
    rover.BindTasks(&schedule);
    autonomy.BindTasks(&schedule);
    // Each stage timed on its own thread's CPU clock, counted only when it did work.
    const auto time_task = [&](const std::string& name, std::function<std::uint64_t()> work,
                               std::vector<double>* samples) {
        for (std::size_t i = 0; i < schedule.tasks().size(); ++i) {
            if (schedule.tasks()[i].name != name) continue;
            hal::TaskBody body = schedule.body(i);
            schedule.Bind(name, [body, work, samples](MonotonicTime t) {
                const std::uint64_t before = work();
                const double t0 = ThreadCpuMs();
                body(t);
                const double ms = ThreadCpuMs() - t0;
                if (work() != before) samples->push_back(ms);
            });
        }
    };
    time_task("local_mapping",
              [&] {
                  return static_cast<std::uint64_t>(
                      autonomy.local_mapper().cloud().stamp.time_since_epoch().count());
              },
              &out.local_ms);
    time_task("global_mapping",
              [&] { return static_cast<std::uint64_t>(autonomy.slam().trajectory().size()); },
              &out.global_ms);
    time_task("graph_optimisation",
              [&] { return static_cast<std::uint64_t>(autonomy.slam().optimisations()); },
              &out.optimisation_ms);
    if (std::getenv("SLAM_SIM_DEBUG")) {
        // One line per revolution: what the registration did, against the truth.
        for (std::size_t i = 0; i < schedule.tasks().size(); ++i) {
            if (schedule.tasks()[i].name != "global_mapping") continue;
            hal::TaskBody body = schedule.body(i);
            schedule.Bind("global_mapping", [body, &autonomy, &truth](MonotonicTime t) {
                const std::size_t before = autonomy.slam().trajectory().size();
                body(t);
                if (autonomy.slam().trajectory().size() == before) return;
                const auto& r = autonomy.slam().last_step();
                const auto& p = autonomy.slam().trajectory().back();
                const StampedPose g = truth.PoseAt(p.stamp);
                std::printf("rev %zu t %.1f ok %d valid %d corr %d hgt %d dist %d it %d S_o %.3f "
                            "(%.3f + %.3f) N_o %d N_n %d kf %d forced %d edges %d/%d loop %d "
                            "err %.3f prior_err %.3f icp_err %.3f dyaw %.2f deg\n",
                            before, ToSeconds(p.stamp), r.registration_accepted, r.icp.valid,
                            r.icp.correspondences, r.icp.rejected_by_height,
                            r.icp.rejected_by_distance, r.icp.iterations,
                            r.scores.registration_uncertainty, r.scores.residual_term,
                            r.scores.height_term, r.scores.n_o, r.scores.n_n, r.keyframe_added,
                            r.keyframe_forced, r.edges_added, r.edges_rejected, r.loop_closed,
                            std::hypot(r.pose.x_m - g.x_m, r.pose.y_m - g.y_m),
                            std::hypot(r.prior_in_map.x_m - g.x_m, r.prior_in_map.y_m - g.y_m),
                            std::hypot(r.icp.transform.x_m - g.x_m, r.icp.transform.y_m - g.y_m),
                            (r.pose.theta_rad - g.yaw_rad) * 180.0 / M_PI);
            });
        }
    }
    schedule.CheckAllBound();

    hal::RunLimits limits;
    limits.duration = FromSeconds(3.0 * out.path_length_m + 300.0);
    if (const char* cap = std::getenv("SLAM_SIM_DURATION_S")) limits.duration = FromSeconds(std::atof(cap));
    const auto wall0 = std::chrono::steady_clock::now();
    const hal::Status ran = hal->executor->Run(schedule, limits);
    rover.Close();
    out.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!ran.ok()) {
        out.error = ran.message();
        return out;
    }
    RunRecord record = autonomy.Record();
    record.mission_s = ToSeconds(hal->executor->Stats().elapsed);
    out.summary = Summarise(record);
    out.mission_s = record.mission_s;
    out.final_state = ToString(record.final_state);
    out.keyframes = record.keyframes;
    out.loop_closures = record.loop_closures;
    out.revolutions = autonomy.slam().trajectory().size();
    for (const auto& p : autonomy.slam().trajectory()) out.accepted += p.registration_accepted;
    if (!record.estimate.empty()) {
        const StampedPose& last = record.estimate.back();
        if (const auto t = Interpolate(record.truth, last.t_s)) {
            out.final_error_m = (Eigen::Vector2d(last.x_m, last.y_m) - *t).norm();
        }
    }
    out.ok = true;
    return out;
}

void Print(const char* name, const RunResult& r) {
    std::printf(
        "%s: %s after %.0f s (%.0f s wall), path %.0f m planned / %.0f m driven, ATE mean "
        "%.3f m max %.3f m, final error %.3f m, %zu revolutions (%zu accepted), %llu "
        "keyframes, %llu loop closures, %zu optimisations; CPU ms median/p99/max: local "
        "mapping %.2f/%.2f/%.2f, global mapping %.2f/%.2f/%.2f, optimisation %.2f/%.2f/%.2f\n",
        name, r.final_state.c_str(), r.mission_s, r.wall_s, r.path_length_m,
        r.summary.path_length_m, r.summary.ate_mean_m, r.summary.ate_max_m, r.final_error_m,
        r.revolutions, r.accepted, static_cast<unsigned long long>(r.keyframes),
        static_cast<unsigned long long>(r.loop_closures), r.optimisation_ms.size(),
        bench::Median(r.local_ms), bench::Percentile(r.local_ms, 0.99),
        r.local_ms.empty() ? 0.0 : *std::max_element(r.local_ms.begin(), r.local_ms.end()),
        bench::Median(r.global_ms), bench::Percentile(r.global_ms, 0.99),
        r.global_ms.empty() ? 0.0 : *std::max_element(r.global_ms.begin(), r.global_ms.end()),
        bench::Median(r.optimisation_ms), bench::Percentile(r.optimisation_ms, 0.99),
        r.optimisation_ms.empty()
            ? 0.0
            : *std::max_element(r.optimisation_ms.begin(), r.optimisation_ms.end()));
    std::fflush(stdout);
}

void ExpectCompleted(const RunResult& r) {
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.final_state, "done") << "the rover drove the path and came home";
    EXPECT_GT(r.summary.path_length_m, 0.9 * r.path_length_m);
}

TEST(SlamSimBench, SweepPath) {
    const RunResult r = RunOnce(Route::kSweep, nullptr);
    Print("sweep", r);
    ExpectCompleted(r);
    bench::BenchJson json("slam");
    json.Set("ate_mean_m", r.summary.ate_mean_m);
    json.Set("ate_max_m", r.summary.ate_max_m);
    json.Set("local_mapping_ms_median", bench::Median(r.local_ms));
    json.Set("local_mapping_ms_p99", bench::Percentile(r.local_ms, 0.99));
    json.Set("global_mapping_ms_median", bench::Median(r.global_ms));
    json.Set("global_mapping_ms_p99", bench::Percentile(r.global_ms, 0.99));
    json.Set("graph_optimisation_ms_median", bench::Median(r.optimisation_ms));
    json.Set("graph_optimisation_ms_p99", bench::Percentile(r.optimisation_ms, 0.99));
    json.Set("keyframes", static_cast<double>(r.keyframes));
    json.Set("loop_closures", static_cast<double>(r.loop_closures));
    json.Merge();
}

TEST(SlamSimBench, LoopPath) {
    const RunResult r = RunOnce(Route::kLoop, nullptr);
    Print("loop", r);
    ExpectCompleted(r);
    bench::BenchJson json("slam");
    json.Set("loop_error_m", r.final_error_m);
    json.Merge();
}

// One sweep with `tune` applied: its ATE as <key>.ate_mean_m / <key>.ate_max_m.
void SweepVariant(const char* label, const std::string& key,
                  const std::function<void(SpcSlamParams*)>& tune) {
    const RunResult r = RunOnce(Route::kSweep, tune);
    Print(label, r);
    ExpectCompleted(r);
    bench::BenchJson json("slam");
    json.Set(key + ".ate_mean_m", r.summary.ate_mean_m);
    json.Set(key + ".ate_max_m", r.summary.ate_max_m);
    json.Merge();
}

TEST(SlamSimBench, AblationPlainIcp) {
    SweepVariant("plain ICP", "ablation.plain_icp", [](SpcSlamParams* p) {
        p->icp.class_constrained = false;
        p->icp.height_gating = false;
    });
}

TEST(SlamSimBench, AblationOdometry) {
    SweepVariant("odometry", "ablation.odometry",
                 [](SpcSlamParams* p) { p->apply_registrations = false; });
}

TEST(SlamSimBench, AblationNoOdometryScale) {
    SweepVariant("no odometry scale", "ablation.no_odometry_scale",
                 [](SpcSlamParams* p) { p->odometry_scale.enabled = false; });
}

TEST(SlamSimBench, WithConfirmation) {
    SweepVariant("with confirmation", "with_confirmation",
                 [](SpcSlamParams* p) { p->confirm_revolutions = 2; });
}

TEST(SlamSimBench, EkfCorrectedBySlam) {
    SweepVariant("EKF corrected", "ekf_corrected",
                 [](SpcSlamParams* p) { p->prior_in_map_frame = true; });
}

}  // namespace
}  // namespace forager::mission

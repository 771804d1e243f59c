#pragma once
// Simulated lidar revolutions for the SPC-SLAM tests and benchmark: a world of
// trees (trunk + canopy), buildings, hedges, rocks and shrubs on flat ground,
// ray-cast with the HDL-32E's 32 beam elevations from a sensor 1 m above the
// base, labelled from the world's ground truth the way estimation/ground
// labels them (ground / obstacle below the vehicle height / overhang above).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "estimation/ground/labelled_cloud.hpp"
#include "estimation/slam/pose_graph.hpp"
#include "estimation/slam/slam_types.hpp"
#include "hal/sim/world/ray_caster.hpp"
#include "hal/sim/world/world.hpp"
#include "hal/sim/world/world_config.hpp"

namespace forager::estimation::slam::testing {

inline constexpr double kHdl32ElevationDeg[32] = {
    -30.67, -9.33,  -29.33, -8.00,  -28.00, -6.67,  -26.67, -5.33,  -25.33, -4.00,  -24.00,
    -2.67,  -22.67, -1.33,  -21.33, 0.00,   -20.00, 1.33,   -18.67, 2.67,   -17.33, 4.00,
    -16.00, 5.33,   -14.67, 6.67,   -13.33, 8.00,   -12.00, 9.33,   -10.67, 10.67};

// A flat, empty world of size_x_m x size_y_m (x, y from 0), no samples, the start in the
// middle; the caller adds obstacles.
inline hal::sim::WorldConfig FlatWorldConfig(const char* name, double size_x_m, double size_y_m) {
    hal::sim::WorldConfig c;
    c.name = name;
    c.boundary.size_x_m = size_x_m;
    c.boundary.size_y_m = size_y_m;
    c.terrain.margin_m = 50.0;
    c.terrain.hill_amplitude_m = 0.0;
    c.terrain.roughness_amplitude_m = 0.0;
    c.terrain.max_drivable_slope_deg = 30.0;
    c.samples.count = 0;
    c.start.automatic = false;
    c.start.x_m = 0.5 * size_x_m;
    c.start.y_m = 0.5 * size_y_m;
    return c;
}

// Flat world of size_m x size_m (x, y from 0) with obstacles scattered at
// random, none within clear_m of the segments of `keep_clear` (the path).
inline hal::sim::World MakeForestWorld(std::uint64_t seed, double size_m,
                                       const std::vector<Eigen::Vector2d>& keep_clear,
                                       double clear_m = 3.0, int trees = 70) {
    hal::sim::WorldConfig c = FlatWorldConfig("slam-test", size_m, size_m);
    c.seed = seed;
    hal::sim::World w = hal::sim::GenerateWorld(c);
    std::mt19937 rng(static_cast<std::uint32_t>(seed));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const auto clear_of_path = [&](const Eigen::Vector2d& p, double radius) {
        for (std::size_t i = 0; i + 1 < keep_clear.size(); ++i) {
            const Eigen::Vector2d a = keep_clear[i], b = keep_clear[i + 1];
            const double t = std::clamp((p - a).dot(b - a) / std::max(1e-9, (b - a).squaredNorm()),
                                        0.0, 1.0);
            if ((a + t * (b - a) - p).norm() < clear_m + radius) return false;
        }
        return true;
    };
    const auto place = [&](double radius) {
        for (int attempt = 0; attempt < 200; ++attempt) {
            const Eigen::Vector2d p(u(rng) * size_m, u(rng) * size_m);
            if (clear_of_path(p, radius)) return p;
        }
        return Eigen::Vector2d(-1000.0, -1000.0);
    };
    for (int i = 0; i < trees; ++i) {
        const Eigen::Vector2d p = place(0.5);
        w.AddTree(p.x(), p.y(), 0.12 + 0.25 * u(rng), 1.2 + 1.8 * u(rng), 2.2 + 1.5 * u(rng),
                  1.5 + 2.0 * u(rng));
    }
    for (int i = 0; i < trees / 6; ++i) {
        const Eigen::Vector2d p = place(1.0);
        w.AddShrub(p.x(), p.y(), 0.4 + 0.6 * u(rng), 0.5 + 0.8 * u(rng));
    }
    for (int i = 0; i < trees / 6; ++i) {
        const Eigen::Vector2d p = place(0.6);
        w.AddRock(p.x(), p.y(), 0.3 + 0.4 * u(rng), 0.3 + 0.5 * u(rng));
    }
    for (int i = 0; i < 3; ++i) {
        const Eigen::Vector2d p = place(6.0);
        w.AddBuilding(p.x(), p.y(), u(rng) * M_PI, 6.0 + 6.0 * u(rng), 4.0 + 3.0 * u(rng),
                      2.5 + 2.0 * u(rng));
    }
    for (int i = 0; i < 2; ++i) {
        const Eigen::Vector2d p = place(4.0);
        w.AddHedge(p.x(), p.y(), u(rng) * M_PI, 6.0 + 4.0 * u(rng), 0.8, 1.2 + 0.5 * u(rng));
    }
    w.Finalize();
    return w;
}

struct ScanSimParams {
    double sensor_height_m = 1.0;
    double azimuth_step_deg = 0.8;
    double max_range_m = 70.0;
    double range_noise_m = 0.015;
    double vehicle_height_m = 1.3;  // obstacle points above this are overhangs
};

// One revolution at the true base pose `truth` (world frame), in the levelled
// base frame, labelled from ground truth.
inline LabelledCloud SimulateScan(const hal::sim::RayCaster& caster, const Pose2& truth,
                                  std::uint64_t sequence, std::mt19937& rng,
                                  const ScanSimParams& p = {}) {
    const hal::sim::World& w = caster.world();
    LabelledCloud cloud;
    cloud.sequence = sequence;
    std::normal_distribution<double> noise(0.0, p.range_noise_m);
    const double base_z = w.HeightAt(truth.x_m, truth.y_m);
    const Eigen::Vector3d origin(truth.x_m, truth.y_m, base_z + p.sensor_height_m);
    const int steps = static_cast<int>(std::round(360.0 / p.azimuth_step_deg));
    const double c = std::cos(truth.theta_rad), s = std::sin(truth.theta_rad);
    for (int a = 0; a < steps; ++a) {
        const double az = a * p.azimuth_step_deg * M_PI / 180.0;
        for (int ring = 0; ring < 32; ++ring) {
            const double el = kHdl32ElevationDeg[ring] * M_PI / 180.0;
            const Eigen::Vector3d d_base(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                         std::sin(el));
            const Eigen::Vector3d d(c * d_base.x() - s * d_base.y(), s * d_base.x() + c * d_base.y(),
                                    d_base.z());
            const hal::sim::RayHit hit = caster.Cast(origin, d, p.max_range_m);
            if (!hit.hit) continue;
            const double range = hit.range_m + noise(rng);
            const Eigen::Vector3d world_point = origin + range * d;
            LabelledPoint point;
            const Eigen::Vector3d local = range * d_base;
            point.position_m = Eigen::Vector3f(static_cast<float>(local.x()),
                                               static_cast<float>(local.y()),
                                               static_cast<float>(local.z() + p.sensor_height_m));
            const double h = world_point.z() - w.HeightAt(world_point.x(), world_point.y());
            point.ring = static_cast<std::uint8_t>(ring);
            if (hit.object < 0 || h < 0.15) {
                point.label = PointLabel::kGround;
                point.height_above_ground_m = 0.0f;
            } else {
                point.label = h > p.vehicle_height_m ? PointLabel::kDrivableObstacle
                                                     : PointLabel::kNonDrivableObstacle;
                point.height_above_ground_m = static_cast<float>(h);
            }
            cloud.points.push_back(point);
        }
    }
    return cloud;
}

// Points every step_m along a closed or open polyline, heading along it.
inline std::vector<Pose2> SamplePath(const std::vector<Eigen::Vector2d>& vertices, double step_m) {
    std::vector<Pose2> out;
    for (std::size_t i = 0; i + 1 < vertices.size(); ++i) {
        const Eigen::Vector2d a = vertices[i], b = vertices[i + 1];
        const double len = (b - a).norm();
        const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
        for (double t = 0.0; t < len - 1e-9; t += step_m) {
            const Eigen::Vector2d p = a + (b - a) * (t / len);
            out.push_back({p.x(), p.y(), heading});
        }
    }
    const Eigen::Vector2d last = vertices.back();
    const Eigen::Vector2d prev = vertices[vertices.size() - 2];
    out.push_back({last.x(), last.y(), std::atan2(last.y() - prev.y(), last.x() - prev.x())});
    return out;
}

// Odometry that drifts: a relative scale error and a heading drift per metre.
inline std::vector<Pose2> DriftedOdometry(const std::vector<Pose2>& truth, double scale_error,
                                          double heading_drift_rad_per_m) {
    std::vector<Pose2> out;
    if (truth.empty()) return out;
    out.push_back(truth.front());
    for (std::size_t i = 1; i < truth.size(); ++i) {
        const Pose2 step = Se2Between(truth[i - 1], truth[i]);
        const double len = std::hypot(step.x_m, step.y_m);
        Pose2 drifted{step.x_m * (1.0 + scale_error), step.y_m * (1.0 + scale_error),
                      step.theta_rad + heading_drift_rad_per_m * len};
        out.push_back(Se2Compose(out.back(), drifted));
    }
    return out;
}

}  // namespace forager::estimation::slam::testing

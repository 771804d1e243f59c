#pragma once
// Value types shared by the SPC-SLAM back end (the paper's sections 2.3-2.7):
// SE(2) helpers over Pose2, the compact scan cloud every stage works on, and
// grid cell coordinates.
//
// Frames: "scan" or "base" is the levelled base frame of a LabelledCloud (x
// forward, y left, z up along gravity); "map" is the SLAM frame fixed by the
// first keyframe. Heights are heights above the local ground model
// (LabelledPoint::height_above_ground_m): the paper's z-components, made
// comparable between scans taken at different altitudes, which a 2-D map
// frame cannot tell apart.

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "estimation/ground/labelled_cloud.hpp"
#include "estimation/slam/pose_graph.hpp"
#include "common/time.hpp"

namespace forager::estimation::slam {

// Named apart from the pose graph's Compose/Inverse so that argument-dependent
// lookup never finds two candidates.
inline double WrapAngle(double angle_rad) {
    double a = std::remainder(angle_rad, 2.0 * M_PI);
    if (a <= -M_PI) a += 2.0 * M_PI;
    return a;
}
inline Pose2 Se2Compose(const Pose2& a, const Pose2& b) {
    const double c = std::cos(a.theta_rad), s = std::sin(a.theta_rad);
    return {a.x_m + c * b.x_m - s * b.y_m, a.y_m + s * b.x_m + c * b.y_m,
            WrapAngle(a.theta_rad + b.theta_rad)};
}
inline Pose2 Se2Inverse(const Pose2& a) {
    const double c = std::cos(a.theta_rad), s = std::sin(a.theta_rad);
    return {-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, WrapAngle(-a.theta_rad)};
}
// a^-1 * b: b expressed in a's frame.
inline Pose2 Se2Between(const Pose2& a, const Pose2& b) { return Se2Compose(Se2Inverse(a), b); }
inline Eigen::Vector2d Se2Apply(const Pose2& t, const Eigen::Vector2d& p) {
    const double c = std::cos(t.theta_rad), s = std::sin(t.theta_rad);
    return {t.x_m + c * p.x() - s * p.y(), t.y_m + s * p.x() + c * p.y()};
}
inline double Se2Distance(const Pose2& a, const Pose2& b) {
    return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

// Ground adjacency class of an obstacle point or cell (sections 2.3, 2.4).
enum class Adjacency : std::uint8_t { kGroundAdjacent = 0, kNonGroundAdjacent = 1 };

// One 2-D voxel of a scan: the points of one label and one adjacency class
// whose x-y projection falls in one voxel of the base frame. Means and the
// Welford sum of squared height deviations, so cells built from voxels get the
// same statistics as cells built from the raw points (Chan's parallel merge).
struct ScanVoxel {
    float x_m = 0.0f;  // mean x of the points, base frame
    float y_m = 0.0f;  // mean y
    float height_m = 0.0f;  // mean height above ground
    float height_m2 = 0.0f;  // sum of squared deviations from height_m (m^2)
    std::uint32_t count = 0;  // raw points merged
    PointLabel label = PointLabel::kGround;
    Adjacency adjacency = Adjacency::kGroundAdjacent;  // obstacles only
};

// A revolution in the form the back end keeps: obstacle voxels (drivable and
// non-drivable) and ground voxels. This is also what a keyframe stores.
struct ScanCloud {
    std::uint64_t sequence = 0;
    MonotonicTime stamp{};
    std::vector<ScanVoxel> obstacles;
    std::vector<ScanVoxel> ground;
    // Raw points left out: non-finite, closer than min_range_m or beyond max_range_m.
    std::uint32_t dropped_points = 0;
    std::uint32_t raw_points = 0;
};

// Absolute cell coordinates of a grid with cells [ix * res, (ix + 1) * res).
inline int CellCoord(double v_m, double resolution_m) {
    return static_cast<int>(std::floor(v_m / resolution_m));
}

}  // namespace forager::estimation::slam

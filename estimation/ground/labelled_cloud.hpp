#pragma once
// The local mapping node's output (the paper's section 2.2): one lidar
// revolution, motion-corrected, levelled by the EKF roll and pitch, every point
// labelled ground / drivable obstacle / non-drivable obstacle. Produced by
// estimation/ground, consumed by estimation/slam.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/time.hpp"

namespace forager::estimation {

enum class PointLabel : std::uint8_t {
    kGround = 0,
    // Obstacle point higher above the ground prototype than the vehicle: an
    // overhang (tree canopy, archway) the rover drives under (grey cells).
    kDrivableObstacle = 1,
    // Obstacle point lower than the vehicle height above the ground prototype.
    kNonDrivableObstacle = 2,
};

const char* ToString(PointLabel label);

struct LabelledPoint {
    // Levelled base frame at LabelledCloud::stamp: origin at the base, x
    // forward, y left, z up along gravity (roll and pitch removed, yaw kept).
    Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
    // z minus the height of the ground model under the point (0 for ground).
    float height_above_ground_m = 0.0f;
    std::uint8_t ring = 0;  // lidar laser 0 (lowest) .. 31
    PointLabel label = PointLabel::kGround;
};

struct LabelledCloud {
    std::uint64_t sequence = 0;  // the lidar scan's sequence number
    MonotonicTime stamp{};       // every point is expressed at this instant
    std::vector<LabelledPoint> points;
};

}  // namespace forager::estimation

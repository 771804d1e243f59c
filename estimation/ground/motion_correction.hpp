#pragma once
// Motion-distortion correction of one lidar revolution (the paper's local
// mapping node, Figure 2): each point is moved with the base pose at its own
// firing time into the levelled base frame at the cloud stamp (labelled_cloud.hpp:
// origin at the base, x forward, y left, z up along gravity; roll and pitch
// removed, yaw kept).
//
//   p_levelled = levelled(stamp)^-1 * world_from_base(t_i) * base_from_lidar * p_lidar
//
// The pose comes from the EKF's PoseHistory at slot times spread over the
// scan (every slot_s, at most max_slots); a point between two slots is the
// linear blend of its two slot transforms (exact for uniform motion to second
// order: 2 m/s and 1 rad/s over 0.5 ms leave well under a millimetre).
// Prepare() once per scan, then Apply() per point. No allocation after the
// constructor; no clock. Called from the lidar task.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>

#include "estimation/ekf/pose_history.hpp"
#include "common/time.hpp"

namespace forager::estimation {

struct MotionCorrectionParams {
    double slot_s = 0.0005;  // pose sampling interval within a scan
};

struct MotionCorrectionStatus {
    bool history_empty = false;            // no poses: points are only levelled by a zero pose
    std::uint32_t slots_extrapolated = 0;  // slot poses past the newest history sample
    std::uint32_t slots_clamped = 0;       // slot poses outside what the history can answer
};

class MotionCorrector {
  public:
    static constexpr std::size_t kMaxSlots = 1024;

    explicit MotionCorrector(const MotionCorrectionParams& params = {}) : params_(params) {}

    // Scan interval [start, stamp]; the cloud is expressed at `stamp`.
    MotionCorrectionStatus Prepare(const PoseHistory& history,
                                   const Eigen::Isometry3d& base_from_lidar, MonotonicTime start,
                                   MonotonicTime stamp);

    // `time_s` since `start`.
    Eigen::Vector3f Apply(const Eigen::Vector3f& p_lidar, float time_s) const {
        float u = time_s * inv_slot_s_;
        u = u < 0.0f ? 0.0f : (u > static_cast<float>(slots_) ? static_cast<float>(slots_) : u);
        std::size_t k = static_cast<std::size_t>(u);
        if (k >= slots_) k = slots_ - 1;
        const float a = u - static_cast<float>(k);
        const Eigen::Matrix<float, 3, 4> m = (1.0f - a) * transforms_[k] + a * transforms_[k + 1];
        return m.leftCols<3>() * p_lidar + m.col(3);
    }

    // Rotation levelled <- base at the stamp (roll and pitch only); its third
    // column dotted with a levelled point gives the point's height above the
    // plane the rover stands on.
    const Eigen::Matrix3f& levelled_from_base() const { return levelled_from_base_; }
    MonotonicTime stamp() const { return stamp_; }
    std::size_t slots() const { return slots_; }

  private:
    MotionCorrectionParams params_;
    std::array<Eigen::Matrix<float, 3, 4>, kMaxSlots + 1> transforms_{};
    std::size_t slots_ = 1;
    float inv_slot_s_ = 0.0f;
    Eigen::Matrix3f levelled_from_base_ = Eigen::Matrix3f::Identity();
    MonotonicTime stamp_{};
};

}  // namespace forager::estimation

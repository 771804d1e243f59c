#pragma once
// A bounded record of the rover's recent motion, for motion-distortion
// correction of lidar revolutions and for applying delayed pose corrections.
//
// Contract:
// - Samples are base_link poses in the odometry (EKF) frame: x, y planar
//   position (m), z a dead-reckoned height (m, only its differences over a
//   revolution mean anything), yaw unwrapped (continuous, rad, so that
//   interpolation never crosses the +-pi cut), roll and pitch the ROS
//   fixed-axis angles of world_from_base (rad), plus the forward speed and yaw
//   rate at that instant for a short extrapolation.
// - Push() takes samples in non-decreasing time; a sample at the time of the
//   newest one replaces it, an older one is refused (counted). Capacity is
//   fixed (kCapacity): the oldest samples fall out. Nothing allocates.
// - Query(t) interpolates linearly between the two samples around t. Past the
//   newest sample it extrapolates with the newest speed and yaw rate for at
//   most max_extrapolation_s; before the oldest sample, or further ahead, it
//   answers the nearest end and says so.
// - A value type (about 20 kB): the fast task owns the EKF's copy; another
//   task takes a copy through a latest-value slot. Not thread-safe itself.

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>

#include "common/time.hpp"

namespace forager::estimation {

struct PoseSample {
    MonotonicTime time{};
    double x_m = 0.0;
    double y_m = 0.0;
    double z_m = 0.0;
    double yaw_rad = 0.0;  // unwrapped
    double roll_rad = 0.0;
    double pitch_rad = 0.0;
    double speed_m_s = 0.0;       // forward speed along the ground
    double yaw_rate_rad_s = 0.0;  // about the world vertical

    // world_from_base: Rz(yaw) * Ry(pitch) * Rx(roll), translation (x, y, z).
    Eigen::Isometry3d WorldFromBase() const;
    // The levelled frame of labelled_cloud.hpp: same origin, yaw only.
    Eigen::Isometry3d WorldFromLevelled() const;
};

enum class PoseQuery : std::uint8_t {
    kInterpolated,  // between two samples (or exactly on one)
    kExtrapolated,  // up to max_extrapolation_s past the newest sample
    kClamped,       // outside that: the nearest end sample
    kEmpty,         // no samples at all (the answer is a zero pose)
};

class PoseHistory {
  public:
    // 256 samples: 2.5 s at the fast loop's 100 Hz, covers updates in between.
    static constexpr std::size_t kCapacity = 256;

    explicit PoseHistory(double max_extrapolation_s = 0.15)
        : max_extrapolation_s_(max_extrapolation_s) {}

    // False (and counted) when older than the newest sample.
    bool Push(const PoseSample& sample);
    void Clear();

    PoseQuery Query(MonotonicTime t, PoseSample* out) const;

    // Applies a world-frame planar rigid correction to every sample at or
    // after `from`: p' = delta * p (rotation about the world origin, then
    // translation), yaw' = yaw + delta rotation.
    void ApplyCorrection(MonotonicTime from, const Eigen::Isometry2d& delta);

    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    // i = 0 is the oldest.
    const PoseSample& at(std::size_t i) const { return samples_[(head_ + i) % kCapacity]; }
    const PoseSample& newest() const { return at(size_ - 1); }
    const PoseSample& oldest() const { return at(0); }
    std::uint64_t refused() const { return refused_; }
    double max_extrapolation_s() const { return max_extrapolation_s_; }

  private:
    std::array<PoseSample, kCapacity> samples_{};
    std::size_t head_ = 0;
    std::size_t size_ = 0;
    std::uint64_t refused_ = 0;
    double max_extrapolation_s_;
};

}  // namespace forager::estimation

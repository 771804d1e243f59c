#pragma once
// Visual servoing to a detected sample: a confident detection starts an approach; the sample's
// position is estimated in the map frame (a static-point Kalman filter over the range/bearing
// observations, each taken with the rover pose at its time), so frames without a detection,
// or the sample leaving the camera's view in the last metre, do not lose it. The rover turns
// towards the estimate and drives until the sample centre is pickup_distance_m in front of
// its front edge, slowing down on the way. It gives up after timeout_s, when no
// observation has confirmed the target for lost_timeout_s while still farther than
// blind_range_m, or when the rover is blocked (over blocked_window_s it moved less than
// blocked_progress_fraction of what it was told to drive: a rock the sample sits on, or a
// rock taken for a sample), and reports the estimated place so the mission can mark it.
//
// Observations are control's own type; the mission converts perception's detections
// (camera bearing and range -> base_link) and passes the pose at the detection's time.
// Map frame for poses and the target. Pure; no allocation.

#include <Eigen/Core>
#include <cstdint>

#include "control/control_types.hpp"
#include "control/tracking/progress_watch.hpp"
#include "common/time.hpp"

namespace forager::control {

struct ServoObservation {
    MonotonicTime time{};      // the image's time stamp
    double bearing_rad = 0.0;  // to the sample centre, base_link, counter-clockwise from x
    double range_m = 0.0;      // horizontal distance from base_link's origin to the centre
    double probability = 0.0;  // the classifier's probability, 0..1
    int class_id = -1;         // the sample class (perception's numbering)
};

struct VisualServoParams {
    double min_probability = 0.7;            // to start, and to accept an observation
    bool require_same_class = true;          // observations of another class are ignored
    double approach_speed_m_s = 0.5;         // slower than cruise: re-detection needs sharp images
    double min_speed_m_s = 0.08;             // creeping speed at the end
    double max_decel_m_s2 = 0.25;            // v <= sqrt(2 a d) on the remaining distance
    double front_offset_m = 0.6;             // base_link origin to the camera-visible front edge
    double pickup_distance_m = 0.5;          // sample centre to the front edge at the stop
    double stop_tolerance_m = 0.05;          // stopped at remaining 0 (approaching) or within this
                                             // much too close (backing up)
    double heading_tolerance_rad = 0.15;     // and the sample this close to straight ahead
    double turn_in_place_heading_rad = 0.6;  // beyond this: turn on the spot first
    double heading_gain_1_s = 1.5;           // yaw rate per radian of bearing error
    double max_yaw_rate_rad_s = 0.6;
    double range_sigma_fraction = 0.1;  // range noise: fraction of the range ...
    double range_sigma_min_m = 0.05;    // ... but at least this
    double bearing_sigma_rad = 0.03;
    double gate_m = 1.5;      // observations farther than this from the estimate: another object
    double timeout_s = 60.0;  // the whole approach
    double lost_timeout_s = 8.0;  // no accepted observation for this long while far: give up
    double blind_range_m = 1.6;   // closer than this the sample may be out of view: keep going
    // Blocked: judged per window, the net move of the pose against the forward distance
    // commanded in it. In the demo a rover pressed against a rock taken for a stone for the
    // whole 60 s time-out, its wheels spinning.
    double blocked_window_s = 3.0;
    double blocked_min_commanded_m = 0.2;     // windows with less commanded are not judged
    double blocked_progress_fraction = 0.25;  // moved less than this x commanded: blocked
};

enum class ServoState : std::uint8_t {
    kIdle,
    kApproaching,
    kArrived,  // stopped at the pick-up distance; zero twist until Reset/Start
    kGaveUp,   // time-out or target lost; target() is the place to mark
};
const char* ToString(ServoState state);

enum class ServoGiveUp : std::uint8_t { kNone, kTimeout, kLost, kBlocked };
const char* ToString(ServoGiveUp reason);

struct ServoOutput {
    Twist twist;
    ServoState state = ServoState::kIdle;
    ServoGiveUp give_up = ServoGiveUp::kNone;
    Point target{0.0, 0.0};    // estimated sample centre, map frame
    double remaining_m = 0.0;  // still to drive until the pick-up distance (negative: too close)
    double bearing_rad = 0.0;  // of the estimate from the rover
};

struct ServoCounters {
    std::uint64_t accepted = 0;
    std::uint64_t rejected_probability = 0;
    std::uint64_t rejected_class = 0;
    std::uint64_t rejected_gate = 0;
    std::uint64_t rejected_invalid = 0;  // non-finite or non-positive range
};

class VisualServo {
  public:
    explicit VisualServo(const VisualServoParams& params = {});

    // Begins an approach on `first` seen from `pose` (the pose at first.time). False, and
    // nothing changes, when the detection is not confident or not valid.
    bool Start(const ServoObservation& first, const PlanarPose& pose, MonotonicTime now);
    void Reset();

    // A re-detection during the approach with the pose at observation.time; true when fused.
    bool Observe(const ServoObservation& observation, const PlanarPose& pose);

    // The command for the control step at `now` with the rover at `pose`.
    ServoOutput Update(const PlanarPose& pose, MonotonicTime now);

    ServoState state() const { return state_; }
    Point target() const { return target_; }
    const Eigen::Matrix2d& target_covariance() const { return covariance_; }
    int class_id() const { return class_id_; }
    const ServoCounters& counters() const { return counters_; }

  private:
    bool Valid(const ServoObservation& o) const;
    // Map position of the observation and its covariance.
    Point Measure(const ServoObservation& o, const PlanarPose& pose, double noise_range_m,
                  Eigen::Matrix2d* cov) const;

    VisualServoParams params_;
    ServoState state_ = ServoState::kIdle;
    ServoGiveUp give_up_ = ServoGiveUp::kNone;
    Point target_{0.0, 0.0};
    Eigen::Matrix2d covariance_ = Eigen::Matrix2d::Identity();
    int class_id_ = -1;
    MonotonicTime start_time_{};
    MonotonicTime last_seen_{};
    ProgressWatch progress_;            // blocked: forward distance commanded against the move
    MonotonicTime last_update_time_{};
    double last_linear_m_s_ = 0.0;      // forward command of the last update
    ServoCounters counters_;
};

}  // namespace forager::control

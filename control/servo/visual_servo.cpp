#include "control/servo/visual_servo.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace forager::control {

const char* ToString(ServoState state) {
    switch (state) {
        case ServoState::kIdle:
            return "idle";
        case ServoState::kApproaching:
            return "approaching";
        case ServoState::kArrived:
            return "arrived";
        case ServoState::kGaveUp:
            return "gave-up";
    }
    return "?";
}

const char* ToString(ServoGiveUp reason) {
    switch (reason) {
        case ServoGiveUp::kNone:
            return "none";
        case ServoGiveUp::kTimeout:
            return "timeout";
        case ServoGiveUp::kLost:
            return "lost";
        case ServoGiveUp::kBlocked:
            return "blocked";
    }
    return "?";
}

VisualServo::VisualServo(const VisualServoParams& params)
    : params_(params),
      progress_(ProgressWatchParams{params.blocked_window_s, params.blocked_min_commanded_m, 0.0,
                                    params.blocked_progress_fraction}) {}

bool VisualServo::Valid(const ServoObservation& o) const {
    return std::isfinite(o.bearing_rad) && std::isfinite(o.range_m) && o.range_m > 0.0 &&
           std::isfinite(o.probability);
}

Point VisualServo::Measure(const ServoObservation& o, const PlanarPose& pose, double noise_range_m,
                           Eigen::Matrix2d* cov) const {
    // The noise scales with the range it is evaluated at; evaluating it at the measured range
    // would trust short readings more and bias the estimate towards the rover.
    const double sigma_r =
        std::max(params_.range_sigma_min_m, params_.range_sigma_fraction * noise_range_m);
    const double sigma_t = std::max(1e-3, params_.bearing_sigma_rad * noise_range_m);
    const double a = pose.yaw_rad + o.bearing_rad;
    Eigen::Matrix2d rot;
    rot << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    const Eigen::Matrix2d local =
        Eigen::Vector2d(sigma_r * sigma_r, sigma_t * sigma_t).asDiagonal();
    *cov = rot * local * rot.transpose();
    return pose.Position() + o.range_m * Point(std::cos(a), std::sin(a));
}

bool VisualServo::Start(const ServoObservation& first, const PlanarPose& pose, MonotonicTime now) {
    if (!Valid(first)) {
        ++counters_.rejected_invalid;
        return false;
    }
    if (first.probability < params_.min_probability) {
        ++counters_.rejected_probability;
        return false;
    }
    target_ = Measure(first, pose, first.range_m, &covariance_);
    class_id_ = first.class_id;
    state_ = ServoState::kApproaching;
    give_up_ = ServoGiveUp::kNone;
    start_time_ = now;
    last_seen_ = first.time;
    progress_.Reset(pose.Position(), now);
    last_update_time_ = now;
    last_linear_m_s_ = 0.0;
    ++counters_.accepted;
    return true;
}

void VisualServo::Reset() {
    state_ = ServoState::kIdle;
    give_up_ = ServoGiveUp::kNone;
    class_id_ = -1;
}

bool VisualServo::Observe(const ServoObservation& o, const PlanarPose& pose) {
    if (state_ != ServoState::kApproaching) return false;
    if (!Valid(o)) {
        ++counters_.rejected_invalid;
        return false;
    }
    if (o.probability < params_.min_probability) {
        ++counters_.rejected_probability;
        return false;
    }
    if (params_.require_same_class && o.class_id != class_id_) {
        ++counters_.rejected_class;
        return false;
    }
    Eigen::Matrix2d r;
    const Point z = Measure(o, pose, (target_ - pose.Position()).norm(), &r);
    if ((z - target_).norm() > params_.gate_m) {
        ++counters_.rejected_gate;
        return false;
    }
    // Static point: x += K (z - x), P = (I - K) P, K = P (P + R)^-1.
    const Eigen::Matrix2d k = covariance_ * (covariance_ + r).inverse();
    target_ += k * (z - target_);
    covariance_ = (Eigen::Matrix2d::Identity() - k) * covariance_;
    covariance_ = 0.5 * (covariance_ + covariance_.transpose());
    if (o.time > last_seen_) last_seen_ = o.time;
    ++counters_.accepted;
    return true;
}

ServoOutput VisualServo::Update(const PlanarPose& pose, MonotonicTime now) {
    ServoOutput out;
    out.state = state_;
    out.give_up = give_up_;
    out.target = target_;
    if (state_ == ServoState::kIdle) return out;

    const Point body = ToBody(pose, target_);
    const double distance = body.norm();
    out.bearing_rad = std::atan2(body.y(), body.x());
    out.remaining_m = distance - (params_.front_offset_m + params_.pickup_distance_m);
    if (state_ != ServoState::kApproaching) return out;

    // Only forward commands count: backing up from an overshoot and turning on the spot
    // are meant to make little net progress.
    const double commanded_m =
        std::max(0.0, last_linear_m_s_) * std::max(0.0, ToSeconds(now - last_update_time_));
    last_update_time_ = now;
    const bool blocked = progress_.Step(pose.Position(), commanded_m, now);

    const bool far = distance > params_.blind_range_m;
    if (ToSeconds(now - start_time_) > params_.timeout_s) {
        give_up_ = ServoGiveUp::kTimeout;
    } else if (far && ToSeconds(now - last_seen_) > params_.lost_timeout_s) {
        give_up_ = ServoGiveUp::kLost;
    } else if (blocked) {
        give_up_ = ServoGiveUp::kBlocked;
    }
    if (give_up_ != ServoGiveUp::kNone) {
        state_ = ServoState::kGaveUp;
        out.state = state_;
        out.give_up = give_up_;
        return out;
    }

    last_linear_m_s_ = 0.0;  // until a forward command below
    const double heading = out.bearing_rad;
    // Approaching, the stop is where the remaining distance reaches zero (the creeping speed
    // moves under 2 mm per step); backing up, anywhere within the tolerance.
    const bool in_position = out.remaining_m <= 0.0 && out.remaining_m >= -params_.stop_tolerance_m;
    if (in_position && std::abs(heading) <= params_.heading_tolerance_rad) {
        state_ = ServoState::kArrived;
        out.state = state_;
        return out;
    }
    const double w = std::clamp(params_.heading_gain_1_s * heading, -params_.max_yaw_rate_rad_s,
                                params_.max_yaw_rate_rad_s);
    out.twist.angular_rad_s = w;
    if (in_position || std::abs(heading) > params_.turn_in_place_heading_rad) return out;

    const double to_go = std::abs(out.remaining_m);
    double v =
        std::min(params_.approach_speed_m_s, std::sqrt(2.0 * params_.max_decel_m_s2 * to_go));
    v = std::max(v, params_.min_speed_m_s) * std::cos(heading);
    // Too close (overshoot, or the sample first seen nearer than the pick-up distance): back up.
    out.twist.linear_m_s = out.remaining_m > 0.0 ? v : -std::min(v, params_.min_speed_m_s);
    if (out.remaining_m < 0.0) out.twist.angular_rad_s = 0.0;
    last_linear_m_s_ = out.twist.linear_m_s;
    return out;
}

}  // namespace forager::control

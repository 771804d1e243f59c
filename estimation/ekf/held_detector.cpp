#include "estimation/ekf/held_detector.hpp"

#include <algorithm>
#include <cmath>

namespace forager::estimation {

void HeldDetector::Reset() {
    head_ = count_ = 0;
    have_time_ = false;
    inertial_speed_m_s_ = smoothed_speed_m_s_ = 0.0;
    held_ = false;
    held_direction_ = 0.0;
    window_direction_ = 0.0;
}

void HeldDetector::Push(const Sample& s) {
    ring_[head_] = s;
    head_ = (head_ + 1) % kCapacity;
    count_ = std::min(count_ + 1, kCapacity);
}

void HeldDetector::DropOlderThan(MonotonicTime t) {
    while (count_ > 1 && Oldest().time < t) --count_;
}

void HeldDetector::AddWheelSpeed(double speed_m_s) {
    if (!std::isfinite(speed_m_s)) return;
    wheel_speed_m_s_ = speed_m_s;
    if (held_ && (std::abs(speed_m_s) < params_.release_wheel_speed_m_s ||
                  speed_m_s * held_direction_ < 0.0)) {
        held_ = false;  // stopped or backing off: nothing holds a rover that leaves the obstacle
        count_ = 0;     // the window held the spinning wheels' speed: start it again
        have_time_ = false;
    }
    if (std::abs(speed_m_s) >= params_.release_wheel_speed_m_s) {
        const double direction = speed_m_s > 0.0 ? 1.0 : -1.0;
        if (window_direction_ != 0.0 && direction != window_direction_) {
            // A reversal: what the wheels lost going the other way is no speed the rover
            // failed to gain this way, so the window starts again.
            count_ = 0;
            have_time_ = false;
        }
        window_direction_ = direction;
    }
}

void HeldDetector::AddAcceleration(double forward_m_s2, MonotonicTime t) {
    if (!params_.enabled || !std::isfinite(forward_m_s2)) return;
    if (have_time_ && t <= last_time_) return;  // out of order: the integral would be wrong
    // A gap (the IMU silent) breaks the integral: start the window again.
    const double dt = have_time_ ? ToSeconds(t - last_time_) : 0.0;
    if (!have_time_ || dt > params_.window_s) {
        count_ = 0;
        inertial_speed_m_s_ = smoothed_speed_m_s_ = 0.0;
        smoothed_wheels_m_s_ = wheel_speed_m_s_;
    } else {
        inertial_speed_m_s_ += forward_m_s2 * dt;
        // A rover scraping along a rock stops and goes from one physics step to the next;
        // its mean speed is what the odometry must follow, not the flicker. The wheels' speed
        // is smoothed alike, so that a step of both (driving off) is no mismatch.
        const double a = dt / (dt + std::max(params_.smoothing_time_constant_s, 1e-6));
        smoothed_speed_m_s_ += a * (inertial_speed_m_s_ - smoothed_speed_m_s_);
        smoothed_wheels_m_s_ += a * (wheel_speed_m_s_ - smoothed_wheels_m_s_);
    }
    have_time_ = true;
    last_time_ = t;
    Push({t, smoothed_speed_m_s_, smoothed_wheels_m_s_});
    DropOlderThan(t - FromSeconds(params_.window_s));

    const Sample& then = Oldest();
    const double wheels_now = wheel_speed_m_s_;
    if (std::abs(wheels_now) < params_.min_wheel_speed_m_s) return;
    const double direction = wheels_now > 0.0 ? 1.0 : -1.0;
    // What the wheels gained over the window and the rover did not, along the wheels'
    // direction: the whole speed when the rover hits a rock (the wheels keep their speed,
    // the rover loses it) or when wheels spin up against one (they gain it, it does not).
    const double missing_m_s = direction * ((smoothed_wheels_m_s_ - then.smoothed_wheels_m_s) -
                                            (smoothed_speed_m_s_ - then.smoothed_speed_m_s));
    const double threshold_m_s = params_.speed_mismatch_fraction * std::abs(wheels_now);
    // A lurch free is the rover itself gaining speed the wheels' way, not the wheels
    // spinning down while it stands (that difference has the same sign).
    const double gained_m_s = held_direction_ * (smoothed_speed_m_s_ - then.smoothed_speed_m_s);
    if (!held_ && missing_m_s >= threshold_m_s) {
        held_ = true;
        held_direction_ = direction;
        ++holds_;
        count_ = 1;  // the stop is judged; a lurch free is judged from here on
    } else if (held_ && missing_m_s <= -threshold_m_s && gained_m_s >= threshold_m_s) {
        held_ = false;
        ++lurches_free_;
        count_ = 1;
    }
}

}  // namespace forager::estimation

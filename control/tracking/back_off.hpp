#pragma once
// Backing off after a stall, judged by the distance the pose moved back rather than by time.
// The wheels of a held rover were told to drive on (2 m/s under the adaptive cruise), and the
// commanded speed ramps through zero at the acceleration limit, so a back-off of fixed time
// (2.5 s before) reversed for 0.2 s and moved the rover 0.03-0.15 m: simulated nsrrc, seed 1,
// a rover pressed against a shrub beside its path stalled there 602 times in 4200 s, another
// 253 times at a low rock. The caller stops the wheels at the stall (the rover is not moving;
// nothing to decelerate), and the distance grows with the stalls at the same place, so that
// the path replanned round the stall mark has room to start.
//
// Straight back: the rover drove forwards into what holds it. The back-off ends when the pose
// is distance_m from the stall, or after distance / speed + slack_s (held behind as well).
//
// Map frame. Pure; no allocation.

#include <algorithm>

#include "common/time.hpp"
#include "control/control_types.hpp"

namespace forager::control {

struct BackOffParams {
    double speed_m_s = 0.3;
    double first_m = 1.0;    // after a first stall at a place
    double growth_m = 0.5;   // more per earlier stall there
    double max_m = 3.0;
    double slack_s = 3.0;    // over distance / speed before the back-off gives up
};

class BackOff {
  public:
    explicit BackOff(const BackOffParams& params = {}) : params_(params) {}

    // A stall at `position` with `earlier_stalls` before it at the same place.
    void Start(const Point& position, int earlier_stalls, MonotonicTime now) {
        from_ = position;
        distance_m_ = std::min(params_.max_m,
                               params_.first_m + params_.growth_m * std::max(0, earlier_stalls));
        until_ = now + FromSeconds(distance_m_ / std::max(1e-3, params_.speed_m_s) +
                                   params_.slack_s);
    }

    // Whether the back-off goes on at `position` and `now`; once it has ended it stays ended
    // until the next Start.
    bool Active(const Point& position, MonotonicTime now) {
        if (now >= until_) return false;
        if ((position - from_).norm() >= distance_m_) {
            until_ = now;  // far enough back: drive on
            return false;
        }
        return true;
    }
    // Without a position: still within its time (the stall watch waits for it).
    bool Pending(MonotonicTime now) const { return now < until_; }

    // The twist while it is active.
    Twist Command() const {
        Twist t;
        t.linear_m_s = -params_.speed_m_s;
        return t;
    }
    double distance_m() const { return distance_m_; }

  private:
    BackOffParams params_;
    Point from_{0.0, 0.0};
    double distance_m_ = 0.0;
    MonotonicTime until_{};
};

}  // namespace forager::control

#pragma once
// Stall detection by progress: per window of window_s, the net move of the pose against the
// distance the rover was told to drive in it. Judged "held" when at least min_commanded_m was
// commanded and the pose moved less than max(min_move_m, progress_fraction x commanded). An
// anchor reset on every small excursion never fires when a SLAM-corrected pose sawtooths
// round a stuck rover; the net move over a window does. The stall watch on the coverage path
// and the visual servo's blocked check both use it.
//
// Map frame. Pure; no allocation.

#include <algorithm>

#include "common/time.hpp"
#include "control/control_types.hpp"

namespace forager::control {

struct ProgressWatchParams {
    double window_s = 4.0;
    double min_commanded_m = 0.0;    // windows with less commanded are not judged
    double min_move_m = 0.0;         // moved less than this is no progress, however little
                                     // was commanded
    double progress_fraction = 0.25;
};

class ProgressWatch {
  public:
    explicit ProgressWatch(const ProgressWatchParams& params = {}) : params_(params) {}

    // A new window from `position` at `now`, nothing commanded yet.
    void Reset(const Point& position, MonotonicTime now) {
        anchor_ = position;
        anchor_time_ = now;
        commanded_m_ = 0.0;
    }

    // Adds the distance commanded since the last call; at the end of a window judges it and
    // starts the next one. True: the rover was held over the window that just ended.
    bool Step(const Point& position, double commanded_m, MonotonicTime now) {
        commanded_m_ += commanded_m;
        if (now - anchor_time_ < FromSeconds(params_.window_s)) return false;
        const double moved_m = (position - anchor_).norm();
        const bool held =
            commanded_m_ >= params_.min_commanded_m &&
            moved_m < std::max(params_.min_move_m, params_.progress_fraction * commanded_m_);
        Reset(position, now);
        return held;
    }

  private:
    ProgressWatchParams params_;
    Point anchor_{0.0, 0.0};
    MonotonicTime anchor_time_{};
    double commanded_m_ = 0.0;
};

}  // namespace forager::control

#pragma once
// Backing off after a stall, along the way the rover came. Straight back is where the rover
// came from only while it has not turned since it arrived; a rover that stalled against one
// obstacle and turned while held (the tracker steering round it) points its tail at wherever
// the turn left it. In the simulator such a rover, nudged against a second obstacle by
// straight-back moves, stood held at one place for 350 s (nsrrc, 51 stalls 7 s apart). The
// way it came is clear: it drove it.
//
// So the back-off drives the arc tangent to the rover's heading through a point of its
// driven trail a little way back: reversing when that point is behind the rover, forwards
// when the turn has brought it ahead. Without such a point (no trail yet), straight back.
//
// Map frame. Pure; no allocation.

#include <optional>
#include <vector>

#include "control/control_types.hpp"

namespace forager::control {

struct BackOffParams {
    double speed_m_s = 0.3;
    // Trail points nearer than this to the rover are passed over (the rover stands on them).
    double min_target_distance_m = 0.6;
    double max_curvature_1_m = 2.0;  // the arc, however far to the side the point lies
    // The back-off ends at its point (within arrived_m) or after max_time_s (an arc round a
    // half turn is 1.3 m long); straight back, without a point, lasts straight_time_s.
    double arrived_m = 0.2;
    double max_time_s = 6.0;
    double straight_time_s = 2.5;
};

// The newest point of `trail` (oldest first, as driven) at least min_target_distance_m from
// `position`, looking back over at most max_points_back points; nullopt when there is none.
std::optional<Point> BackOffTarget(const std::vector<Point>& trail, const Point& position,
                                   const BackOffParams& params, std::size_t max_points_back = 8);

// The twist that drives the back-off towards `target` (see above); straight back at
// params.speed_m_s without one.
Twist BackOffTwist(const PlanarPose& pose, const std::optional<Point>& target,
                   const BackOffParams& params);

}  // namespace forager::control

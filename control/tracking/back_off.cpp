#include "control/tracking/back_off.hpp"

#include <algorithm>

namespace forager::control {

std::optional<Point> BackOffTarget(const std::vector<Point>& trail, const Point& position,
                                   const BackOffParams& params, std::size_t max_points_back) {
    const std::size_t n = std::min(trail.size(), max_points_back);
    for (std::size_t k = 1; k <= n; ++k) {
        const Point& p = trail[trail.size() - k];
        if ((p - position).norm() >= params.min_target_distance_m) return p;
    }
    return std::nullopt;
}

Twist BackOffTwist(const PlanarPose& pose, const std::optional<Point>& target,
                   const BackOffParams& params) {
    Twist t;
    t.linear_m_s = -params.speed_m_s;
    if (!target) return t;
    const Point body = ToBody(pose, *target);
    const double d2 = body.squaredNorm();
    if (!(d2 > 1e-6)) return t;
    // The circle through the rover and the target, tangent to the heading: kappa = 2 y / d^2,
    // driven forwards or backwards alike (pure pursuit's arc).
    const double kappa =
        std::clamp(2.0 * body.y() / d2, -params.max_curvature_1_m, params.max_curvature_1_m);
    t.linear_m_s = body.x() >= 0.0 ? params.speed_m_s : -params.speed_m_s;
    t.angular_rad_s = t.linear_m_s * kappa;
    return t;
}

}  // namespace forager::control

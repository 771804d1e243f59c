#include "mission/stall_marks.hpp"

#include <algorithm>
#include <cmath>

namespace forager::mission {

StallMark MarkForStall(const control::PlanarPose& pose,
                       const std::vector<Eigen::Vector2d>& earlier_stalls_m,
                       const StallMarkParams& params) {
    StallMark mark;
    for (const Eigen::Vector2d& p : earlier_stalls_m) {
        if ((p - pose.Position()).norm() <= params.repeat_distance_m) ++mark.earlier_stalls;
    }
    mark.radius_m = std::min(params.max_radius_m,
                             params.first_radius_m + params.growth_m * mark.earlier_stalls);
    const double ahead_m = params.clearance_m + mark.radius_m;
    mark.centre_m = pose.Position() +
                    ahead_m * Eigen::Vector2d(std::cos(pose.yaw_rad), std::sin(pose.yaw_rad));
    return mark;
}

}  // namespace forager::mission

#include "control/tracking/cruise_policy.hpp"

#include <algorithm>
#include <cmath>

namespace forager::control {

double CruiseSpeedFor(const CruisePolicyParams& params, double remaining_path_m,
                      double time_left_s) {
    const double limit = std::max(0.0, params.max_speed_m_s);
    const double base = std::clamp(params.base_speed_m_s, 0.0, limit);
    if (!(remaining_path_m > 0.0)) return base;
    if (!(time_left_s > 0.0)) return limit;
    const double needed = std::max(1.0, params.slack) * remaining_path_m / time_left_s;
    return std::clamp(needed, base, limit);
}

}  // namespace forager::control

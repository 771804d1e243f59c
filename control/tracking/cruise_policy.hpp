#pragma once
// Coverage speed from the time budget. The paper sweeps at 1 m/s; the challenge allows 2 m/s
// and 2 hours. When the rest of the coverage path would not fit the time left at the base
// speed, the cruise speed rises just enough that it does (with slack for bends, turns on the
// spot and approaches, where the rover is slower than its cruise speed), never above the
// limit. Pure arithmetic, allocation free: for the control task.

namespace forager::control {

struct CruisePolicyParams {
    double base_speed_m_s = 1.0;  // the paper's sweep speed: the speed when time is plentiful
    double max_speed_m_s = 2.0;   // the challenge's limit
    // Average speed over a coverage path is below the cruise speed (bends, turns on the spot,
    // approaches, stalls): the needed speed is multiplied by this.
    double slack = 1.25;
};

// The cruise speed for `remaining_path_m` of coverage path with `time_left_s` to drive it
// (the budget minus the time spent, the way home and its margin). No time left: the limit.
double CruiseSpeedFor(const CruisePolicyParams& params, double remaining_path_m,
                      double time_left_s);

}  // namespace forager::control

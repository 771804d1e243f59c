#pragma once
// Where a stall marks the map blocked, and how much of it. A first stall marks a small disc
// just ahead of the rover (what held it is usually a rock the lidar map called ground). A
// stall where the rover has stalled before means the detour round the last mark led it into
// the same obstacle: the mark grows with every repeat, and moves ahead with its radius so the
// rover itself stays outside it. On nsrrc a rover stalled 359 times at one place at the
// field's edge, 7 s apart, each mark a 0.5 m disc on the last one, from 4800 s to the end.
//
// Map frame. Pure.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "control/control_types.hpp"

namespace forager::mission {

struct StallMarkParams {
    double first_radius_m = 0.5;     // the mark of a first stall ...
    double clearance_m = 0.4;        // ... whose edge is this far ahead of the base origin
    double growth_m = 0.5;           // radius added per earlier stall nearby
    double max_radius_m = 3.0;
    double repeat_distance_m = 1.5;  // earlier stalls this close to this one count
};

struct StallMark {
    Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();
    double radius_m = 0.0;
    int earlier_stalls = 0;  // within repeat_distance_m of this one
};

// The mark for a stall at `pose`, given the positions of the earlier stalls.
StallMark MarkForStall(const control::PlanarPose& pose,
                       const std::vector<Eigen::Vector2d>& earlier_stalls_m,
                       const StallMarkParams& params = {});

}  // namespace forager::mission

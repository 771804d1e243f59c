#pragma once
// Low-level planner between waypoints (the paper's section 4.1: "a simple A* graph based path
// planner"): A* over the drivable cells of a grid, 8-connected with octile costs, followed by
// line-of-sight shortcuts so the result is a short polyline of straight, collision-free (at
// cell resolution) segments.
//
// The grid is used as given: pass the configuration space (ConfigurationSpace()) so that the
// robot's radius is accounted for. Pure; O(cells log cells) in the worst case, a window round the ends first.

#include <optional>
#include <vector>

#include "planning/polygons/map_polygons.hpp"

namespace forager::planning {

struct GridAStarConfig {
    // A start or goal on a blocked cell is moved to the nearest drivable cell within this.
    double snap_radius_m = 2.0;
    // The search first runs in a window round both ends, grown by the larger of these (the
    // whole grid only when the window holds no route): a short route on a 300 m map costs what
    // its neighbourhood costs. 0 searches the whole grid at once.
    double window_margin_m = 10.0;
    double window_margin_fraction = 0.5;  // of the straight-line distance
};

// Waypoints from `from` to `to` (both included, the ends snapped when blocked), or nullopt when
// no drivable connection exists.
std::optional<std::vector<Point>> GridAStar(const OccupancyGrid& free_space, const Point& from,
                                            const Point& to, const GridAStarConfig& config = {});

// The drivable cell centre nearest to `p` within radius_m (p's own cell when drivable).
std::optional<Point> NearestDrivable(const OccupancyGrid& free_space, const Point& p,
                                     double radius_m);

// True when every cell the segment passes through is drivable.
bool SegmentDrivable(const OccupancyGrid& free_space, const Point& a, const Point& b);

}  // namespace forager::planning

#pragma once
// Detours for a whole path around the obstacles it crosses (the paper's section 4.1 low-level
// A* planner, applied to every stretch of a coverage path that leaves the free configuration
// space). Coverage sweeps are planned on simplified polygons, which may cut into the inflated
// obstacles by up to the simplification tolerance, and obstacles found after planning (a stall
// place, a rock the map showed late) lie across old sweeps: each blocked stretch is replaced by
// a GridAStar route from the last drivable point before it to the first point after it from
// which the path stays drivable for rejoin_clear_m (or its end).
//
// The grid is used as given: pass the configuration space (ConfigurationSpace()). A stretch
// with no drivable route is kept as it is and counted: the tracker and the stall watch deal
// with it on the ground. Pure; allocates.

#include <vector>

#include "planning/local/grid_astar.hpp"
#include "planning/polygons/map_polygons.hpp"

namespace forager::planning {

struct PathRepairConfig {
    double rejoin_clear_m = 1.0;  // the path must be drivable this long where a detour rejoins
    GridAStarConfig astar;
};

struct PathRepairStats {
    int detours = 0;     // blocked stretches replaced by an A* route
    int unrepaired = 0;  // blocked stretches with no drivable route, kept as they were
};

// `path` with every blocked stretch replaced by a detour. The waypoints outside blocked
// stretches are kept, in order; a path that is drivable throughout comes back unchanged.
// `components`, when given, labels free_space's 4-connected components (cv::connectedComponents,
// CV_32S): a detour then rejoins only where its entry's component reaches, and no A* runs
// between components (a failing A* floods the whole component it starts in).
std::vector<Point> DetourObstacles(const OccupancyGrid& free_space, const std::vector<Point>& path,
                                   const PathRepairConfig& config = {},
                                   PathRepairStats* stats = nullptr,
                                   const cv::Mat* components = nullptr);

}  // namespace forager::planning

#pragma once
// Small obstacles left to the low-level planner (the paper's section 4.1: the coverage path is
// "a set of waypoints that can be executed by low-level obstacle avoidance planners").
//
// Every hole of the free space costs the greedy cut its non-convex vertices, and each of them
// a cut and usually a sector: on the challenge field a rock or a shrub (a disc of 2-3 m once
// grown by the robot radius) split the sweeps around it into several sectors, each paying its
// own turns, its own rounding of the line count and a transit, and the planned path came out
// 18 % longer than a single zig-zag over the field. A hole small against the sweep pitch is
// better swept over and driven round: the decomposition sees the region without it, and each
// stretch of the path through it is replaced by the shorter way round its convex hull.
//
// The hull walk stays in the free space when the hull keeps clear of every other ring (the
// hole's own points are free space's boundary), so a hole is absorbed only then. What a detour
// gives up is a strip beside the hole no wider than the hole, which the footprint mostly covers
// anyway (the paper's own premise for simplifying borders, 4.2): the coverage check measures
// it (bench-planning.json, coverage_pct against the unabsorbed configuration space).
//
// Pure functions: no I/O.

#include <cstddef>
#include <vector>

#include "planning/polygons/polygon.hpp"

namespace forager::planning {

struct AbsorbedObstacles {
    PolygonWithHoles region;  // the input without the absorbed holes (what is decomposed)
    std::vector<Ring> hulls;  // the absorbed holes' convex hulls, counter-clockwise
};

// Absorbs the holes of `region` whose convex hull is at most max_diameter_m across and at
// least clearance_m from every other ring (the outer one and every other hole, absorbed or
// not). max_diameter_m <= 0 absorbs nothing.
AbsorbedObstacles AbsorbSmallObstacles(const PolygonWithHoles& region, double max_diameter_m,
                                       double clearance_m);

// `path` with every stretch through a convex hull's interior replaced by the shorter way round
// the hull, between the points where the path enters and leaves it. A path that starts inside
// a hull keeps its points until it leaves; one that ends inside ends at the hull's boundary
// point nearest its end.
//
// `marks`, when given, are indices into `path` (ascending; a mark may equal path.size()) and
// come back as indices into the result: a kept point's new index, and for a point dropped
// inside a hull the index of the point where that detour ends.
std::vector<Point> DetourAroundHulls(const std::vector<Point>& path, const std::vector<Ring>& hulls,
                                     std::vector<std::size_t>* marks = nullptr);

}  // namespace forager::planning

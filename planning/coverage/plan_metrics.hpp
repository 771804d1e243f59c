#pragma once
// The coverage benchmark's metrics for one plan (the paper's Tables 8 and 9): our path against
// the lower bound (free area / pitch) and against Arkin's single-direction zig-zag over the same
// free space, and the checked coverage of both paths. Shared by the benchmark and
// `forager plan`, so the numbers a user gets for a map are the benchmark's numbers.
//
// Coverage is checked with a disc footprint of radius pitch / 2. For grid maps it is checked
// against the free configuration space as rasterised (before border tracing, RDP and
// envelopes), restricted to the connected part that holds the robot's start, so the planner's
// simplification losses count against it; for polygon maps against the planned polygon.
// Pure computation: no I/O, no clock.

#include <optional>
#include <string>

#include "planning/coverage/coverage_planner.hpp"

namespace forager::planning {

struct PlanMetrics {
    double pitch_m = 0.0;
    double path_m = 0.0;
    double lower_bound_m = 0.0;
    double arkin_m = 0.0;          // Arkin baseline, contour pass (arkin_baseline.hpp)
    double arkin_minimal_m = 0.0;  // our stronger variant of the baseline
    double improvement_vs_arkin_pct = 0.0;  // 100 (1 - path / arkin)
    double sectors = 0.0;
    double ncv = 0.0;
    double coverage_pct = 0.0;
    double arkin_coverage_pct = 0.0;
    double free_area_m2 = 0.0;
    double unreachable_area_m2 = 0.0;
};

// The connected free cells of `cspace` around `start` (or around the free cell nearest to it).
OccupancyGrid StartComponent(OccupancyGrid cspace, const Point& start);

// `map` is the grid the plan was made from (nullptr for a polygon plan) with the same
// `boundary` and `config`.
PlanMetrics EvaluatePlan(const CoveragePlan& plan, const CoveragePlannerConfig& config,
                         const OccupancyGrid* map, const std::optional<Ring>& boundary,
                         const Point& start);

// Flat JSON object of the metrics (keys as the PlanMetrics members), optionally with extra
// string members (e.g. the map's name) first; strings are escaped.
std::string MetricsToJson(const PlanMetrics& metrics,
                          const std::vector<std::pair<std::string, std::string>>& strings = {},
                          const std::vector<std::pair<std::string, double>>& numbers = {});

}  // namespace forager::planning

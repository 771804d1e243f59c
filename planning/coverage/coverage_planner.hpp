#pragma once
// The coverage planner (the paper's section 4, Figure 17): drivability map + governing boundary
// + robot position + sweep pitch -> convex sectors, their visit order and the waypoint path.
//
//   1. map pre-processing (4.2): FreeSpacePolygons(), robot radius dilation, RDP;
//   2. decomposition (4.3): GreedyCutDecompose();
//   3. inter-sector order (4.5): sector graph G_s, vertex graph G_v, augmented metric closure
//      (eq. 17), Hamiltonian path from the robot's sector (Lin-Kernighan-style heuristic);
//      paths from its nearest neighbours in G_s are candidates too (first_sector_candidates).
//      Eq. 17 prices every step between adjacent sectors at 0, so many orders tie whatever
//      their sweeps then cost; a few more orders with centroid distances breaking the ties
//      are tried and the one whose step-4 path is shortest is kept;
//   4. intra-sector optimisation (4.6): per sector the candidate zig-zag sweeps (orientation
//      from its edge directions); the entry/exit vertices come from a shortest path over the
//      sweep graph G_a, whose layers are the vertices shared by consecutive sectors. Where two
//      consecutive sectors share no vertex, the paper's dummy vertex is expanded into the exit
//      vertices of one and the entry vertices of the next, joined by their G_v routes (A*), so
//      the transit is optimised together with the sweeps. G_a is a layered DAG, so the
//      shortest path is found exactly by one dynamic-programming pass over the layers.
//
// The promise: every point of the planned free-space polygon lies within pitch / 2 of the path
// (each sector's sweep guarantees it for that sector; check with CheckCoverage()). All path
// segments lie in the free-space polygon, except the first leg when the start lies outside it.
//
// Frames and units: world frame, metres. Pure computation: no I/O, no clock; the cost grows
// with the number of NCVs (see greedy_cut.hpp) and sectors. May be called from a background
// task.

#include <optional>
#include <vector>

#include "planning/coverage/small_obstacles.hpp"
#include "planning/coverage/sweep.hpp"
#include "planning/coverage/tsp.hpp"
#include "planning/decomposition/greedy_cut.hpp"
#include "planning/polygons/map_polygons.hpp"

namespace forager::planning {

struct CoveragePlannerConfig {
    double pitch_m = 6.0;  // sweep line spacing at most this: the camera footprint diameter
    MapPolygonsConfig map;
    // MapPolygonsConfig::simplify_tolerance_m is the least RDP tolerance (see
    // simplify_per_pitch). When > 0, grid planning envelopes reflex structures (envelope.hpp) giving up at most this
    // times pitch^2 of free area each, overriding map.envelope_max_loss_m2: what the footprint
    // can be expected to cover scales with its size.
    double envelope_loss_per_pitch2 = 0.03;
    // When > 0, grid planning simplifies borders (RDP) with at least this times pitch as the
    // tolerance: the paper's premise for RDP ("the sensor footprint of the robot will cover any
    // small areas no longer present due to smoothing") scales with the footprint, and every
    // border wiggle that survives costs an NCV, a cut and usually a sector.
    double simplify_per_pitch = 1.0 / 6.0;
    GreedyCutConfig decomposition;
    TspConfig order;
    // Holes at most this times pitch across, and clear of every other ring by
    // absorb_clearance_m, are swept over and driven round (small_obstacles.hpp) instead of
    // decomposed around: each costs the greedy cut a handful of sectors. 0: every hole is
    // decomposed, as the paper.
    double absorb_obstacle_diameter_per_pitch = 1.0;
    double absorb_clearance_m = 0.5;
    // Sector orders tried: the paper's (eq. 17) plus this many minus one with the distance
    // between sector centroids added to break eq. 17's ties; the one whose sweep-graph path is
    // shortest is planned. 1 = the paper's order only.
    int order_candidates = 4;
    // Sectors an order may start in: the robot's own, as the paper (4.5: a path "starting at
    // v_0"), and the nearest others to the robot, this many in all; each with every order
    // candidate, the shortest path kept. 1: the robot's sector only.
    int first_sector_candidates = 3;
};

struct SectorVisit {
    int sector = -1;
    SweepPattern sweep;
    int entry_vertex = -1;           // decomposition vertex; -1 for the robot's start
    int exit_vertex = -1;            // -1 for the free end of the last sector
    std::size_t first_waypoint = 0;  // the sweep's waypoints in CoveragePlan::waypoints
    std::size_t last_waypoint = 0;
};

struct CoveragePlan {
    bool ok = false;          // false: no free space to cover
    PolygonWithHoles region;  // the free space planned over (configuration space)
    // region without the small holes the path drives round (absorbed_hulls): what
    // `decomposition` tiles.
    PolygonWithHoles decomposed_region;
    std::vector<Ring> absorbed_hulls;  // counter-clockwise convex hulls
    Decomposition decomposition;
    std::vector<int> order;           // sector visit order
    std::vector<SectorVisit> visits;  // in visit order
    std::vector<Point> waypoints;     // the path, from the start
    double length_m = 0.0;
    double free_area_m2 = 0.0;
    double lower_bound_m = 0.0;  // free area / pitch
    // Grid planning only: all traced free regions, and the area of those not planned (not
    // connected to the robot's region).
    std::vector<PolygonWithHoles> free_space;
    double unreachable_area_m2 = 0.0;
};

class CoveragePlanner {
  public:
    explicit CoveragePlanner(CoveragePlannerConfig config = {});

    // Plans the free region of the map that holds `start` (or the nearest one).
    CoveragePlan Plan(const OccupancyGrid& map, const std::optional<Ring>& boundary,
                      const Point& start) const;
    // Plans a free-space polygon that is already in configuration space (valid, any
    // orientation).
    CoveragePlan Plan(const PolygonWithHoles& free_space, const Point& start) const;

    const CoveragePlannerConfig& config() const { return config_; }

  private:
    CoveragePlannerConfig config_;
};

double PolylineLength(const std::vector<Point>& path);

}  // namespace forager::planning

#pragma once
// Dynamic re-planning (the paper's section 4.7) on top of CoveragePlanner.
//
// The replanner remembers the sectors the robot has swept, in the world frame. On every map
// update it re-decomposes the map with that memory blocked out and plans from where the robot
// will be; the sector being swept is never changed under the robot (its remaining sweep is kept
// and the new plan starts where it ends), so at most one sector at a time is in execution and the
// plan only changes between sectors. Blocking out may split the free space; each remaining
// region is planned in turn (nearest first) and joined by A* transits over the drivability grid,
// which may cross swept area (driving through is allowed, sweeping it again is not).
//
// Map shifts (a loop closure moving the map against the memory) come in as the correction that
// takes old map coordinates to new ones. Within shift_tolerance the memory is moved by it and
// shrunk by the size of the shift, so the uncertain rims are swept again; beyond it the memory is
// dropped and everything is covered again: conservative, re-cover rather than skip.
//
// Not thread-safe; owned by the background planning task. No I/O, no clock.

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "planning/coverage/coverage_planner.hpp"
#include "planning/local/grid_astar.hpp"
#include "planning/local/path_repair.hpp"

namespace forager::planning {

struct ReplannerConfig {
    CoveragePlannerConfig planner;
    double shift_tolerance_m = 2.0;  // larger map corrections drop the visited memory
    double shift_tolerance_rad = 0.05;
    // Swept sectors, and the pitch / 2 band round their sweeps, are blocked out shrunk by this
    // much (plus the map shift), so rasterisation never blocks unswept free space.
    double visited_shrink_m = 0.1;
    // Every transit and sweep is checked against the configuration space and its blocked
    // stretches detoured (DetourObstacles): sweeps follow simplified polygons, which may cut
    // into inflated obstacles, and obstacles marked after a stall must be driven around.
    bool detour_obstacles = true;
    PathRepairConfig repair;
    double trail_max_step_m = 3.0;  // longer steps of the driven trail (a map jump) are not opened
};

// One unit of execution: reach the sector (transit), then sweep it.
struct PlannedSector {
    Ring sector;                 // convex, world frame
    std::vector<Point> transit;  // waypoints from the previous end to the sweep start
    std::vector<Point> sweep;    // the sector's sweep waypoints
};

struct ReplanStats {
    int replans = 0;
    int memory_resets = 0;        // map shifts beyond tolerance
    int unreachable_regions = 0;  // free regions with no drivable connection, last update
    double unreachable_area_m2 = 0.0;  // their area, left out of the plan
    int detours = 0;              // blocked stretches of planned paths driven around, in total
    int unrepaired = 0;           // blocked stretches with no way round, in total
    int abandoned_sectors = 0;    // sectors in progress dropped by AbandonCurrentSector
    double visited_area_m2 = 0.0;
};

class CoverageReplanner {
  public:
    explicit CoverageReplanner(ReplannerConfig config = {});

    // Plans (first call) or re-plans after a map update. `pose` is the robot's position, used
    // when no sector is in progress. `map_correction` maps the previous map frame into this
    // map's frame (identity when the map did not move). `driven_trail` is where the robot's
    // centre has been (this map's frame): drivable for transits wherever the map does not show
    // an obstacle, so gaps the robot drove through stay open when inflation closes them.
    void Update(const OccupancyGrid& map, const std::optional<Ring>& boundary, const Point& pose,
                const Eigen::Isometry2d& map_correction = Eigen::Isometry2d::Identity(),
                const std::vector<Point>& driven_trail = {});

    // The robot finished sweeping the current sector: it joins the memory.
    void CompleteCurrentSector();
    // The rest of the current sector cannot be driven as planned (a stall marked what blocks
    // it, and no detour reaches past it): the plan is dropped, the sector is not remembered as
    // swept, and the next Update re-decomposes its area with the rest and plans from the pose.
    // Its swept part is swept again: a re-cover, never a skip. Without it a stretch no detour
    // could repair was kept under the robot and driven into the same rock after every back-off
    // (a simulated mission stalled 190 times at one rock). Done() until that Update.
    void AbandonCurrentSector();

    bool Done() const { return current_ >= plan_.size(); }
    // The plan from the current sector on (plan()[current()] is in progress or next).
    const std::vector<PlannedSector>& plan() const { return plan_; }
    std::size_t current() const { return current_; }
    // Transit and sweep waypoints from the current sector on, in order.
    std::vector<Point> RemainingWaypoints() const;
    // Swept sectors, world frame.
    const std::vector<Ring>& visited() const { return visited_; }
    // The sweeps already done (for coverage accounting), world frame.
    const std::vector<std::vector<Point>>& swept_paths() const { return swept_paths_; }
    const ReplanStats& stats() const { return stats_; }
    const ReplannerConfig& config() const { return config_; }
    // The robot centre's free configuration space of the last update, driven trail opened
    // (empty before the first).
    const OccupancyGrid& configuration_space() const { return cspace_; }

  private:
    ReplannerConfig config_;
    std::vector<PlannedSector> plan_;
    std::size_t current_ = 0;
    std::vector<Ring> visited_;
    OccupancyGrid cspace_;
    std::vector<std::vector<Point>> swept_paths_;
    // swept_paths_ from this index on are the sweeps of visited_: a memory
    // reset forgets the sectors and the sweeps before it, not the coverage record.
    std::size_t remembered_sweeps_from_ = 0;
    ReplanStats stats_;
};

}  // namespace forager::planning

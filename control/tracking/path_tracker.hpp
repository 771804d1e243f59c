#pragma once
// Waypoint tracking by pure pursuit (Coulter, "Implementation of the pure pursuit path tracking
// algorithm", CMU-RI-TR-92-01): steer on the arc through a point one lookahead distance ahead
// along the path, curvature k = 2 y / d^2 with (x, y) the point in base_link and d its
// distance. Speed is the cruise speed (1 m/s as the paper drives its coverage paths), lowered
// in bends (lateral acceleration) and towards the end (deceleration), never above
// max_speed_m_s (2 m/s, the challenge's limit); |w / v| never above max_curvature_1_m. A
// heading error beyond turn_in_place_heading_rad (the path behind or beside the rover) is
// first turned away on the spot (v = 0), which skid steer can do.
//
// Progress along the path only moves forward and only within progress_window_m per update, so
// a coverage path that passes close to itself (neighbouring sweep lines) does not make the
// tracker skip ahead.
//
// Obstacles the global path did not know: CheckObstacles() looks check_distance_m ahead on
// the path in the current configuration space (planning::ConfigurationSpace of the
// drivability map) and, when the path is blocked, replaces the stretch up to the first
// drivable point behind the obstruction by a planning::GridAStar detour.
//
// Poses are in the map frame. Update() is for the control task (no allocation);
// SetPath() and CheckObstacles() allocate and belong to the task that receives paths and map
// updates (lidar or mission rate).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "control/control_types.hpp"
#include "planning/local/grid_astar.hpp"
#include "planning/polygons/map_polygons.hpp"

namespace forager::control {

struct PathTrackerParams {
    double cruise_speed_m_s = 1.0;  // the paper's coverage speed
    double max_speed_m_s = 2.0;     // hard limit (challenge rule); cruise is clamped to it
    double min_speed_m_s = 0.15;    // creeping speed close to the end, so the end is reached
    double lookahead_min_m = 1.0;
    double lookahead_max_m = 3.0;
    double lookahead_time_s = 1.5;           // lookahead = clamp(time * |v|, min, max)
    double max_curvature_1_m = 1.0;          // |w / v| while moving (turn radius >= 1 m)
    double max_lateral_accel_m_s2 = 0.6;     // bends: v <= sqrt(a / |k|)
    double max_decel_m_s2 = 0.5;             // towards the end: v <= sqrt(2 a d)
    double goal_tolerance_m = 0.2;           // arrived when this close to the last waypoint
    double turn_in_place_heading_rad = 1.0;  // |heading error| beyond this: turn on the spot
    double turn_in_place_rate_rad_s = 0.8;   // largest yaw rate of a turn on the spot
    double turn_gain_1_s = 2.0;              // yaw rate per radian of heading error (on the spot)
    double progress_window_m = 4.0;          // furthest the progress may advance per update
};

struct LocalPlannerParams {
    double check_distance_m = 8.0;  // how far ahead along the path obstacles are looked for
    double rejoin_clear_m = 1.0;    // the path must be drivable this long where the detour joins
    planning::GridAStarConfig astar;
};

enum class TrackerState : std::uint8_t {
    kIdle,     // no path
    kTurning,  // turning on the spot towards the path
    kTracking,
    kArrived,  // within goal_tolerance_m of the last waypoint (or passed it); zero twist
};
const char* ToString(TrackerState state);

struct TrackerOutput {
    Twist twist;  // base_link command, before acceleration limits (DriveCommander)
    TrackerState state = TrackerState::kIdle;
    double cross_track_m = 0.0;  // distance from the path (at the progress point)
    double remaining_m = 0.0;    // path length from the progress point to the end
    Point lookahead{0.0, 0.0};   // the pursued point, map frame
};

enum class ObstacleStatus : std::uint8_t {
    kClear,    // the path ahead is drivable
    kDetour,   // it was blocked; a detour now replaces the blocked stretch
    kBlocked,  // blocked and no drivable detour exists: the tracker stops (kIdle)
};
const char* ToString(ObstacleStatus status);

struct TrackerCounters {
    std::uint64_t detours = 0;
    std::uint64_t blocked = 0;
};

class PathTracker {
  public:
    explicit PathTracker(const PathTrackerParams& params = {});

    // Starts tracking `waypoints` (map frame) from their beginning. Consecutive duplicates are
    // dropped; a single waypoint is a path from wherever the rover is (the first Update()).
    void SetPath(const std::vector<Point>& waypoints);
    void Clear();

    // The command for the rover at `pose`. `current_speed_m_s` (the last commanded or measured
    // forward speed) sets the lookahead.
    TrackerOutput Update(const PlanarPose& pose, double current_speed_m_s);

    // Looks for obstacles on the remaining path in `free_space` (nonzero = drivable for the
    // rover centre) and plans around them; see the file comment.
    ObstacleStatus CheckObstacles(const planning::OccupancyGrid& free_space, const PlanarPose& pose,
                                  const LocalPlannerParams& params = {});

    const std::vector<Point>& path() const { return path_; }
    double progress_m() const { return progress_m_; }
    double length_m() const { return cumulative_m_.empty() ? 0.0 : cumulative_m_.back(); }
    bool arrived() const { return arrived_; }
    bool has_path() const { return !path_.empty(); }
    const TrackerCounters& counters() const { return counters_; }
    const PathTrackerParams& params() const { return params_; }
    // Changes the cruise speed from the next Update() (still capped by max_speed_m_s);
    // allocation free, for the control task.
    void SetCruiseSpeed(double cruise_speed_m_s) { params_.cruise_speed_m_s = cruise_speed_m_s; }

    // The path point at arc length s (clamped to the path).
    Point PointAt(double s_m) const;

  private:
    void Rebuild();
    // Moves the progress to the nearest path point within the window; returns the distance.
    double AdvanceProgress(const Point& position);
    // Nearest point of the path to `p` with arc length in [s_from, s_to]; returns its arc
    // length and writes its distance.
    double Project(const Point& p, double s_from, double s_to, double* distance_m) const;

    PathTrackerParams params_;
    std::vector<Point> path_;
    std::vector<double> cumulative_m_;  // arc length at each waypoint
    double progress_m_ = 0.0;
    bool arrived_ = false;
    bool anchor_pending_ = false;  // single-waypoint path: prepend the pose at the next Update
    TrackerCounters counters_;
};

}  // namespace forager::control

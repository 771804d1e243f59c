#pragma once
// Drive to a pose (return home, drive to a dropped sample place): a planning::GridAStar path
// over the configuration space from the rover to the goal, tracked by a PathTracker, then an
// on-the-spot turn to the goal yaw. Obstacles that appear on the way are handled by
// CheckObstacles() (the tracker's local A* detour).
//
// Map frame throughout. Plan() and CheckObstacles() allocate (mission / lidar rate);
// Update() does not (control task).

#include <cstdint>
#include <vector>

#include "control/tracking/path_tracker.hpp"

namespace forager::control {

struct DriveToPoseParams {
    PathTrackerParams tracker;
    LocalPlannerParams local;
    bool align_yaw = true;           // turn to the goal yaw at the end
    double yaw_tolerance_rad = 0.1;  // aligned within this
    double align_rate_rad_s = 0.6;   // largest yaw rate of the final turn
    double align_gain_1_s = 2.0;     // yaw rate per radian of yaw error
};

enum class DriveToPoseState : std::uint8_t {
    kIdle,      // nothing planned
    kNoPath,    // no drivable path to the goal (Plan failed, or blocked on the way)
    kDriving,   // tracking the path
    kAligning,  // at the goal position, turning to its yaw
    kArrived,
};
const char* ToString(DriveToPoseState state);

struct DriveToPoseOutput {
    Twist twist;
    DriveToPoseState state = DriveToPoseState::kIdle;
    double distance_m = 0.0;     // straight-line distance to the goal position
    double yaw_error_rad = 0.0;  // goal yaw - rover yaw, wrapped
};

class DriveToPose {
  public:
    explicit DriveToPose(const DriveToPoseParams& params = {});

    // Plans from `from` to `goal` over `free_space` (nonzero = drivable for the rover centre).
    // False (state kNoPath) when the goal cannot be reached.
    bool Plan(const planning::OccupancyGrid& free_space, const PlanarPose& from,
              const PlanarPose& goal);
    // Uses a given path (its last point is the goal position) instead of planning.
    void SetPath(const std::vector<Point>& path, const PlanarPose& goal);

    DriveToPoseOutput Update(const PlanarPose& pose, double current_speed_m_s);
    // The tracker's cruise speed from now on (a return home against the clock).
    void SetCruiseSpeed(double cruise_speed_m_s) { tracker_.SetCruiseSpeed(cruise_speed_m_s); }

    // Forwards to the tracker while driving; a blocked path ends in kNoPath.
    ObstacleStatus CheckObstacles(const planning::OccupancyGrid& free_space,
                                  const PlanarPose& pose);

    DriveToPoseState state() const { return state_; }
    const PathTracker& tracker() const { return tracker_; }
    const PlanarPose& goal() const { return goal_; }

  private:
    DriveToPoseParams params_;
    PathTracker tracker_;
    PlanarPose goal_;
    DriveToPoseState state_ = DriveToPoseState::kIdle;
};

}  // namespace forager::control

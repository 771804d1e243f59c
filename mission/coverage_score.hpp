#pragma once
// Scores how much of the true drivable area the run has covered, from ground
// truth (the simulator's rover pose and free space); the rover never reads it.
//
// Two measures, both over the free cells inside the governing boundary:
// - camera: cells the cameras actually had in view on the ground within the
//   detection range (perception.max_range_m) - the mission's own goal, "pass
//   the camera footprint over every drivable point";
// - pitch disc: cells within pitch/2 of the rover's true position - the
//   planner's promise (planning's coverage check), which assumes a round
//   footprint the width of the sweep pitch.
// The camera footprint is wider than the pitch (the pitch keeps an overlap
// margin, perception.footprint_overlap) but sees only ahead and to the sides.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "drivers/camera/camera_model.hpp"
#include "planning/polygons/map_polygons.hpp"

namespace forager::mission {

// Base-frame ground points (x forward, y left, flat ground at z = 0) that some
// camera sees inside its image and within max_range_m of the base origin, on
// a square lattice of spacing_m.
std::vector<Eigen::Vector2d> CameraGroundFootprint(
    const std::vector<drivers::camera::CameraModel>& cameras, double max_range_m,
    double spacing_m);

// The rover's obstacle cells against the truth: the true free area inside the
// boundary that the rover's map holds as obstacle although no true obstacle
// lies within a margin (mislabelled ground, which costs the planner sectors
// and the rover detours).
struct MapObstacleScore {
    double false_obstacle_m2 = 0.0;
    double false_obstacle_pct = 0.0;  // of the true free area
};

class CoverageScore {
  public:
    CoverageScore() = default;
    // free: true drivable cells inside the boundary, map frame (non-zero = free).
    CoverageScore(planning::OccupancyGrid free, std::vector<Eigen::Vector2d> camera_footprint_base,
                  double pitch_m);

    // The rover's true pose (map frame) now: marks what is covered from it.
    void Observe(double x_m, double y_m, double yaw_rad);

    // occupied: CV_8UC1 mask of the rover's map (non-zero = obstacle), row 0
    // the lowest y, cell (0, 0) at origin_m.
    MapObstacleScore ScoreObstacles(const cv::Mat& occupied, double resolution_m,
                                    const Eigen::Vector2d& origin_m, double margin_m) const;

    double camera_pct() const { return Percent(camera_cells_); }
    double pitch_disc_pct() const { return Percent(disc_cells_); }
    bool empty() const { return free_cells_ == 0; }

  private:
    double Percent(std::size_t cells) const;
    void Mark(cv::Mat* covered, std::size_t* count, const Eigen::Vector2d& p);

    planning::OccupancyGrid free_;
    std::vector<Eigen::Vector2d> footprint_base_;
    double pitch_m_ = 0.0;
    cv::Mat camera_covered_;  // CV_8UC1, the free grid's size
    cv::Mat disc_covered_;
    cv::Mat clearance_m_;  // CV_32F: distance of each free cell to the nearest non-free one
    std::size_t free_cells_ = 0;
    std::size_t camera_cells_ = 0;
    std::size_t disc_cells_ = 0;
};

}  // namespace forager::mission

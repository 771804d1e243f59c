#pragma once
// The drivability map (the paper's section 2.7): a second global grid, on the
// global map's cells, fed with every integration and every regeneration.
//   non-drivable obstacle points -> log-odds of an obstacle (black cells),
//   drivable obstacle points     -> log-odds of an overhang the rover passes
//                                   under (tree canopy, archway: grey cells),
//   ground points                -> free evidence (one miss per scan and cell
//                                   for both log-odds) and "seen",
//   never seen                   -> unknown.
// State of a cell: occupied when the obstacle log-odds is at or above the
// occupancy threshold; else overhang when the overhang log-odds is; else free
// when ground was seen there or a log-odds went negative; else unknown.
//
// Exports: a CV_8U raster (map_server grey values, see DrivabilityImage) and
// the ROS map_server PGM (P5) + YAML text. Files are written by the caller.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "estimation/slam/global_map.hpp"
#include "estimation/slam/growing_grid.hpp"
#include "estimation/slam/slam_types.hpp"

namespace forager::estimation::slam {

enum class Drivability : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2, kOverhang = 3 };
const char* ToString(Drivability d);

struct DrivabilityParams {
    OccupancyParams occupancy;  // log_odds_integrate is the occupied threshold here
    // Obstacle voxels farther than this from the rover mark no cell (ground
    // voxels still clear cells at any range), as a ROS costmap's obstacle_range.
    // Far out the ground model extrapolates across the wide gaps between the
    // upper lasers' rings: on nsrrc's gentle terrain (slopes under 0.1 rad) it
    // called no terrain point an obstacle within 25 m, 0.4 % at 25-30 m and
    // 8-26 % at 30-50 m, and each such revolution drew arcs of obstacle cells
    // across open ground. The rover comes closer to whatever it has to avoid.
    double max_obstacle_range_m = 25.0;
    // Grey values of the raster (map_server, negate 0: p = (255 - v) / 255).
    // Overhang is light grey and below free_thresh, so map_server reads it as
    // free, which it is for driving.
    std::uint8_t free_value = 254;
    std::uint8_t occupied_value = 0;
    std::uint8_t unknown_value = 205;
    std::uint8_t overhang_value = 230;
    double occupied_thresh = 0.65;  // written into the YAML
    double free_thresh = 0.196;
};

struct DrivabilityCell {
    float obstacle_log_odds = 0.0f;
    float overhang_log_odds = 0.0f;
    bool ground_seen = false;
    std::uint32_t scan_stamp = 0;
    std::uint16_t scan_obstacle_hits = 0;
    std::uint16_t scan_overhang_hits = 0;
    bool scan_ground = false;
};

// A raster of the drivability map. Row 0 is the lowest y (nav_msgs
// convention, as planning::OccupancyGrid); the PGM writer flips it so that
// row 0 of the file is the top, as map_server expects.
struct DrivabilityImage {
    cv::Mat image;  // CV_8UC1 grey values of DrivabilityParams
    double resolution_m = 0.5;
    double origin_x_m = 0.0;  // map-frame corner of cell (row 0, col 0): lowest x and y
    double origin_y_m = 0.0;
};

class DrivabilityMap {
  public:
    explicit DrivabilityMap(const GlobalMapParams& grid_params = {},
                            const DrivabilityParams& params = {});

    const DrivabilityParams& params() const { return params_; }
    const GrowingGrid<DrivabilityCell>& grid() const { return grid_; }
    double cell_size_m() const { return grid_.resolution_m(); }
    std::uint64_t revision() const { return revision_; }

    void Integrate(const ScanCloud& scan, const Pose2& pose);
    void Clear();
    // Empty, over exactly the other map's extent (a map rebuilt beside it).
    void ResetToExtentOf(const DrivabilityMap& other);
    // As GlobalMap::Reserve.
    bool Reserve(double x_min_m, double y_min_m, double x_max_m, double y_max_m);

    Drivability StateOf(const DrivabilityCell& cell) const;
    Drivability StateAt(double x_m, double y_m) const;  // unknown outside the grid
    DrivabilityImage ToImage() const;

  private:
    DrivabilityParams params_;
    GrowingGrid<DrivabilityCell> grid_;
    std::uint32_t scan_stamp_ = 0;
    std::uint64_t revision_ = 0;
    std::vector<std::size_t> touched_;
};

// ROS map_server files for an image whose row 0 is the lowest y.
// PGM: binary P5, 8 bit, rows from the top (highest y) down.
std::string DrivabilityPgm(const DrivabilityImage& image);
// YAML: image, resolution, origin [x, y, 0], negate 0, occupied_thresh, free_thresh.
std::string DrivabilityYaml(const DrivabilityImage& image, const std::string& image_file,
                            const DrivabilityParams& params = {});

}  // namespace forager::estimation::slam

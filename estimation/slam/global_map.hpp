#pragma once
// The global map Theta (the paper's sections 2.1, 2.4, 2.5): a 2-D grid of
// cells g_i in the SLAM map frame, each with
//   mu_i^xy  mean of the x-y projection of the obstacle points integrated in it,
//   mu_i^z   mean height and sigma_i^z standard deviation (Welford/Chan),
//   a log-odds occupancy (the standard Bayesian update, Thrun et al. 2005),
//   its ground adjacency class (delta_Theta, beta_Theta; analogous to eq. 3).
// A cell without integrated statistics is a ground cell (mu_z = 0).
//
// Integration of a registered scan: every obstacle point in a cell is one hit
// (at most max_hits_per_cell_per_scan per cell and scan), a cell with ground
// points and no obstacle point this scan gets one miss. The means and sigma of
// a cell are updated with the scan's points only when its log-odds, after this
// update, is at or above log_odds_integrate (the paper: "cells are not updated
// until a required log-odds ratio of occupancy is achieved"). A cell whose
// log-odds falls below that again drops its statistics and is a ground cell.
// No ray tracing: cells the scan has no return in are left as they were.
//
// The model clouds P_GA^M and P_NGA^M (the cell means by class) and their
// kd-trees are rebuilt lazily, only after the map changed.
//
// Memory: dense, grown in margins, capped at max_cells_per_side^2 cells; scan
// points beyond the cap are left out and counted. Not thread-safe.

#include <cstdint>
#include <vector>

#include "estimation/slam/cc_icp.hpp"
#include "estimation/slam/growing_grid.hpp"
#include "estimation/slam/scores.hpp"
#include "estimation/slam/slam_types.hpp"

namespace forager::estimation::slam {

struct OccupancyParams {
    double log_odds_hit = 0.85;    // p = 0.7 per hit
    double log_odds_miss = -0.4;   // p = 0.4 per scan that saw ground there
    double log_odds_min = -2.0;    // clamps keep the map able to change
    double log_odds_max = 3.5;
    double log_odds_integrate = 1.5;  // two hits: statistics and model only from here on
    int max_hits_per_cell_per_scan = 3;
};

struct GlobalMapParams {
    double cell_size_m = 0.5;      // the paper's 2.8
    double delta_theta_m = 0.75;   // delta_Theta: the 8 neighbours with 0.5 m cells
    int beta_theta = 3;            // beta_Theta: ground cells needed among them
    OccupancyParams occupancy;
    int max_cells_per_side = 2400;  // 1.2 km at 0.5 m (the field is ~300 m across)
    int growth_margin_cells = 64;
};

struct GlobalCell {
    float log_odds = 0.0f;
    std::uint32_t count = 0;  // points integrated; 0: ground cell
    double mean_x_m = 0.0;    // mu_i^xy
    double mean_y_m = 0.0;
    double height_mean_m = 0.0;  // mu_i^z
    double height_m2 = 0.0;      // Welford sum of squared deviations
    bool ground_adjacent = false;
    // Per-scan scratch.
    std::uint32_t scan_stamp = 0;
    std::uint16_t scan_hits = 0;
    bool scan_ground = false;

    bool obstacle() const { return count > 0; }
    double height_sigma_m() const;  // population sigma_i^z; 0 for one point
};

class GlobalMap {
  public:
    explicit GlobalMap(const GlobalMapParams& params = {});

    const GlobalMapParams& params() const { return params_; }
    double cell_size_m() const { return params_.cell_size_m; }
    // Bumped by every change (integration, clearing).
    std::uint64_t revision() const { return revision_; }
    const GrowingGrid<GlobalCell>& grid() const { return grid_; }
    const GlobalCell* Find(int ix, int iy) const { return grid_.Find(ix, iy); }
    const GlobalCell* FindAt(double x_m, double y_m) const;
    std::size_t obstacle_cells() const { return obstacle_cells_; }
    // Scan points that fell beyond the size cap, since construction.
    std::uint64_t points_out_of_bounds() const { return out_of_bounds_; }

    // Integrates a scan at `pose` (scan frame -> map frame).
    void Integrate(const ScanCloud& scan, const Pose2& pose);
    // Forgets every cell (before a regeneration), keeping the extent.
    void Clear();
    // Empty, over exactly the other map's extent (a map rebuilt beside it).
    void ResetToExtentOf(const GlobalMap& other);
    // Allocates the cells of the box [x_min, x_max] x [y_min, y_max] (map frame) now, so
    // that integrating scans inside it never grows the grid (a growth copies every cell:
    // some hundred milliseconds on the challenge field). False when over the side cap.
    bool Reserve(double x_min_m, double y_min_m, double x_max_m, double y_max_m);

    // The model clouds and kd-trees, rebuilt here when the map changed.
    const IcpModel& Model();
    // The map as the scores see it (CellLookup for ScoreScan).
    CellLookup Lookup() const;

  private:
    void UpdateAdjacencyAndModel();

    GlobalMapParams params_;
    GrowingGrid<GlobalCell> grid_;
    std::uint64_t revision_ = 0;
    std::uint64_t model_revision_ = ~std::uint64_t{0};
    std::uint32_t scan_stamp_ = 0;
    std::size_t obstacle_cells_ = 0;
    std::uint64_t out_of_bounds_ = 0;
    IcpModel model_;
    std::vector<std::size_t> touched_;
};

// The scan's obstacle voxels in the map frame, for ScoreScan.
std::vector<MapVoxel> ToMapVoxels(const ScanCloud& scan, const Pose2& pose);

// A small stand-alone map of one scan in its own frame (a keyframe's model for
// edge registration): the same cell statistics and classification, without
// the occupancy threshold (every obstacle cell of the scan counts).
class ScanGridModel {
  public:
    ScanGridModel() = default;
    ScanGridModel(const ScanCloud& scan, const GlobalMapParams& params);
    const IcpModel& model() const { return model_; }
    CellLookup Lookup() const;
    double cell_size_m() const { return cell_size_m_; }

  private:
    struct Cell {
        std::int32_t ix = 0, iy = 0;
        CellStats stats;
    };
    double cell_size_m_ = 0.5;
    std::vector<Cell> cells_;  // sorted by (ix, iy)
    IcpModel model_;
};

}  // namespace forager::estimation::slam

#pragma once
// Map and registration confidence (the paper's section 2.5, eq. 4-7).
//
// For the cells g_i of a grid map that the registered scan P-bar touches:
//   zeta_i  = exp(-1/2 (mu_i^z - mu-bar_i^z)^2 / (sigma_i^z^2 + sigma-bar_i^z^2))   eq. 4
//   kappa_i = 0 for a ground cell, else sum_{p in gamma_i} |p^xy - mu_i^xy|          eq. 5
//   map uncertainty:          N_n / (N_n + N_o) > epsilon_n                            eq. 6
//   registration uncertainty: S_o < epsilon_o                                          eq. 7
// N_o counts the touched non-ground cells, N_n the touched ground cells.
//
// Two readings of eq. 7, both documented here because the printed form cannot
// be used literally: (a) the "1 -" is inside the sum in print, which would
// make the left side at least N_o - 1; it is taken outside, so the height term
// is 1 - mean(zeta). (b) kappa_i sums over the points of the cell, so
// kappa_i / delta_d grows with the point density (tens of points per 0.5 m
// cell near the rover) and no threshold near 0.1 could hold; each kappa_i is
// divided by |gamma_i|, i.e. the residual term is the mean point-to-cell-mean
// distance in units of the cell diagonal delta_d. So
//   S_o = (1/N_o) sum_i kappa_i / (delta_d |gamma_i|) + (1 - (1/N_o) sum_i zeta_i).
// With no touched non-ground cell (N_o = 0) nothing can be verified: S_o is
// +infinity. Sigmas are floored at min_height_sigma_m in eq. 4 so that cells
// of a single point (sigma = 0) give a finite divergence.

#include <functional>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "estimation/slam/slam_types.hpp"

namespace forager::estimation::slam {

struct ScoreParams {
    double epsilon_n = 0.3;  // eq. 6 threshold (the paper's 2.8)
    // Eq. 7 threshold. The paper's 0.1 cannot be met by this reading of eq. 7 on our data:
    // correctly registered simulated HDL-32E scans (pose error < 6 cm) score 0.28-0.55 (mean
    // point-to-cell-mean distance 0.17-0.2 m against 0.71 m cell diagonals; 1 - mean zeta
    // 0.1-0.28, growing with the distance to the scans the cells were built from, as a tree
    // shows other heights from farther away); a scan 0.3 m / 2 deg off scores 0.7-0.8.
    double epsilon_o = 0.6;
    // Floor on sigma in eq. 4. A cell that one or two beams hit has a height mean that moves
    // with the viewpoint by up to half the HDL-32E's beam spacing (1.33 deg: 0.23 m at 20 m),
    // and sigma 0: with a 0.1 m floor correctly registered scans of the waterloo-park field
    // scored 1 - mean zeta = 0.3-0.58 a few metres from the keyframe (eq. 7 rejected them
    // and the pose drifted on odometry); with 0.25 m they score 0.2-0.33.
    double min_height_sigma_m = 0.25;
    // Cells with fewer scan points than this are not scored (N_o, N_n); 1 = every touched cell.
    int min_points_per_cell = 1;
    // Residual term of eq. 7: false, kappa_i / |gamma_i| (mean point-to-cell-mean distance);
    // true, the distance between the scan's and the map's mean of the cell.
    bool residual_of_cell_means = false;
};

// What the score needs of a map cell.
struct CellStats {
    bool obstacle = false;   // false: a ground cell (mu_z = 0)
    double mean_x_m = 0.0;   // mu_i^xy
    double mean_y_m = 0.0;
    double height_mean_m = 0.0;   // mu_i^z
    double height_sigma_m = 0.0;  // sigma_i^z
};

// Returns false for a cell the map does not have (counted as a ground cell).
using CellLookup = std::function<bool(int ix, int iy, CellStats* cell)>;

// A point set of the registered scan in the map frame: voxel means with counts.
struct MapVoxel {
    double x_m = 0.0;
    double y_m = 0.0;
    double height_m = 0.0;
    double height_m2 = 0.0;  // Welford sum of squared deviations of the merged points
    std::uint32_t count = 1;
};

struct ScanScores {
    int n_o = 0;  // N_o
    int n_n = 0;  // N_n
    double map_uncertainty = 0.0;  // eq. 6 left side, N_n / (N_n + N_o); 0 when nothing touched
    double residual_term = 0.0;    // eq. 7, (1/N_o) sum kappa_i / (delta_d |gamma_i|)
    double height_term = 0.0;      // eq. 7, 1 - mean zeta_i
    double registration_uncertainty = std::numeric_limits<double>::infinity();  // eq. 7 left side
    bool map_uncertain = false;    // eq. 6 holds
    bool registration_good = false;  // eq. 7 holds
};

// Eq. 4 (sigmas floored at min_sigma_m).
double HeightDivergence(double map_mean_m, double map_sigma_m, double scan_mean_m,
                        double scan_sigma_m, double min_sigma_m = 0.0);
// Eq. 5 over raw points.
double ResidualKappa(const CellStats& cell, const std::vector<Eigen::Vector2d>& points_xy);
// Eq. 6.
bool MapUncertaintyCondition(int n_n, int n_o, double epsilon_n);
// Eq. 7 from per-cell values (kappa_i already divided by |gamma_i|), see the header comment.
double RegistrationUncertainty(const std::vector<double>& kappa_per_point_m,
                               const std::vector<double>& zeta, double cell_diagonal_m);

// All of the above for a scan against a grid of cell_size_m cells (delta_d = sqrt(2) cell).
ScanScores ScoreScan(const CellLookup& map, const std::vector<MapVoxel>& scan, double cell_size_m,
                     const ScoreParams& params);

}  // namespace forager::estimation::slam

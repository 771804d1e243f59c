#include "estimation/slam/drivability_map.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

namespace forager::estimation::slam {

const char* ToString(Drivability d) {
    switch (d) {
        case Drivability::kUnknown:
            return "unknown";
        case Drivability::kFree:
            return "free";
        case Drivability::kOccupied:
            return "occupied";
        case Drivability::kOverhang:
            return "overhang";
    }
    return "unknown";
}

DrivabilityMap::DrivabilityMap(const GlobalMapParams& grid_params, const DrivabilityParams& params)
    : params_(params),
      grid_(grid_params.cell_size_m, grid_params.max_cells_per_side,
            grid_params.growth_margin_cells) {}

void DrivabilityMap::Clear() {
    grid_.ClearCells();
    scan_stamp_ = 0;
    ++revision_;
}

void DrivabilityMap::ResetToExtentOf(const DrivabilityMap& other) {
    grid_.ResetToExtentOf(other.grid_);
    scan_stamp_ = 0;
    ++revision_;
}

bool DrivabilityMap::Reserve(double x_min_m, double y_min_m, double x_max_m, double y_max_m) {
    const double res = grid_.resolution_m();
    return grid_.Cover(CellCoord(x_min_m, res), CellCoord(y_min_m, res), CellCoord(x_max_m, res),
                       CellCoord(y_max_m, res));
}

void DrivabilityMap::Integrate(const ScanCloud& scan, const Pose2& pose) {
    const double res = grid_.resolution_m();
    const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
    const auto to_map = [&](const ScanVoxel& v) {
        return Eigen::Vector2d(pose.x_m + c * v.x_m - s * v.y_m, pose.y_m + s * v.x_m + c * v.y_m);
    };
    int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
    for (const auto* voxels : {&scan.obstacles, &scan.ground}) {
        for (const ScanVoxel& v : *voxels) {
            const Eigen::Vector2d p = to_map(v);
            const int ix = CellCoord(p.x(), res), iy = CellCoord(p.y(), res);
            x0 = std::min(x0, ix);
            y0 = std::min(y0, iy);
            x1 = std::max(x1, ix);
            y1 = std::max(y1, iy);
        }
    }
    if (x0 > x1) return;
    grid_.Cover(x0, y0, x1, y1);
    if (++scan_stamp_ == 0) {
        for (DrivabilityCell& cell : grid_.cells()) cell.scan_stamp = 0;
        scan_stamp_ = 1;
    }
    const OccupancyParams& occ = params_.occupancy;
    const auto max_hits = static_cast<std::uint32_t>(std::max(1, occ.max_hits_per_cell_per_scan));
    touched_.clear();
    const auto touch = [&](const Eigen::Vector2d& p) -> DrivabilityCell* {
        const int ix = CellCoord(p.x(), res), iy = CellCoord(p.y(), res);
        if (!grid_.Contains(ix, iy)) return nullptr;
        const std::size_t index = grid_.Index(ix, iy);
        DrivabilityCell& cell = grid_.cells()[index];
        if (cell.scan_stamp != scan_stamp_) {
            cell.scan_stamp = scan_stamp_;
            cell.scan_obstacle_hits = cell.scan_overhang_hits = 0;
            cell.scan_ground = false;
            touched_.push_back(index);
        }
        return &cell;
    };
    const double max_range2 = params_.max_obstacle_range_m * params_.max_obstacle_range_m;
    for (const ScanVoxel& v : scan.obstacles) {
        if (static_cast<double>(v.x_m) * v.x_m + static_cast<double>(v.y_m) * v.y_m > max_range2) {
            continue;
        }
        DrivabilityCell* cell = touch(to_map(v));
        if (!cell) continue;
        std::uint16_t& hits = v.label == PointLabel::kNonDrivableObstacle ? cell->scan_obstacle_hits
                                                                          : cell->scan_overhang_hits;
        hits = static_cast<std::uint16_t>(std::min<std::uint32_t>(max_hits, hits + v.count));
    }
    for (const ScanVoxel& v : scan.ground) {
        if (DrivabilityCell* cell = touch(to_map(v))) cell->scan_ground = true;
    }
    const auto update = [&](float* log_odds, std::uint16_t hits, bool ground) {
        double l = *log_odds;
        if (hits > 0) {
            l += occ.log_odds_hit * hits;
        } else if (ground) {
            l += occ.log_odds_miss;
        }
        *log_odds = static_cast<float>(std::clamp(l, occ.log_odds_min, occ.log_odds_max));
    };
    for (const std::size_t index : touched_) {
        DrivabilityCell& cell = grid_.cells()[index];
        update(&cell.obstacle_log_odds, cell.scan_obstacle_hits, cell.scan_ground);
        update(&cell.overhang_log_odds, cell.scan_overhang_hits, cell.scan_ground);
        cell.ground_seen = cell.ground_seen || cell.scan_ground;
    }
    ++revision_;
}

Drivability DrivabilityMap::StateOf(const DrivabilityCell& cell) const {
    const double threshold = params_.occupancy.log_odds_integrate;
    if (cell.obstacle_log_odds >= threshold) return Drivability::kOccupied;
    if (cell.overhang_log_odds >= threshold) return Drivability::kOverhang;
    if (cell.ground_seen || cell.obstacle_log_odds < 0.0f) return Drivability::kFree;
    return Drivability::kUnknown;
}

Drivability DrivabilityMap::StateAt(double x_m, double y_m) const {
    const double res = grid_.resolution_m();
    const DrivabilityCell* cell = grid_.Find(CellCoord(x_m, res), CellCoord(y_m, res));
    return cell ? StateOf(*cell) : Drivability::kUnknown;
}

DrivabilityImage DrivabilityMap::ToImage() const {
    DrivabilityImage out;
    out.resolution_m = grid_.resolution_m();
    out.origin_x_m = grid_.x0() * out.resolution_m;
    out.origin_y_m = grid_.y0() * out.resolution_m;
    out.image = cv::Mat(grid_.height(), grid_.width(), CV_8UC1);
    for (int r = 0; r < grid_.height(); ++r) {
        auto* row = out.image.ptr<std::uint8_t>(r);
        for (int col = 0; col < grid_.width(); ++col) {
            switch (StateOf(grid_.cells()[static_cast<std::size_t>(r) * grid_.width() + col])) {
                case Drivability::kFree:
                    row[col] = params_.free_value;
                    break;
                case Drivability::kOccupied:
                    row[col] = params_.occupied_value;
                    break;
                case Drivability::kOverhang:
                    row[col] = params_.overhang_value;
                    break;
                case Drivability::kUnknown:
                    row[col] = params_.unknown_value;
                    break;
            }
        }
    }
    return out;
}

std::string DrivabilityPgm(const DrivabilityImage& image) {
    const cv::Mat& m = image.image;
    if (m.empty() || m.type() != CV_8UC1) return "P5\n0 0\n255\n";
    std::string out = "P5\n# forager drivability map, " + std::to_string(image.resolution_m) +
                      " m/cell\n" + std::to_string(m.cols) + " " + std::to_string(m.rows) +
                      "\n255\n";
    const std::size_t header = out.size();
    out.resize(header + static_cast<std::size_t>(m.rows) * m.cols);
    for (int r = 0; r < m.rows; ++r) {
        // File row 0 is the top: the highest y, the raster's last row.
        const auto* src = m.ptr<std::uint8_t>(m.rows - 1 - r);
        std::copy_n(src, m.cols, out.begin() + static_cast<std::ptrdiff_t>(header) +
                                     static_cast<std::ptrdiff_t>(r) * m.cols);
    }
    return out;
}

std::string DrivabilityYaml(const DrivabilityImage& image, const std::string& image_file,
                            const DrivabilityParams& params) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer,
                  "resolution: %.9g\norigin: [%.9g, %.9g, 0.0]\nnegate: 0\n"
                  "occupied_thresh: %.9g\nfree_thresh: %.9g\n",
                  image.resolution_m, image.origin_x_m, image.origin_y_m, params.occupied_thresh,
                  params.free_thresh);
    // Quoted, so a file name with YAML-special characters stays a plain string.
    std::string quoted = "\"";
    for (const char ch : image_file) {
        if (ch == '"' || ch == '\\') quoted += '\\';
        if (static_cast<unsigned char>(ch) >= 0x20) quoted += ch;
    }
    quoted += "\"";
    return "image: " + quoted + "\n" + buffer;
}

}  // namespace forager::estimation::slam

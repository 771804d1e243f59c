#include "estimation/slam/global_map.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "estimation/slam/local_map.hpp"

namespace forager::estimation::slam {

namespace {

// Chan et al.'s merge of (n_b, mean_b, m2_b) into (n_a, mean_a, m2_a).
void MergeHeights(double n_a, double* mean_a, double* m2_a, double n_b, double mean_b,
                  double m2_b) {
    const double n = n_a + n_b;
    if (!(n > 0.0)) return;
    const double d = mean_b - *mean_a;
    *mean_a += d * n_b / n;
    *m2_a += m2_b + d * d * n_a * n_b / n;
}

struct Transformed {
    double x, y;
};

Transformed Apply(double c, double s, const Pose2& pose, const ScanVoxel& v) {
    return {pose.x_m + c * v.x_m - s * v.y_m, pose.y_m + s * v.x_m + c * v.y_m};
}

}  // namespace

double GlobalCell::height_sigma_m() const {
    return count > 1 ? std::sqrt(std::max(0.0, height_m2) / count) : 0.0;
}

GlobalMap::GlobalMap(const GlobalMapParams& params)
    : params_(params),
      grid_(params.cell_size_m, params.max_cells_per_side, params.growth_margin_cells) {
    if (!(params_.cell_size_m > 0.0)) params_.cell_size_m = grid_.resolution_m();
}

const GlobalCell* GlobalMap::FindAt(double x_m, double y_m) const {
    return grid_.Find(CellCoord(x_m, params_.cell_size_m), CellCoord(y_m, params_.cell_size_m));
}

void GlobalMap::Clear() {
    grid_.ClearCells();
    obstacle_cells_ = 0;
    scan_stamp_ = 0;
    ++revision_;
}

void GlobalMap::ResetToExtentOf(const GlobalMap& other) {
    grid_.ResetToExtentOf(other.grid_);
    obstacle_cells_ = 0;
    scan_stamp_ = 0;
    ++revision_;
}

bool GlobalMap::Reserve(double x_min_m, double y_min_m, double x_max_m, double y_max_m) {
    const double res = params_.cell_size_m;
    return grid_.Cover(CellCoord(x_min_m, res), CellCoord(y_min_m, res), CellCoord(x_max_m, res),
                       CellCoord(y_max_m, res));
}

void GlobalMap::Integrate(const ScanCloud& scan, const Pose2& pose) {
    const double res = params_.cell_size_m;
    const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
    int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
    const auto extend = [&](const std::vector<ScanVoxel>& voxels) {
        for (const ScanVoxel& v : voxels) {
            const Transformed p = Apply(c, s, pose, v);
            const int ix = CellCoord(p.x, res), iy = CellCoord(p.y, res);
            x0 = std::min(x0, ix);
            y0 = std::min(y0, iy);
            x1 = std::max(x1, ix);
            y1 = std::max(y1, iy);
        }
    };
    extend(scan.obstacles);
    extend(scan.ground);
    if (x0 > x1) return;
    grid_.Cover(x0, y0, x1, y1);  // when refused, the points outside are counted below

    if (++scan_stamp_ == 0) {
        for (GlobalCell& cell : grid_.cells()) cell.scan_stamp = 0;
        scan_stamp_ = 1;
    }
    const OccupancyParams& occ = params_.occupancy;
    const auto max_hits = static_cast<std::uint32_t>(std::max(1, occ.max_hits_per_cell_per_scan));
    touched_.clear();
    const auto touch = [&](double x, double y) -> GlobalCell* {
        const int ix = CellCoord(x, res), iy = CellCoord(y, res);
        if (!grid_.Contains(ix, iy)) {
            ++out_of_bounds_;
            return nullptr;
        }
        const std::size_t index = grid_.Index(ix, iy);
        GlobalCell& cell = grid_.cells()[index];
        if (cell.scan_stamp != scan_stamp_) {
            cell.scan_stamp = scan_stamp_;
            cell.scan_hits = 0;
            cell.scan_ground = false;
            touched_.push_back(index);
        }
        return &cell;
    };
    for (const ScanVoxel& v : scan.obstacles) {
        const Transformed p = Apply(c, s, pose, v);
        if (GlobalCell* cell = touch(p.x, p.y)) {
            cell->scan_hits = static_cast<std::uint16_t>(
                std::min<std::uint32_t>(max_hits, cell->scan_hits + v.count));
        }
    }
    for (const ScanVoxel& v : scan.ground) {
        const Transformed p = Apply(c, s, pose, v);
        if (GlobalCell* cell = touch(p.x, p.y)) cell->scan_ground = true;
    }
    // Log-odds update (one hit per obstacle point, one miss per scan that saw only ground).
    for (const std::size_t index : touched_) {
        GlobalCell& cell = grid_.cells()[index];
        double l = cell.log_odds;
        if (cell.scan_hits > 0) {
            l += occ.log_odds_hit * cell.scan_hits;
        } else if (cell.scan_ground) {
            l += occ.log_odds_miss;
        }
        cell.log_odds = static_cast<float>(std::clamp(l, occ.log_odds_min, occ.log_odds_max));
        if (cell.log_odds < occ.log_odds_integrate && cell.count > 0) {
            cell.count = 0;  // no longer occupied: back to a ground cell
            cell.height_mean_m = cell.height_m2 = cell.mean_x_m = cell.mean_y_m = 0.0;
            --obstacle_cells_;
        }
    }
    // Statistics only for cells at or above the occupancy threshold.
    for (const ScanVoxel& v : scan.obstacles) {
        const Transformed p = Apply(c, s, pose, v);
        GlobalCell* cell = grid_.Find(CellCoord(p.x, res), CellCoord(p.y, res));
        if (!cell || cell->log_odds < occ.log_odds_integrate || v.count == 0) continue;
        if (cell->count == 0) ++obstacle_cells_;
        const double n_a = cell->count, n_b = v.count, n = n_a + n_b;
        cell->mean_x_m += (p.x - cell->mean_x_m) * n_b / n;
        cell->mean_y_m += (p.y - cell->mean_y_m) * n_b / n;
        MergeHeights(n_a, &cell->height_mean_m, &cell->height_m2, n_b, v.height_m, v.height_m2);
        cell->count += v.count;
    }
    ++revision_;
}

void GlobalMap::UpdateAdjacencyAndModel() {
    const int reach = NeighbourReach(params_.delta_theta_m, params_.cell_size_m);
    const auto is_obstacle = [this](int ix, int iy) {
        const GlobalCell* cell = grid_.Find(ix, iy);
        return cell && cell->obstacle();
    };
    std::vector<ModelPoint> ga, nga;
    for (int r = 0; r < grid_.height(); ++r) {
        for (int col = 0; col < grid_.width(); ++col) {
            GlobalCell& cell = grid_.cells()[static_cast<std::size_t>(r) * grid_.width() + col];
            if (!cell.obstacle()) continue;
            const int ix = grid_.x0() + col, iy = grid_.y0() + r;
            cell.ground_adjacent = IsGroundAdjacent(ix, iy, reach, params_.beta_theta, is_obstacle);
            const ModelPoint p{static_cast<float>(cell.mean_x_m), static_cast<float>(cell.mean_y_m),
                               static_cast<float>(cell.height_mean_m),
                               static_cast<float>(cell.height_sigma_m())};
            (cell.ground_adjacent ? ga : nga).push_back(p);
        }
    }
    model_.Build(std::move(ga), std::move(nga));
    model_revision_ = revision_;
}

const IcpModel& GlobalMap::Model() {
    if (model_revision_ != revision_) UpdateAdjacencyAndModel();
    return model_;
}

CellLookup GlobalMap::Lookup() const {
    return [this](int ix, int iy, CellStats* out) {
        const GlobalCell* cell = grid_.Find(ix, iy);
        if (!cell) return false;
        out->obstacle = cell->obstacle();
        out->mean_x_m = cell->mean_x_m;
        out->mean_y_m = cell->mean_y_m;
        out->height_mean_m = cell->height_mean_m;
        out->height_sigma_m = cell->height_sigma_m();
        return true;
    };
}

std::vector<MapVoxel> ToMapVoxels(const ScanCloud& scan, const Pose2& pose) {
    std::vector<MapVoxel> out;
    out.reserve(scan.obstacles.size());
    const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
    for (const ScanVoxel& v : scan.obstacles) {
        const Transformed p = Apply(c, s, pose, v);
        out.push_back({p.x, p.y, v.height_m, v.height_m2, v.count});
    }
    return out;
}

ScanGridModel::ScanGridModel(const ScanCloud& scan, const GlobalMapParams& params)
    : cell_size_m_(params.cell_size_m > 0.0 ? params.cell_size_m : 0.5) {
    struct Keyed {
        std::int32_t ix, iy;
        std::uint32_t voxel;
    };
    std::vector<Keyed> keyed;
    keyed.reserve(scan.obstacles.size());
    for (std::uint32_t i = 0; i < scan.obstacles.size(); ++i) {
        const ScanVoxel& v = scan.obstacles[i];
        keyed.push_back({CellCoord(v.x_m, cell_size_m_), CellCoord(v.y_m, cell_size_m_), i});
    }
    std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
        return a.ix != b.ix ? a.ix < b.ix : a.iy < b.iy;
    });
    for (std::size_t a = 0; a < keyed.size();) {
        std::size_t b = a;
        double n = 0.0, mx = 0.0, my = 0.0, mh = 0.0, m2 = 0.0;
        for (; b < keyed.size() && keyed[b].ix == keyed[a].ix && keyed[b].iy == keyed[a].iy; ++b) {
            const ScanVoxel& v = scan.obstacles[keyed[b].voxel];
            const double nb = v.count;
            if (!(nb > 0.0)) continue;
            mx += (v.x_m - mx) * nb / (n + nb);
            my += (v.y_m - my) * nb / (n + nb);
            MergeHeights(n, &mh, &m2, nb, v.height_m, v.height_m2);
            n += nb;
        }
        if (n > 0.0) {
            Cell cell;
            cell.ix = keyed[a].ix;
            cell.iy = keyed[a].iy;
            cell.stats = {true, mx, my, mh, n > 1.0 ? std::sqrt(std::max(0.0, m2) / n) : 0.0};
            cells_.push_back(cell);
        }
        a = b;
    }
    const auto find = [this](int ix, int iy) {
        const auto it = std::lower_bound(cells_.begin(), cells_.end(), std::make_pair(ix, iy),
                                         [](const Cell& c, const std::pair<int, int>& k) {
                                             return c.ix != k.first ? c.ix < k.first
                                                                    : c.iy < k.second;
                                         });
        return it != cells_.end() && it->ix == ix && it->iy == iy ? &*it : nullptr;
    };
    const int reach = NeighbourReach(params.delta_theta_m, cell_size_m_);
    std::vector<ModelPoint> ga, nga;
    for (const Cell& cell : cells_) {
        const bool adjacent = IsGroundAdjacent(cell.ix, cell.iy, reach, params.beta_theta,
                                               [&](int ix, int iy) { return find(ix, iy) != nullptr; });
        const ModelPoint p{static_cast<float>(cell.stats.mean_x_m),
                           static_cast<float>(cell.stats.mean_y_m),
                           static_cast<float>(cell.stats.height_mean_m),
                           static_cast<float>(cell.stats.height_sigma_m)};
        (adjacent ? ga : nga).push_back(p);
    }
    model_.Build(std::move(ga), std::move(nga));
}

CellLookup ScanGridModel::Lookup() const {
    return [this](int ix, int iy, CellStats* out) {
        const auto it = std::lower_bound(cells_.begin(), cells_.end(), std::make_pair(ix, iy),
                                         [](const Cell& c, const std::pair<int, int>& k) {
                                             return c.ix != k.first ? c.ix < k.first
                                                                    : c.iy < k.second;
                                         });
        if (it == cells_.end() || it->ix != ix || it->iy != iy) return false;
        *out = it->stats;
        return true;
    };
}

}  // namespace forager::estimation::slam

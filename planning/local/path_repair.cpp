#include "planning/local/path_repair.hpp"

#include <algorithm>
#include <cmath>

namespace forager::planning {
namespace {

bool Drivable(const OccupancyGrid& g, const Point& p) {
    const Point q = (p - g.origin_m) / g.resolution_m;
    if (!std::isfinite(q.x()) || !std::isfinite(q.y())) return false;
    const double r = std::floor(q.y()), c = std::floor(q.x());
    if (r < 0.0 || c < 0.0 || r >= g.free.rows || c >= g.free.cols) return false;
    return g.free.at<std::uint8_t>(static_cast<int>(r), static_cast<int>(c)) != 0;
}

// Arc-length view of a polyline.
class Polyline {
  public:
    explicit Polyline(const std::vector<Point>& points) : points_(points) {
        cumulative_m_.reserve(points.size());
        double s = 0.0;
        for (std::size_t i = 0; i < points.size(); ++i) {
            if (i > 0) s += (points[i] - points[i - 1]).norm();
            cumulative_m_.push_back(s);
        }
    }
    double length_m() const { return cumulative_m_.back(); }
    double ArcAt(std::size_t i) const { return cumulative_m_[i]; }
    Point PointAt(double s) const {
        if (s <= 0.0) return points_.front();
        if (s >= length_m()) return points_.back();
        const auto it = std::upper_bound(cumulative_m_.begin(), cumulative_m_.end(), s);
        const std::size_t i = static_cast<std::size_t>(it - cumulative_m_.begin());  // >= 1
        const double span = cumulative_m_[i] - cumulative_m_[i - 1];
        const double t = span > 0.0 ? (s - cumulative_m_[i - 1]) / span : 0.0;
        return points_[i - 1] + t * (points_[i] - points_[i - 1]);
    }

  private:
    const std::vector<Point>& points_;
    std::vector<double> cumulative_m_;
};

// The component label at p (snapped to the nearest drivable cell), 0 when none is near.
int ComponentAt(const OccupancyGrid& g, const cv::Mat& components, const Point& p,
                double snap_radius_m) {
    const auto cell = NearestDrivable(g, p, snap_radius_m);
    if (!cell) return 0;
    const Point q = (*cell - g.origin_m) / g.resolution_m;
    return components.at<int>(static_cast<int>(std::floor(q.y())),
                              static_cast<int>(std::floor(q.x())));
}

}  // namespace

std::vector<Point> DetourObstacles(const OccupancyGrid& free_space, const std::vector<Point>& path,
                                   const PathRepairConfig& config, PathRepairStats* stats,
                                   const cv::Mat* components) {
    PathRepairStats local;
    PathRepairStats& counts = stats != nullptr ? *stats : local;
    if (path.size() < 2 || free_space.free.empty() || !(free_space.resolution_m > 0.0)) {
        return path;
    }
    const Polyline line(path);
    const double length = line.length_m();
    // Half a cell: no crossed cell is stepped over by more than half its width.
    const double step = 0.5 * free_space.resolution_m;

    std::vector<Point> out;
    out.reserve(path.size());
    auto append = [&out](const Point& p) {
        if (out.empty() || (out.back() - p).norm() > 1e-9) out.push_back(p);
    };
    // The original waypoints strictly between arc lengths a and b, then the point at b.
    auto copy_between = [&](double a, double b) {
        for (std::size_t i = 0; i < path.size(); ++i) {
            if (line.ArcAt(i) > a + 1e-9 && line.ArcAt(i) < b - 1e-9) append(path[i]);
        }
        append(line.PointAt(b));
    };

    append(path.front());
    double cursor = 0.0;
    while (cursor < length) {
        double blocked_s = -1.0;
        for (double t = cursor;; t += step) {
            const double s = std::min(t, length);
            if (!Drivable(free_space, line.PointAt(s))) {
                blocked_s = s;
                break;
            }
            if (s >= length) break;
        }
        if (blocked_s < 0.0) break;

        const double entry_s = std::max(cursor, blocked_s - step);
        // With the components known, a rejoin must be reachable from the entry.
        const int entry_component =
            components != nullptr ? ComponentAt(free_space, *components, line.PointAt(entry_s),
                                                config.astar.snap_radius_m)
                                  : 0;
        const auto reachable = [&](const Point& p) {
            if (components == nullptr) return true;
            const Point q = (p - free_space.origin_m) / free_space.resolution_m;
            return entry_component != 0 &&
                   components->at<int>(static_cast<int>(std::floor(q.y())),
                                       static_cast<int>(std::floor(q.x()))) == entry_component;
        };
        // Rejoin where the path stays drivable for rejoin_clear_m (or reaches its end drivable);
        // a path that never becomes drivable again ends the detour at its end (A* snaps it).
        double rejoin_s = length;
        double clear_from = -1.0;
        for (double t = blocked_s + step;; t += step) {
            const double s = std::min(t, length);
            if (Drivable(free_space, line.PointAt(s)) && reachable(line.PointAt(s))) {
                if (clear_from < 0.0) clear_from = s;
                if (s - clear_from >= config.rejoin_clear_m || s >= length) {
                    rejoin_s = clear_from;
                    break;
                }
            } else {
                clear_from = -1.0;
            }
            if (s >= length) break;
        }

        copy_between(cursor, entry_s);
        const bool connected =
            components == nullptr ||
            (entry_component != 0 &&
             ComponentAt(free_space, *components, line.PointAt(rejoin_s),
                         config.astar.snap_radius_m) == entry_component);
        const auto route = connected ? GridAStar(free_space, line.PointAt(entry_s),
                                                 line.PointAt(rejoin_s), config.astar)
                                     : std::nullopt;
        if (route && !route->empty()) {
            for (const Point& p : *route) append(p);
            // The route ends on the rejoin point unless A* had to snap it off an obstacle.
            const Point rejoin = line.PointAt(rejoin_s);
            if (Drivable(free_space, rejoin)) append(rejoin);
            ++counts.detours;
        } else {
            copy_between(entry_s, rejoin_s);
            ++counts.unrepaired;
        }
        cursor = rejoin_s;
    }
    if (cursor < length) copy_between(cursor, length);
    return out;
}

}  // namespace forager::planning

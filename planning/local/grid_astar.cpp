#include "planning/local/grid_astar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace forager::planning {
namespace {

struct Cell {
    int r = 0;
    int c = 0;
};

bool Inside(const cv::Mat& m, int r, int c) { return r >= 0 && c >= 0 && r < m.rows && c < m.cols; }

bool Free(const cv::Mat& m, int r, int c) {
    return Inside(m, r, c) && m.at<std::uint8_t>(r, c) != 0;
}

Cell ToCell(const OccupancyGrid& g, const Point& p) {
    const Point q = (p - g.origin_m) / g.resolution_m;
    return {static_cast<int>(std::floor(q.y())), static_cast<int>(std::floor(q.x()))};
}

std::optional<Cell> Snap(const OccupancyGrid& g, const Point& p, double radius_m) {
    const Cell c = ToCell(g, p);
    if (Free(g.free, c.r, c.c)) return c;
    const int k = static_cast<int>(std::ceil(radius_m / g.resolution_m));
    std::optional<Cell> best;
    double best_d = std::numeric_limits<double>::infinity();
    for (int dr = -k; dr <= k; ++dr) {
        for (int dc = -k; dc <= k; ++dc) {
            if (!Free(g.free, c.r + dr, c.c + dc)) continue;
            const double d = std::hypot(dr, dc);
            if (d <= k && d < best_d) {
                best_d = d;
                best = Cell{c.r + dr, c.c + dc};
            }
        }
    }
    return best;
}

}  // namespace

bool SegmentDrivable(const OccupancyGrid& g, const Point& a, const Point& b) {
    // Sample at a quarter cell so no crossed cell is skipped.
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(4.0 * len / g.resolution_m)));
    for (int i = 0; i <= steps; ++i) {
        const Cell c = ToCell(g, a + (b - a) * (static_cast<double>(i) / steps));
        if (!Free(g.free, c.r, c.c)) return false;
    }
    return true;
}

namespace {

// A* restricted to the cells of `window`; the route's cell centres from start to goal, or
// nothing when the window holds no connection.
std::optional<std::vector<Point>> SearchWindow(const OccupancyGrid& g, const Cell& start,
                                               const Cell& goal, const cv::Rect& window) {
    const int cols = window.width;
    const auto index = [&](int r, int c) {
        return static_cast<std::size_t>(r - window.y) * static_cast<std::size_t>(cols) +
               static_cast<std::size_t>(c - window.x);
    };
    const auto in_window = [&](int r, int c) {
        return r >= window.y && c >= window.x && r < window.y + window.height &&
               c < window.x + window.width && g.free.at<std::uint8_t>(r, c) != 0;
    };
    const std::size_t n = static_cast<std::size_t>(window.height) * static_cast<std::size_t>(cols);
    std::vector<float> cost(n, std::numeric_limits<float>::infinity());
    std::vector<std::int32_t> parent(n, -1);
    auto h = [&](int r, int c) {
        const double dr = std::abs(r - goal.r), dc = std::abs(c - goal.c);
        return (dr + dc) + (std::sqrt(2.0) - 2.0) * std::min(dr, dc);
    };
    using Item = std::pair<double, std::int32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    cost[index(start.r, start.c)] = 0.0f;
    open.emplace(h(start.r, start.c), static_cast<std::int32_t>(index(start.r, start.c)));
    const std::size_t target = index(goal.r, goal.c);
    while (!open.empty()) {
        const auto [f, id] = open.top();
        open.pop();
        const auto uid = static_cast<std::size_t>(id);
        if (uid == target) break;
        const int r = window.y + static_cast<int>(uid / static_cast<std::size_t>(cols));
        const int c = window.x + static_cast<int>(uid % static_cast<std::size_t>(cols));
        if (f > static_cast<double>(cost[uid]) + h(r, c) + 1e-9) continue;
        for (int dr = -1; dr <= 1; ++dr) {
            for (int dc = -1; dc <= 1; ++dc) {
                if ((dr == 0 && dc == 0) || !in_window(r + dr, c + dc)) continue;
                // No corner cutting between two blocked cells.
                if (dr != 0 && dc != 0 && (!in_window(r + dr, c) || !in_window(r, c + dc)))
                    continue;
                const float step = (dr != 0 && dc != 0) ? std::sqrt(2.0f) : 1.0f;
                const std::size_t w = index(r + dr, c + dc);
                // In float, as stored: the stale-entry test above then compares like with
                // like (a double key against a rounded-down float cost skipped live entries and
                // lost routes longer than a few dozen cells).
                const float nc = cost[uid] + step;
                if (nc < cost[w]) {
                    cost[w] = nc;
                    parent[w] = id;
                    open.emplace(static_cast<double>(nc) + h(r + dr, c + dc),
                                 static_cast<std::int32_t>(w));
                }
            }
        }
    }
    if (!std::isfinite(cost[target])) return std::nullopt;
    std::vector<Point> cells;
    for (std::int32_t id = static_cast<std::int32_t>(target); id >= 0;
         id = parent[static_cast<std::size_t>(id)]) {
        const auto uid = static_cast<std::size_t>(id);
        cells.push_back(
            g.CellCentre(static_cast<double>(window.y + static_cast<int>(uid / cols)),
                         static_cast<double>(window.x + static_cast<int>(uid % cols))));
    }
    std::reverse(cells.begin(), cells.end());
    return cells;
}

// False when the component of one end (A*'s moves) has fewer than `limit` cells and does not hold
// the other end; true otherwise. A failing A* floods the whole component of its start, which on
// a large map costs seconds: when an end sits in a small pocket, flooding the pocket is cheap.
bool MayConnect(const OccupancyGrid& g, const Cell& a, const Cell& b, std::size_t limit) {
    const int cols = g.free.cols;
    std::vector<std::uint8_t> seen;
    std::vector<Cell> frontier;
    for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
        seen.assign(static_cast<std::size_t>(g.free.rows) * static_cast<std::size_t>(cols), 0);
        frontier.assign(1, from);
        seen[static_cast<std::size_t>(from.r) * cols + from.c] = 1;
        std::size_t visited = 0;
        while (!frontier.empty() && visited < limit) {
            const Cell c = frontier.back();
            frontier.pop_back();
            ++visited;
            if (c.r == to.r && c.c == to.c) return true;
            for (int dr = -1; dr <= 1; ++dr) {
                for (int dc = -1; dc <= 1; ++dc) {
                    const int r = c.r + dr, k = c.c + dc;
                    if ((dr == 0 && dc == 0) || !Free(g.free, r, k)) continue;
                    if (dr != 0 && dc != 0 && (!Free(g.free, r, c.c) || !Free(g.free, c.r, k)))
                        continue;
                    std::uint8_t& s = seen[static_cast<std::size_t>(r) * cols + k];
                    if (s == 0) {
                        s = 1;
                        frontier.push_back({r, k});
                    }
                }
            }
        }
        if (frontier.empty()) return false;  // a pocket without the other end
    }
    return true;
}

}  // namespace

std::optional<Point> NearestDrivable(const OccupancyGrid& g, const Point& p, double radius_m) {
    if (g.free.empty() || !(g.resolution_m > 0.0)) return std::nullopt;
    const auto cell = Snap(g, p, radius_m);
    if (!cell) return std::nullopt;
    return g.CellCentre(cell->r, cell->c);
}

std::optional<std::vector<Point>> GridAStar(const OccupancyGrid& g, const Point& from,
                                            const Point& to, const GridAStarConfig& config) {
    if (g.free.empty() || !(g.resolution_m > 0.0)) return std::nullopt;
    const auto start = Snap(g, from, config.snap_radius_m);
    const auto goal = Snap(g, to, config.snap_radius_m);
    if (!start || !goal) return std::nullopt;
    // Most routes stay near the straight line: search a window round both ends first (cost
    // in proportion to the window, not the map), the whole grid only when that fails.
    const cv::Rect whole(0, 0, g.free.cols, g.free.rows);
    std::optional<std::vector<Point>> route;
    if (config.window_margin_m > 0.0) {
        const int margin = static_cast<int>(std::ceil(
            std::max(config.window_margin_m,
                     config.window_margin_fraction * std::hypot(goal->r - start->r,
                                                                goal->c - start->c) *
                         g.resolution_m) /
            g.resolution_m));
        const int r0 = std::min(start->r, goal->r) - margin;
        const int c0 = std::min(start->c, goal->c) - margin;
        const int r1 = std::max(start->r, goal->r) + margin;
        const int c1 = std::max(start->c, goal->c) + margin;
        const cv::Rect window = cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1) & whole;
        // A pocket check costs at most 2 * kPocketCells visits: worth it before a large search.
        constexpr std::size_t kPocketCells = 65536;
        const bool checked = window.area() > static_cast<int>(kPocketCells);
        if (checked && !MayConnect(g, *start, *goal, kPocketCells)) return std::nullopt;
        route = SearchWindow(g, *start, *goal, window);
        if (!route && window != whole &&
            (checked || MayConnect(g, *start, *goal, kPocketCells))) {
            route = SearchWindow(g, *start, *goal, whole);
        }
    } else {
        route = SearchWindow(g, *start, *goal, whole);
    }
    if (!route) return std::nullopt;
    std::vector<Point>& cells = *route;
    // Exact ends where they are drivable.
    if (SegmentDrivable(g, from, cells.front())) cells.front() = from;
    if (SegmentDrivable(g, cells.back(), to)) cells.back() = to;
    // Line-of-sight shortcuts: from each kept point run on while the next point stays visible.
    std::vector<Point> path{cells.front()};
    std::size_t i = 0;
    while (i + 1 < cells.size()) {
        std::size_t j = i + 1;
        while (j + 1 < cells.size() && SegmentDrivable(g, cells[i], cells[j + 1])) ++j;
        path.push_back(cells[j]);
        i = j;
    }
    return path;
}

}  // namespace forager::planning

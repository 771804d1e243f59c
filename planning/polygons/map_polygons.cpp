#include "planning/polygons/map_polygons.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "planning/polygons/envelope.hpp"

namespace forager::planning {
namespace {

// Cells whose centre lies in the free space of the rings (even-odd rule over all rings), set
// to 255 in `mask`. Rings are in cell coordinates (col, row), cell centres at integers.
void ScanlineFill(const std::vector<std::vector<cv::Point2d>>& rings, cv::Mat& mask) {
    std::vector<double> xs;
    for (int r = 0; r < mask.rows; ++r) {
        const double y = r;
        xs.clear();
        for (const auto& ring : rings) {
            const std::size_t n = ring.size();
            for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
                const cv::Point2d& a = ring[i];
                const cv::Point2d& b = ring[j];
                if ((a.y > y) != (b.y > y))
                    xs.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        std::sort(xs.begin(), xs.end());
        auto* row = mask.ptr<std::uint8_t>(r);
        for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
            const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k])));
            const int c1 = std::min(mask.cols - 1, static_cast<int>(std::ceil(xs[k + 1])) - 1);
            for (int c = c0; c <= c1; ++c) row[c] = 255;
        }
    }
}

std::vector<cv::Point2d> ToCells(const Ring& ring, const Point& origin_m, double resolution_m) {
    std::vector<cv::Point2d> cells;
    cells.reserve(ring.size());
    for (const Point& p : ring) {
        const Point q = (p - origin_m) / resolution_m - Point(0.5, 0.5);
        cells.emplace_back(q.x(), q.y());
    }
    return cells;
}

// Opens away slivers and breaks diagonal-only (pinch) connections until neither changes the
// mask, so that every border traced afterwards is a simple ring.
void RemoveSliversAndPinches(cv::Mat& mask, int opening_px) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(opening_px, opening_px));
    for (int iteration = 0; iteration < 20; ++iteration) {
        cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel, cv::Point(-1, -1), 1,
                         cv::BORDER_CONSTANT, cv::Scalar(0));
        bool changed = false;
        for (int r = 0; r + 1 < mask.rows; ++r) {
            auto* top = mask.ptr<std::uint8_t>(r);
            auto* bottom = mask.ptr<std::uint8_t>(r + 1);
            for (int c = 0; c + 1 < mask.cols; ++c) {
                const bool a = top[c] != 0;
                const bool b = top[c + 1] != 0;
                const bool d = bottom[c] != 0;
                const bool e = bottom[c + 1] != 0;
                if (a && e && !b && !d) {
                    top[c] = 0;
                    changed = true;
                } else if (b && d && !a && !e) {
                    top[c + 1] = 0;
                    changed = true;
                }
            }
        }
        if (!changed) return;
    }
}

struct Tracer {
    const OccupancyGrid& grid;
    const MapPolygonsConfig& config;
    int pad_px;

    Ring ToWorld(const std::vector<cv::Point>& contour, const cv::Point& offset) const {
        Ring ring;
        ring.reserve(contour.size());
        for (const cv::Point& p : contour) {
            ring.push_back(grid.CellCentre(p.y + offset.y - pad_px, p.x + offset.x - pad_px));
        }
        return CleanRing(ring, 1e-9 * grid.resolution_m);
    }

    // One ring simplified with RDP at epsilon_px, falling back to smaller tolerances until the
    // ring stays a simple polygon.
    Ring Simplify(const std::vector<cv::Point>& contour, const cv::Point& offset,
                  double epsilon_px) const {
        for (double eps = epsilon_px; eps > 0.3; eps *= 0.5) {
            std::vector<cv::Point> approx;
            cv::approxPolyDP(contour, approx, eps, true);
            Ring ring = ToWorld(approx, offset);
            if (ring.size() >= 3 && IsSimple(ring, 1e-9)) return ring;
        }
        return ToWorld(contour, offset);
    }

    // The polygons of one component mask (cell coordinates offset by `offset`); components that
    // do not trace into valid polygons are eroded by one more cell and traced again.
    void Trace(const cv::Mat& component, const cv::Point& offset, int depth,
               std::vector<PolygonWithHoles>& out) const {
        std::vector<std::vector<cv::Point>> contours;
        std::vector<cv::Vec4i> hierarchy;
        cv::findContours(component, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
        const double min_area_m2 = config.min_region_area_m2;
        const double eps_px = config.simplify_tolerance_m / grid.resolution_m;
        bool failed = false;
        std::vector<PolygonWithHoles> traced;
        for (std::size_t top = 0; top < contours.size(); ++top) {
            if (hierarchy[top][3] >= 0) continue;  // a hole, handled with its outer border
            std::optional<PolygonWithHoles> accepted;
            for (double eps = eps_px; !accepted; eps *= 0.5) {
                const double use_eps = eps > 0.3 ? eps : 0.0;
                PolygonWithHoles polygon;
                polygon.outer = use_eps > 0.0 ? Simplify(contours[top], offset, use_eps)
                                              : ToWorld(contours[top], offset);
                for (int h = hierarchy[top][2]; h >= 0;
                     h = hierarchy[static_cast<std::size_t>(h)][0]) {
                    const auto& hole_contour = contours[static_cast<std::size_t>(h)];
                    Ring hole = use_eps > 0.0 ? Simplify(hole_contour, offset, use_eps)
                                              : ToWorld(hole_contour, offset);
                    if (hole.size() >= 3) polygon.holes.push_back(std::move(hole));
                }
                Orient(polygon);
                if (polygon.outer.size() >= 3 && IsValid(polygon, 1e-9)) {
                    accepted = std::move(polygon);
                } else if (use_eps == 0.0) {
                    break;
                }
            }
            if (!accepted) {
                failed = true;
                continue;
            }
            if (config.envelope_max_loss_m2 > 0.0) {
                PolygonWithHoles enveloped = *accepted;
                EnvelopeReflexStructures(enveloped, config.envelope_max_loss_m2);
                if (IsValid(enveloped, 1e-9)) accepted = std::move(enveloped);
            }
            if (Area(*accepted) >= min_area_m2) traced.push_back(std::move(*accepted));
        }
        if (!failed || depth >= 3) {
            for (auto& polygon : traced) out.push_back(std::move(polygon));
            return;
        }
        // A border touched itself or another even unsimplified: shave one cell off the whole
        // component and trace it again.
        cv::Mat eroded;
        cv::erode(component, eroded, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)),
                  cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
        RemoveSliversAndPinches(eroded, 3);
        Trace(eroded, offset, depth + 1, out);
    }
};

}  // namespace

OccupancyGrid GridFromMapServerImage(const cv::Mat& image, double resolution_m,
                                     const Point& origin_m, bool negate, double free_thresh) {
    cv::Mat grey;
    if (image.channels() == 3) {
        cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    } else if (image.channels() == 4) {
        cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
    } else {
        grey = image;
    }
    if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
    OccupancyGrid grid;
    grid.resolution_m = resolution_m;
    grid.origin_m = origin_m;
    grid.free = cv::Mat::zeros(grey.rows, grey.cols, CV_8UC1);
    for (int r = 0; r < grey.rows; ++r) {
        const auto* in = grey.ptr<std::uint8_t>(r);
        // Image row 0 is the top (highest y); grid row 0 is the lowest y.
        auto* out = grid.free.ptr<std::uint8_t>(grey.rows - 1 - r);
        for (int c = 0; c < grey.cols; ++c) {
            const double occupancy = negate ? in[c] / 255.0 : (255.0 - in[c]) / 255.0;
            out[c] = occupancy < free_thresh ? 255 : 0;
        }
    }
    return grid;
}

namespace {

// The free configuration space, padded by `pad` zero cells on every side.
cv::Mat PaddedConfigurationSpace(const OccupancyGrid& grid, const MapPolygonsConfig& config,
                                 const std::optional<Ring>& boundary, int& pad) {
    cv::Mat free;
    cv::compare(grid.free, 0, free, cv::CMP_NE);

    // Obstacle specks: small blocked components that do not touch the map edge.
    if (config.min_obstacle_area_m2 > 0.0) {
        cv::Mat blocked = free == 0;
        cv::Mat labels, stats, centroids;
        const int n =
            cv::connectedComponentsWithStats(blocked, labels, stats, centroids, 8, CV_32S);
        const double cell_m2 = grid.resolution_m * grid.resolution_m;
        std::vector<std::uint8_t> speck(static_cast<std::size_t>(n), 0);
        for (int k = 1; k < n; ++k) {
            const int x = stats.at<int>(k, cv::CC_STAT_LEFT);
            const int y = stats.at<int>(k, cv::CC_STAT_TOP);
            const int w = stats.at<int>(k, cv::CC_STAT_WIDTH);
            const int h = stats.at<int>(k, cv::CC_STAT_HEIGHT);
            const bool on_edge = x == 0 || y == 0 || x + w == free.cols || y + h == free.rows;
            speck[static_cast<std::size_t>(k)] =
                !on_edge &&
                stats.at<int>(k, cv::CC_STAT_AREA) * cell_m2 < config.min_obstacle_area_m2;
        }
        for (int r = 0; r < free.rows; ++r) {
            const int* lab = labels.ptr<int>(r);
            auto* f = free.ptr<std::uint8_t>(r);
            for (int c = 0; c < free.cols; ++c) {
                if (lab[c] > 0 && speck[static_cast<std::size_t>(lab[c])]) f[c] = 255;
            }
        }
    }

    if (boundary && boundary->size() >= 3) {
        cv::Mat inside = cv::Mat::zeros(free.size(), CV_8UC1);
        ScanlineFill({ToCells(*boundary, grid.origin_m, grid.resolution_m)}, inside);
        cv::bitwise_and(free, inside, free);
    }

    // Dilating obstacles by the robot radius = eroding the free space by a disc; the map edge
    // counts as blocked, hence the zero padding.
    const int radius_px =
        static_cast<int>(std::ceil(config.robot_radius_m / grid.resolution_m - 1e-9));
    pad = std::max(radius_px, 0) + 2;
    cv::Mat padded;
    cv::copyMakeBorder(free, padded, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
    if (radius_px > 0) {
        const cv::Mat disc = cv::getStructuringElement(
            cv::MORPH_ELLIPSE, cv::Size(2 * radius_px + 1, 2 * radius_px + 1));
        cv::erode(padded, padded, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    }
    int opening_px = static_cast<int>(std::ceil(config.min_passage_width_m / grid.resolution_m));
    opening_px = std::max(3, opening_px | 1);
    RemoveSliversAndPinches(padded, opening_px);

    return padded;
}

}  // namespace

OccupancyGrid ConfigurationSpace(const OccupancyGrid& grid, const MapPolygonsConfig& config,
                                 const std::optional<Ring>& boundary) {
    OccupancyGrid out = grid;
    if (grid.free.empty() || grid.free.type() != CV_8UC1 || !(grid.resolution_m > 0.0)) return out;
    int pad = 0;
    const cv::Mat padded = PaddedConfigurationSpace(grid, config, boundary, pad);
    out.free = padded(cv::Rect(pad, pad, grid.free.cols, grid.free.rows)).clone();
    return out;
}

void OpenDrivenTrail(const std::vector<Point>& trail, double max_step_m, OccupancyGrid* cspace) {
    if (cspace->free.empty() || !(cspace->resolution_m > 0.0)) return;
    const auto to_cell = [&](const Point& p) {
        const Point q = (p - cspace->origin_m) / cspace->resolution_m;
        return cv::Point(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())));
    };
    const cv::Size size = cspace->free.size();
    for (std::size_t i = 0; i + 1 < trail.size(); ++i) {
        if ((trail[i + 1] - trail[i]).norm() > max_step_m) continue;
        cv::Point a = to_cell(trail[i]), b = to_cell(trail[i + 1]);
        if (!cv::clipLine(size, a, b)) continue;
        // 4-connected: GridAStar takes no diagonal step past two blocked cells.
        cv::LineIterator it(cspace->free, a, b, 4);
        for (int k = 0; k < it.count; ++k, ++it) *(*it) = 255;
    }
}

std::vector<PolygonWithHoles> FreeSpacePolygons(const OccupancyGrid& grid,
                                                const MapPolygonsConfig& config,
                                                const std::optional<Ring>& boundary) {
    std::vector<PolygonWithHoles> result;
    if (grid.free.empty() || grid.free.type() != CV_8UC1 || !(grid.resolution_m > 0.0)) {
        return result;
    }
    int pad = 0;
    const cv::Mat padded = PaddedConfigurationSpace(grid, config, boundary, pad);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(padded, labels, stats, centroids, 8, CV_32S);
    const double cell_m2 = grid.resolution_m * grid.resolution_m;
    const Tracer tracer{grid, config, pad};
    for (int k = 1; k < n; ++k) {
        if (stats.at<int>(k, cv::CC_STAT_AREA) * cell_m2 < config.min_region_area_m2) continue;
        const cv::Rect box(
            stats.at<int>(k, cv::CC_STAT_LEFT) - 1, stats.at<int>(k, cv::CC_STAT_TOP) - 1,
            stats.at<int>(k, cv::CC_STAT_WIDTH) + 2, stats.at<int>(k, cv::CC_STAT_HEIGHT) + 2);
        cv::Mat component = labels(box) == k;
        tracer.Trace(component, box.tl(), 0, result);
    }
    std::sort(
        result.begin(), result.end(),
        [](const PolygonWithHoles& a, const PolygonWithHoles& b) { return Area(a) > Area(b); });
    return result;
}

OccupancyGrid RasterisePolygon(const PolygonWithHoles& polygon, double resolution_m,
                               double margin_m) {
    OccupancyGrid grid;
    grid.resolution_m = resolution_m;
    if (polygon.outer.size() < 3 || !(resolution_m > 0.0)) return grid;
    const Box box = BoundingBox(polygon.outer);
    grid.origin_m = box.min - Point(margin_m, margin_m);
    const Point size = box.max - box.min + Point(2.0 * margin_m, 2.0 * margin_m);
    const int cols = static_cast<int>(std::ceil(size.x() / resolution_m)) + 1;
    const int rows = static_cast<int>(std::ceil(size.y() / resolution_m)) + 1;
    grid.free = cv::Mat::zeros(rows, cols, CV_8UC1);
    std::vector<std::vector<cv::Point2d>> rings;
    rings.push_back(ToCells(polygon.outer, grid.origin_m, resolution_m));
    for (const Ring& hole : polygon.holes)
        rings.push_back(ToCells(hole, grid.origin_m, resolution_m));
    ScanlineFill(rings, grid.free);
    return grid;
}

std::vector<PolygonWithHoles> FreeSpacePolygons(const PolygonWithHoles& map, double resolution_m,
                                                const MapPolygonsConfig& config) {
    const double margin_m = 2.0 * resolution_m;
    return FreeSpacePolygons(RasterisePolygon(map, resolution_m, margin_m), config);
}

}  // namespace forager::planning

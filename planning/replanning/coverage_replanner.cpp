#include "planning/replanning/coverage_replanner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace forager::planning {
namespace {

Ring Transform(const Eigen::Isometry2d& t, const Ring& ring) {
    Ring out;
    out.reserve(ring.size());
    for (const Point& p : ring) out.push_back(t * p);
    return out;
}

double DistanceToRing(const Ring& ring, const Point& p) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < ring.size(); ++i) {
        best = std::min(best, DistanceToSegment(p, ring[i], ring[(i + 1) % ring.size()]));
    }
    return best;
}

void Append(std::vector<Point>& path, const Point& p) {
    if (path.empty() || (path.back() - p).norm() > 1e-9) path.push_back(p);
}

}  // namespace

CoverageReplanner::CoverageReplanner(ReplannerConfig config) : config_(std::move(config)) {}

void CoverageReplanner::Update(const OccupancyGrid& map, const std::optional<Ring>& boundary,
                               const Point& pose, const Eigen::Isometry2d& map_correction,
                               const std::vector<Point>& driven_trail) {
    ++stats_.replans;
    stats_.unreachable_regions = 0;
    stats_.unreachable_area_m2 = 0.0;
    // Memory against a moved map.
    const double shift_m = map_correction.translation().norm();
    const double turn_rad = std::abs(Eigen::Rotation2Dd(map_correction.rotation()).angle());
    const bool reset =
        shift_m > config_.shift_tolerance_m || turn_rad > config_.shift_tolerance_rad;
    for (Ring& ring : visited_) ring = Transform(map_correction, ring);
    for (auto& path : swept_paths_) path = Transform(map_correction, path);
    if (reset && !visited_.empty()) {
        visited_.clear();
        remembered_sweeps_from_ = swept_paths_.size();
        stats_.visited_area_m2 = 0.0;
        ++stats_.memory_resets;
    }
    // The sector in progress is kept (moved with the map).
    std::optional<PlannedSector> keep;
    if (current_ < plan_.size()) {
        keep = plan_[current_];
        keep->sector = Transform(map_correction, keep->sector);
        keep->transit = Transform(map_correction, keep->transit);
        keep->sweep = Transform(map_correction, keep->sweep);
    }

    MapPolygonsConfig map_config = config_.planner.map;
    const double pitch = config_.planner.pitch_m;
    if (config_.planner.envelope_loss_per_pitch2 > 0.0) {
        map_config.envelope_max_loss_m2 = config_.planner.envelope_loss_per_pitch2 * pitch * pitch;
    }
    map_config.simplify_tolerance_m = std::max(map_config.simplify_tolerance_m,
                                               config_.planner.simplify_per_pitch * pitch);
    const OccupancyGrid cspace = ConfigurationSpace(map, map_config, boundary);
    // Transits and detours run in the configuration space with the driven trail opened; the
    // regions to cover are traced without it (a one-cell corridor is nothing to sweep).
    OccupancyGrid transit_space = cspace;
    if (driven_trail.size() >= 2) {
        transit_space.free = cspace.free.clone();
        OpenDrivenTrail(driven_trail, config_.trail_max_step_m, &transit_space);
    }
    // Which region the robot can reach at all: one labelling (4-connected: GridAStar steps
    // diagonally only past two drivable cells) instead of an A* that searches
    // a whole component before it fails.
    cv::Mat component;
    cv::connectedComponents(transit_space.free, component, 4, CV_32S);
    const auto component_at = [&](const Point& p) {
        const auto cell = NearestDrivable(transit_space, p, config_.repair.astar.snap_radius_m);
        if (!cell) return 0;
        const Point q = (*cell - transit_space.origin_m) / transit_space.resolution_m;
        return component.at<int>(static_cast<int>(std::floor(q.y())),
                                 static_cast<int>(std::floor(q.x())));
    };

    // Block out the swept sectors and the one in progress, shrunk so rounding never blocks
    // free space that was not swept.
    cv::Mat blocked = cv::Mat::zeros(cspace.free.size(), CV_8UC1);
    std::vector<std::vector<cv::Point>> polys;
    // World point -> raster coordinates, cell centres at whole numbers (as OpenCV draws).
    const auto raster = [&](const Point& p) {
        return Point((p - cspace.origin_m) / cspace.resolution_m - Point(0.5, 0.5));
    };
    auto add_ring = [&](const Ring& ring) {
        std::vector<cv::Point> pts;
        for (const Point& p : ring) {
            const Point q = raster(p);  // 8 fractional bits for fillPoly
            pts.emplace_back(static_cast<int>(std::lround(q.x() * 256.0)),
                             static_cast<int>(std::lround(q.y() * 256.0)));
        }
        polys.push_back(std::move(pts));
    };
    for (const Ring& ring : visited_) add_ring(ring);
    if (keep) add_ring(keep->sector);
    for (const auto& poly : polys) {
        cv::fillPoly(blocked, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255),
                     cv::LINE_8, 8);
    }
    const double shrink_m = config_.visited_shrink_m + (reset ? 0.0 : shift_m);
    const int shrink_px = static_cast<int>(std::ceil(shrink_m / cspace.resolution_m));
    if (shrink_px > 0 && !polys.empty()) {
        cv::erode(blocked, blocked,
                  cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                            cv::Size(2 * shrink_px + 1, 2 * shrink_px + 1)));
    }
    // And what each sweep covered: everything within pitch / 2 of its path (the planner's
    // promise), less the same margin. The eroded sector alone may rasterise to nothing (a
    // sector one or two cells wide, or a sliver with a one-point sweep), and then it is planned
    // and swept again without end; the band also takes in the slivers a re-decomposition
    // leaves along a swept sector's edges, which the sweep beside them covered.
    const double swept_radius_px = (0.5 * pitch - shrink_m) / cspace.resolution_m;
    if (swept_radius_px >= 1.0) {
        const int thickness = 2 * static_cast<int>(std::floor(swept_radius_px)) + 1;
        const auto cell_of = [&](const Point& p) {
            const Point q = raster(p);
            return cv::Point(static_cast<int>(std::lround(q.x())),
                             static_cast<int>(std::lround(q.y())));
        };
        std::vector<const std::vector<Point>*> sweeps;
        for (std::size_t i = remembered_sweeps_from_; i < swept_paths_.size(); ++i) {
            sweeps.push_back(&swept_paths_[i]);
        }
        if (keep) sweeps.push_back(&keep->sweep);  // in progress: it will be swept
        for (const std::vector<Point>* path : sweeps) {
            const std::vector<Point>& sweep = *path;
            if (sweep.size() == 1) {
                cv::circle(blocked, cell_of(sweep[0]), thickness / 2, cv::Scalar(255), cv::FILLED);
            }
            for (std::size_t i = 1; i < sweep.size(); ++i) {
                cv::line(blocked, cell_of(sweep[i - 1]), cell_of(sweep[i]), cv::Scalar(255),
                         thickness, cv::LINE_8);
            }
        }
    }
    OccupancyGrid to_cover = cspace;
    to_cover.free = cv::Mat();  // cv::Mat copies share pixels: give this one its own
    cv::bitwise_and(cspace.free, ~blocked, to_cover.free);

    // The remaining regions, already in configuration space: trace without growing again.
    MapPolygonsConfig trace = map_config;
    trace.robot_radius_m = 0.0;
    trace.min_obstacle_area_m2 = 0.0;
    std::vector<PolygonWithHoles> regions = FreeSpacePolygons(to_cover, trace);

    std::vector<PlannedSector> next;
    Point at = pose;
    if (keep) {
        next.push_back(*keep);
        at = keep->sweep.empty() ? (keep->transit.empty() ? pose : keep->transit.back())
                                 : keep->sweep.back();
    }
    CoveragePlannerConfig planner_config = config_.planner;
    planner_config.envelope_loss_per_pitch2 = 0.0;  // already applied in tracing
    const CoveragePlanner planner(planner_config);
    while (!regions.empty()) {
        // Nearest region first.
        std::size_t pick = 0;
        double pick_m = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < regions.size(); ++i) {
            const double d = Contains(regions[i], at) ? 0.0 : DistanceToRing(regions[i].outer, at);
            if (d < pick_m) {
                pick_m = d;
                pick = i;
            }
        }
        PolygonWithHoles region = std::move(regions[pick]);
        regions.erase(regions.begin() + static_cast<std::ptrdiff_t>(pick));
        Point entry = at;
        std::vector<Point> transit;
        if (!Contains(region, at)) {
            entry = region.outer[0];
            for (const Point& v : region.outer) {
                if ((v - at).norm() < (entry - at).norm()) entry = v;
            }
            const int from_component = component_at(at);

            const auto route = from_component != 0 && component_at(entry) == from_component
                                   ? GridAStar(transit_space, at, entry, config_.repair.astar)
                                   : std::nullopt;
            if (!route) {
                ++stats_.unreachable_regions;
                stats_.unreachable_area_m2 += Area(region);
                continue;
            }
            transit = *route;
        }
        const CoveragePlan plan = planner.Plan(region, entry);
        if (!plan.ok || plan.visits.empty()) continue;
        std::size_t from = 0;
        for (std::size_t v = 0; v < plan.visits.size(); ++v) {
            const SectorVisit& visit = plan.visits[v];
            PlannedSector sector;
            sector.sector =
                plan.decomposition.ConvexSectorRing(static_cast<std::size_t>(visit.sector));
            if (v == 0) sector.transit = transit;
            for (std::size_t k = from; k < visit.first_waypoint; ++k)
                Append(sector.transit, plan.waypoints[k]);
            for (std::size_t k = visit.first_waypoint; k <= visit.last_waypoint; ++k) {
                sector.sweep.push_back(plan.waypoints[k]);
            }
            from = visit.last_waypoint + 1;
            next.push_back(std::move(sector));
        }
        at = plan.waypoints.back();
    }
    if (config_.detour_obstacles) {
        PathRepairStats repair;
        for (std::size_t k = keep ? 1 : 0; k < next.size(); ++k) {
            next[k].transit =
                DetourObstacles(transit_space, next[k].transit, config_.repair, &repair, &component);
            next[k].sweep =
                DetourObstacles(transit_space, next[k].sweep, config_.repair, &repair, &component);
        }
        stats_.detours += repair.detours;
        stats_.unrepaired += repair.unrepaired;
    }
    plan_ = std::move(next);
    current_ = 0;
    cspace_ = transit_space;
}

void CoverageReplanner::CompleteCurrentSector() {
    if (current_ >= plan_.size()) return;
    const PlannedSector& done = plan_[current_];
    visited_.push_back(done.sector);
    swept_paths_.push_back(done.sweep);
    stats_.visited_area_m2 += std::abs(SignedArea(done.sector));
    ++current_;
}

void CoverageReplanner::AbandonCurrentSector() {
    if (current_ >= plan_.size()) return;
    plan_.clear();
    current_ = 0;
    ++stats_.abandoned_sectors;
}

std::vector<Point> CoverageReplanner::RemainingWaypoints() const {
    std::vector<Point> out;
    for (std::size_t i = current_; i < plan_.size(); ++i) {
        for (const Point& p : plan_[i].transit) Append(out, p);
        for (const Point& p : plan_[i].sweep) Append(out, p);
    }
    return out;
}

}  // namespace forager::planning

#include "planning/coverage/small_obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace forager::planning {
namespace {

// A segment counts as entering a hull only this far (metres) inside its edges, so a path that
// runs along a hull edge or touches a vertex is left alone.
constexpr double kInsideTolerance_m = 1e-6;

// Andrew's monotone chain, counter-clockwise, collinear points dropped. In double precision:
// the hull's vertices are the hole's own, so a walk round it stays on free space's boundary
// (cv::convexHull works in float).
Ring ConvexHull(Ring points) {
    std::sort(points.begin(), points.end(), [](const Point& a, const Point& b) {
        return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    });
    points.erase(std::unique(points.begin(), points.end()), points.end());
    if (points.size() < 3) return points;
    Ring hull(2 * points.size());
    std::size_t k = 0;
    for (const Point& p : points) {  // lower chain
        while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
        hull[k++] = p;
    }
    for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
        while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0.0) --k;
        hull[k++] = points[i];
    }
    hull.resize(k - 1);  // the last point is the first
    return hull;
}

// Boxes (polygon.hpp's) that come within margin_m of each other.
bool Overlap(const Box& a, const Box& b, double margin_m) {
    return a.min.x() <= b.max.x() + margin_m && b.min.x() <= a.max.x() + margin_m &&
           a.min.y() <= b.max.y() + margin_m && b.min.y() <= a.max.y() + margin_m;
}

Box SegmentBox(const Point& a, const Point& b) { return {a.cwiseMin(b), a.cwiseMax(b)}; }

double Diameter(const Ring& hull) {
    double best = 0.0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        for (std::size_t j = i + 1; j < hull.size(); ++j) {
            best = std::max(best, (hull[i] - hull[j]).norm());
        }
    }
    return best;
}

double SegmentDistance(const Point& a, const Point& b, const Point& c, const Point& d) {
    if (SegmentsIntersect(a, b, c, d)) return 0.0;
    return std::min({DistanceToSegment(a, c, d), DistanceToSegment(b, c, d),
                     DistanceToSegment(c, a, b), DistanceToSegment(d, a, b)});
}

// True when no edge of `ring` comes within clearance_m of the convex hull or inside it.
bool ClearOf(const Ring& hull, const Box& hull_box, const Ring& ring, double clearance_m) {
    for (std::size_t i = 0; i < ring.size(); ++i) {
        const Point& c = ring[i];
        const Point& d = ring[(i + 1) % ring.size()];
        if (!Overlap(SegmentBox(c, d), hull_box, clearance_m)) continue;
        if (Locate(hull, c) != Location::kOutside) return false;
        for (std::size_t k = 0; k < hull.size(); ++k) {
            if (SegmentDistance(hull[k], hull[(k + 1) % hull.size()], c, d) < clearance_m) {
                return false;
            }
        }
    }
    return true;
}

// The part of segment a + t (b - a), t in [0, 1], strictly inside a counter-clockwise convex
// ring (Cyrus-Beck): t_in / t_out and the edges crossed there (-1: that end is inside).
struct Clip {
    bool hit = false;
    double t_in = 0.0, t_out = 1.0;
    int edge_in = -1, edge_out = -1;
};

Clip ClipSegment(const Ring& hull, const Point& a, const Point& b) {
    Clip c;
    const Point d = b - a;
    const double length = d.norm();
    for (std::size_t k = 0; k < hull.size(); ++k) {
        const Point& p = hull[k];
        const Point& q = hull[(k + 1) % hull.size()];
        const double tol = kInsideTolerance_m * (q - p).norm();
        const double f0 = Cross(p, q, a);  // > 0: a lies left of the edge, inside
        const double df = Cross(q - p, d);
        if (std::abs(df) <= 1e-15) {
            if (f0 <= tol) return {};
            continue;
        }
        const double t = (tol - f0) / df;
        if (df > 0.0) {
            if (t > c.t_in) {
                c.t_in = t;
                c.edge_in = static_cast<int>(k);
            }
        } else if (t < c.t_out) {
            c.t_out = t;
            c.edge_out = static_cast<int>(k);
        }
        if (c.t_in >= c.t_out) return {};
    }
    c.hit = (c.t_out - c.t_in) * length > kInsideTolerance_m;
    // The crossings themselves exactly on the edges, not the tolerance inside them: a detour
    // runs on the hull's boundary.
    const auto on_edge = [&](int k) {
        const Point& p = hull[static_cast<std::size_t>(k)];
        const Point& q = hull[(static_cast<std::size_t>(k) + 1) % hull.size()];
        return std::clamp(-Cross(p, q, a) / Cross(q - p, d), 0.0, 1.0);
    };
    if (c.edge_in >= 0) c.t_in = on_edge(c.edge_in);
    if (c.edge_out >= 0) c.t_out = on_edge(c.edge_out);
    return c;
}

// The shorter way round the hull from `from` on edge `from_edge` to `to` on edge `to_edge`,
// the hull's vertices between them (the end points themselves excluded).
std::vector<Point> WalkRound(const Ring& hull, int from_edge, const Point& from, int to_edge,
                             const Point& to) {
    if (from_edge == to_edge) return {};  // both on one edge: the straight line is on it
    const int n = static_cast<int>(hull.size());
    std::vector<Point> ccw, cw;
    double ccw_m = 0.0, cw_m = 0.0;
    Point at = from;
    for (int v = (from_edge + 1) % n;; v = (v + 1) % n) {  // counter-clockwise
        ccw_m += (hull[v] - at).norm();
        at = hull[v];
        ccw.push_back(at);
        if (v == to_edge) break;
    }
    ccw_m += (to - at).norm();
    at = from;
    for (int v = from_edge;; v = (v + n - 1) % n) {  // clockwise
        cw_m += (hull[v] - at).norm();
        at = hull[v];
        cw.push_back(at);
        if (v == (to_edge + 1) % n) break;
    }
    cw_m += (to - at).norm();
    return ccw_m <= cw_m ? ccw : cw;
}

// The point of the hull's boundary nearest p, and its edge.
std::pair<Point, int> NearestOnHull(const Ring& hull, const Point& p) {
    double best_m = std::numeric_limits<double>::infinity();
    std::pair<Point, int> best{hull.front(), 0};
    for (std::size_t k = 0; k < hull.size(); ++k) {
        const Point& a = hull[k];
        const Point& b = hull[(k + 1) % hull.size()];
        const Point ab = b - a;
        const double u = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
        const Point q = a + u * ab;
        if ((q - p).norm() < best_m) {
            best_m = (q - p).norm();
            best = {q, static_cast<int>(k)};
        }
    }
    return best;
}

// One hull: the detoured path, and for each input index (and path.size()) its output index.
std::vector<Point> DetourAroundHull(const std::vector<Point>& path, const Ring& hull,
                                    std::vector<std::size_t>* index_of) {
    std::vector<Point> out;
    out.reserve(path.size() + 8);
    index_of->assign(path.size() + 1, 0);
    if (path.empty()) return out;
    const Box hull_box = BoundingBox(hull);
    std::vector<std::size_t> dropped;  // inside a detour: mapped to where it ends
    bool inside = Locate(hull, path.front(), kInsideTolerance_m) == Location::kInside;
    bool have_entry = false;  // inside since a crossing (not since the path's start)
    Point entry{0.0, 0.0};
    int entry_edge = -1;
    const auto close_detour = [&](int exit_edge, const Point& exit) {
        out.push_back(entry);
        for (const Point& p : WalkRound(hull, entry_edge, entry, exit_edge, exit)) out.push_back(p);
        out.push_back(exit);
        for (const std::size_t i : dropped) (*index_of)[i] = out.size() - 1;
        dropped.clear();
    };
    (*index_of)[0] = 0;
    out.push_back(path.front());
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        const Point& a = path[i];
        const Point& b = path[i + 1];
        const Clip clip = Overlap(SegmentBox(a, b), hull_box, 0.0) ? ClipSegment(hull, a, b) : Clip{};
        if (!clip.hit) {
            if (inside && have_entry) {
                // Inside by the last crossing yet this segment misses the interior (a on the
                // boundary within the tolerance): the detour ends where the path stands.
                const auto [exit, edge] = NearestOnHull(hull, a);
                close_detour(edge, exit);
            }
            inside = false;
            have_entry = false;
            (*index_of)[i + 1] = out.size();
            out.push_back(b);
            continue;
        }
        if (clip.edge_in >= 0) {  // enters on this segment: a detour opens
            if (have_entry) {
                // One is open still (a within the tolerance of the boundary): it ends at a
                // first, so no straight stretch cuts through the hull.
                const auto [exit, edge] = NearestOnHull(hull, a);
                close_detour(edge, exit);
            }
            entry = a + clip.t_in * (b - a);
            entry_edge = clip.edge_in;
            have_entry = true;
        }
        inside = true;
        if (clip.edge_out >= 0) {  // leaves on this segment
            if (have_entry) close_detour(clip.edge_out, a + clip.t_out * (b - a));
            inside = false;
            have_entry = false;
            (*index_of)[i + 1] = out.size();
            out.push_back(b);
        } else if (have_entry) {
            dropped.push_back(i + 1);
        } else {
            (*index_of)[i + 1] = out.size();
            out.push_back(b);
        }
    }
    if (inside && have_entry) {
        const auto [end, edge] = NearestOnHull(hull, path.back());
        close_detour(edge, end);
    }
    (*index_of)[path.size()] = out.size();
    return out;
}

}  // namespace

AbsorbedObstacles AbsorbSmallObstacles(const PolygonWithHoles& region, double max_diameter_m,
                                       double clearance_m) {
    AbsorbedObstacles result;
    result.region.outer = region.outer;
    if (!(max_diameter_m > 0.0)) {
        result.region.holes = region.holes;
        return result;
    }
    for (std::size_t h = 0; h < region.holes.size(); ++h) {
        const Ring& hole = region.holes[h];
        Ring hull = hole.size() >= 3 ? ConvexHull(hole) : Ring{};
        bool absorb = hull.size() >= 3 && Diameter(hull) <= max_diameter_m;
        if (absorb) {
            const Box box = BoundingBox(hull);
            absorb = ClearOf(hull, box, region.outer, clearance_m);
            for (std::size_t o = 0; absorb && o < region.holes.size(); ++o) {
                if (o != h) absorb = ClearOf(hull, box, region.holes[o], clearance_m);
            }
        }
        if (absorb) {
            result.hulls.push_back(std::move(hull));
        } else {
            result.region.holes.push_back(hole);
        }
    }
    return result;
}

std::vector<Point> DetourAroundHulls(const std::vector<Point>& path, const std::vector<Ring>& hulls,
                                     std::vector<std::size_t>* marks) {
    std::vector<Point> current = path;
    std::vector<std::size_t> index_of;
    for (const Ring& hull : hulls) {
        std::vector<Point> next = DetourAroundHull(current, hull, &index_of);
        if (marks != nullptr) {
            for (std::size_t& m : *marks) m = index_of[std::min(m, index_of.size() - 1)];
        }
        current = std::move(next);
    }
    return current;
}

}  // namespace forager::planning

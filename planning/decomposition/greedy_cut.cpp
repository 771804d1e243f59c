#include "planning/decomposition/greedy_cut.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace forager::planning {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

double WrapPositive(double angle) {
    while (angle <= 0.0) angle += kTwoPi;
    while (angle > kTwoPi) angle -= kTwoPi;
    return angle;
}

// A planar straight-line graph of the free space: boundary edges and cuts as pairs of
// half-edges (2k, 2k + 1). A half-edge knows whether the free space lies on its left.
class Pslg {
  public:
    struct HalfEdge {
        int origin = -1;
        bool free_left = false;
        double angle = 0.0;  // direction from the origin, atan2
    };

    // The wedge of free space at a vertex between two consecutive outgoing half-edges.
    struct Wedge {
        int first = -1;      // outgoing half-edge that bounds the wedge clockwise
        double start = 0.0;  // its direction
        double angle = 0.0;  // counter-clockwise opening
    };

    int AddVertex(const Point& p) {
        pos_.push_back(p);
        out_.emplace_back();
        return static_cast<int>(pos_.size()) - 1;
    }

    void AddEdge(int u, int v, bool free_left_uv, bool free_left_vu) {
        const int h = static_cast<int>(he_.size());
        he_.push_back({u, free_left_uv, Direction(u, v)});
        he_.push_back({v, free_left_vu, Direction(v, u)});
        Insert(u, h);
        Insert(v, h + 1);
    }

    // Splits edge `edge` (half-edges 2e: u->v and 2e+1: v->u) at the new vertex w.
    void SplitEdge(int edge, int w) {
        const int h = 2 * edge;
        const int u = he_[static_cast<std::size_t>(h)].origin;
        const int v = Dest(h);
        const bool left_uv = he_[static_cast<std::size_t>(h)].free_left;
        const bool left_vu = he_[static_cast<std::size_t>(h + 1)].free_left;
        Erase(v, h + 1);
        he_[static_cast<std::size_t>(h + 1)].origin = w;
        he_[static_cast<std::size_t>(h + 1)].angle = Direction(w, u);
        Insert(w, h + 1);
        he_[static_cast<std::size_t>(h)].angle = Direction(u, w);
        Resort(u);
        AddEdge(w, v, left_uv, left_vu);
    }

    int Dest(int h) const { return he_[static_cast<std::size_t>(h ^ 1)].origin; }
    const Point& Pos(int v) const { return pos_[static_cast<std::size_t>(v)]; }
    const std::vector<Point>& Positions() const { return pos_; }
    std::size_t EdgeCount() const { return he_.size() / 2; }
    std::size_t VertexCount() const { return pos_.size(); }
    const HalfEdge& Half(int h) const { return he_[static_cast<std::size_t>(h)]; }

    // The reflex free wedge at v (opening > pi + tolerance), if there is one (there can be at
    // most one: the wedges at a vertex sum to 2 pi).
    std::optional<Wedge> ReflexWedge(int v, double tolerance) const {
        const auto& out = out_[static_cast<std::size_t>(v)];
        const std::size_t k = out.size();
        for (std::size_t i = 0; i < k; ++i) {
            const HalfEdge& first = he_[static_cast<std::size_t>(out[i])];
            if (!first.free_left) continue;
            const HalfEdge& second = he_[static_cast<std::size_t>(out[(i + 1) % k])];
            const double opening = k == 1 ? kTwoPi : WrapPositive(second.angle - first.angle);
            if (opening > kPi + tolerance) return Wedge{out[i], first.angle, opening};
        }
        return std::nullopt;
    }

    // Next half-edge of the face on the left of h: the tightest turn at h's destination.
    int Next(int h) const {
        const int v = Dest(h);
        const auto& out = out_[static_cast<std::size_t>(v)];
        const auto it = std::find(out.begin(), out.end(), h ^ 1);
        const std::size_t k = static_cast<std::size_t>(it - out.begin());
        return out[(k + out.size() - 1) % out.size()];
    }

  private:
    double Direction(int from, int to) const {
        const Point d = Pos(to) - Pos(from);
        return std::atan2(d.y(), d.x());
    }
    void Insert(int v, int h) {
        auto& out = out_[static_cast<std::size_t>(v)];
        const double a = he_[static_cast<std::size_t>(h)].angle;
        auto it = std::lower_bound(out.begin(), out.end(), a, [&](int x, double value) {
            return he_[static_cast<std::size_t>(x)].angle < value;
        });
        out.insert(it, h);
    }
    void Erase(int v, int h) {
        auto& out = out_[static_cast<std::size_t>(v)];
        out.erase(std::remove(out.begin(), out.end(), h), out.end());
    }
    void Resort(int v) {
        auto& out = out_[static_cast<std::size_t>(v)];
        std::sort(out.begin(), out.end(), [&](int a, int b) {
            return he_[static_cast<std::size_t>(a)].angle < he_[static_cast<std::size_t>(b)].angle;
        });
    }

    std::vector<Point> pos_;
    std::vector<std::vector<int>> out_;
    std::vector<HalfEdge> he_;
};

// Where a cut from a vertex ends: at an existing vertex, or inside an edge.
struct CutEnd {
    double length = std::numeric_limits<double>::infinity();
    int vertex = -1;
    int edge = -1;
    Point point{0.0, 0.0};
};

class GreedyCutter {
  public:
    GreedyCutter(const PolygonWithHoles& polygon, const GreedyCutConfig& config) : config_(config) {
        // Internally the free space is on the left of boundary half-edges; the paper's rings
        // have it on the right, so each ring edge a -> b is stored as the half-edge pair with
        // b -> a free on the left.
        const PolygonWithHoles oriented = Oriented(polygon);
        AddRing(CleanRing(oriented.outer));
        for (const Ring& hole : oriented.holes) AddRing(CleanRing(hole));
        holes_ = oriented.holes.size();
    }

    Decomposition Run() {
        Decomposition result;
        result.holes = holes_;
        for (std::size_t v = 0; v < graph_.VertexCount(); ++v) {
            if (graph_.ReflexWedge(static_cast<int>(v), config_.angle_tolerance_rad)) ++result.ncv;
        }
        MatchingCuts(result.cuts);
        SingleCuts(result.cuts);
        TraceSectors(result);
        result.vertices = graph_.Positions();
        return result;
    }

  private:
    void AddRing(const Ring& ring) {
        if (ring.size() < 3) return;
        const int first = static_cast<int>(graph_.VertexCount());
        for (const Point& p : ring) graph_.AddVertex(p);
        const int n = static_cast<int>(ring.size());
        for (int i = 0; i < n; ++i) {
            const int a = first + i;
            const int b = first + (i + 1) % n;
            graph_.AddEdge(b, a, true, false);
        }
    }

    // True when direction d (not necessarily unit) from the wedge's vertex splits the wedge
    // into two parts of at most pi each: the cone of bisection.
    bool InCone(const Pslg::Wedge& wedge, const Point& d) const {
        const double alpha = WrapPositive(std::atan2(d.y(), d.x()) - wedge.start);
        const double tol = config_.angle_tolerance_rad;
        return alpha >= wedge.angle - kPi - tol && alpha <= kPi + tol;
    }

    // The open segment between vertices a and b meets no edge and no other vertex.
    bool SegmentClear(int a, int b) const {
        const Point& pa = graph_.Pos(a);
        const Point& pb = graph_.Pos(b);
        const double tol = config_.snap_m * 1e-3;
        for (std::size_t e = 0; e < graph_.EdgeCount(); ++e) {
            const int h = static_cast<int>(2 * e);
            const int u = graph_.Half(h).origin;
            const int v = graph_.Dest(h);
            if (u == a || u == b || v == a || v == b) {
                // Sharing an end: blocked only if collinear and overlapping.
                const int shared = (u == a || v == a) ? a : b;
                const int other = (u == shared) ? v : u;
                const int far = shared == a ? b : a;
                const Point d1 = graph_.Pos(other) - graph_.Pos(shared);
                const Point d2 = graph_.Pos(far) - graph_.Pos(shared);
                if (other == far) return false;  // the edge already exists
                if (std::abs(Cross(d1, d2)) <= 1e-12 * d1.norm() * d2.norm() && d1.dot(d2) > 0.0) {
                    return false;
                }
                continue;
            }
            if (SegmentsIntersect(pa, pb, graph_.Pos(u), graph_.Pos(v), tol)) return false;
        }
        return true;
    }

    // First thing hit by the ray from vertex `from` in direction d (unit).
    CutEnd CastRay(int from, const Point& d) const {
        CutEnd best;
        const Point& o = graph_.Pos(from);
        for (std::size_t e = 0; e < graph_.EdgeCount(); ++e) {
            const int h = static_cast<int>(2 * e);
            const int u = graph_.Half(h).origin;
            const int v = graph_.Dest(h);
            if (u == from || v == from) continue;
            const Point& a = graph_.Pos(u);
            const Point& b = graph_.Pos(v);
            const auto hit = IntersectRaySegment(o, d, a, b);
            if (!hit) continue;
            const double len = (b - a).norm();
            const double slack = config_.snap_m / len;
            if (hit->u < -slack || hit->u > 1.0 + slack) continue;
            if (hit->t >= best.length) continue;
            best.length = hit->t;
            if (hit->u * len <= config_.snap_m) {
                best.vertex = u;
                best.edge = -1;
            } else if ((1.0 - hit->u) * len <= config_.snap_m) {
                best.vertex = v;
                best.edge = -1;
            } else {
                best.vertex = -1;
                best.edge = static_cast<int>(e);
                best.point = a + hit->u * (b - a);
            }
        }
        if (best.vertex >= 0) {
            best.point = graph_.Pos(best.vertex);
            best.length = (best.point - o).norm();
        }
        return best;
    }

    void MatchingCuts(std::vector<Cut>& cuts) {
        std::vector<int> reflex;
        for (std::size_t v = 0; v < graph_.VertexCount(); ++v) {
            if (graph_.ReflexWedge(static_cast<int>(v), config_.angle_tolerance_rad)) {
                reflex.push_back(static_cast<int>(v));
            }
        }
        struct Candidate {
            double length;
            int a;
            int b;
        };
        // The single cut each NCV would get on the uncut polygon bounds its matching cuts.
        std::vector<double> single(reflex.size(), std::numeric_limits<double>::infinity());
        if (std::isfinite(config_.matching_length_factor)) {
            for (std::size_t i = 0; i < reflex.size(); ++i) {
                const auto w = graph_.ReflexWedge(reflex[i], config_.angle_tolerance_rad);
                single[i] = BestSingleCut(reflex[i], *w).length;
            }
        }
        std::vector<Candidate> candidates;
        for (std::size_t i = 0; i < reflex.size(); ++i) {
            const int a = reflex[i];
            const auto wa = graph_.ReflexWedge(a, config_.angle_tolerance_rad);
            for (std::size_t j = i + 1; j < reflex.size(); ++j) {
                const int b = reflex[j];
                const Point d = graph_.Pos(b) - graph_.Pos(a);
                const double length = d.norm();
                if (length > config_.matching_length_factor * (single[i] + single[j])) continue;
                if (!InCone(*wa, d)) continue;
                const auto wb = graph_.ReflexWedge(b, config_.angle_tolerance_rad);
                if (!InCone(*wb, -d)) continue;
                candidates.push_back({length, a, b});
            }
        }
        std::sort(candidates.begin(), candidates.end(),
                  [](const Candidate& x, const Candidate& y) { return x.length < y.length; });
        for (const Candidate& c : candidates) {
            const auto wa = graph_.ReflexWedge(c.a, config_.angle_tolerance_rad);
            const auto wb = graph_.ReflexWedge(c.b, config_.angle_tolerance_rad);
            if (!wa || !wb) continue;
            const Point d = graph_.Pos(c.b) - graph_.Pos(c.a);
            if (!InCone(*wa, d) || !InCone(*wb, -d)) continue;
            if (!SegmentClear(c.a, c.b)) continue;
            graph_.AddEdge(c.a, c.b, true, true);
            cuts.push_back({c.a, c.b, true});
        }
    }

    // The shortest cut from reflex vertex v that stays in its cone of bisection.
    CutEnd BestSingleCut(int v, const Pslg::Wedge& wedge) const {
        CutEnd best;
        const Point& o = graph_.Pos(v);
        auto consider = [&](const Point& direction) {
            const double norm = direction.norm();
            if (!(norm > 0.0) || !InCone(wedge, direction)) return;
            const CutEnd end = CastRay(v, direction / norm);
            if (!(end.length < best.length)) return;
            // A snap onto a vertex must not push the cut out of the cone.
            if (end.vertex >= 0 && !InCone(wedge, graph_.Pos(end.vertex) - o)) return;
            best = end;
        };
        // Directions spread over the cone, the cone's edges (the extensions of the two edges at
        // v) included.
        const double lo = wedge.angle - kPi;
        const double width = kPi - lo;
        for (int k = 0; k <= 4; ++k) {
            const double a = wedge.start + lo + width * k / 4.0;
            consider(Point(std::cos(a), std::sin(a)));
        }
        // Vertices and edge feet closer than the best so far: a cut to the nearest visible
        // point of the edge set.
        for (std::size_t w = 0; w < graph_.VertexCount(); ++w) {
            if (static_cast<int>(w) == v) continue;
            const Point d = graph_.Pos(static_cast<int>(w)) - o;
            if (d.norm() < best.length - config_.snap_m) consider(d);
        }
        for (std::size_t e = 0; e < graph_.EdgeCount(); ++e) {
            const int h = static_cast<int>(2 * e);
            const Point& a = graph_.Pos(graph_.Half(h).origin);
            const Point& b = graph_.Pos(graph_.Dest(h));
            const Point ab = b - a;
            const double len2 = ab.squaredNorm();
            if (len2 <= 0.0) continue;
            const double u = (o - a).dot(ab) / len2;
            if (u <= 0.0 || u >= 1.0) continue;
            const Point foot = a + u * ab;
            const Point d = foot - o;
            if (d.norm() < best.length - config_.snap_m) consider(d);
        }
        return best;
    }

    void SingleCuts(std::vector<Cut>& cuts) {
        // Each pass resolves every vertex that is reflex when it is reached; new vertices from
        // cut ends lie on straight edges and are never reflex, but a second pass guards against
        // a cut that ends on a reflex vertex without resolving it.
        for (int pass = 0; pass < 3; ++pass) {
            bool any = false;
            for (std::size_t i = 0; i < graph_.VertexCount(); ++i) {
                const int v = static_cast<int>(i);
                const auto wedge = graph_.ReflexWedge(v, config_.angle_tolerance_rad);
                if (!wedge) continue;
                any = true;
                const CutEnd end = BestSingleCut(v, *wedge);
                if (!std::isfinite(end.length)) continue;
                int to = end.vertex;
                if (to < 0) {
                    to = graph_.AddVertex(end.point);
                    graph_.SplitEdge(end.edge, to);
                }
                graph_.AddEdge(v, to, true, true);
                cuts.push_back({v, to, false});
            }
            if (!any) break;
        }
    }

    void TraceSectors(Decomposition& result) const {
        const std::size_t halves = 2 * graph_.EdgeCount();
        std::vector<std::uint8_t> visited(halves, 0);
        for (std::size_t start = 0; start < halves; ++start) {
            if (visited[start] || !graph_.Half(static_cast<int>(start)).free_left) continue;
            std::vector<int> face;
            int h = static_cast<int>(start);
            for (std::size_t guard = 0; guard <= halves; ++guard) {
                visited[static_cast<std::size_t>(h)] = 1;
                face.push_back(graph_.Half(h).origin);
                h = graph_.Next(h);
                if (h == static_cast<int>(start)) break;
            }
            // Traced with the face on the left (counter-clockwise); the paper lists clockwise.
            std::reverse(face.begin(), face.end());
            result.sectors.push_back(std::move(face));
        }
    }

    GreedyCutConfig config_;
    Pslg graph_;
    std::size_t holes_ = 0;
};

}  // namespace

Ring Decomposition::SectorRing(std::size_t sector) const {
    Ring ring;
    for (int v : sectors[sector]) ring.push_back(vertices[static_cast<std::size_t>(v)]);
    return ring;
}

Ring Decomposition::ConvexSectorRing(std::size_t sector, double angle_tolerance_rad) const {
    Ring ring = SectorRing(sector);
    bool changed = true;
    while (changed && ring.size() > 3) {
        changed = false;
        for (std::size_t i = 0; i < ring.size() && ring.size() > 3; ++i) {
            const std::size_t n = ring.size();
            const Point u = ring[i] - ring[(i + n - 1) % n];
            const Point w = ring[(i + 1) % n] - ring[i];
            const double turn = std::atan2(Cross(u, w), u.dot(w));
            if (std::abs(turn) <= angle_tolerance_rad || u.norm() == 0.0 || w.norm() == 0.0) {
                ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i));
                changed = true;
            }
        }
    }
    return ring;
}

std::vector<Point> NonConvexVertices(const PolygonWithHoles& polygon, double angle_tolerance_rad) {
    const PolygonWithHoles oriented = Oriented(polygon);
    std::vector<Point> ncv;
    auto scan = [&](const Ring& raw) {
        const Ring ring = CleanRing(raw);
        for (std::size_t i = 0; i < ring.size(); ++i) {
            // Free-side angle > pi: psi > pi on S, psi = 2 pi - (free angle) < pi on a hole.
            if (AngleOnRight(ring, i) > kPi + angle_tolerance_rad) ncv.push_back(ring[i]);
        }
    };
    scan(oriented.outer);
    for (const Ring& hole : oriented.holes) scan(hole);
    return ncv;
}

SectorBounds SectorCountBounds(std::size_t ncv, std::size_t holes) {
    const double r = static_cast<double>(ncv);
    const double h = static_cast<double>(holes);
    return {r / 2.0 - h + 1.0, r - h + 1.0};
}

namespace {

// The union of two sectors across their shared edge a -> b (in `first`; b -> a in `second`),
// clockwise like both; empty when they do not share that edge.
std::vector<int> MergeAcross(const std::vector<int>& first, const std::vector<int>& second,
                             int a, int b) {
    const std::size_t n1 = first.size(), n2 = second.size();
    std::size_t i1 = n1, i2 = n2;
    for (std::size_t i = 0; i < n1; ++i) {
        if (first[i] == a && first[(i + 1) % n1] == b) i1 = i;
    }
    for (std::size_t i = 0; i < n2; ++i) {
        if (second[i] == b && second[(i + 1) % n2] == a) i2 = i;
    }
    if (i1 == n1 || i2 == n2) return {};
    std::vector<int> merged;
    // first from b around to a, then second from a around to b, without repeating a and b.
    for (std::size_t k = 1; k <= n1; ++k) merged.push_back(first[(i1 + k) % n1]);
    for (std::size_t k = 2; k < n2; ++k) merged.push_back(second[(i2 + k) % n2]);
    return merged;
}

// Hertel-Mehlhorn: drops cuts whose two sectors have a convex union, longest cuts first (a
// long cut makes the worse slivers).
void RemoveInessentialCuts(Decomposition& d, double angle_tolerance_rad) {
    std::vector<std::size_t> by_length(d.cuts.size());
    for (std::size_t i = 0; i < by_length.size(); ++i) by_length[i] = i;
    auto length = [&](std::size_t c) {
        return (d.vertices[static_cast<std::size_t>(d.cuts[c].from)] -
                d.vertices[static_cast<std::size_t>(d.cuts[c].to)])
            .norm();
    };
    std::sort(by_length.begin(), by_length.end(),
              [&](std::size_t x, std::size_t y) { return length(x) > length(y); });
    std::vector<std::uint8_t> removed(d.cuts.size(), 0);
    std::vector<std::uint8_t> alive(d.sectors.size(), 1);
    for (std::size_t c : by_length) {
        const int u = d.cuts[c].from;
        const int v = d.cuts[c].to;
        // The two sectors on either side: one holds u -> v, the other v -> u.
        std::size_t su = d.sectors.size(), sv = d.sectors.size();
        for (std::size_t s = 0; s < d.sectors.size(); ++s) {
            if (!alive[s]) continue;
            const auto& ring = d.sectors[s];
            for (std::size_t i = 0; i < ring.size(); ++i) {
                const int x = ring[i];
                const int y = ring[(i + 1) % ring.size()];
                if (x == u && y == v) su = s;
                if (x == v && y == u) sv = s;
            }
        }
        if (su == d.sectors.size() || sv == d.sectors.size() || su == sv) continue;
        std::vector<int> merged = MergeAcross(d.sectors[su], d.sectors[sv], u, v);
        if (merged.size() < 3) continue;
        Ring ring;
        for (int w : merged) ring.push_back(d.vertices[static_cast<std::size_t>(w)]);
        if (!IsConvex(ring, angle_tolerance_rad)) continue;
        d.sectors[su] = std::move(merged);
        alive[sv] = 0;
        removed[c] = 1;
    }
    std::vector<std::vector<int>> sectors;
    for (std::size_t s = 0; s < d.sectors.size(); ++s) {
        if (alive[s]) sectors.push_back(std::move(d.sectors[s]));
    }
    d.sectors = std::move(sectors);
    std::vector<Cut> cuts;
    for (std::size_t c = 0; c < d.cuts.size(); ++c) {
        if (!removed[c]) cuts.push_back(d.cuts[c]);
    }
    d.cuts = std::move(cuts);
}

}  // namespace

Decomposition GreedyCutDecompose(const PolygonWithHoles& polygon, const GreedyCutConfig& config) {
    GreedyCutter cutter(polygon, config);
    Decomposition d = cutter.Run();
    if (config.remove_inessential_cuts) RemoveInessentialCuts(d, config.angle_tolerance_rad);
    return d;
}

}  // namespace forager::planning

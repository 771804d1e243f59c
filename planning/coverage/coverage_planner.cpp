#include "planning/coverage/coverage_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "planning/coverage/coverage_check.hpp"
#include "planning/coverage/sector_graph.hpp"

namespace forager::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double DistanceToRing(const Ring& ring, const Point& p) {
    double best = kInf;
    for (std::size_t i = 0; i < ring.size(); ++i) {
        best = std::min(best, DistanceToSegment(p, ring[i], ring[(i + 1) % ring.size()]));
    }
    return best;
}

// The sector holding p, else the one nearest to it.
int StartSector(const Decomposition& d, const Point& p) {
    int nearest = 0;
    double nearest_m = kInf;
    for (std::size_t s = 0; s < d.sectors.size(); ++s) {
        const Ring ring = d.SectorRing(s);
        if (Locate(ring, p, 1e-9) != Location::kOutside) return static_cast<int>(s);
        const double dist = DistanceToRing(ring, p);
        if (dist < nearest_m) {
            nearest_m = dist;
            nearest = static_cast<int>(s);
        }
    }
    return nearest;
}

// The sectors a sector order may start in: the robot's own (the paper's v_0, 4.5) first, then
// the nearest of its neighbours in G_s, up to `count` in all; none but the robot's when the
// robot is outside every sector. From a sliver beside the robot's sector the rest may sweep
// on without coming back for it.
std::vector<int> FirstSectors(const Decomposition& d, const SectorGraph& graph, const Point& start,
                              int robot_sector, int count) {
    std::vector<std::pair<double, int>> by_distance;
    const bool inside = Locate(d.SectorRing(static_cast<std::size_t>(robot_sector)), start, 1e-9) !=
                        Location::kOutside;
    for (std::size_t s = 0; inside && s < d.sectors.size(); ++s) {
        if (static_cast<int>(s) == robot_sector || !graph.Adjacent(robot_sector, static_cast<int>(s)))
            continue;
        by_distance.emplace_back(DistanceToRing(d.SectorRing(s), start), static_cast<int>(s));
    }
    const std::size_t others =
        std::min(by_distance.size(), static_cast<std::size_t>(std::max(0, count - 1)));
    std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(others),
                      by_distance.end());
    std::vector<int> firsts{robot_sector};
    for (std::size_t i = 0; i < others; ++i) firsts.push_back(by_distance[i].second);
    return firsts;
}

void Append(std::vector<Point>& path, const Point& p) {
    if (path.empty() || (path.back() - p).norm() > 1e-9) path.push_back(p);
}

// One node of the sweep graph G_a: a point where a sector is entered (and the previous one
// left), with the cheapest cost to reach it and how.
struct Node {
    Point point{0.0, 0.0};
    int vertex = -1;
    double cost = kInf;
    int from = -1;            // node index in the previous layer
    std::size_t pattern = 0;  // sweep used in the sector just left
    int via_exit = -1;        // non-adjacent transit: the exit vertex of the sector left
};

struct SweepGraphSolution {
    std::vector<int> order;
    std::vector<std::vector<Node>> layers;
    std::size_t best_entry = 0;
    SweepChoice best_last{0, kInf};
    double total_m = kInf;
};

// Shortest path over G_a for one sector order, layer by layer: layers[i] holds the entry nodes
// of order[i].
// `first_via`: empty when the order starts in the robot's sector (the sweep starts from the
// robot), else the vertices the first sector shares with the robot's sector, through one of
// which the robot enters it (a straight line inside the robot's convex sector).
SweepGraphSolution SolveSweepGraph(const Decomposition& d, const SectorGraph& graph,
                                   const std::vector<std::vector<SweepPattern>>& patterns,
                                   const std::vector<int>& order, const Point& start,
                                   const std::vector<int>& first_via) {
    SweepGraphSolution solution;
    solution.order = order;
    const int ns = static_cast<int>(order.size());
    auto vertex_point = [&](int v) { return d.vertices[static_cast<std::size_t>(v)]; };
    auto& layers = solution.layers;
    layers.assign(static_cast<std::size_t>(ns), {});
    if (first_via.empty()) layers[0].push_back({start, -1, 0.0, -1, 0, -1});
    for (const int v : first_via) {
        layers[0].push_back({vertex_point(v), v, (vertex_point(v) - start).norm(), -1, 0, -1});
    }
    for (int i = 0; i + 1 < ns; ++i) {
        const int s = order[static_cast<std::size_t>(i)];
        const int t = order[static_cast<std::size_t>(i + 1)];
        const auto& here = layers[static_cast<std::size_t>(i)];
        const auto& sweeps = patterns[static_cast<std::size_t>(s)];
        auto& next = layers[static_cast<std::size_t>(i + 1)];
        const std::vector<int> shared = graph.SharedVertices(d, s, t);
        if (!shared.empty()) {
            // V_{a,i}: the shared vertices; leaving s at v is entering t at v.
            for (int v : shared) {
                Node node{vertex_point(v), v, kInf, -1, 0, -1};
                for (std::size_t k = 0; k < here.size(); ++k) {
                    const SweepChoice c = BestSweep(sweeps, here[k].point, node.point);
                    if (here[k].cost + c.cost_m < node.cost) {
                        node.cost = here[k].cost + c.cost_m;
                        node.from = static_cast<int>(k);
                        node.pattern = c.pattern;
                    }
                }
                next.push_back(node);
            }
            continue;
        }
        // No shared vertex (the paper's dummy vertex): leave s at any of its vertices, travel
        // the G_v route, enter t at any of its vertices.
        struct Exit {
            int vertex;
            double cost;
            int from;
            std::size_t pattern;
            RouteTree routes;
        };
        std::vector<Exit> exits;
        for (int x : d.sectors[static_cast<std::size_t>(s)]) {
            Exit e{x, kInf, -1, 0, {}};
            for (std::size_t k = 0; k < here.size(); ++k) {
                const SweepChoice c = BestSweep(sweeps, here[k].point, vertex_point(x));
                if (here[k].cost + c.cost_m < e.cost) {
                    e.cost = here[k].cost + c.cost_m;
                    e.from = static_cast<int>(k);
                    e.pattern = c.pattern;
                }
            }
            e.routes = ShortestRoutes(graph, {x});
            exits.push_back(std::move(e));
        }
        for (int y : d.sectors[static_cast<std::size_t>(t)]) {
            Node node{vertex_point(y), y, kInf, -1, 0, -1};
            for (const Exit& e : exits) {
                const double c = e.cost + e.routes.distance_m[static_cast<std::size_t>(y)];
                if (c < node.cost) {
                    node.cost = c;
                    node.from = e.from;
                    node.pattern = e.pattern;
                    node.via_exit = e.vertex;
                }
            }
            if (!std::isfinite(node.cost)) {
                // Disconnected: fall back to the straight line from the nearest exit.
                for (const Exit& e : exits) {
                    const double c = e.cost + (vertex_point(e.vertex) - node.point).norm();
                    if (c < node.cost) {
                        node.cost = c;
                        node.from = e.from;
                        node.pattern = e.pattern;
                        node.via_exit = e.vertex;
                    }
                }
            }
            next.push_back(node);
        }
    }
    // The last sector ends wherever its sweep ends.
    const int last = order.back();
    const auto& tail = layers.back();
    std::size_t best_entry = 0;
    SweepChoice best_last{0, kInf};
    double best_total = kInf;
    for (std::size_t k = 0; k < tail.size(); ++k) {
        const SweepChoice c =
            BestSweepFreeExit(patterns[static_cast<std::size_t>(last)], tail[k].point);
        if (tail[k].cost + c.cost_m < best_total) {
            best_total = tail[k].cost + c.cost_m;
            best_entry = k;
            best_last = c;
        }
    }
    solution.best_entry = best_entry;
    solution.best_last = best_last;
    solution.total_m = best_total;
    return solution;
}

}  // namespace

double PolylineLength(const std::vector<Point>& path) {
    double length = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
    return length;
}

CoveragePlanner::CoveragePlanner(CoveragePlannerConfig config) : config_(std::move(config)) {}

CoveragePlan CoveragePlanner::Plan(const OccupancyGrid& map, const std::optional<Ring>& boundary,
                                   const Point& start) const {
    MapPolygonsConfig map_config = config_.map;
    if (config_.envelope_loss_per_pitch2 > 0.0) {
        map_config.envelope_max_loss_m2 =
            config_.envelope_loss_per_pitch2 * config_.pitch_m * config_.pitch_m;
    }
    map_config.simplify_tolerance_m = std::max(map_config.simplify_tolerance_m,
                                               config_.simplify_per_pitch * config_.pitch_m);
    std::vector<PolygonWithHoles> regions = FreeSpacePolygons(map, map_config, boundary);
    if (regions.empty()) return {};
    std::size_t chosen = regions.size();
    double nearest_m = kInf;
    for (std::size_t i = 0; i < regions.size(); ++i) {
        if (Contains(regions[i], start)) {
            chosen = i;
            break;
        }
        const double dist = DistanceToRing(regions[i].outer, start);
        if (dist < nearest_m) {
            nearest_m = dist;
            chosen = i;
        }
    }
    CoveragePlan plan = Plan(regions[chosen], start);
    for (std::size_t i = 0; i < regions.size(); ++i) {
        if (i != chosen) plan.unreachable_area_m2 += Area(regions[i]);
    }
    plan.free_space = std::move(regions);
    return plan;
}

CoveragePlan CoveragePlanner::Plan(const PolygonWithHoles& free_space, const Point& start) const {
    CoveragePlan plan;
    plan.region = Oriented(free_space);
    plan.free_area_m2 = Area(plan.region);
    plan.lower_bound_m = CoverageLowerBound(plan.free_area_m2, config_.pitch_m);
    if (plan.region.outer.size() < 3 || !(plan.free_area_m2 > 0.0)) return plan;

    // Small holes are driven round, not decomposed around.
    AbsorbedObstacles absorbed =
        AbsorbSmallObstacles(plan.region, config_.absorb_obstacle_diameter_per_pitch * config_.pitch_m,
                             config_.absorb_clearance_m);
    plan.decomposed_region = std::move(absorbed.region);
    plan.absorbed_hulls = std::move(absorbed.hulls);

    // 4.3: convex sectors.
    plan.decomposition = GreedyCutDecompose(plan.decomposed_region, config_.decomposition);
    const Decomposition& d = plan.decomposition;
    const int ns = static_cast<int>(d.sectors.size());
    if (ns == 0) return plan;

    // 4.5: sector order over the augmented metric closure.
    const SectorGraph graph = BuildSectorGraph(d);
    const Eigen::MatrixXd closure = AugmentedMetricClosure(d, graph);
    const Eigen::MatrixXd finite_closure = closure.unaryExpr([](double c) {
        return std::isfinite(c) ? c : 1e12;  // unreachable pairs: last resort only
    });
    const std::vector<int> firsts =
        FirstSectors(d, graph, start, StartSector(d, start), config_.first_sector_candidates);

    // 4.6: candidate sweeps per sector.
    std::vector<std::vector<SweepPattern>> patterns(static_cast<std::size_t>(ns));
    for (int s = 0; s < ns; ++s) {
        patterns[static_cast<std::size_t>(s)] =
            CandidateSweeps(d.ConvexSectorRing(static_cast<std::size_t>(s)), config_.pitch_m);
    }
    std::vector<Point> centroids(static_cast<std::size_t>(ns), Point::Zero());
    for (int s = 0; s < ns; ++s) {
        const Ring ring = d.SectorRing(static_cast<std::size_t>(s));
        for (const Point& p : ring) centroids[static_cast<std::size_t>(s)] += p;
        centroids[static_cast<std::size_t>(s)] /= static_cast<double>(ring.size());
    }
    auto vertex_point = [&](int v) { return d.vertices[static_cast<std::size_t>(v)]; };

    // Sector orders: the paper's (eq. 17 costs) and, as candidates, the same Hamiltonian path
    // problem with the centroid distance between adjacent sectors breaking eq. 17's ties
    // (every order through adjacent sectors costs 0 there, whatever the sweeps then need);
    // the order whose sweep-graph path (below) is shortest is kept.
    const int order_candidates = std::max(1, config_.order_candidates);
    std::vector<Eigen::MatrixXd> tie_broken(static_cast<std::size_t>(order_candidates));
    for (int candidate = 1; candidate < order_candidates; ++candidate) {
        constexpr double kWeights[] = {1.0, 0.3, 3.0};
        const double weight = kWeights[(candidate - 1) % 3];
        Eigen::MatrixXd& cost = tie_broken[static_cast<std::size_t>(candidate)];
        cost = finite_closure;
        for (int a = 0; a < ns; ++a) {
            for (int b = 0; b < ns; ++b) {
                if (a == b) continue;
                cost(a, b) += weight * (centroids[static_cast<std::size_t>(a)] -
                                        centroids[static_cast<std::size_t>(b)])
                                           .norm();
            }
        }
    }
    SweepGraphSolution best;
    for (const int first : firsts) {
        // The tie-broken orders from the robot's own sector only: from the others the paper's
        // order alone, which is where a sliver beside the robot pays (planning time x1.5, not x3).
        const int candidates = first == firsts.front() ? order_candidates : 1;
        for (int candidate = 0; candidate < candidates; ++candidate) {
            TspConfig tsp = config_.order;
            tsp.seed = config_.order.seed + static_cast<std::uint32_t>(candidate);
            const std::vector<int> order = SolveHamiltonianPath(
                candidate == 0 ? finite_closure : tie_broken[static_cast<std::size_t>(candidate)],
                first, candidate == 0 ? config_.order : tsp);
            const std::vector<int> via = first == firsts.front()
                                             ? std::vector<int>{}
                                             : graph.SharedVertices(d, firsts.front(), first);
            SweepGraphSolution solution = SolveSweepGraph(d, graph, patterns, order, start, via);
            if (solution.total_m < best.total_m) best = std::move(solution);
        }
    }
    plan.order = best.order;
    const auto& layers = best.layers;
    const std::size_t best_entry = best.best_entry;
    const SweepChoice best_last = best.best_last;

    // Back-track the chosen entry node per sector.
    std::vector<int> entry(static_cast<std::size_t>(ns), 0);
    entry.back() = static_cast<int>(best_entry);
    for (int i = ns - 1; i > 0; --i) {
        entry[static_cast<std::size_t>(i - 1)] =
            layers[static_cast<std::size_t>(i)]
                  [static_cast<std::size_t>(entry[static_cast<std::size_t>(i)])]
                      .from;
    }

    // Assemble the waypoints.
    Append(plan.waypoints, start);
    for (int i = 0; i < ns; ++i) {
        const int s = plan.order[static_cast<std::size_t>(i)];
        const Node& in = layers[static_cast<std::size_t>(i)]
                               [static_cast<std::size_t>(entry[static_cast<std::size_t>(i)])];
        SectorVisit visit;
        visit.sector = s;
        visit.entry_vertex = in.vertex;
        // Where the sector is entered: the last waypoint already, but for a first sector beside
        // the robot's, the vertex the robot crosses into it by.
        Append(plan.waypoints, in.point);
        std::size_t pattern = best_last.pattern;
        const Node* out = nullptr;
        if (i + 1 < ns) {
            out = &layers[static_cast<std::size_t>(i + 1)]
                         [static_cast<std::size_t>(entry[static_cast<std::size_t>(i + 1)])];
            pattern = out->pattern;
        }
        visit.sweep = patterns[static_cast<std::size_t>(s)][pattern];
        const std::size_t before = plan.waypoints.size();
        for (const Point& p : visit.sweep.waypoints) Append(plan.waypoints, p);
        // The sweep's first point may coincide with the last waypoint and be merged into it.
        visit.first_waypoint =
            plan.waypoints.size() - before == visit.sweep.waypoints.size() ? before : before - 1;
        visit.last_waypoint = plan.waypoints.empty() ? 0 : plan.waypoints.size() - 1;
        if (out != nullptr) {
            if (out->via_exit < 0) {
                visit.exit_vertex = out->vertex;
                Append(plan.waypoints, out->point);
            } else {
                visit.exit_vertex = out->via_exit;
                const std::vector<int> route =
                    ShortestRoute(graph, d.vertices, out->via_exit, out->vertex);
                if (route.empty()) {
                    Append(plan.waypoints, vertex_point(out->via_exit));
                    Append(plan.waypoints, out->point);
                }
                for (int v : route) Append(plan.waypoints, vertex_point(v));
            }
        }
        plan.visits.push_back(std::move(visit));
    }
    if (!plan.absorbed_hulls.empty()) {
        // Each visit's sweep spans [first, next transit start): carried through the detours.
        std::vector<std::size_t> marks;
        for (const SectorVisit& visit : plan.visits) {
            marks.push_back(visit.first_waypoint);
            marks.push_back(visit.last_waypoint + 1);
        }
        plan.waypoints = DetourAroundHulls(plan.waypoints, plan.absorbed_hulls, &marks);
        const std::size_t last_index = plan.waypoints.empty() ? 0 : plan.waypoints.size() - 1;
        for (std::size_t v = 0; v < plan.visits.size(); ++v) {
            SectorVisit& visit = plan.visits[v];
            visit.first_waypoint = std::min(marks[2 * v], last_index);
            visit.last_waypoint = std::clamp(marks[2 * v + 1], visit.first_waypoint + 1,
                                             last_index + 1) - 1;
        }
    }
    plan.length_m = PolylineLength(plan.waypoints);
    plan.ok = true;
    return plan;
}

}  // namespace forager::planning

#include "planning/coverage/coverage_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planning/coverage/coverage_check.hpp"
#include "planning/coverage/sector_graph.hpp"
#include "tests/unit/planning/planning_checks.hpp"

namespace forager::planning {
namespace {

Ring Square(double x0, double y0, double side) {
    return {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
}

// Segments a-b and c-d cross with every endpoint more than tol from the other's line (points
// on an edge up to rounding do not count).
bool ClearlyCross(const Point& a, const Point& b, const Point& c, const Point& d, double tol) {
    const double lab = (b - a).norm(), lcd = (d - c).norm();
    if (lab <= tol || lcd <= tol) return false;
    const double d1 = Cross(c, d, a) / lcd, d2 = Cross(c, d, b) / lcd;
    const double d3 = Cross(a, b, c) / lab, d4 = Cross(a, b, d) / lab;
    return ((d1 > tol && d2 < -tol) || (d1 < -tol && d2 > tol)) &&
           ((d3 > tol && d4 < -tol) || (d3 < -tol && d4 > tol));
}

// Every path segment stays in the free space: it crosses no ring edge and its midpoint (and
// quarter points) are not outside.
testing::AssertionResult CollisionFree(const PolygonWithHoles& region,
                                       const std::vector<Point>& path, std::size_t first = 1) {
    std::vector<const Ring*> rings{&region.outer};
    for (const Ring& h : region.holes) rings.push_back(&h);
    for (std::size_t i = first; i < path.size(); ++i) {
        const Point& a = path[i - 1];
        const Point& b = path[i];
        for (const Ring* ring : rings) {
            for (std::size_t k = 0; k < ring->size(); ++k) {
                if (ClearlyCross(a, b, (*ring)[k], (*ring)[(k + 1) % ring->size()], 1e-6)) {
                    return testing::AssertionFailure() << "segment " << i << " crosses a ring edge";
                }
            }
        }
        for (double t : {0.25, 0.5, 0.75}) {
            const Point p = a + t * (b - a);
            if (Locate(region, p, 1e-6) == Location::kOutside) {
                return testing::AssertionFailure()
                       << "segment " << i << " leaves the free space at (" << p.x() << "," << p.y()
                       << ")";
            }
        }
    }
    return testing::AssertionSuccess();
}

double CoverageOf(const CoveragePlan& plan, double pitch_m) {
    return CheckCoverage({plan.region}, plan.waypoints, 0.5 * pitch_m, pitch_m / 10.0)
        .covered_fraction;
}

// The paper's test field in spirit: a rectangle of about 11,000 m^2 with 4 obstacles.
PolygonWithHoles FieldWithFourObstacles() {
    return {{{0, 0}, {130, 0}, {130, 85}, {0, 85}},
            {Square(20, 20, 8),
             Square(80, 15, 12),
             {{40, 55}, {55, 50}, {60, 62}, {45, 68}},
             Square(100, 55, 6)}};
}

TEST(CoveragePlanner, RectangleWithFourObstaclesIsCoveredAndCollisionFree) {
    CoveragePlannerConfig config;
    config.pitch_m = 6.0;
    const CoveragePlanner planner(config);
    const PolygonWithHoles field = FieldWithFourObstacles();
    const CoveragePlan plan = planner.Plan(field, {5, 5});
    ASSERT_TRUE(plan.ok);
    EXPECT_TRUE(testing_support::IsConvexTiling(plan.decomposed_region, plan.decomposition));
    EXPECT_EQ(plan.order.size(), plan.decomposition.sectors.size());
    EXPECT_EQ(plan.visits.size(), plan.order.size());
    EXPECT_TRUE(plan.waypoints.front().isApprox(Point(5, 5)));
    EXPECT_GE(CoverageOf(plan, 6.0), 0.995);
    EXPECT_TRUE(CollisionFree(plan.region, plan.waypoints));
    EXPECT_GT(plan.length_m, plan.lower_bound_m);
    EXPECT_LT(plan.length_m, 1.6 * plan.lower_bound_m);
    EXPECT_NEAR(plan.length_m, PolylineLength(plan.waypoints), 1e-9);
}

TEST(CoveragePlanner, OrderIsAPermutationStartingInTheRobotsSector) {
    CoveragePlannerConfig config;
    config.first_sector_candidates = 1;  // the paper's rule: the path starts at v_0
    const CoveragePlanner planner(config);
    const PolygonWithHoles field = FieldWithFourObstacles();
    const Point start(120, 80);
    const CoveragePlan plan = planner.Plan(field, start);
    ASSERT_TRUE(plan.ok);
    std::vector<int> sorted = plan.order;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], static_cast<int>(i));
    const Ring first = plan.decomposition.SectorRing(static_cast<std::size_t>(plan.order[0]));
    EXPECT_NE(Locate(first, start, 1e-9), Location::kOutside);
    // Each visit's sweep is the slice of waypoints it says it is.
    for (const SectorVisit& v : plan.visits) {
        ASSERT_LE(v.last_waypoint, plan.waypoints.size() - 1);
        EXPECT_TRUE(plan.waypoints[v.last_waypoint].isApprox(v.sweep.End()));
        EXPECT_TRUE(plan.waypoints[v.first_waypoint].isApprox(v.sweep.Start()));
    }
}

TEST(CoveragePlanner, ConsecutiveSectorsAreJoinedThroughSharedVerticesOrRoutes) {
    const CoveragePlanner planner;
    const CoveragePlan plan = planner.Plan(FieldWithFourObstacles(), {5, 5});
    ASSERT_TRUE(plan.ok);
    const SectorGraph g = BuildSectorGraph(plan.decomposition);
    for (std::size_t i = 0; i + 1 < plan.visits.size(); ++i) {
        const SectorVisit& a = plan.visits[i];
        const SectorVisit& b = plan.visits[i + 1];
        ASSERT_GE(a.exit_vertex, 0);
        ASSERT_GE(b.entry_vertex, 0);
        const auto& sa = plan.decomposition.sectors[static_cast<std::size_t>(a.sector)];
        const auto& sb = plan.decomposition.sectors[static_cast<std::size_t>(b.sector)];
        EXPECT_NE(std::find(sa.begin(), sa.end(), a.exit_vertex), sa.end());
        EXPECT_NE(std::find(sb.begin(), sb.end(), b.entry_vertex), sb.end());
        if (g.Adjacent(a.sector, b.sector)) {
            EXPECT_EQ(a.exit_vertex, b.entry_vertex);
        }
    }
}

TEST(CoveragePlanner, ASliverBesideTheRobotIsSweptFirstWhenThatIsShorter) {
    // Given the `rectangle` world's field, whose west edge bends in by 1.5 m (one NCV, cut into
    // a sliver along that edge), and the robot at its south-west corner inside the big sector,
    // when orders may also start in the sectors nearest the robot, then the sliver is swept
    // first and the path is shorter than the paper's order from the robot's sector, which
    // leaves the sliver to the end and drives back across the field for it.
    const PolygonWithHoles field{{{0, 0}, {130, 0}, {130, 85}, {0, 85}, {1.5, 50}}, {}};
    CoveragePlannerConfig config;
    config.pitch_m = 6.0;
    CoveragePlannerConfig paper = config;
    paper.first_sector_candidates = 1;
    const Point start(3, 3);
    const CoveragePlan ours = CoveragePlanner(config).Plan(field, start);
    const CoveragePlan theirs = CoveragePlanner(paper).Plan(field, start);
    ASSERT_TRUE(ours.ok);
    ASSERT_TRUE(theirs.ok);
    ASSERT_EQ(ours.decomposition.sectors.size(), 2u);
    EXPECT_LT(ours.length_m, theirs.length_m - 20.0) << ours.length_m << " against " << theirs.length_m;
    EXPECT_GE(CoverageOf(ours, 6.0), 0.995);
    EXPECT_TRUE(CollisionFree(ours.region, ours.waypoints));
}

TEST(CoveragePlanner, RandomPolygonsAreCoveredAtSeveralPitches) {
    for (unsigned seed = 1; seed <= 12; ++seed) {
        const PolygonWithHoles p = testing_support::RandomPolygonWithHoles(seed, 5, 60.0);
        for (double pitch : {2.0, 5.0}) {
            SCOPED_TRACE(testing::Message() << "seed " << seed << " pitch " << pitch);
            CoveragePlannerConfig config;
            config.pitch_m = pitch;
            const CoveragePlan plan = CoveragePlanner(config).Plan(p, p.outer[0] * 0.5);
            ASSERT_TRUE(plan.ok);
            EXPECT_GE(CoverageOf(plan, pitch), 0.995);
            EXPECT_TRUE(CollisionFree(plan.region, plan.waypoints, 2));
        }
    }
}

TEST(CoveragePlanner, TieBrokenSectorOrdersNeverLengthenThePath) {
    // Given random fields, when more sector orders are tried, then the path planned is never
    // longer than with the paper's order alone (that order is always among the candidates),
    // and it still covers everything.
    double paper_total = 0.0, chosen_total = 0.0;
    for (unsigned seed = 1; seed <= 8; ++seed) {
        const PolygonWithHoles p = testing_support::RandomPolygonWithHoles(seed, 6, 60.0);
        CoveragePlannerConfig config;
        config.pitch_m = 3.0;
        config.order_candidates = 1;
        const CoveragePlan paper = CoveragePlanner(config).Plan(p, p.outer[0] * 0.5);
        config.order_candidates = 4;
        const CoveragePlan chosen = CoveragePlanner(config).Plan(p, p.outer[0] * 0.5);
        ASSERT_TRUE(paper.ok && chosen.ok);
        EXPECT_LE(chosen.length_m, paper.length_m + 1e-3) << "seed " << seed;
        EXPECT_GE(CoverageOf(chosen, 3.0), 0.995) << "seed " << seed;
        paper_total += paper.length_m;
        chosen_total += chosen.length_m;
    }
    std::printf("paper's order %.0f m, best of 4 orders %.0f m\n", paper_total, chosen_total);
}

TEST(CoveragePlanner, GridMapPlansTheRobotsRegionAndReportsTheRest) {
    // Two rooms with no passage: the robot is in the left one.
    OccupancyGrid grid;
    grid.resolution_m = 0.1;
    grid.free = cv::Mat::zeros(300, 700, CV_8UC1);
    grid.free(cv::Rect(10, 10, 380, 280)).setTo(255);
    grid.free(cv::Rect(420, 10, 270, 280)).setTo(255);
    cv::circle(grid.free, cv::Point(200, 150), 40, cv::Scalar(0), cv::FILLED);
    CoveragePlannerConfig config;
    config.pitch_m = 3.0;
    config.map.robot_radius_m = 0.4;
    const CoveragePlan plan = CoveragePlanner(config).Plan(grid, std::nullopt, {3.0, 3.0});
    ASSERT_TRUE(plan.ok);
    EXPECT_EQ(plan.free_space.size(), 2u);
    EXPECT_EQ(plan.region.holes.size(), 1u);
    // 0.4 m of dilation and half a cell of border tracing on every side.
    EXPECT_NEAR(plan.unreachable_area_m2, (27.0 - 0.9) * (28.0 - 0.9), 1.0);
    EXPECT_GE(CoverageOf(plan, 3.0), 0.995);
    EXPECT_TRUE(CollisionFree(plan.region, plan.waypoints));
}

TEST(CoveragePlanner, RealIndoorMapsAreCovered) {
    const std::filesystem::path maps = std::filesystem::path(FORAGER_DATA_DIR) / "maps";
    const auto willow = maps / "willow-2010-02-18-0.10.pgm";
    const auto freiburg = maps / "Freiburg79_scan.png";
    if (!std::filesystem::exists(willow) || !std::filesystem::exists(freiburg)) {
        GTEST_SKIP() << "real maps not found under " << maps;
    }
    for (const auto& [path, res] : {std::pair{willow, 0.1}, std::pair{freiburg, 0.05}}) {
        SCOPED_TRACE(path.string());
        const OccupancyGrid grid =
            GridFromMapServerImage(cv::imread(path.string(), cv::IMREAD_GRAYSCALE), res, {0, 0});
        CoveragePlannerConfig config;
        config.pitch_m = 1.0;
        config.map.robot_radius_m = 0.3;
        config.map.simplify_tolerance_m = 0.1;
        // The planner's envelope budget and RDP tolerance scale with the pitch.
        MapPolygonsConfig traced = config.map;
        traced.envelope_max_loss_m2 =
            config.envelope_loss_per_pitch2 * config.pitch_m * config.pitch_m;
        traced.simplify_tolerance_m =
            std::max(traced.simplify_tolerance_m, config.simplify_per_pitch * config.pitch_m);
        const auto regions = FreeSpacePolygons(grid, traced);
        ASSERT_FALSE(regions.empty());
        const CoveragePlan plan =
            CoveragePlanner(config).Plan(grid, std::nullopt, regions[0].outer[0]);
        ASSERT_TRUE(plan.ok);
        EXPECT_NEAR(Area(plan.region), Area(regions[0]), 1e-9);
        EXPECT_TRUE(testing_support::IsConvexTiling(plan.decomposed_region, plan.decomposition));
        EXPECT_TRUE(testing_support::SectorCountWithinBounds(plan.decomposition));
        EXPECT_GE(CoverageOf(plan, 1.0), 0.995);
        EXPECT_TRUE(CollisionFree(plan.region, plan.waypoints));
    }
}

TEST(CoveragePlanner, EmptyMapGivesNoPlan) {
    OccupancyGrid grid;
    grid.free = cv::Mat::zeros(50, 50, CV_8UC1);
    const CoveragePlan plan = CoveragePlanner().Plan(grid, std::nullopt, {0, 0});
    EXPECT_FALSE(plan.ok);
    EXPECT_TRUE(plan.waypoints.empty());
}

}  // namespace
}  // namespace forager::planning

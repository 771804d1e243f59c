#include "planning/coverage/small_obstacles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planning/coverage/coverage_check.hpp"
#include "planning/coverage/coverage_planner.hpp"

namespace forager::planning {
namespace {

Ring Square(double x0, double y0, double side) {
    return {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
}

double Length(const std::vector<Point>& path) {
    double m = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) m += (path[i] - path[i - 1]).norm();
    return m;
}

// No point of the path (sampled every 5 cm) lies strictly inside the ring.
bool StaysOutOf(const Ring& ring, const std::vector<Point>& path) {
    for (std::size_t i = 1; i < path.size(); ++i) {
        const int steps = std::max(1, static_cast<int>((path[i] - path[i - 1]).norm() / 0.05));
        for (int k = 0; k <= steps; ++k) {
            const Point p = path[i - 1] + (path[i] - path[i - 1]) * (double(k) / steps);
            if (Locate(ring, p, 1e-6) == Location::kInside) return false;
        }
    }
    return true;
}

TEST(SmallObstacles, HolesSmallAgainstThePitchAreAbsorbedAndLargeOnesKept) {
    PolygonWithHoles field;
    field.outer = Square(0, 0, 100);
    field.holes = {Square(20, 20, 2), Square(60, 60, 15), Square(80, 20, 3)};
    const AbsorbedObstacles a = AbsorbSmallObstacles(field, 6.0, 0.5);
    ASSERT_EQ(a.hulls.size(), 2u);
    ASSERT_EQ(a.region.holes.size(), 1u);
    EXPECT_NEAR(std::abs(SignedArea(a.region.holes[0])), 225.0, 1e-9);
    for (const Ring& hull : a.hulls) {
        EXPECT_GT(SignedArea(hull), 0.0) << "counter-clockwise";
        EXPECT_TRUE(IsConvex(hull));
    }
    EXPECT_EQ(AbsorbSmallObstacles(field, 0.0, 0.5).hulls.size(), 0u) << "0: off";
}

TEST(SmallObstacles, AHoleCloseToAnotherRingIsKept) {
    // An L-shaped rock whose hull takes in a small rock in its corner, and a rock 0.2 m from
    // the field's edge: walking round either hull would leave the free space. The small rock
    // in the corner keeps 1 m from the L, and is absorbed.
    PolygonWithHoles field;
    field.outer = Square(0, 0, 50);
    field.holes = {{{10, 10}, {14, 10}, {14, 11}, {11, 11}, {11, 14}, {10, 14}},
                   Square(12, 12, 1),
                   Square(0.2, 30, 1)};
    const AbsorbedObstacles a = AbsorbSmallObstacles(field, 10.0, 0.5);
    ASSERT_EQ(a.hulls.size(), 1u);
    EXPECT_NEAR(SignedArea(a.hulls[0]), 1.0, 1e-9);
    EXPECT_EQ(a.region.holes.size(), 2u);
    EXPECT_EQ(AbsorbSmallObstacles(field, 10.0, 1.5).hulls.size(), 0u)
        << "1.5 m clearance: the corner rock is kept too";
}

TEST(SmallObstacles, APathThroughAHullGoesTheShorterWayRound) {
    const Ring hull = Square(4, -1, 2);  // counter-clockwise, y in [-1, 1]
    const std::vector<Point> line{{0, 0.5}, {10, 0.5}};
    const std::vector<Point> out = DetourAroundHulls(line, {hull});
    EXPECT_TRUE(StaysOutOf(hull, out));
    EXPECT_EQ(out.front(), line.front());
    EXPECT_EQ(out.back(), line.back());
    // Round the top (0.5 m off the line) rather than the bottom (1.5 m).
    EXPECT_NEAR(Length(out), 10.0 + 2 * 0.5, 1e-9);
    for (const Point& p : out) EXPECT_GE(p.y(), 0.5 - 1e-9);
}

TEST(SmallObstacles, APathAlongAHullEdgeOrPastItIsUnchanged) {
    const Ring hull = Square(4, -1, 2);
    const std::vector<Point> along{{0, 1}, {10, 1}};
    EXPECT_EQ(DetourAroundHulls(along, {hull}), along);
    const std::vector<Point> past{{0, 3}, {10, 3}, {10, 6}};
    EXPECT_EQ(DetourAroundHulls(past, {hull}), past);
}

TEST(SmallObstacles, MarksFollowTheirPointsThroughADetour) {
    const Ring hull = Square(4, -1, 2);
    // Points 2 and 3 turn inside the hull; point 4 is outside again.
    const std::vector<Point> path{{0, 0}, {2, 0}, {5, 0}, {5, 0.5}, {8, 0.5}, {8, 4}};
    std::vector<std::size_t> marks{1, 2, 3, 4, 5, path.size()};
    const std::vector<Point> out = DetourAroundHulls(path, {hull}, &marks);
    EXPECT_TRUE(StaysOutOf(hull, out));
    EXPECT_EQ(out[marks[0]], path[1]);
    EXPECT_EQ(out[marks[3]], path[4]);
    EXPECT_EQ(out[marks[4]], path[5]);
    EXPECT_EQ(marks[5], out.size());
    // The dropped points map to where the detour rejoins the path: the hull's right edge.
    EXPECT_EQ(marks[1], marks[2]);
    EXPECT_NEAR(out[marks[1]].x(), 6.0, 1e-9);
    EXPECT_EQ(marks[1] + 1, marks[3]);
}

TEST(SmallObstacles, APathEndingInsideAHullEndsOnItsBoundary) {
    const Ring hull = Square(4, -1, 2);
    const std::vector<Point> path{{0, 0}, {5.5, 0}};
    const std::vector<Point> out = DetourAroundHulls(path, {hull});
    EXPECT_TRUE(StaysOutOf(hull, out));
    EXPECT_EQ(Locate(hull, out.back(), 1e-9), Location::kBoundary);
    // and one starting inside (the robot inside an inflated obstacle) keeps its way out.
    const std::vector<Point> from_inside{{5, 0}, {10, 0}};
    EXPECT_EQ(DetourAroundHulls(from_inside, {hull}), from_inside);
}

TEST(SmallObstacles, RocksInAFieldCostFewerSectorsAndAShorterPathThanDecomposingRoundThem) {
    // Given a 120 m x 80 m field with 25 rocks of 1-3 m (grown by the robot radius), when it is
    // planned at a 6 m pitch with and without absorbing them, then absorbing them gives fewer
    // sectors and a shorter path that still covers the free space and never enters a rock.
    PolygonWithHoles field;
    field.outer = {{0, 0}, {0, 80}, {120, 80}, {120, 0}};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(8, 112), y(8, 72), size(1, 3);
    while (field.holes.size() < 25) {
        const Point c(x(rng), y(rng));
        const double s = size(rng);
        bool apart = true;
        for (const Ring& h : field.holes) apart = apart && (h[0] - c).norm() > 8.0;
        if (!apart) continue;
        // An irregular hexagon, counter-clockwise.
        Ring rock;
        for (int k = 0; k < 6; ++k) {
            const double angle = k * M_PI / 3.0;
            const double r = 0.5 * s * (k % 2 == 0 ? 1.0 : 0.7);
            rock.push_back(c + r * Point(std::cos(angle), std::sin(angle)));
        }
        field.holes.push_back(rock);
    }
    CoveragePlannerConfig config;
    config.pitch_m = 6.0;
    CoveragePlannerConfig decomposed = config;
    decomposed.absorb_obstacle_diameter_per_pitch = 0.0;
    const CoveragePlan absorbed = CoveragePlanner(config).Plan(field, {1, 1});
    const CoveragePlan paper = CoveragePlanner(decomposed).Plan(field, {1, 1});
    ASSERT_TRUE(absorbed.ok);
    ASSERT_TRUE(paper.ok);
    EXPECT_EQ(absorbed.absorbed_hulls.size(), 25u);
    EXPECT_LT(absorbed.decomposition.sectors.size(), paper.decomposition.sectors.size() / 4);
    EXPECT_LT(absorbed.length_m, 0.9 * paper.length_m)
        << absorbed.length_m << " m against " << paper.length_m << " m";
    for (const Ring& rock : field.holes) EXPECT_TRUE(StaysOutOf(rock, absorbed.waypoints));
    const CoverageReport covered = CheckCoverage({field}, absorbed.waypoints, 3.0, 0.25);
    EXPECT_GE(covered.covered_fraction, 0.995);
    // Each visit's sweep indices still point into the detoured path, in order.
    for (std::size_t v = 0; v < absorbed.visits.size(); ++v) {
        EXPECT_LE(absorbed.visits[v].first_waypoint, absorbed.visits[v].last_waypoint);
        EXPECT_LT(absorbed.visits[v].last_waypoint, absorbed.waypoints.size());
        if (v > 0) {
            EXPECT_GE(absorbed.visits[v].first_waypoint, absorbed.visits[v - 1].last_waypoint);
        }
    }
}

}  // namespace
}  // namespace forager::planning

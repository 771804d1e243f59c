#include "planning/local/path_repair.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace forager::planning {
namespace {

// A 30 x 20 m field at 0.1 m, all drivable.
OccupancyGrid OpenField() {
    OccupancyGrid g;
    g.resolution_m = 0.1;
    g.free = cv::Mat(200, 300, CV_8UC1, cv::Scalar(255));
    return g;
}

void AddDisc(OccupancyGrid* g, const Point& centre_m, double radius_m) {
    const Point c = (centre_m - g->origin_m) / g->resolution_m;
    cv::circle(g->free, cv::Point(static_cast<int>(c.x()), static_cast<int>(c.y())),
               static_cast<int>(radius_m / g->resolution_m), cv::Scalar(0), cv::FILLED);
}

bool PathDrivable(const OccupancyGrid& g, const std::vector<Point>& path) {
    for (std::size_t i = 1; i < path.size(); ++i) {
        if (!SegmentDrivable(g, path[i - 1], path[i])) return false;
    }
    return true;
}

// Two sweep lanes joined by a turn: the shape of a coverage sweep.
std::vector<Point> TwoLanes() { return {{2, 5}, {28, 5}, {28, 9}, {2, 9}}; }

TEST(DetourObstacles, DrivablePathComesBackUnchanged) {
    const OccupancyGrid g = OpenField();
    PathRepairStats stats;
    const std::vector<Point> path = TwoLanes();
    const std::vector<Point> out = DetourObstacles(g, path, {}, &stats);
    ASSERT_EQ(out.size(), path.size());
    for (std::size_t i = 0; i < path.size(); ++i) EXPECT_TRUE(out[i].isApprox(path[i]));
    EXPECT_EQ(stats.detours, 0);
    EXPECT_EQ(stats.unrepaired, 0);
}

TEST(DetourObstacles, GoesAroundARockOnTheLaneAndKeepsTheRest) {
    // Given a rock (inflated to 1.5 m) on the first lane,
    OccupancyGrid g = OpenField();
    AddDisc(&g, {15, 5}, 1.5);
    PathRepairStats stats;
    // when the sweep is repaired,
    const std::vector<Point> out = DetourObstacles(g, TwoLanes(), {}, &stats);
    // then it is drivable everywhere, starts and ends where it did, still turns at the far
    // end and drives the second lane, and is longer only by the way round the rock.
    EXPECT_TRUE(PathDrivable(g, out));
    EXPECT_EQ(stats.detours, 1);
    EXPECT_TRUE(out.front().isApprox(Point(2, 5)));
    EXPECT_TRUE(out.back().isApprox(Point(2, 9)));
    const auto has = [&](const Point& p) {
        return std::any_of(out.begin(), out.end(), [&](const Point& q) { return q.isApprox(p); });
    };
    EXPECT_TRUE(has(Point(28, 5)));
    EXPECT_TRUE(has(Point(28, 9)));
    double length = 0.0;
    for (std::size_t i = 1; i < out.size(); ++i) length += (out[i] - out[i - 1]).norm();
    EXPECT_GT(length, 56.0);
    EXPECT_LT(length, 56.0 + 4.0);
}

TEST(DetourObstacles, RepairsEveryBlockedStretch) {
    OccupancyGrid g = OpenField();
    AddDisc(&g, {10, 5}, 1.0);
    AddDisc(&g, {20, 9}, 1.0);
    PathRepairStats stats;
    const std::vector<Point> out = DetourObstacles(g, TwoLanes(), {}, &stats);
    EXPECT_TRUE(PathDrivable(g, out));
    EXPECT_EQ(stats.detours, 2);
}

TEST(DetourObstacles, AWallWithNoGapIsKeptAndCounted) {
    // Given a wall right across the field, no route exists: the path is kept as it was (the
    // tracker and the stall watch handle it on the ground) and the stretch is counted.
    OccupancyGrid g = OpenField();
    cv::rectangle(g.free, cv::Rect(145, 0, 10, 200), cv::Scalar(0), cv::FILLED);
    PathRepairStats stats;
    const std::vector<Point> path{{2, 5}, {28, 5}};
    const std::vector<Point> out = DetourObstacles(g, path, {}, &stats);
    EXPECT_EQ(stats.detours, 0);
    EXPECT_EQ(stats.unrepaired, 1);
    EXPECT_TRUE(out.front().isApprox(path.front()));
    EXPECT_TRUE(out.back().isApprox(path.back()));
}

TEST(DetourObstacles, AnEndInsideAnObstacleIsSnappedOffIt) {
    // A sweep whose last point cuts into an inflated obstacle (a simplified border): the
    // repaired path ends on the nearest drivable cell instead.
    OccupancyGrid g = OpenField();
    AddDisc(&g, {28, 5}, 0.5);
    PathRepairStats stats;
    const std::vector<Point> out = DetourObstacles(g, {{2, 5}, {28, 5}}, {}, &stats);
    EXPECT_TRUE(PathDrivable(g, out));
    EXPECT_LT((out.back() - Point(28, 5)).norm(), 1.0);
}

}  // namespace
}  // namespace forager::planning

#include "planning/local/grid_astar.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace forager::planning {
namespace {

// A 30 x 20 m room at 0.1 m with a wall across it that has one gap at the top.
OccupancyGrid RoomWithWall() {
    OccupancyGrid g;
    g.resolution_m = 0.1;
    g.free = cv::Mat(200, 300, CV_8UC1, cv::Scalar(255));
    cv::rectangle(g.free, cv::Rect(145, 0, 10, 170), cv::Scalar(0), cv::FILLED);
    return g;
}

double Length(const std::vector<Point>& p) {
    double l = 0.0;
    for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
    return l;
}

TEST(GridAStar, StraightLineWhenVisible) {
    const OccupancyGrid g = RoomWithWall();
    const auto path = GridAStar(g, {2, 2}, {12, 8});
    ASSERT_TRUE(path.has_value());
    ASSERT_EQ(path->size(), 2u);
    EXPECT_TRUE(path->front().isApprox(Point(2, 2)));
    EXPECT_TRUE(path->back().isApprox(Point(12, 8)));
}

TEST(GridAStar, GoesAroundTheWallThroughTheGap) {
    const OccupancyGrid g = RoomWithWall();
    const auto path = GridAStar(g, {5, 5}, {25, 5});
    ASSERT_TRUE(path.has_value());
    for (std::size_t i = 1; i < path->size(); ++i) {
        EXPECT_TRUE(SegmentDrivable(g, (*path)[i - 1], (*path)[i])) << "segment " << i;
    }
    // Up to the gap (y > 17 m) and back down: at least 2 * sqrt(10^2 + 12^2) m.
    EXPECT_GT(Length(*path), 2.0 * std::hypot(10.0, 12.0) - 0.5);
    EXPECT_LT(Length(*path), 2.0 * std::hypot(10.0, 12.5) + 1.0);
    const bool through_gap = std::any_of(path->begin(), path->end(), [](const Point& p) {
        return p.y() > 16.9 && p.x() > 14.0 && p.x() < 16.0;
    });
    EXPECT_TRUE(through_gap);
}

TEST(GridAStar, BlockedEndsSnapAndDisconnectedGivesNothing) {
    OccupancyGrid g = RoomWithWall();
    const auto snapped = GridAStar(g, {14.8, 5}, {2, 5});  // starts inside the wall
    ASSERT_TRUE(snapped.has_value());
    EXPECT_GT(std::abs(snapped->front().x() - 15.0), 0.4);
    cv::rectangle(g.free, cv::Rect(145, 170, 10, 30), cv::Scalar(0), cv::FILLED);  // close the gap
    EXPECT_FALSE(GridAStar(g, {5, 5}, {25, 5}).has_value());
}

// A 300 m field at 0.5 m crossed by walls with their gaps at alternating ends: the route
// winds through all of them, thousands of cells long.
OccupancyGrid Serpentine() {
    OccupancyGrid g;
    g.resolution_m = 0.5;
    g.free = cv::Mat(600, 600, CV_8UC1, cv::Scalar(255));
    for (int k = 1; k < 10; ++k) {
        const int col = 60 * k;
        const int gap_row = k % 2 == 0 ? 0 : 560;
        cv::rectangle(g.free, cv::Rect(col, 0, 4, 600), cv::Scalar(0), cv::FILLED);
        cv::rectangle(g.free, cv::Rect(col, gap_row, 4, 40), cv::Scalar(255), cv::FILLED);
    }
    return g;
}

TEST(GridAStar, FindsARouteThousandsOfCellsLong) {
    // Costs of this size lose precision in float: a search that compared them against double
    // keys threw away live entries and found no route.
    const OccupancyGrid g = Serpentine();
    const auto path = GridAStar(g, {10, 150}, {290, 150});
    ASSERT_TRUE(path.has_value());
    for (std::size_t i = 1; i < path->size(); ++i) {
        EXPECT_TRUE(SegmentDrivable(g, (*path)[i - 1], (*path)[i])) << "segment " << i;
    }
    // 130 m up to the first gap, eight legs of at least 260 m from one end's gap to the other's
    // (60 m apart sideways), 130 m down to the goal.
    EXPECT_GT(Length(*path), 130.0 + 8 * 260.0 + 130.0 - 10.0);
    EXPECT_LT(Length(*path), 140.0 + 8 * std::hypot(280.0, 60.0) + 140.0);
}

TEST(GridAStar, LeavesTheSearchWindowWhenTheRouteMust) {
    // A 100 m wall between the ends with its gap 45 m off the straight line, beyond the window
    // the search starts in.
    OccupancyGrid g;
    g.resolution_m = 0.5;
    g.free = cv::Mat(200, 200, CV_8UC1, cv::Scalar(255));
    cv::rectangle(g.free, cv::Rect(98, 0, 4, 190), cv::Scalar(0), cv::FILLED);
    GridAStarConfig config;
    config.window_margin_m = 10.0;
    const auto path = GridAStar(g, {40, 50}, {60, 50}, config);
    ASSERT_TRUE(path.has_value());
    EXPECT_TRUE(std::any_of(path->begin(), path->end(),
                            [](const Point& p) { return p.y() > 94.5; }));
    config.window_margin_m = 0.0;  // the whole grid at once: the same route
    const auto whole = GridAStar(g, {40, 50}, {60, 50}, config);
    ASSERT_TRUE(whole.has_value());
    EXPECT_NEAR(Length(*path), Length(*whole), 1.0);
}

TEST(GridAStar, AGoalSealedInAPocketGivesNothingEitherWay) {
    OccupancyGrid g;
    g.resolution_m = 0.5;
    g.free = cv::Mat(600, 600, CV_8UC1, cv::Scalar(255));
    cv::circle(g.free, cv::Point(500, 500), 12, cv::Scalar(0), 2);  // a ring round the goal
    EXPECT_FALSE(GridAStar(g, {10, 10}, {250, 250}).has_value());
    EXPECT_FALSE(GridAStar(g, {250, 250}, {10, 10}).has_value());
    EXPECT_TRUE(GridAStar(g, {10, 10}, {200, 200}).has_value());
}

TEST(GridAStar, NearestDrivableSnapsWithinTheRadiusOnly) {
    const OccupancyGrid g = RoomWithWall();
    const auto free_cell = NearestDrivable(g, {5.03, 5.07}, 1.0);
    ASSERT_TRUE(free_cell.has_value());
    EXPECT_NEAR(free_cell->x(), 5.05, 1e-9);
    const auto snapped = NearestDrivable(g, {15.0, 5.0}, 1.0);  // in the 1 m wall
    ASSERT_TRUE(snapped.has_value());
    EXPECT_NEAR(std::abs(snapped->x() - 15.0), 0.55, 1e-9);
    EXPECT_FALSE(NearestDrivable(g, {15.0, 5.0}, 0.3).has_value());
}

}  // namespace
}  // namespace forager::planning

#include "planning/polygons/map_polygons.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "planning/local/grid_astar.hpp"

namespace forager::planning {
namespace {

constexpr double kRes = 0.1;  // m per cell

// A 30 m x 20 m room: free inside a one-cell wall ring.
OccupancyGrid Room() {
    OccupancyGrid grid;
    grid.resolution_m = kRes;
    grid.origin_m = {-5.0, 2.0};
    grid.free = cv::Mat(200, 300, CV_8UC1, cv::Scalar(255));
    cv::rectangle(grid.free, cv::Rect(0, 0, 300, 200), cv::Scalar(0), 1);
    return grid;
}

// Cell-space rectangle (columns x0..x1, rows y0..y1 inclusive) marked as obstacle.
void Block(OccupancyGrid& grid, int x0, int y0, int x1, int y1) {
    cv::rectangle(grid.free, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(0), cv::FILLED);
}

testing::AssertionResult AllValidAndOriented(const std::vector<PolygonWithHoles>& polygons) {
    for (std::size_t i = 0; i < polygons.size(); ++i) {
        const PolygonWithHoles& p = polygons[i];
        if (!IsValid(p)) return testing::AssertionFailure() << "polygon " << i << " is not valid";
        if (!IsClockwise(p.outer)) {
            return testing::AssertionFailure() << "polygon " << i << " boundary is not clockwise";
        }
        for (std::size_t h = 0; h < p.holes.size(); ++h) {
            if (IsClockwise(p.holes[h])) {
                return testing::AssertionFailure()
                       << "polygon " << i << " hole " << h << " is not counter-clockwise";
            }
        }
    }
    return testing::AssertionSuccess();
}

MapPolygonsConfig Config(double radius_m) {
    MapPolygonsConfig config;
    config.robot_radius_m = radius_m;
    config.simplify_tolerance_m = 0.2;
    return config;
}

TEST(MapPolygons, EmptyRoomGivesOneRectangleShrunkByTheRobotRadius) {
    // Given a 30 x 20 m room (the wall cells take 0.1 m on each side)
    const OccupancyGrid grid = Room();
    // When traced for a robot of radius 0.5 m
    const auto polygons = FreeSpacePolygons(grid, Config(0.5));
    // Then there is one clockwise polygon with no holes, about 28.8 x 18.8 m (cell-centre
    // borders lose another half cell per side)
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_TRUE(polygons[0].holes.empty());
    EXPECT_EQ(polygons[0].outer.size(), 4u);
    EXPECT_NEAR(Area(polygons[0]), 28.7 * 18.7, 6.0);
    const Box box = BoundingBox(polygons[0].outer);
    EXPECT_NEAR(box.min.x(), -5.0 + 0.1 + 0.5 + 0.05, 0.11);
    EXPECT_NEAR(box.min.y(), 2.0 + 0.1 + 0.5 + 0.05, 0.11);
}

TEST(MapPolygons, ObstacleBecomesACounterClockwiseHoleGrownByTheRadius) {
    OccupancyGrid grid = Room();
    Block(grid, 100, 80, 139, 119);  // 4 x 4 m block
    const auto polygons = FreeSpacePolygons(grid, Config(0.5));
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    ASSERT_EQ(polygons[0].holes.size(), 1u);
    // A 4 m square grown by 0.5 m with rounded corners: 16 + 4 * 4 * 0.5 + pi 0.25 = 24.8 m^2,
    // plus the half cell the hole border sits out in the free cells.
    const double hole_area = std::abs(SignedArea(polygons[0].holes[0]));
    EXPECT_NEAR(hole_area, 24.8 + 0.05 * 20.0, 1.5);
    // The hole's centre is where the block is.
    const Box box = BoundingBox(polygons[0].holes[0]);
    const Point centre = 0.5 * (box.min + box.max);
    EXPECT_NEAR(centre.x(), -5.0 + 12.0, 0.15);
    EXPECT_NEAR(centre.y(), 2.0 + 10.0, 0.15);
}

TEST(MapPolygons, TouchingObstaclesMergeIntoOneHole) {
    OccupancyGrid grid = Room();
    Block(grid, 60, 60, 99, 99);
    Block(grid, 100, 100, 139, 139);  // touches the first only at a corner
    Block(grid, 180, 60, 199, 99);
    Block(grid, 203, 60, 222, 99);  // 0.2 m gap: closed by the dilation
    const auto polygons = FreeSpacePolygons(grid, Config(0.5));
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_EQ(polygons[0].holes.size(), 2u);
}

TEST(MapPolygons, ObstacleOnTheBoundaryIndentsTheOuterRing) {
    OccupancyGrid grid = Room();
    Block(grid, 140, 0, 159, 49);  // a 2 x 5 m bay from the bottom wall
    const auto polygons = FreeSpacePolygons(grid, Config(0.5));
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_TRUE(polygons[0].holes.empty());
    EXPECT_GT(polygons[0].outer.size(), 6u);
    EXPECT_FALSE(Contains(polygons[0], {-5.0 + 15.0, 2.0 + 3.0}));
    EXPECT_TRUE(Contains(polygons[0], {-5.0 + 15.0, 2.0 + 6.0}));
}

TEST(MapPolygons, TinySpecksAndFreeCrumbsAreIgnored) {
    OccupancyGrid grid = Room();
    // Single-cell obstacle noise all over the room.
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> col(5, 294), row(5, 194);
    for (int k = 0; k < 200; ++k) grid.free.at<std::uint8_t>(row(rng), col(rng)) = 0;
    // A free crumb outside the room's wall (beyond the map's drivable region) is too small.
    OccupancyGrid big;
    big.resolution_m = kRes;
    big.origin_m = grid.origin_m;
    big.free = cv::Mat::zeros(220, 320, CV_8UC1);
    grid.free.copyTo(big.free(cv::Rect(0, 0, 300, 200)));
    big.free(cv::Rect(305, 205, 10, 10)).setTo(255);  // 1 m^2 crumb
    const auto polygons = FreeSpacePolygons(big, Config(0.3));
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_TRUE(polygons[0].holes.empty());
}

TEST(MapPolygons, OneCellSliverIsOpenedAway) {
    // Given two rooms joined by a one-cell-wide corridor, and a point robot
    OccupancyGrid grid;
    grid.resolution_m = kRes;
    grid.free = cv::Mat::zeros(100, 250, CV_8UC1);
    grid.free(cv::Rect(5, 5, 100, 90)).setTo(255);
    grid.free(cv::Rect(145, 5, 100, 90)).setTo(255);
    grid.free(cv::Rect(105, 50, 40, 1)).setTo(255);
    // When traced
    const auto polygons = FreeSpacePolygons(grid, Config(0.0));
    // Then the sliver is gone: two separate simple regions
    ASSERT_EQ(polygons.size(), 2u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_EQ(polygons[0].outer.size(), 4u);
}

TEST(MapPolygons, DiagonalPinchesDoNotMakeSelfTouchingRings) {
    // Obstacles that meet only at a corner leave free cells joined only diagonally.
    OccupancyGrid grid = Room();
    for (int k = 0; k < 10; ++k) {
        Block(grid, 40 + 10 * k, 40 + 10 * k, 49 + 10 * k, 49 + 10 * k);
        Block(grid, 50 + 10 * k, 30 + 10 * k, 59 + 10 * k, 39 + 10 * k);
    }
    const auto polygons = FreeSpacePolygons(grid, Config(0.0));
    ASSERT_GE(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
}

TEST(MapPolygons, GoverningBoundaryIsIntersectedIn) {
    const OccupancyGrid grid = Room();
    // A triangle boundary inside the room, 20 m base and 15 m height: 150 m^2.
    const Ring boundary{{-3.0, 3.0}, {17.0, 3.0}, {7.0, 18.0}};
    const auto polygons = FreeSpacePolygons(grid, Config(0.5), boundary);
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    // Shrunk by 0.5 m on all sides: the inradius shrinks from r to r - 0.5.
    const double perimeter = 20.0 + 2.0 * std::hypot(10.0, 15.0);
    const double inradius = 2.0 * 150.0 / perimeter;
    const double scale = (inradius - 0.55) / inradius;
    EXPECT_NEAR(Area(polygons[0]), 150.0 * scale * scale, 3.0);
    EXPECT_LE(polygons[0].outer.size(), 5u);
}

TEST(MapPolygons, SimplifiedBordersStayWithinTheToleranceOfTheRaster) {
    // A disc obstacle of radius 3 m: the RDP polygon has few vertices and every vertex lies on
    // the traced border (distance from the disc centre ~ 3.5 m grown).
    OccupancyGrid grid = Room();
    cv::circle(grid.free, cv::Point(150, 100), 30, cv::Scalar(0), cv::FILLED);
    const auto polygons = FreeSpacePolygons(grid, Config(0.5));
    ASSERT_EQ(polygons.size(), 1u);
    ASSERT_EQ(polygons[0].holes.size(), 1u);
    const Ring& hole = polygons[0].holes[0];
    EXPECT_LT(hole.size(), 40u);
    EXPECT_GT(hole.size(), 8u);
    const Point centre = grid.CellCentre(100, 150);
    for (const Point& v : hole) EXPECT_NEAR((v - centre).norm(), 3.55, 0.25);
    // Every edge midpoint is within the RDP tolerance (plus a cell) of the circle.
    for (std::size_t i = 0; i < hole.size(); ++i) {
        const Point mid = 0.5 * (hole[i] + hole[(i + 1) % hole.size()]);
        EXPECT_NEAR((mid - centre).norm(), 3.55, 0.2 + 0.15);
    }
}

TEST(MapPolygons, RandomClutterAlwaysGivesValidPolygons) {
    for (unsigned seed = 1; seed <= 12; ++seed) {
        SCOPED_TRACE(testing::Message() << "seed " << seed);
        OccupancyGrid grid = Room();
        std::mt19937 rng(seed);
        std::uniform_int_distribution<int> col(0, 299), row(0, 199), size(1, 25);
        for (int k = 0; k < 40; ++k) {
            const int x = col(rng), y = row(rng);
            if (k % 3 == 0) {
                cv::circle(grid.free, cv::Point(x, y), size(rng), cv::Scalar(0), cv::FILLED);
            } else {
                Block(grid, x, y, x + size(rng), y + size(rng) / 3);
            }
        }
        const double radius = (seed % 3) * 0.2;
        const auto polygons = FreeSpacePolygons(grid, Config(radius));
        ASSERT_FALSE(polygons.empty());
        EXPECT_TRUE(AllValidAndOriented(polygons));
        double area = 0.0;
        for (const auto& p : polygons) area += Area(p);
        const double free_m2 = cv::countNonZero(grid.free) * kRes * kRes;
        EXPECT_LT(area, free_m2);
        EXPECT_GT(area, 0.5 * free_m2);
    }
}

TEST(MapPolygons, MapServerImageIsFlippedAndThresholded) {
    // Image row 0 is the top of the map: a dark cell at the image's top-left corner is the
    // grid's highest row.
    cv::Mat image(10, 20, CV_8UC1, cv::Scalar(254));
    image.at<std::uint8_t>(0, 0) = 0;    // occupied
    image.at<std::uint8_t>(0, 1) = 205;  // unknown
    const OccupancyGrid grid = GridFromMapServerImage(image, 0.5, {1.0, 2.0});
    EXPECT_EQ(grid.free.at<std::uint8_t>(9, 0), 0);
    EXPECT_EQ(grid.free.at<std::uint8_t>(9, 1), 0);
    EXPECT_NE(grid.free.at<std::uint8_t>(0, 0), 0);
    EXPECT_EQ(cv::countNonZero(grid.free), 198);
    EXPECT_TRUE(grid.CellCentre(9, 0).isApprox(Point(1.25, 6.75)));
}

TEST(MapPolygons, PolygonMapRasterisesAndTracesBack) {
    PolygonWithHoles field{{{0, 0}, {100, 0}, {120, 60}, {10, 80}},
                           {{{40, 30}, {50, 30}, {50, 40}, {40, 40}}}};
    const double area = Area(field);
    const auto polygons = FreeSpacePolygons(field, 0.25, Config(0.0));
    ASSERT_EQ(polygons.size(), 1u);
    EXPECT_TRUE(AllValidAndOriented(polygons));
    EXPECT_EQ(polygons[0].holes.size(), 1u);
    EXPECT_NEAR(Area(polygons[0]), area, 0.01 * area);
    EXPECT_LE(polygons[0].outer.size(), 6u);
}

TEST(MapPolygons, RealMapsTraceIntoValidPolygons) {
    const std::filesystem::path maps = std::filesystem::path(FORAGER_DATA_DIR) / "maps";
    const auto willow = maps / "willow-2010-02-18-0.10.pgm";
    const auto freiburg = maps / "Freiburg79_scan.png";
    if (!std::filesystem::exists(willow) || !std::filesystem::exists(freiburg)) {
        GTEST_SKIP() << "real maps not found under " << maps;
    }
    for (const auto& [path, res] : {std::pair{willow, 0.1}, std::pair{freiburg, 0.05}}) {
        SCOPED_TRACE(path.string());
        const cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
        ASSERT_FALSE(image.empty());
        const OccupancyGrid grid = GridFromMapServerImage(image, res, {0.0, 0.0});
        MapPolygonsConfig config;
        config.robot_radius_m = 0.3;
        config.simplify_tolerance_m = 0.1;
        const auto polygons = FreeSpacePolygons(grid, config);
        ASSERT_FALSE(polygons.empty());
        EXPECT_TRUE(AllValidAndOriented(polygons));
        EXPECT_GT(Area(polygons[0]), 100.0);
    }
}

TEST(MapPolygons, DrivenTrailOpensTheCellsCrossedExceptAcrossAJump) {
    OccupancyGrid cspace;
    cspace.resolution_m = 0.5;
    cspace.free = cv::Mat::zeros(40, 40, CV_8UC1);  // all blocked
    const auto open_at = [&](double x, double y) {
        return cspace.free.at<std::uint8_t>(static_cast<int>(y / 0.5), static_cast<int>(x / 0.5)) !=
               0;
    };
    // 1 m steps, then a 6 m jump (the map moved under the trail), then one more step
    OpenDrivenTrail({{1, 1}, {2, 1}, {3, 2}, {9, 8}, {10, 8}}, 3.0, &cspace);
    EXPECT_TRUE(open_at(1.2, 1.2));
    EXPECT_TRUE(open_at(2.6, 1.6));
    EXPECT_TRUE(open_at(9.6, 8.2));
    EXPECT_FALSE(open_at(6.0, 5.0));  // on the jump
    // 4-connected, so a grid search can follow it
    const auto route = GridAStar(cspace, {1.2, 1.2}, {3.2, 2.2});
    EXPECT_TRUE(route.has_value());
    // A trail off the grid is clipped, not written out of bounds
    OpenDrivenTrail({{-5, 15.2}, {30, 15.2}}, 100.0, &cspace);
    EXPECT_TRUE(open_at(0.1, 15.2));
    EXPECT_TRUE(open_at(19.9, 15.2));
}

}  // namespace
}  // namespace forager::planning

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <opencv2/imgproc.hpp>

#include "planning/coverage/coverage_check.hpp"
#include "planning/replanning/coverage_replanner.hpp"

namespace forager::planning {
namespace {

constexpr double kPitch = 4.0;

// A 60 x 40 m field at 0.1 m with two shrubs; `hedge` adds the hedge that was occluded at the
// start (the paper's Figure 24(b)).
OccupancyGrid Field(bool hedge, const Point& origin = {0.0, 0.0}) {
    OccupancyGrid g;
    g.resolution_m = 0.1;
    g.origin_m = origin;
    g.free = cv::Mat::zeros(400, 600, CV_8UC1);
    g.free(cv::Rect(5, 5, 590, 390)).setTo(255);
    cv::circle(g.free, cv::Point(150, 120), 15, cv::Scalar(0), cv::FILLED);
    cv::circle(g.free, cv::Point(420, 280), 20, cv::Scalar(0), cv::FILLED);
    if (hedge) cv::rectangle(g.free, cv::Rect(380, 60, 120, 15), cv::Scalar(0), cv::FILLED);
    return g;
}

ReplannerConfig Config() {
    ReplannerConfig c;
    c.planner.pitch_m = kPitch;
    c.planner.map.robot_radius_m = 0.4;
    return c;
}

// Covered fraction of the map's free configuration space by the swept paths plus the rest of
// the plan.
double CoverageAfter(const CoverageReplanner& r, const OccupancyGrid& map) {
    const ReplannerConfig config = Config();
    const OccupancyGrid cspace = ConfigurationSpace(map, config.planner.map);
    CoverageReport report = CheckCoverage(cspace, r.RemainingWaypoints(), 0.5 * kPitch);
    // Add the swept paths by checking them against the cells still uncovered.
    OccupancyGrid rest = cspace;
    rest.free = report.cells == 1;
    double covered = report.covered_area_m2;
    for (const auto& path : r.swept_paths()) {
        const CoverageReport more = CheckCoverage(rest, path, 0.5 * kPitch);
        covered += more.covered_area_m2;
        rest.free = more.cells == 1;
    }
    return covered / report.free_area_m2;
}

// True when no sampled point of a sweep segment lies inside a visited sector by more than
// `margin_m` (sweeps may touch a visited sector's edge, never run through it).
testing::AssertionResult NoSweepThrough(const CoverageReplanner& r,
                                        const std::vector<Ring>& visited, std::size_t first,
                                        double margin_m) {
    for (std::size_t s = first; s < r.plan().size(); ++s) {
        const auto& sweep = r.plan()[s].sweep;
        for (std::size_t i = 1; i < sweep.size(); ++i) {
            for (double t = 0.05; t < 1.0; t += 0.1) {
                const Point p = sweep[i - 1] + t * (sweep[i] - sweep[i - 1]);
                for (std::size_t v = 0; v < visited.size(); ++v) {
                    const Ring& ring = visited[v];
                    if (Locate(ring, p, 0.0) != Location::kInside) continue;
                    double edge = 1e300;
                    for (std::size_t k = 0; k < ring.size(); ++k) {
                        edge = std::min(edge,
                                        DistanceToSegment(p, ring[k], ring[(k + 1) % ring.size()]));
                    }
                    if (edge > margin_m) {
                        return testing::AssertionFailure()
                               << "sector " << s << " sweeps through visited sector " << v
                               << " at (" << p.x() << "," << p.y() << "), " << edge << " m inside";
                    }
                }
            }
        }
    }
    return testing::AssertionSuccess();
}

TEST(Replanner, FirstPlanCoversTheField) {
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    ASSERT_FALSE(r.Done());
    EXPECT_GT(r.plan().size(), 1u);
    EXPECT_GE(CoverageAfter(r, Field(false)), 0.995);
}

TEST(Replanner, NewObstacleKeepsTheSectorInProgressAndNeverResweepsVisitedSectors) {
    // Given a plan of which three sectors are swept and the fourth is in progress
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    for (int k = 0; k < 3; ++k) r.CompleteCurrentSector();
    const PlannedSector in_progress = r.plan()[r.current()];
    // When the hedge comes into view and the map is updated
    const OccupancyGrid updated = Field(true);
    r.Update(updated, std::nullopt, in_progress.sweep.front());
    // Then the sector in progress is unchanged and comes first
    ASSERT_FALSE(r.Done());
    EXPECT_EQ(r.plan()[0].sweep, in_progress.sweep);
    EXPECT_EQ(r.visited().size(), 3u);
    // and no later sweep runs through a swept sector
    EXPECT_TRUE(NoSweepThrough(r, r.visited(), 1, 0.3));
    // and the hedge is avoided
    const OccupancyGrid cspace = ConfigurationSpace(updated, Config().planner.map);
    for (std::size_t s = 1; s < r.plan().size(); ++s) {
        for (const Point& p : r.plan()[s].sweep) {
            const Point q = (p - cspace.origin_m) / cspace.resolution_m;
            const int row = std::clamp(static_cast<int>(q.y()), 0, cspace.free.rows - 1);
            const int col = std::clamp(static_cast<int>(q.x()), 0, cspace.free.cols - 1);
            EXPECT_NE(cspace.free.at<std::uint8_t>(row, col), 0) << "waypoint in an obstacle";
        }
    }
    // and what was swept plus what is planned still covers the new map
    EXPECT_GE(CoverageAfter(r, updated), 0.995);
}

TEST(Replanner, AnAbandonedSectorIsPlannedAgainRoundTheBlockFromTheRobot) {
    // Given a plan of which two sectors are swept and the third is in progress
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    for (int k = 0; k < 2; ++k) r.CompleteCurrentSector();
    const PlannedSector in_progress = r.plan()[r.current()];
    ASSERT_GE(in_progress.sweep.size(), 4u);
    // When the robot stalls halfway along its sweep, a block is marked ahead of it across the
    // sweep, and the sector is abandoned
    const std::size_t half = in_progress.sweep.size() / 2;
    const Point stall = in_progress.sweep[half];
    const Point ahead = stall + 1.5 * (in_progress.sweep[half + 1] - stall).normalized();
    OccupancyGrid blocked = Field(false);
    const Point cell = (ahead - blocked.origin_m) / blocked.resolution_m;
    cv::circle(blocked.free, cv::Point(static_cast<int>(cell.x()), static_cast<int>(cell.y())), 12,
               cv::Scalar(0), cv::FILLED);
    r.AbandonCurrentSector();
    EXPECT_TRUE(r.Done());  // until the next update
    r.Update(blocked, std::nullopt, stall);
    // Then nothing of the old sector is kept: the new plan starts where the robot is
    ASSERT_FALSE(r.Done());
    EXPECT_NE(r.plan()[0].sweep, in_progress.sweep);
    const Point first = r.plan()[0].transit.empty() ? r.plan()[0].sweep.front()
                                                    : r.plan()[0].transit.front();
    EXPECT_LT((first - stall).norm(), 2.5);
    EXPECT_EQ(r.stats().abandoned_sectors, 1);
    // it is not counted as swept, and no sweep runs through the swept two
    EXPECT_EQ(r.visited().size(), 2u);
    EXPECT_TRUE(NoSweepThrough(r, r.visited(), 0, 0.3));
    // and the swept sectors and the new plan still cover the field round the block
    EXPECT_GE(CoverageAfter(r, blocked), 0.99);
}

TEST(Replanner, ReplanningRepeatedlyUntilDoneCoversEverything) {
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    int steps = 0;
    while (!r.Done() && steps < 500) {
        r.CompleteCurrentSector();
        // A map update after every second sector; the hedge appears after the fifth.
        if (++steps % 2 == 0) r.Update(Field(steps >= 5), std::nullopt, {0, 0});
    }
    EXPECT_TRUE(r.Done());
    EXPECT_GE(CoverageAfter(r, Field(true)), 0.995);
    EXPECT_GT(r.stats().replans, 2);
    EXPECT_EQ(r.stats().memory_resets, 0);
}

// Replanning after every sector, from where the sweep ended, as the rover does while the map
// keeps changing: the plan runs out, and a swept place is not planned again. The memory once
// blocked out only each swept sector shrunk by 0.1 m; at the rover's 0.5 m cells that erosion
// is a whole cell, a sector one or two cells wide left nothing behind, and it was planned and
// swept again without end (tests/integration/planning/replanning has that case on the nsrrc
// map). Here: 30 fields of rocks and hedges at 0.5 m cells, at the rover's pitch.
TEST(Replanner, ReplanningAfterEverySectorRunsOutAndNeverPlansASweptPlaceAgain) {
    for (unsigned seed = 1; seed <= 30; ++seed) {
        std::mt19937 rng(seed);
        OccupancyGrid map;
        map.resolution_m = 0.5;
        map.free = cv::Mat::zeros(60, 60, CV_8UC1);
        map.free(cv::Rect(2, 2, 56, 56)).setTo(255);
        for (int k = 0; k < 8; ++k) {
            const cv::Point c(4 + static_cast<int>(rng() % 52), 4 + static_cast<int>(rng() % 52));
            cv::circle(map.free, c, static_cast<int>(rng() % 3), cv::Scalar(0), cv::FILLED);
        }
        for (int k = 0; k < 2; ++k) {
            const cv::Rect hedge(4 + static_cast<int>(rng() % 40), 4 + static_cast<int>(rng() % 40),
                                 1 + static_cast<int>(rng() % 12), 1 + static_cast<int>(rng() % 3));
            cv::rectangle(map.free, hedge, cv::Scalar(0), cv::FILLED);
        }
        ReplannerConfig config = Config();
        config.planner.pitch_m = 5.92;
        config.planner.map.robot_radius_m = 0.6;
        CoverageReplanner r(config);
        Point at(3.0, 3.0);
        r.Update(map, std::nullopt, at);
        const std::size_t first_plan = r.plan().size();
        std::vector<Point> swept_ends;
        std::size_t completed = 0;
        while (!r.Done() && completed < 4 * first_plan) {
            const PlannedSector& s = r.plan()[r.current()];
            if (!s.sweep.empty()) at = s.sweep.back();
            for (const Point& before : swept_ends) {
                ASSERT_GT((before - at).norm(), 1e-6)
                    << "field " << seed << ": sector " << completed << " ends at (" << at.x()
                    << "," << at.y() << ") like an earlier one: a swept place is swept again";
            }
            swept_ends.push_back(at);
            r.CompleteCurrentSector();
            ++completed;
            r.Update(map, std::nullopt, at);
        }
        EXPECT_TRUE(r.Done()) << "field " << seed << ": " << completed << " sectors, first plan "
                              << first_plan;
    }
}

TEST(Replanner, SmallMapShiftMovesTheMemoryAndReSweepsItsRims) {
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    for (int k = 0; k < 4; ++k) r.CompleteCurrentSector();
    const Ring before = r.visited()[0];
    // The loop closure moves the map by 0.5 m in x.
    Eigen::Isometry2d correction = Eigen::Isometry2d::Identity();
    correction.translation() = Eigen::Vector2d(0.5, 0.0);
    const OccupancyGrid moved = Field(false, {0.5, 0.0});
    r.Update(moved, std::nullopt, {2.5, 2}, correction);
    EXPECT_EQ(r.stats().memory_resets, 0);
    ASSERT_EQ(r.visited().size(), 4u);
    EXPECT_TRUE(r.visited()[0][0].isApprox(before[0] + Point(0.5, 0.0)));
    EXPECT_GE(CoverageAfter(r, moved), 0.995);
}

TEST(Replanner, LargeMapShiftDropsTheMemoryAndReCovers) {
    CoverageReplanner r(Config());
    r.Update(Field(false), std::nullopt, {2, 2});
    for (int k = 0; k < 4; ++k) r.CompleteCurrentSector();
    std::vector<Ring> swept;
    for (const Ring& ring : r.visited()) {
        swept.emplace_back();
        for (const Point& p : ring) swept.back().push_back(p + Point(3.0, 0.0));
    }
    Eigen::Isometry2d correction = Eigen::Isometry2d::Identity();
    correction.translation() = Eigen::Vector2d(3.0, 0.0);
    const OccupancyGrid moved = Field(false, {3.0, 0.0});
    r.Update(moved, std::nullopt, {5, 2}, correction);
    EXPECT_EQ(r.stats().memory_resets, 1);
    EXPECT_TRUE(r.visited().empty());
    // The new plan sweeps the formerly swept sectors again...
    EXPECT_FALSE(NoSweepThrough(r, swept, 1, 0.3));
    // ...and alone covers the whole field.
    const OccupancyGrid cspace = ConfigurationSpace(moved, Config().planner.map);
    EXPECT_GE(CheckCoverage(cspace, r.RemainingWaypoints(), 0.5 * kPitch).covered_fraction, 0.995);
}

TEST(Replanner, AGapTheRobotDroveThroughStaysOpenWhereInflationClosesIt) {
    // Given small obstacle detections in a line across the field, 0.6 m apart: each grown by
    // the robot radius, they seal the 10 m strip the robot starts in from the rest
    OccupancyGrid map = Field(false);
    for (double y = 0.5; y < 40.0; y += 0.6) {
        cv::rectangle(map.free, cv::Rect(100, static_cast<int>(y * 10.0) - 1, 3, 3), cv::Scalar(0),
                      cv::FILLED);
    }
    CoverageReplanner sealed(Config());
    sealed.Update(map, std::nullopt, {2, 20});
    EXPECT_GE(sealed.stats().unreachable_regions, 1);
    EXPECT_GT(sealed.stats().unreachable_area_m2, 1500.0);  // the rest of the field, counted
    // When the robot's trail shows it drove through between two of them
    const std::vector<Point> trail{{2, 20}, {4, 20}, {6, 20}, {8, 20}, {10, 20}, {12, 20}};
    CoverageReplanner r(Config());
    r.Update(map, std::nullopt, {2, 20}, Eigen::Isometry2d::Identity(), trail);
    // Then the rest of the field is planned, reached through that gap
    EXPECT_EQ(r.stats().unreachable_regions, 0);
    EXPECT_DOUBLE_EQ(r.stats().unreachable_area_m2, 0.0);
    const auto waypoints = r.RemainingWaypoints();
    EXPECT_TRUE(std::any_of(waypoints.begin(), waypoints.end(),
                            [](const Point& p) { return p.x() > 50.0; }));
    for (std::size_t i = 1; i < waypoints.size(); ++i) {
        const Point& a = waypoints[i - 1];
        const Point& b = waypoints[i];
        if ((a.x() < 9.5) != (b.x() < 9.5)) {  // crossing the line of detections
            EXPECT_TRUE(SegmentDrivable(r.configuration_space(), a, b))
                << "(" << a.x() << "," << a.y() << ") -> (" << b.x() << "," << b.y() << ")";
        }
    }
}

}  // namespace
}  // namespace forager::planning

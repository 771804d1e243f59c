#include "mission/stall_marks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace forager::mission {
namespace {

TEST(StallMarks, AFirstStallMarksASmallDiscJustAhead) {
    // Given a rover heading north that stalls for the first time
    const control::PlanarPose pose{10.0, 5.0, M_PI / 2};
    const StallMark m = MarkForStall(pose, {});
    // Then a 0.5 m disc is marked 0.9 m ahead of it, the rover outside it
    EXPECT_EQ(m.earlier_stalls, 0);
    EXPECT_DOUBLE_EQ(m.radius_m, 0.5);
    EXPECT_NEAR(m.centre_m.x(), 10.0, 1e-9);
    EXPECT_NEAR(m.centre_m.y(), 5.9, 1e-9);
}

TEST(StallMarks, RepeatedStallsAtOnePlaceGrowTheMarkAndKeepTheRoverOutOfIt) {
    // Given a rover that keeps stalling at the same place, heading east
    std::vector<Eigen::Vector2d> earlier;
    const control::PlanarPose pose{389.4, 10.1, 0.0};
    double last_radius = 0.0;
    for (int i = 0; i < 10; ++i) {
        const StallMark m = MarkForStall(pose, earlier);
        // Then every repeat marks more, up to the cap, and the mark's near edge stays 0.4 m
        // ahead of the rover
        EXPECT_EQ(m.earlier_stalls, i);
        EXPECT_GE(m.radius_m, last_radius);
        EXPECT_LE(m.radius_m, StallMarkParams{}.max_radius_m);
        EXPECT_NEAR((m.centre_m - pose.Position()).norm() - m.radius_m, 0.4, 1e-9);
        last_radius = m.radius_m;
        earlier.push_back(pose.Position() + Eigen::Vector2d(0.05 * i, -0.03 * i));
    }
    EXPECT_DOUBLE_EQ(last_radius, 3.0);
}

TEST(StallMarks, StallsElsewhereDoNotGrowTheMark) {
    // Given stalls at rocks 5 m and 20 m away
    const std::vector<Eigen::Vector2d> earlier{{5.0, 0.0}, {0.0, 20.0}};
    const StallMark m = MarkForStall({0.0, 0.0, 0.0}, earlier);
    EXPECT_EQ(m.earlier_stalls, 0);
    EXPECT_DOUBLE_EQ(m.radius_m, 0.5);
}

}  // namespace
}  // namespace forager::mission

// Backing off after a stall goes back the way the rover came: straight back while it has not
// turned, along an arc to its trail when it turned while held.

#include "control/tracking/back_off.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/unit/control/tracking/unicycle_sim.hpp"

namespace forager::control {
namespace {

// A trail driven along +x to the origin, one point per 0.5 m.
std::vector<Point> TrailAlongX() {
    std::vector<Point> trail;
    for (int i = 8; i >= 0; --i) trail.emplace_back(-0.5 * i, 0.0);
    return trail;
}

// Drives the back-off from `start` at the 50 Hz control rate until it reaches its target or
// its time is up, as the mission does; returns where the rover ends.
PlanarPose DriveBackOff(const PlanarPose& start, const std::vector<Point>& trail) {
    testing::UnicycleSim sim;
    sim.pose = start;
    const BackOffParams params;
    const auto target = BackOffTarget(trail, start.Position(), params);
    while (sim.t_s < (target ? params.max_time_s : params.straight_time_s)) {
        if (target && (sim.pose.Position() - *target).norm() < params.arrived_m) break;
        sim.Step(BackOffTwist(sim.pose, target, params));
    }
    return sim.pose;
}

TEST(BackOff, TargetIsTheNewestTrailPointFarEnoughBack) {
    const std::vector<Point> trail = TrailAlongX();
    const BackOffParams params;  // at least 0.6 m away
    const auto target = BackOffTarget(trail, {0.0, 0.0}, params);
    ASSERT_TRUE(target);
    EXPECT_NEAR(target->x(), -1.0, 1e-12);  // -0.5 is nearer than 0.6 m
    // No trail, or a trail the rover stands on: no target (straight back).
    EXPECT_FALSE(BackOffTarget({}, {0.0, 0.0}, params));
    EXPECT_FALSE(BackOffTarget({{0.1, 0.0}, {0.2, 0.0}}, {0.0, 0.0}, params));
}

TEST(BackOff, WithoutTurningItIsStraightBack) {
    // Given a rover that drove along +x and stalled without turning
    const PlanarPose start{0.0, 0.0, 0.0};
    // When it backs off along its trail
    const Twist t = BackOffTwist(start, BackOffTarget(TrailAlongX(), start.Position(), {}), {});
    // Then it reverses straight, as the back-off always did.
    EXPECT_NEAR(t.linear_m_s, -0.3, 1e-12);
    EXPECT_NEAR(t.angular_rad_s, 0.0, 1e-12);
    EXPECT_NEAR(BackOffTwist(start, std::nullopt, {}).linear_m_s, -0.3, 1e-12);
}

TEST(BackOff, ARoverThatTurnedWhileHeldGoesBackOntoItsTrail) {
    // Given a rover that drove along +x to the origin and turned 70 deg left while held there
    const double turned = 70.0 * std::numbers::pi / 180.0;
    const PlanarPose start{0.0, 0.0, turned};
    // When it backs off along its trail
    const PlanarPose end = DriveBackOff(start, TrailAlongX());
    // Then it ends on the trail it came by (within 0.2 m of the point 1 m back), where
    // straight back would have left it 0.94 m off it to the right.
    EXPECT_LT(std::abs(end.y_m), 0.25);
    EXPECT_LT(end.x_m, -0.7);
    const Point straight_back = start.Position() - 1.0 * Point(std::cos(turned), std::sin(turned));
    EXPECT_GT(std::abs(straight_back.y()), 0.9);
}

TEST(BackOff, ARoverTurnedRoundDrivesForwardsToItsTrail) {
    // Given a rover that turned 160 deg while held, so its trail lies ahead of it
    const PlanarPose start{0.0, 0.0, 160.0 * std::numbers::pi / 180.0};
    const auto target = BackOffTarget(TrailAlongX(), start.Position(), {});
    // When it backs off, it drives forwards, towards the trail, and ends on it.
    EXPECT_GT(BackOffTwist(start, target, {}).linear_m_s, 0.0);
    const PlanarPose end = DriveBackOff(start, TrailAlongX());
    EXPECT_LT((end.Position() - *target).norm(), 0.25);
}

}  // namespace
}  // namespace forager::control

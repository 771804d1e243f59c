// The back-off after a stall (control/tracking/back_off.hpp): it lasts until the rover is
// far enough back, however long the ramp through zero takes, grows with the stalls at the
// place, and gives up when the rover is held behind as well.
#include "control/tracking/back_off.hpp"

#include <gtest/gtest.h>

namespace forager::control {
namespace {

MonotonicTime At(double t_s) { return MonotonicTime{} + FromSeconds(t_s); }

TEST(BackOff, LastsUntilTheRoverIsAMetreBackNotAFixedTime) {
    BackOff back_off;
    back_off.Start(Point(10.0, 5.0), 0, At(100.0));
    // Given a rover whose commanded speed takes 2.3 s to ramp from 2 m/s through zero
    // (nothing moves), then reverses at 0.3 m/s along -x
    double x = 10.0;
    double t = 100.0;
    int steps_active = 0;
    for (; t < 120.0; t += 0.02) {
        if (!back_off.Active(Point(x, 5.0), At(t))) break;
        ++steps_active;
        EXPECT_LT(back_off.Command().linear_m_s, 0.0);
        if (t >= 102.3) x -= 0.3 * 0.02;
    }
    // Then it ends once the pose is 1 m from the stall, 2.3 s + 3.3 s after it (the 2.5 s of
    // the fixed back-off would have moved it 0.06 m),
    EXPECT_NEAR(t, 102.3 + 1.0 / 0.3, 0.05);
    EXPECT_NEAR(10.0 - x, 1.0, 0.01);
    EXPECT_GT(steps_active, 0);
    // and stays ended.
    EXPECT_FALSE(back_off.Active(Point(x + 0.5, 5.0), At(t + 0.02)));
    EXPECT_FALSE(back_off.Pending(At(t + 0.02)));
}

TEST(BackOff, GrowsWithTheStallsAtThePlaceUpToItsLimit) {
    BackOff back_off;
    back_off.Start(Point(0.0, 0.0), 0, At(0.0));
    EXPECT_DOUBLE_EQ(back_off.distance_m(), 1.0);
    back_off.Start(Point(0.0, 0.0), 2, At(0.0));
    EXPECT_DOUBLE_EQ(back_off.distance_m(), 2.0);
    EXPECT_TRUE(back_off.Active(Point(-1.9, 0.0), At(1.0)));
    EXPECT_FALSE(back_off.Active(Point(-2.0, 0.0), At(1.0)));
    back_off.Start(Point(0.0, 0.0), 40, At(0.0));
    EXPECT_DOUBLE_EQ(back_off.distance_m(), 3.0);
}

TEST(BackOff, ARoverHeldBehindAsWellGivesUpAfterItsTime) {
    // Given a rover that cannot move back at all
    BackOff back_off;
    back_off.Start(Point(3.0, 3.0), 0, At(50.0));
    // Then the back-off holds for distance / speed + the slack, 3.3 s + 3 s, and then ends.
    EXPECT_TRUE(back_off.Active(Point(3.0, 3.0), At(56.2)));
    EXPECT_TRUE(back_off.Pending(At(56.2)));
    EXPECT_FALSE(back_off.Active(Point(3.0, 3.0), At(56.4)));
    EXPECT_FALSE(back_off.Pending(At(56.4)));
}

TEST(BackOff, NothingStartedIsNothingActive) {
    BackOff back_off;
    EXPECT_FALSE(back_off.Active(Point(0.0, 0.0), At(0.0)));
    EXPECT_FALSE(back_off.Pending(At(1.0)));
}

}  // namespace
}  // namespace forager::control

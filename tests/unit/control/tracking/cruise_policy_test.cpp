#include "control/tracking/cruise_policy.hpp"

#include <gtest/gtest.h>

namespace forager::control {
namespace {

TEST(CruisePolicy, PlentyOfTimeKeepsThePapersSpeed) {
    const CruisePolicyParams p;  // 1 m/s base, 2 m/s limit, slack 1.25
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, 300.0, 3000.0), 1.0);
}

TEST(CruisePolicy, RisesJustEnoughForTheRestToFit) {
    const CruisePolicyParams p;
    // 6 km in 5000 s: 1.2 m/s on average, 1.5 m/s cruise with the slack.
    EXPECT_NEAR(CruiseSpeedFor(p, 6000.0, 5000.0), 1.5, 1e-12);
}

TEST(CruisePolicy, NeverAboveTheLimit) {
    const CruisePolicyParams p;
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, 13500.0, 7000.0), 2.0);  // the nsrrc field at 6 m pitch
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, 100.0, 0.0), 2.0);        // no time left
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, 100.0, -50.0), 2.0);
    CruisePolicyParams over = p;
    over.max_speed_m_s = 5.0;
    over.base_speed_m_s = 1.0;
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(over, 1e6, 10.0), 5.0);
}

TEST(CruisePolicy, NothingLeftToDriveOrBadInputGivesTheBase) {
    const CruisePolicyParams p;
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, 0.0, 100.0), 1.0);
    EXPECT_DOUBLE_EQ(CruiseSpeedFor(p, -3.0, 100.0), 1.0);
}

}  // namespace
}  // namespace forager::control

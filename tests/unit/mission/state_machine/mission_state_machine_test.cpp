#include "mission/mission_state_machine.hpp"

#include <gtest/gtest.h>

namespace forager::mission {
namespace {

MissionInputs At(double t_s) {
    MissionInputs in;
    in.now = TimeFromSeconds(t_s);
    in.streams_ready = true;
    in.stopped = true;
    return in;
}

SampleSighting Sighting(double x, double y, double p = 0.9, int cls = 1) {
    return {TimeFromSeconds(0), Eigen::Vector2d(x, y), cls, p};
}

// The tests of the mission's flow take one sighting as a confirmed sample;
// the confirmation rule has tests of its own below.
MissionParams OneSightingConfirms() {
    MissionParams p;
    p.confirm_sightings = 1;
    return p;
}

// Steps to kExplore with healthy streams at t = 1 s.
MissionStateMachine Exploring(MissionParams params = OneSightingConfirms()) {
    MissionStateMachine m(params);
    MissionInputs in = At(0.0);
    in.streams_ready = false;
    m.Step(in);
    m.Step(At(1.0));
    return m;
}

TEST(MissionStateMachine, HoldsTheWheelsUntilEveryStreamIsReady) {
    MissionStateMachine m;
    MissionInputs in = At(0.0);
    in.streams_ready = false;
    EXPECT_EQ(m.Step(in).drive, DriveMode::kStop);
    EXPECT_EQ(m.state(), MissionState::kStartup);
    const MissionCommand cmd = m.Step(At(0.5));
    EXPECT_EQ(m.state(), MissionState::kExplore);
    EXPECT_EQ(cmd.drive, DriveMode::kFollowCoverage);
}

TEST(MissionStateMachine, AbortsWhenStartupChecksTimeOut) {
    MissionParams p = OneSightingConfirms();
    p.startup_timeout_s = 5.0;
    MissionStateMachine m(p);
    MissionInputs in = At(0.0);
    in.streams_ready = false;
    m.Step(in);
    in.now = TimeFromSeconds(5.5);
    EXPECT_EQ(m.Step(in).drive, DriveMode::kStop);
    EXPECT_EQ(m.state(), MissionState::kAborted);
    in.streams_ready = true;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kAborted) << "an aborted mission stays stopped";
}

TEST(MissionStateMachine, ApproachesTheNearestConfidentSightingOnce) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(10, 0, 0.3), Sighting(8, 0), Sighting(3, 0)};
    const MissionCommand cmd = m.Step(in);
    ASSERT_EQ(m.state(), MissionState::kApproach);
    EXPECT_TRUE(cmd.start_servo);
    ASSERT_TRUE(cmd.servo_target);
    EXPECT_DOUBLE_EQ(cmd.servo_target->position_m.x(), 3.0);
    EXPECT_EQ(cmd.drive, DriveMode::kServo);

    MissionInputs next = At(2.1);
    next.servo = ServoOutcome::kTracking;
    EXPECT_FALSE(m.Step(next).start_servo) << "the approach is started once";
}

TEST(MissionStateMachine, CollectsThenResumesAndIgnoresTheSameSampleAfterwards) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(3, 0)};
    m.Step(in);
    in = At(3.0);
    in.servo = ServoOutcome::kArrived;
    MissionCommand cmd = m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kCollect);
    EXPECT_EQ(cmd.drive, DriveMode::kStop);
    EXPECT_TRUE(cmd.request_collect);
    in = At(3.1);
    in.collect = CollectOutcome::kPending;
    EXPECT_FALSE(m.Step(in).request_collect) << "one request per attempt";
    in = At(3.5);
    in.collect = CollectOutcome::kCollected;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
    ASSERT_EQ(m.collected().size(), 1u);

    in = At(4.0);
    in.sightings = {Sighting(3.5, 0.5)};  // the same sample, seen again from elsewhere
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
}

TEST(MissionStateMachine, GivenUpPlacesAreNotApproachedAgain) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(5, 5)};
    m.Step(in);
    in = At(30.0);
    in.servo = ServoOutcome::kGaveUp;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
    ASSERT_EQ(m.given_up().size(), 1u);
    in = At(31.0);
    in.sightings = {Sighting(5.2, 4.9)};
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
}

TEST(MissionStateMachine, ABlockedApproachMarksThePlaceAndExploresOn) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(5, 5)};
    m.Step(in);
    ASSERT_EQ(m.state(), MissionState::kApproach);
    in = At(6.0);
    in.servo = ServoOutcome::kBlocked;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
    ASSERT_EQ(m.given_up().size(), 1u);
    EXPECT_NEAR(m.given_up()[0].x(), 5.0, 1e-9);
    in = At(7.0);
    in.sightings = {Sighting(5.1, 5.0)};
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
}

TEST(MissionStateMachine, AsksTheCollectorOnlyOnceTheRoverIsAtRest) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(3, 0)};
    m.Step(in);
    in = At(3.0);
    in.servo = ServoOutcome::kArrived;
    in.stopped = false;
    EXPECT_FALSE(m.Step(in).request_collect) << "still rolling";
    EXPECT_EQ(m.state(), MissionState::kCollect);
    in = At(3.1);
    EXPECT_TRUE(m.Step(in).request_collect);
}

TEST(MissionStateMachine, RetriesAFailedCollectionThenGivesUp) {
    MissionParams p = OneSightingConfirms();
    p.max_collect_attempts = 2;
    MissionStateMachine m = Exploring(p);
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(3, 0)};
    m.Step(in);
    in = At(3.0);
    in.servo = ServoOutcome::kArrived;
    EXPECT_TRUE(m.Step(in).request_collect);
    in = At(3.2);
    in.collect = CollectOutcome::kFailed;
    EXPECT_TRUE(m.Step(in).request_collect) << "second attempt";
    in = At(3.4);
    in.collect = CollectOutcome::kFailed;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
    EXPECT_EQ(m.given_up().size(), 1u);
    EXPECT_TRUE(m.collected().empty());
}

TEST(MissionStateMachine, GoesHomeWhenAllSamplesAreCollected) {
    MissionParams p = OneSightingConfirms();
    p.expected_samples = 1;
    MissionStateMachine m = Exploring(p);
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(3, 0)};
    m.Step(in);
    in = At(3.0);
    in.servo = ServoOutcome::kArrived;
    m.Step(in);
    in = At(3.5);
    in.collect = CollectOutcome::kCollected;
    m.Step(in);
    const MissionCommand cmd = m.Step(At(3.6));
    EXPECT_EQ(m.state(), MissionState::kReturnHome);
    EXPECT_EQ(cmd.drive, DriveMode::kGoHome);
    EXPECT_EQ(m.return_reason(), "all 1 samples collected");
    in = At(50.0);
    in.home_reached = true;
    EXPECT_EQ(m.Step(in).drive, DriveMode::kStop);
    EXPECT_EQ(m.state(), MissionState::kDone);
}

TEST(MissionStateMachine, GoesHomeWhenTheAreaIsCovered) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(100.0);
    in.coverage_done = true;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kReturnHome);
    EXPECT_EQ(m.return_reason(), "area covered");
}

TEST(MissionStateMachine, LeavesForHomeInTimeForTheBudget) {
    MissionParams p = OneSightingConfirms();
    p.time_budget_s = 1000.0;
    p.return_speed_mps = 1.0;
    p.return_margin_s = 100.0;
    MissionStateMachine m = Exploring(p);  // started at t = 0
    MissionInputs in = At(599.0);
    in.distance_home_m = 300.0;  // 599 + 300 + 100 < 1000: keep exploring
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kExplore);
    in = At(601.0);
    in.distance_home_m = 300.0;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kReturnHome);
    EXPECT_EQ(m.return_reason().rfind("time budget", 0), 0u);
}

TEST(MissionStateMachine, TimeBudgetInterruptsAnApproach) {
    MissionParams p = OneSightingConfirms();
    p.time_budget_s = 100.0;
    p.return_margin_s = 10.0;
    MissionStateMachine m = Exploring(p);
    MissionInputs in = At(2.0);
    in.sightings = {Sighting(3, 0)};
    m.Step(in);
    in = At(95.0);
    in.servo = ServoOutcome::kTracking;
    m.Step(in);
    EXPECT_EQ(m.state(), MissionState::kReturnHome);
}

TEST(MissionStateMachine, RecordsEveryTransitionWithItsReason) {
    MissionStateMachine m = Exploring();
    MissionInputs in = At(10.0);
    in.coverage_done = true;
    m.Step(in);
    ASSERT_EQ(m.events().size(), 2u);
    EXPECT_EQ(m.events()[0].to, MissionState::kExplore);
    EXPECT_EQ(m.events()[1].from, MissionState::kExplore);
    EXPECT_EQ(m.events()[1].to, MissionState::kReturnHome);
    EXPECT_EQ(m.events()[1].reason, "area covered");
    EXPECT_STREQ(ToString(m.state()), "return-home");
}

TEST(MissionStateMachine, ALoneSightingDoesNotStartAnApproach) {
    // Given the default rule (three sightings of one place within 3 s)
    MissionStateMachine m = Exploring(MissionParams{});
    MissionInputs in = At(2.0);
    in.sightings = {{TimeFromSeconds(2.0), Eigen::Vector2d(4, 1), 1, 0.95}};
    // When one frame sees a sample-like spot and later frames see nothing there
    m.Step(in);
    for (double t = 2.1; t < 8.0; t += 0.1) m.Step(At(t));
    // Then the rover keeps exploring
    EXPECT_EQ(m.state(), MissionState::kExplore);
}

TEST(MissionStateMachine, RepeatedSightingsOfOnePlaceConfirmASample) {
    MissionStateMachine m = Exploring(MissionParams{});
    // Given the same sample seen in three frames, from slightly different
    // places (pose and range noise), twice as a ball and once as a cube
    const double xs[] = {4.0, 4.3, 3.8};
    const int classes[] = {1, 1, 4};
    for (int i = 0; i < 3; ++i) {
        MissionInputs in = At(2.0 + 0.1 * i);
        in.sightings = {{in.now, Eigen::Vector2d(xs[i], 1.0), classes[i], 0.9}};
        m.Step(in);
        if (i < 2) {
            EXPECT_EQ(m.state(), MissionState::kExplore) << "sighting " << i;
        }
    }
    // Then the third starts the approach to their mean, with the majority class
    ASSERT_EQ(m.state(), MissionState::kApproach);
    MissionInputs in = At(2.3);
    in.servo = ServoOutcome::kTracking;
    const MissionCommand cmd = m.Step(in);
    ASSERT_TRUE(cmd.servo_target);
    EXPECT_NEAR(cmd.servo_target->position_m.x(), 4.033, 1e-3);
    EXPECT_EQ(cmd.servo_target->class_id, 1);
}

TEST(MissionStateMachine, SightingsOfTwoPlacesDoNotAddUp) {
    MissionStateMachine m = Exploring(MissionParams{});
    // Given two different spots 3 m apart, each seen twice
    for (int i = 0; i < 2; ++i) {
        MissionInputs in = At(2.0 + 0.1 * i);
        in.sightings = {{in.now, Eigen::Vector2d(4, 0), 2, 0.9},
                        {in.now, Eigen::Vector2d(4, 3), 2, 0.9}};
        m.Step(in);
    }
    // Then neither is confirmed
    EXPECT_EQ(m.state(), MissionState::kExplore);
}

}  // namespace
}  // namespace forager::mission

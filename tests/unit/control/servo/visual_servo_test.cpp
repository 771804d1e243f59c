#include "control/servo/visual_servo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/unit/control/tracking/unicycle_sim.hpp"

namespace forager::control {
namespace {

using testing::UnicycleSim;

// A front camera that sees the sample within +-0.5 rad and from 1.3 m (below that the sample
// is under the image's lower edge) to 12 m, at every third control step (16.7 Hz), with
// Gaussian bearing and range noise and random missed frames.
struct Camera {
    std::mt19937 rng{20261213};
    double bearing_sigma_rad = 0.03;
    double range_sigma_fraction = 0.08;
    double miss_probability = 0.3;
    double min_range_m = 1.3;

    std::optional<ServoObservation> See(const PlanarPose& pose, const Point& sample, double t_s) {
        const Point body = ToBody(pose, sample);
        const double range = body.norm(), bearing = std::atan2(body.y(), body.x());
        if (std::abs(bearing) > 0.5 || range < min_range_m || range > 12.0) return std::nullopt;
        if (std::uniform_real_distribution<double>(0.0, 1.0)(rng) < miss_probability) {
            return std::nullopt;
        }
        std::normal_distribution<double> n(0.0, 1.0);
        ServoObservation o;
        o.time = TimeFromSeconds(t_s);
        o.bearing_rad = bearing + bearing_sigma_rad * n(rng);
        o.range_m = range * (1.0 + range_sigma_fraction * n(rng));
        o.probability = 0.9;
        o.class_id = 2;
        return o;
    }
};

struct ServoRun {
    ServoOutput last;
    double time_s = 0.0;
    double true_distance_m = 0.0;  // base_link origin to the sample centre at the end
    double true_bearing_rad = 0.0;
};

// Runs the approach; `blackout` returns true for the times when the camera sees nothing.
template <typename Blackout>
ServoRun Approach(VisualServo& servo, UnicycleSim& sim, Camera& camera, const Point& sample,
                  double time_limit_s, Blackout blackout) {
    ServoRun run;
    int step = 0;
    for (; sim.t_s < time_limit_s; ++step) {
        if (step % 3 == 0 && !blackout(sim.t_s)) {
            if (const auto o = camera.See(sim.pose, sample, sim.t_s)) {
                if (servo.state() == ServoState::kIdle) {
                    servo.Start(*o, sim.pose, o->time);
                } else {
                    servo.Observe(*o, sim.pose);
                }
            }
        }
        run.last = servo.Update(sim.pose, TimeFromSeconds(sim.t_s));
        if (run.last.state == ServoState::kArrived || run.last.state == ServoState::kGaveUp) {
            EXPECT_EQ(run.last.twist.linear_m_s, 0.0);
            EXPECT_EQ(run.last.twist.angular_rad_s, 0.0);
            if (sim.speed() == 0.0 && sim.drive.last_twist().angular_rad_s == 0.0) break;
        }
        sim.Step(run.last.twist);
    }
    run.time_s = sim.t_s;
    const Point body = ToBody(sim.pose, sample);
    run.true_distance_m = body.norm();
    run.true_bearing_rad = std::atan2(body.y(), body.x());
    return run;
}

constexpr double kStopDistanceM = 0.6 + 0.5;  // front offset + pick-up distance (defaults)

TEST(VisualServo, ConvergesOnTheSampleFromNoisyObservationsAndStopsAtPickUpDistance) {
    // Given a sample 6 m ahead, 1.5 m to the left, seen with noise and missed frames
    const Point sample(6.0, 1.5);
    VisualServo servo;
    UnicycleSim sim;
    Camera camera;
    // When the rover servos on it
    const ServoRun r = Approach(servo, sim, camera, sample, 60.0, [](double) { return false; });
    // Then it stops with the sample centre at the pick-up distance from its front, straight
    // ahead, although the last metre was driven blind
    EXPECT_EQ(r.last.state, ServoState::kArrived);
    EXPECT_NEAR(r.true_distance_m, kStopDistanceM, 0.1);
    EXPECT_LT(std::abs(r.true_bearing_rad), 0.2);
    EXPECT_LT((servo.target() - sample).norm(), 0.15);
    EXPECT_GT(servo.counters().accepted, 20u);
}

TEST(VisualServo, SurvivesSeveralSecondsWithoutObservations) {
    const Point sample(8.0, -1.0);
    VisualServo servo;
    UnicycleSim sim;
    Camera camera;
    // Given the camera blind from 2 s to 6 s into the approach
    const ServoRun r =
        Approach(servo, sim, camera, sample, 60.0, [](double t) { return t > 2.0 && t < 6.0; });
    // Then the approach still ends at the pick-up distance
    EXPECT_EQ(r.last.state, ServoState::kArrived);
    EXPECT_NEAR(r.true_distance_m, kStopDistanceM, 0.1);
}

TEST(VisualServo, GivesUpAfterTheTimeOutAndReportsThePlace) {
    // Given a sample far away and a short time-out
    const Point sample(10.0, 0.0);
    VisualServoParams params;
    params.timeout_s = 5.0;
    VisualServo servo(params);
    UnicycleSim sim;
    Camera camera;
    const ServoRun r = Approach(servo, sim, camera, sample, 30.0, [](double) { return false; });
    // Then it gives up for the time-out, stops, and reports where the sample is
    EXPECT_EQ(r.last.state, ServoState::kGaveUp);
    EXPECT_EQ(r.last.give_up, ServoGiveUp::kTimeout);
    EXPECT_LT(r.time_s, 5.0 + 2.0);
    EXPECT_LT((r.last.target - sample).norm(), 0.5);
}

TEST(VisualServo, GivesUpWhenTheTargetIsNotSeenAgainWhileFar) {
    const Point sample(12.0, 0.0);
    VisualServo servo;  // lost_timeout_s = 8 s
    UnicycleSim sim;
    Camera camera;
    // Given only the first second of observations (a false detection, or the sample hidden)
    const ServoRun r = Approach(servo, sim, camera, sample, 30.0, [](double t) { return t > 1.0; });
    EXPECT_EQ(r.last.state, ServoState::kGaveUp);
    EXPECT_EQ(r.last.give_up, ServoGiveUp::kLost);
    EXPECT_LT((r.last.target - sample).norm(), 1.0);
}

TEST(VisualServo, GivesUpWithinSecondsWhenARockHoldsTheRover) {
    // Given a sample 8 m ahead and a rock 3 m ahead that the rover cannot drive past: its
    // wheels turn, it stays where it is (as the demo's rover did at a rock taken for a stone)
    const Point sample(8.0, 0.0);
    VisualServo servo;
    UnicycleSim sim;
    Camera camera;
    ServoOutput out;
    double contact_s = -1.0;
    for (int step = 0; sim.t_s < 60.0; ++step) {
        if (step % 3 == 0) {
            if (const auto o = camera.See(sim.pose, sample, sim.t_s)) {
                if (servo.state() == ServoState::kIdle) {
                    servo.Start(*o, sim.pose, o->time);
                } else {
                    servo.Observe(*o, sim.pose);
                }
            }
        }
        out = servo.Update(sim.pose, TimeFromSeconds(sim.t_s));
        if (out.state == ServoState::kGaveUp) break;
        sim.Step(out.twist);
        if (sim.pose.x_m > 3.0) {
            sim.pose.x_m = 3.0;
            if (contact_s < 0.0) contact_s = sim.t_s;
        }
    }
    // Then it gives up as blocked two windows after the contact at the latest, long before
    // the 60 s time-out, and reports the place it was heading for
    ASSERT_GT(contact_s, 0.0);
    EXPECT_EQ(out.state, ServoState::kGaveUp);
    EXPECT_EQ(out.give_up, ServoGiveUp::kBlocked);
    EXPECT_LT(sim.t_s - contact_s, 2.0 * VisualServoParams{}.blocked_window_s + 0.1);
    EXPECT_LT((out.target - sample).norm(), 0.5);
    EXPECT_EQ(out.twist.linear_m_s, 0.0);
}

TEST(VisualServo, IgnoresUnconfidentOtherClassAndFarAwayObservations) {
    VisualServo servo;
    ServoObservation o;
    o.time = TimeFromSeconds(0.0);
    o.range_m = 5.0;
    o.probability = 0.5;
    o.class_id = 1;
    // An unconfident detection does not start an approach
    EXPECT_FALSE(servo.Start(o, {}, o.time));
    EXPECT_EQ(servo.state(), ServoState::kIdle);
    o.probability = 0.95;
    ASSERT_TRUE(servo.Start(o, {}, o.time));
    const Point before = servo.target();
    // Another class, another object 3 m beside it, and a non-finite range are not fused
    ServoObservation other = o;
    other.class_id = 4;
    EXPECT_FALSE(servo.Observe(other, {}));
    ServoObservation beside = o;
    beside.bearing_rad = 0.6;
    EXPECT_FALSE(servo.Observe(beside, {}));
    ServoObservation bad = o;
    bad.range_m = std::nan("");
    EXPECT_FALSE(servo.Observe(bad, {}));
    EXPECT_EQ(servo.target(), before);
    EXPECT_EQ(servo.counters().rejected_class, 1u);
    EXPECT_EQ(servo.counters().rejected_gate, 1u);
    EXPECT_EQ(servo.counters().rejected_invalid, 1u);
}

TEST(VisualServo, TargetSeenTooCloseMakesTheRoverBackUp) {
    VisualServo servo;
    ServoObservation o;
    o.range_m = 0.8;  // nearer than 1.1 m
    o.probability = 0.9;
    ASSERT_TRUE(servo.Start(o, {}, o.time));
    const ServoOutput out = servo.Update({}, TimeFromSeconds(0.02));
    EXPECT_EQ(out.state, ServoState::kApproaching);
    EXPECT_LT(out.twist.linear_m_s, 0.0);
    EXPECT_LT(out.remaining_m, 0.0);
}

}  // namespace
}  // namespace forager::control

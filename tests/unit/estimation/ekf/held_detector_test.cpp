// Held rover: a rover stopped by an obstacle while its wheels drive on is told
// by the accelerometer, and the EKF's odometry then stands with the rover.
#include "estimation/ekf/held_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "drivers/microstrain/imu_types.hpp"
#include "estimation/ekf/ekf.hpp"

namespace forager::estimation {
namespace {

using drivers::microstrain::ImuFrame;
using drivers::microstrain::ImuSample;
using drivers::microstrain::kStandardGravity_m_s2;

MonotonicTime At(double s) { return TimeFromSeconds(s); }

// The rover's speed and its wheels' forward speed over time, fed at 100 Hz.
struct Motion {
    double (*rover_m_s)(double t);
    double (*wheels_m_s)(double t);
};

// Feeds `seconds` from t0 of a motion to the detector: the accelerometer gets the rover's
// speed change (with the sim IMU's noise and a 0.02 m/s^2 bias), the wheels their speed.
void Feed(HeldDetector* d, const Motion& m, double t0, double seconds, std::mt19937* rng) {
    std::normal_distribution<double> noise(0.0, 80e-6 * kStandardGravity_m_s2 * 10.0);
    for (int k = 1; k <= static_cast<int>(std::lround(seconds * 100)); ++k) {
        const double t = t0 + k * 0.01;
        d->AddWheelSpeed(m.wheels_m_s(t));
        const double accel = (m.rover_m_s(t) - m.rover_m_s(t - 0.01)) / 0.01;
        d->AddAcceleration(accel + 0.02 + noise(*rng), At(t));
    }
}

TEST(HeldDetector, RoverStoppedByARockWhileItsWheelsSpinIsHeld) {
    // Given a rover at 1.4 m/s that hits a rock at t = 5 s; its wheels keep 1.4 m/s
    HeldDetector d;
    std::mt19937 rng(1);
    const Motion hit{[](double t) { return t < 5.0 ? 1.4 : 0.0; },
                     [](double) { return 1.4; }};
    Feed(&d, hit, 0.0, 4.99, &rng);
    EXPECT_FALSE(d.held());
    // When the stop is felt
    Feed(&d, hit, 4.99, 0.02, &rng);
    // Then the rover is held at the first sample after the stop, and stays so for the 60 s
    // the wheels spin
    EXPECT_TRUE(d.held());
    Feed(&d, hit, 5.01, 60.0, &rng);
    EXPECT_TRUE(d.held());
    EXPECT_EQ(d.holds(), 1u);
}

TEST(HeldDetector, WheelsSpunUpAgainstARockAreHeld) {
    // Given a rover standing against a rock whose wheels speed up to 1 m/s at 1 m/s^2
    HeldDetector d;
    std::mt19937 rng(2);
    const Motion push{[](double) { return 0.0; },
                      [](double t) { return std::clamp(t - 1.0, 0.0, 1.0); }};
    // When the wheels pass the detector's speed floor
    Feed(&d, push, 0.0, 3.0, &rng);
    // Then it is held although the accelerometer never felt a stop
    EXPECT_TRUE(d.held());
}

TEST(HeldDetector, BackingOffOrStoppingReleases) {
    HeldDetector d;
    std::mt19937 rng(3);
    const Motion hit{[](double t) { return t < 2.0 ? 1.0 : t < 10.0 ? 0.0 : -0.5; },
                     [](double t) { return t < 10.0 ? 1.0 : -0.5; }};
    Feed(&d, hit, 0.0, 5.0, &rng);
    ASSERT_TRUE(d.held());
    // When the wheels turn backwards (the rover backs off)
    Feed(&d, hit, 5.0, 5.1, &rng);
    // Then it is no longer held
    EXPECT_FALSE(d.held());

    HeldDetector e;
    const Motion stop{[](double t) { return t < 2.0 ? 1.0 : 0.0; },
                      [](double t) { return t < 10.0 ? 1.0 : 0.0; }};
    Feed(&e, stop, 0.0, 5.0, &rng);
    ASSERT_TRUE(e.held());
    Feed(&e, stop, 5.0, 5.1, &rng);
    EXPECT_FALSE(e.held());
}

TEST(HeldDetector, WheelsSpinningDownAgainstARockStayHeldAndTheBackOffIsFree) {
    // Given a rover at 1.9 m/s stopped by a rock at t = 2 s, whose wheels are told to stop at
    // t = 4 s and spin down at 1.3 m/s^2 (the motors' own ramp) while the rock holds it, then
    // back off from t = 6 s at 0.3 m/s, reached at 1 m/s^2, the rover going with them
    HeldDetector d;
    std::mt19937 rng(7);
    const Motion stall{
        [](double t) {
            return t < 2.0 ? 1.9 : t < 6.0 ? 0.0 : -std::min(0.3, 1.0 * (t - 6.0));
        },
        [](double t) {
            return t < 4.0 ? 1.9
                   : t < 6.0 ? std::max(0.0, 1.9 - 1.3 * (t - 4.0))
                             : -std::min(0.3, 1.0 * (t - 6.0));
        }};
    Feed(&d, stall, 0.0, 3.9, &rng);
    ASSERT_TRUE(d.held());
    // When the wheels spin down with the rover still at the rock
    Feed(&d, stall, 3.9, 1.3, &rng);
    // Then it is still held (a slowing wheel is not a rover that lurched free), so the
    // odometry does not take the spinning down for motion,
    EXPECT_TRUE(d.held());
    EXPECT_EQ(d.lurches_free(), 0u);
    // it is free once they stop,
    Feed(&d, stall, 5.2, 0.8, &rng);
    EXPECT_FALSE(d.held());
    // and the back-off that follows is not taken for a rover held behind.
    Feed(&d, stall, 6.0, 4.0, &rng);
    EXPECT_FALSE(d.held());
    EXPECT_EQ(d.holds(), 1u);
}

TEST(HeldDetector, AReversalIsNotJudgedAgainstTheWheelsBeforeIt) {
    // Given a held rover whose wheels are released turning forward at 0.9 m/s (the rover
    // freed by the wheels slowing) and then reversed within the window to 0.3 m/s back,
    // the rover standing until the reversal and going back with the wheels after it
    HeldDetector d;
    std::mt19937 rng(8);
    const Motion wedge{
        [](double t) { return t < 1.0 ? 1.0 : t < 3.2 ? 0.0 : -std::min(0.3, 2.0 * (t - 3.2)); },
        [](double t) {
            return t < 3.0 ? 0.9 : t < 3.2 ? 0.9 - 4.5 * (t - 3.0) : -std::min(0.3, 2.0 * (t - 3.2));
        }};
    Feed(&d, wedge, 0.0, 3.0, &rng);
    ASSERT_TRUE(d.held());
    // When the wheels reverse and the rover backs away with them
    Feed(&d, wedge, 3.0, 3.0, &rng);
    // Then the reversal releases it and no new hold is taken from the forward wheels' speed
    EXPECT_FALSE(d.held());
    EXPECT_EQ(d.holds(), 1u);
}

TEST(HeldDetector, RoverThatLurchesFreeIsReleased) {
    // Given a held rover (stopped at t = 2 s, wheels at 1.2 m/s)
    HeldDetector d;
    std::mt19937 rng(4);
    const Motion slide{[](double t) { return t < 2.0 || t >= 8.0 ? 1.2 : 0.0; },
                       [](double) { return 1.2; }};
    Feed(&d, slide, 0.0, 7.9, &rng);
    ASSERT_TRUE(d.held());
    // When it slides off the rock and takes the wheels' speed again
    Feed(&d, slide, 7.9, 0.2, &rng);
    // Then it is free, and stays free while it drives on
    EXPECT_FALSE(d.held());
    Feed(&d, slide, 8.1, 20.0, &rng);
    EXPECT_FALSE(d.held());
    EXPECT_EQ(d.lurches_free(), 1u);
}

TEST(HeldDetector, OrdinaryDrivingIsNeverHeld) {
    // Given a drive that speeds up, cruises, brakes hard, turns round and reverses, with the
    // ground's slip wandering between 3 % and 13 %
    HeldDetector d;
    std::mt19937 rng(5);
    const Motion drive{
        [](double t) {
            const double wheels = t < 2.0 ? t : t < 20.0 ? 2.0 : t < 21.0 ? 2.0 - 2.0 * (t - 20.0)
                                                                           : t < 23.0 ? 0.0
                                                                                      : -0.8;
            return wheels * (1.0 - (0.08 + 0.05 * std::sin(t)));
        },
        [](double t) {
            return t < 2.0 ? t : t < 20.0 ? 2.0 : t < 21.0 ? 2.0 - 2.0 * (t - 20.0)
                                                           : t < 23.0 ? 0.0
                                                                      : -0.8;
        }};
    Feed(&d, drive, 0.0, 40.0, &rng);
    EXPECT_EQ(d.holds(), 0u);
}

TEST(HeldDetector, SmoothedSpeedTakesARoverScrapingAlongARockForFree) {
    // Given a rover that scrapes along a rock: from one 10 ms IMU sample to the next it is
    // stopped or going at the wheels' 1.4 m/s, going 70 % of the time (the simulator's rover
    // can; a real one's speed cannot change that fast), and the detector smoothing over 0.1 s
    HeldDetectorParams params;
    params.smoothing_time_constant_s = 0.1;
    HeldDetector d(params);
    std::mt19937 rng(6);
    std::bernoulli_distribution going(0.7);
    double speed = 1.4;
    for (int k = 1; k <= 2000; ++k) {
        const double next = going(rng) ? 1.4 : 0.0;
        d.AddWheelSpeed(1.4);
        d.AddAcceleration((next - speed) / 0.01, At(k * 0.01));
        speed = next;
    }
    // Then its mean speed, 1 m/s, is not taken for a stop
    EXPECT_EQ(d.holds(), 0u);
    EXPECT_FALSE(d.held());
}

// The EKF with the detector: wheels at 1.4 m/s on, the rover held at a rock.
TEST(Ekf, HeldRoverKeepsItsPoseWhileTheWheelsSpin) {
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    const EkfParams& p = ekf.params();
    const auto step = [&](double t, double rover_accel_m_s2, double wheels_m_s) {
        ekf.Predict(At(t));
        ImuSample s;
        s.frame = ImuFrame::kRoverFlu;
        s.receive_time = At(t);
        s.has_angular_rate = true;
        s.has_acceleration = true;
        s.has_euler = true;  // the unit's own attitude: level
        s.acceleration_m_s2 = Eigen::Vector3d(rover_accel_m_s2, 0.0, kStandardGravity_m_s2);
        ekf.UpdateImu(s);
        const double wheel_rad_s = wheels_m_s / p.wheel_radius_m;
        ekf.UpdateWheelOdometry(wheel_rad_s, wheel_rad_s, At(t));
    };
    // Given a rover that drives 10 s at 1.4 m/s (it got there at 1 m/s^2)
    double t = 0.0;
    for (; t < 10.0 - 1e-9;) {
        t += 0.01;
        const double v = std::min(t, 1.4);
        step(t, t <= 1.4 ? 1.0 : 0.0, v);
    }
    const double x_at_rock = ekf.state().x_m;
    // When a rock stops it dead and the wheels spin on for 30 s
    t += 0.01;
    step(t, -1.4 / 0.01, 1.4);
    for (int k = 0; k < 3000; ++k) {
        t += 0.01;
        step(t, 0.0, 1.4);
    }
    // Then the odometry stands with the rover (the wheels claim 42 m)
    EXPECT_TRUE(ekf.state().held);
    EXPECT_NEAR(ekf.state().x_m, x_at_rock, 0.05);
    EXPECT_EQ(ekf.counters().holds, 1u);
    // And when the rover backs off at 0.5 m/s for 4 s, the odometry follows it
    for (int k = 0; k < 400; ++k) {
        t += 0.01;
        step(t, k == 0 ? -0.5 / 0.01 : 0.0, -0.5);
    }
    EXPECT_FALSE(ekf.state().held);
    EXPECT_NEAR(ekf.state().x_m, x_at_rock - 2.0, 0.15);
}

}  // namespace
}  // namespace forager::estimation

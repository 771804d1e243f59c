// EKF: wheel odometry dead reckoning, gyro yaw rate, roll/pitch from the IMU,
// SLAM corrections, pose history interpolation. The tests own time.
#include "estimation/ekf/ekf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "drivers/microstrain/imu_types.hpp"
#include "estimation/ekf/pose_history.hpp"

namespace forager::estimation {
namespace {

using drivers::microstrain::ImuFrame;
using drivers::microstrain::ImuSample;
using drivers::microstrain::kStandardGravity_m_s2;

constexpr double kPi = std::numbers::pi;

MonotonicTime At(double s) { return TimeFromSeconds(s); }

// Side wheel speed (rad/s) for a body speed and yaw rate, with the EKF's model.
void Wheels(const EkfParams& p, double v, double w, double* left, double* right) {
    const double half = 0.5 * w * p.track_width_m * p.skid_factor;
    *left = (v - half) / p.wheel_radius_m;
    *right = (v + half) / p.wheel_radius_m;
}

ImuSample Gyro(double t, double yaw_rate, double bias = 0.0) {
    ImuSample s;
    s.frame = ImuFrame::kRoverFlu;
    s.receive_time = At(t);
    s.has_angular_rate = true;
    s.angular_rate_rad_s = Eigen::Vector3d(0.0, 0.0, yaw_rate + bias);
    return s;
}

// Drives with wheels at 50 Hz (and the gyro at 100 Hz when asked) for `seconds`.
void Drive(Ekf* ekf, double t0, double seconds, double v, double w, bool gyro,
           double gyro_bias = 0.0, double wheel_yaw_scale = 1.0) {
    const EkfParams& p = ekf->params();
    for (int k = 1; k <= static_cast<int>(std::lround(seconds * 100)); ++k) {
        const double t = t0 + k * 0.01;
        ekf->Predict(At(t));
        if (gyro) ekf->UpdateImu(Gyro(t, w, gyro_bias));
        if (k % 2 == 0) {
            double l = 0, r = 0;
            Wheels(p, v, w * wheel_yaw_scale, &l, &r);
            ekf->UpdateWheelOdometry(l, r, At(t));
        }
    }
}

TEST(Ekf, StraightDriveFromWheelOdometry) {
    // Given a filter at the origin facing +x
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    // When the wheels report 1 m/s on both sides for 10 s
    Drive(&ekf, 0.0, 10.0, 1.0, 0.0, false);
    // Then the rover is about 10 m ahead, on the line, heading unchanged
    const EkfState s = ekf.state();
    EXPECT_NEAR(s.x_m, 10.0, 0.1);
    EXPECT_NEAR(s.y_m, 0.0, 1e-6);
    EXPECT_NEAR(s.yaw_rad, 0.0, 1e-9);
    EXPECT_NEAR(s.speed_m_s, 1.0, 0.01);
    EXPECT_EQ(ekf.counters().wheel_updates, 500u);
}

TEST(Ekf, TurnFromWheelOdometryFollowsTheArc) {
    // Given a filter at the origin facing +x
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    // When the wheels drive 1 m/s at 0.2 rad/s (a 5 m radius) for a half circle
    const double seconds = kPi / 0.2;
    Drive(&ekf, 0.0, seconds, 1.0, 0.2, false);
    // Then the rover is near (0, 10) facing -x
    const EkfState s = ekf.state();
    EXPECT_NEAR(s.x_m, 0.0, 0.25);
    EXPECT_NEAR(s.y_m, 10.0, 0.25);
    EXPECT_NEAR(std::abs(s.yaw_rad), kPi, 0.05);
    EXPECT_NEAR(s.yaw_rate_rad_s, 0.2, 0.01);
}

TEST(Ekf, GyroYawRateOverridesSlippingSkidSteerWheels) {
    // Given wheels that claim 1.5 x the true yaw rate (the skid factor is off)
    // and a gyro that measures the true 0.3 rad/s
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    // When turning in place for 5 s
    Drive(&ekf, 0.0, 5.0, 0.0, 0.3, true, 0.0, 1.5);
    // Then the heading follows the gyro: 1.5 rad, not 2.25
    const EkfState s = ekf.state();
    EXPECT_NEAR(s.yaw_rate_rad_s, 0.3, 0.02);
    EXPECT_NEAR(s.yaw_rad, 1.5, 0.1);
}

TEST(Ekf, GyroBiasIsLearnedWhileStandingStill) {
    // Given a gyro with a 0.004 rad/s bias (within the 3DM-GX3's initial bias)
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    // When the rover stands still (wheels zero) for 30 s
    Drive(&ekf, 0.0, 30.0, 0.0, 0.0, true, 0.004);
    // Then the bias is estimated and the heading stands: standing wheels pin the yaw rate
    // (the zero-rate update), where the bias alone would have turned it 0.12 rad
    const EkfState s = ekf.state();
    EXPECT_NEAR(s.gyro_bias_rad_s, 0.004, 0.0002);
    EXPECT_NEAR(s.yaw_rad, 0.0, 0.002);
    EXPECT_GT(ekf.counters().standstill_updates, 1000u);
}

TEST(Ekf, OneSecondAtRestLearnsTheBiasForTheDriveAfter) {
    // Given the same biased gyro, and the rover at rest for only the 1.3 s of its start-up
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    Drive(&ekf, 0.0, 1.3, 0.0, 0.0, true, 0.004);
    EXPECT_NEAR(ekf.state().gyro_bias_rad_s, 0.004, 0.001);
    // When it then drives straight for 60 s at 1 m/s
    Drive(&ekf, 1.3, 60.0, 1.0, 0.0, true, 0.004);
    // Then the heading has turned by under 0.01 rad, where the bias alone turns it 0.24 rad
    // (measured 0.003 rad and 0.11 m sideways; without the zero-rate update 0.028 rad, 1.3 m)
    EXPECT_NEAR(ekf.state().yaw_rad, 0.0, 0.01);
    EXPECT_NEAR(ekf.state().y_m, 0.0, 0.3);
}

TEST(Ekf, RollAndPitchFromTheImuAttitude) {
    // Given an IMU that reports its own attitude: roll 0.1, pitch -0.2 (rover frame)
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    for (int k = 1; k <= 100; ++k) {
        ImuSample s;
        s.frame = ImuFrame::kRoverFlu;
        s.receive_time = At(k * 0.01);
        s.has_angular_rate = true;
        s.has_euler = true;
        s.roll_rad = 0.1;
        s.pitch_rad = -0.2;
        s.yaw_rad = 2.0;  // magnetometer heading: ignored
        ekf.UpdateImu(s);
    }
    // Then the filter has them, and the heading is not the magnetometer's
    const EkfState st = ekf.state();
    EXPECT_NEAR(st.roll_rad, 0.1, 1e-3);
    EXPECT_NEAR(st.pitch_rad, -0.2, 1e-3);
    EXPECT_NEAR(st.yaw_rad, 0.0, 1e-6);
    EXPECT_EQ(ekf.counters().attitude_from_imu, 100u);
}

TEST(Ekf, RollAndPitchFromGravityOfATiltedImu) {
    // Given an accelerometer-only IMU at rest, tilted roll 0.15, pitch 0.1 (ROS
    // angles, pitch positive = nose down): specific force = R^T (0, 0, g)
    const double roll = 0.15, pitch = 0.1;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d f = r.transpose() * Eigen::Vector3d(0, 0, kStandardGravity_m_s2);
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    // When 5 s of samples arrive (five accelerometer time constants)
    for (int k = 1; k <= 500; ++k) {
        ImuSample s;
        s.frame = ImuFrame::kRoverFlu;
        s.receive_time = At(k * 0.01);
        s.has_acceleration = true;
        s.acceleration_m_s2 = f;
        ekf.UpdateImu(s);
    }
    // Then roll and pitch match the tilt
    EXPECT_NEAR(ekf.state().roll_rad, roll, 1e-3);
    EXPECT_NEAR(ekf.state().pitch_rad, pitch, 1e-3);

    // And a jolt (2 g) does not tilt the estimate
    ImuSample jolt;
    jolt.frame = ImuFrame::kRoverFlu;
    jolt.receive_time = At(5.01);
    jolt.has_acceleration = true;
    jolt.acceleration_m_s2 = 2.0 * f + Eigen::Vector3d(5, 0, 0);
    ekf.UpdateImu(jolt);
    EXPECT_NEAR(ekf.state().pitch_rad, pitch, 1e-3);
    EXPECT_EQ(ekf.counters().accel_not_gravity, 1u);
}

TEST(Ekf, SensorFrameSamplesAreRefused) {
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    ImuSample s = Gyro(0.01, 1.0);
    s.frame = ImuFrame::kSensorFrd;
    ekf.UpdateImu(s);
    EXPECT_EQ(ekf.counters().imu_wrong_frame, 1u);
    EXPECT_EQ(ekf.counters().gyro_updates, 0u);
}

TEST(Ekf, CorrectionPullsThePoseAndCarriesTheMotionSince) {
    // Given a rover driven straight along +x at 1 m/s for 2 s by odometry
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    Drive(&ekf, 0.0, 2.0, 1.0, 0.0, true);
    const EkfState before = ekf.state();
    // When SLAM says that at t = 1.5 s the rover was 0.5 m to the left of the
    // odometry (the odometry's x then: the speed's start-up lag is not corrected
    // into the position) with 1 cm uncertainty
    PoseSample then;
    ASSERT_EQ(ekf.history().Query(At(1.5), &then), PoseQuery::kInterpolated);
    EXPECT_NEAR(then.x_m, 1.5, 0.03);
    Eigen::Isometry2d measured = Eigen::Isometry2d::Identity();
    measured.translation() = Eigen::Vector2d(then.x_m, 0.5);
    const Eigen::Matrix3d cov = Eigen::Vector3d(1e-4, 1e-4, 1e-4).asDiagonal();
    EXPECT_EQ(ekf.CorrectPose(measured, cov, At(1.5)), CorrectionResult::kApplied);
    // Then the present pose moved most of the way there, x unchanged
    const EkfState after = ekf.state();
    EXPECT_GT(after.y_m, 0.4);
    EXPECT_LT(after.y_m, 0.5 + 1e-9);
    EXPECT_NEAR(after.x_m, before.x_m, 0.01);
    // And the history from 1.5 s on carries the correction: the past pose moved too
    PoseSample past;
    ASSERT_EQ(ekf.history().Query(At(1.5), &past), PoseQuery::kInterpolated);
    EXPECT_GT(past.y_m, 0.4);
    EXPECT_LT(past.y_m, 0.5 + 1e-9);
    PoseSample newest;
    ASSERT_EQ(ekf.history().Query(ekf.time(), &newest), PoseQuery::kInterpolated);
    EXPECT_NEAR(newest.y_m, after.y_m, 1e-9);
    // And the position uncertainty shrank
    EXPECT_LT(ekf.covariance()(Ekf::kY, Ekf::kY), 2e-4);
}

TEST(Ekf, YawCorrectionRotatesTheMotionSinceAboutThePastPose) {
    // Given 2 s straight along +x
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    Drive(&ekf, 0.0, 2.0, 1.0, 0.0, true);
    // When SLAM says that at t = 1 s (x = 1) the heading was really 0.1 rad, very surely
    Eigen::Isometry2d measured = Eigen::Isometry2d::Identity();
    measured.linear() = Eigen::Rotation2Dd(0.1).toRotationMatrix();
    measured.translation() = Eigen::Vector2d(1.0, 0.0);
    EXPECT_EQ(ekf.CorrectPose(measured, Eigen::Matrix3d::Identity() * 1e-8, At(1.0)),
              CorrectionResult::kApplied);
    // Then the last metre is rotated about (1, 0): the rover is at (1 + cos 0.1, sin 0.1)
    const EkfState s = ekf.state();
    EXPECT_NEAR(s.yaw_rad, 0.1, 1e-3);
    EXPECT_NEAR(s.x_m, 1.0 + std::cos(0.1), 0.01);
    EXPECT_NEAR(s.y_m, std::sin(0.1), 0.01);
}

TEST(Ekf, StaleAndInvalidCorrectionsAreRefused) {
    Ekf ekf;
    ekf.Reset(Eigen::Isometry2d::Identity(), At(0));
    Drive(&ekf, 0.0, 3.0, 1.0, 0.0, false);
    const Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * 1e-3;
    EXPECT_EQ(ekf.CorrectPose(Eigen::Isometry2d::Identity(), cov, At(1.0)),
              CorrectionResult::kTooOld);
    EXPECT_EQ(ekf.CorrectPose(Eigen::Isometry2d::Identity(), -cov, At(2.9)),
              CorrectionResult::kInvalid);
    EXPECT_NEAR(ekf.state().x_m, 3.0, 0.05);
    EXPECT_EQ(ekf.counters().corrections_too_old, 1u);
    EXPECT_EQ(ekf.counters().corrections_invalid, 1u);
}

TEST(PoseHistory, InterpolatesExtrapolatesAndClamps) {
    // Given samples at 0 and 0.1 s: 0 -> 0.2 m in x, yaw 3.1 -> 3.2 (unwrapped past pi)
    PoseHistory h(0.05);
    PoseSample a, b;
    a.time = At(0.0);
    a.yaw_rad = 3.1;
    b.time = At(0.1);
    b.x_m = 0.2;
    b.yaw_rad = 3.2;
    b.roll_rad = 0.02;
    b.speed_m_s = 2.0;
    ASSERT_TRUE(h.Push(a));
    ASSERT_TRUE(h.Push(b));
    // When asked in between
    PoseSample s;
    EXPECT_EQ(h.Query(At(0.025), &s), PoseQuery::kInterpolated);
    // Then the values are linear in time, yaw without a wrap
    EXPECT_NEAR(s.x_m, 0.05, 1e-9);
    EXPECT_NEAR(s.yaw_rad, 3.125, 1e-9);
    EXPECT_NEAR(s.roll_rad, 0.005, 1e-9);
    // Shortly after the newest: extrapolated with its speed
    EXPECT_EQ(h.Query(At(0.12), &s), PoseQuery::kExtrapolated);
    EXPECT_NEAR(std::hypot(s.x_m - 0.2, s.y_m), 0.04, 1e-6);
    // Far outside: the ends, flagged
    EXPECT_EQ(h.Query(At(-1.0), &s), PoseQuery::kClamped);
    EXPECT_NEAR(s.x_m, 0.0, 1e-12);
    EXPECT_EQ(h.Query(At(5.0), &s), PoseQuery::kClamped);
    // Older samples are refused
    EXPECT_FALSE(h.Push(a));
    EXPECT_EQ(h.refused(), 1u);
}

TEST(PoseHistory, KeepsTheNewestWhenFull) {
    PoseHistory h;
    for (std::size_t k = 0; k < PoseHistory::kCapacity + 10; ++k) {
        PoseSample s;
        s.time = At(0.01 * static_cast<double>(k));
        s.x_m = static_cast<double>(k);
        h.Push(s);
    }
    EXPECT_EQ(h.size(), PoseHistory::kCapacity);
    EXPECT_NEAR(h.oldest().x_m, 10.0, 1e-12);
    PoseSample s;
    EXPECT_EQ(h.Query(At(0.01 * 100.5), &s), PoseQuery::kInterpolated);
    EXPECT_NEAR(s.x_m, 100.5, 1e-6);
}

TEST(Ekf, SideSpeedsAverageLeftThenRightWheels) {
    const double wheels[4] = {1.0, 3.0, 5.0, 7.0};
    double l = 0, r = 0;
    ASSERT_TRUE(SideSpeeds(wheels, 4, &l, &r));
    EXPECT_DOUBLE_EQ(l, 2.0);
    EXPECT_DOUBLE_EQ(r, 6.0);
    EXPECT_FALSE(SideSpeeds(wheels, 1, &l, &r));
}

}  // namespace
}  // namespace forager::estimation

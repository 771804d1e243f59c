#pragma once
// The rover's pose prior (the paper's section 2.1, the "EKF" node of Figure 2):
// planar pose and velocity of a skid-steer rover from wheel odometry and the
// IMU's yaw rate, roll and pitch from the IMU (its own attitude solution, or
// gravity in the accelerometer), corrected by SLAM registrations. No GPS and
// no magnetometer: the IMU's yaw is ignored, the heading is integrated.
// Wheel speeds and the gyro correct the speed, the yaw rate and the gyro bias
// only; the pose is their integral, moved by SLAM corrections alone (why: the
// gain comment in ekf.cpp).
//
// State (odometry frame = the world frame SLAM corrects into; ROS axes):
//   [x_m, y_m, yaw_rad, speed_m_s, yaw_rate_rad_s, gyro_bias_rad_s]
// propagated with constant speed and yaw rate (unmodelled accelerations as
// white process noise). Roll and pitch are kept outside the covariance by a
// complementary filter: integrated from the body rates, pulled towards the
// measured attitude with a time constant (they do not feed back into the
// planar state except through the slope factor cos(pitch) of the ground
// speed, and the dead-reckoned height used only for deskewing).
//
// Time: every input carries its time; Predict(t) integrates up to t. An input
// older than the filter time is applied at the filter time (counted as late).
// Nothing here reads a clock, allocates or throws. Called from one task (the
// fast loop); other tasks read copies of state() and history().

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "drivers/microstrain/imu_types.hpp"
#include "estimation/ekf/held_detector.hpp"
#include "estimation/ekf/pose_history.hpp"
#include "common/time.hpp"

namespace forager::estimation {

// Noise and vehicle parameters. Defaults: the rover of config/rover.yaml
// (0.2 m wheels, 0.8 m track, skid-steer) and a 3DM-GX3-25 class gyro
// (datasheet: noise density ~0.03 deg/s/sqrt(Hz), in-run bias stability
// ~18 deg/h, initial bias up to ~0.25 deg/s).
struct EkfParams {
    // --- vehicle (motors: in config/rover.yaml) ---
    double wheel_radius_m = 0.2;
    double track_width_m = 0.8;
    // Effective / geometric track width in turns (skid-steer wheels scrub, so
    // the yaw rate is lower than the differential-drive formula says).
    double skid_factor = 1.15;

    // --- process noise, continuous white-noise standard deviations ---
    double accel_noise_m_s2 = 1.0;              // forward acceleration the model does not know
    double yaw_accel_noise_rad_s2 = 2.0;        // yaw acceleration the model does not know
    double gyro_bias_walk_rad_s_sqrt_s = 2e-5;  // bias random walk (rad/s per sqrt(s))
    double position_noise_m_sqrt_s = 0.01;      // lateral slip, terrain (m per sqrt(s))
    double yaw_noise_rad_sqrt_s = 0.002;        // heading disturbance (rad per sqrt(s))

    // --- measurement noise, standard deviations ---
    // Wheel odometry: a floor plus a part proportional to the measured value
    // (longitudinal slip grows with speed; skid-steer turning slips a lot).
    double wheel_speed_noise_m_s = 0.05;
    double wheel_speed_noise_fraction = 0.05;
    double wheel_yaw_rate_noise_rad_s = 0.05;
    double wheel_yaw_rate_noise_fraction = 0.5;
    double gyro_noise_rad_s = 0.005;  // one 100 Hz sample (0.03 deg/s/sqrt(Hz) x sqrt(100 Hz))
    // Zero-rate update: while every wheel turns slower than standstill_wheel_rad_s the rover
    // stands, and a skid-steer rover whose wheels stand does not turn either. The yaw rate
    // and the speed are then known far better than the moving-wheel model says, so the gyro's
    // bias is learnt within a second of a stop and the integrated heading stands still
    // instead of turning with the not yet learnt bias.
    double standstill_wheel_rad_s = 0.02;  // 4 mm/s at the wheel
    double standstill_speed_noise_m_s = 0.005;
    double standstill_yaw_rate_noise_rad_s = 0.0005;
    // A rover held at an obstacle while its wheels spin (held_detector.hpp): its wheel speed
    // is replaced by a zero-speed measurement (standstill_speed_noise_m_s) while held.
    HeldDetectorParams held;

    // --- initial uncertainty ---
    double initial_position_sigma_m = 0.01;
    double initial_yaw_sigma_rad = 0.01;
    double initial_speed_sigma_m_s = 0.5;
    double initial_yaw_rate_sigma_rad_s = 0.5;
    double initial_gyro_bias_sigma_rad_s = 0.005;

    // --- roll and pitch (complementary filter) ---
    // Time constants pulling the integrated attitude to the measured one: the
    // IMU's own attitude solution is already filtered; gravity from the
    // accelerometer is disturbed by every bump and acceleration.
    double imu_attitude_time_constant_s = 0.05;
    double accel_attitude_time_constant_s = 1.0;
    // Accelerometer samples whose magnitude differs from 1 g by more than this
    // fraction are not used for attitude.
    double accel_gravity_tolerance = 0.1;

    // --- SLAM corrections ---
    double max_correction_age_s = 1.0;  // older registrations are refused
    // Mahalanobis gate (chi-square, 3 dof) on the correction innovation;
    // 0 = no gate (a registration after a loop closure may legitimately jump).
    double correction_gate_chi2 = 0.0;

    // --- integration ---
    double max_predict_step_s = 0.02;           // longer predictions are split
    double max_predict_gap_s = 1.0;             // a longer silence: speeds are reset to zero
    double history_max_extrapolation_s = 0.15;  // PoseHistory answers ahead of its newest sample
};

struct EkfState {
    MonotonicTime time{};
    double x_m = 0.0;
    double y_m = 0.0;
    double yaw_rad = 0.0;  // wrapped to (-pi, pi]
    double speed_m_s = 0.0;
    double yaw_rate_rad_s = 0.0;
    double gyro_bias_rad_s = 0.0;
    double roll_rad = 0.0;
    double pitch_rad = 0.0;
    double z_m = 0.0;  // dead-reckoned from speed and pitch (drifts; deskew only)
    bool held = false;  // the accelerometer felt the rover stop while its wheels drive on
    Eigen::Isometry2d Pose2d() const;
};

enum class CorrectionResult : std::uint8_t {
    kApplied,
    kTooOld,   // before the pose history or older than max_correction_age_s
    kGated,    // innovation beyond correction_gate_chi2
    kInvalid,  // non-finite values or a covariance that is not positive definite
};
const char* ToString(CorrectionResult result);

struct EkfCounters {
    std::uint64_t predictions = 0;
    std::uint64_t wheel_updates = 0;
    std::uint64_t standstill_updates = 0;  // wheel updates taken as a zero-rate update
    std::uint64_t held_wheel_updates = 0;  // wheel speeds replaced by zero: the rover held
    std::uint64_t holds = 0;               // times the rover was found held
    std::uint64_t gyro_updates = 0;
    std::uint64_t attitude_from_imu = 0;
    std::uint64_t attitude_from_accel = 0;
    std::uint64_t accel_not_gravity = 0;  // accelerometer attitude refused (|a| not 1 g)
    std::uint64_t imu_wrong_frame = 0;    // sample not in the rover frame: refused
    std::uint64_t late_inputs = 0;        // older than the filter time, applied at it
    std::uint64_t invalid_inputs = 0;     // non-finite values: refused
    std::uint64_t long_gaps = 0;          // predictions over more than max_predict_gap_s
    std::uint64_t corrections_applied = 0;
    std::uint64_t corrections_too_old = 0;
    std::uint64_t corrections_gated = 0;
    std::uint64_t corrections_invalid = 0;
};

class Ekf {
  public:
    static constexpr int kX = 0, kY = 1, kYaw = 2, kSpeed = 3, kYawRate = 4, kBias = 5;
    static constexpr int kStates = 6;
    using StateVector = Eigen::Matrix<double, kStates, 1>;
    using Covariance = Eigen::Matrix<double, kStates, kStates>;

    explicit Ekf(const EkfParams& params = {});

    // Starts over at `pose` (odometry frame), at rest, level, at time t.
    void Reset(const Eigen::Isometry2d& pose, MonotonicTime t);

    // Integrates the motion model up to t (no-op for t at or before the filter time).
    void Predict(MonotonicTime t);

    // Mean wheel speeds of the left and right side (rad/s at the wheel, forward positive).
    void UpdateWheelOdometry(double left_rad_s, double right_rad_s, MonotonicTime t);

    // A sample in the rover frame (ImuMounting::ToRover). Uses the angular
    // rate (yaw rate, roll/pitch integration), the attitude (has_euler or
    // has_orientation) or else the accelerometer for roll and pitch. The
    // sample's yaw (magnetometer) is never used. Time: receive_time.
    void UpdateImu(const drivers::microstrain::ImuSample& sample);

    // A SLAM registration: base pose in the odometry frame at time t (the
    // scan's stamp, in the recent past) with its 3x3 covariance (x, y, yaw).
    // The innovation is taken against the pose history at t; the Kalman-
    // weighted correction of that past pose is applied to the present state
    // and to the history from t on as one rigid planar delta (the motion
    // since t is carried along, rotated about the corrected pose).
    CorrectionResult CorrectPose(const Eigen::Isometry2d& measured, const Eigen::Matrix3d& cov,
                                 MonotonicTime t);

    EkfState state() const;
    const StateVector& mean() const { return x_; }
    const Covariance& covariance() const { return p_; }
    const PoseHistory& history() const { return history_; }
    const EkfCounters& counters() const { return counters_; }
    const EkfParams& params() const { return params_; }
    MonotonicTime time() const { return time_; }
    bool initialized() const { return initialized_; }

  private:
    void PredictStep(double dt);
    // Brings the filter to t; false when t is older (input then applies at time_).
    void AdvanceTo(MonotonicTime t);
    template <int M>
    void Update(const Eigen::Matrix<double, M, 1>& innovation,
                const Eigen::Matrix<double, M, kStates>& h, const Eigen::Matrix<double, M, M>& r);
    void Record();

    EkfParams params_;
    StateVector x_ = StateVector::Zero();  // yaw unwrapped
    Covariance p_ = Covariance::Zero();
    double roll_rad_ = 0.0;
    double pitch_rad_ = 0.0;
    double z_m_ = 0.0;
    MonotonicTime time_{};
    bool initialized_ = false;
    MonotonicTime last_rate_time_{};
    bool have_rate_ = false;
    bool have_attitude_ = false;
    Eigen::Vector3d body_rate_rad_s_ = Eigen::Vector3d::Zero();  // latest gyro, base frame
    PoseHistory history_;
    HeldDetector held_;
    EkfCounters counters_;
};

// Mean wheel speed per side from per-wheel odometry: wheels [0, n/2) are the
// left side, [n/2, n) the right (config/rover.yaml motors: node_ids order).
// False when a side has no wheel.
bool SideSpeeds(const double* wheel_rad_s, std::size_t wheel_count, double* left_rad_s,
                double* right_rad_s);

}  // namespace forager::estimation

#include "estimation/ekf/ekf.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace forager::estimation {

namespace {

double Wrap(double a) {
    a = std::remainder(a, 2.0 * std::numbers::pi);
    return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

double YawOf(const Eigen::Isometry2d& t) { return std::atan2(t.linear()(1, 0), t.linear()(0, 0)); }

Eigen::Isometry2d MakePose(double x, double y, double yaw) {
    Eigen::Isometry2d t = Eigen::Isometry2d::Identity();
    t.linear() = Eigen::Rotation2Dd(yaw).toRotationMatrix();
    t.translation() = Eigen::Vector2d(x, y);
    return t;
}

}  // namespace

Eigen::Isometry2d EkfState::Pose2d() const { return MakePose(x_m, y_m, yaw_rad); }

const char* ToString(CorrectionResult result) {
    switch (result) {
        case CorrectionResult::kApplied:
            return "applied";
        case CorrectionResult::kTooOld:
            return "too-old";
        case CorrectionResult::kGated:
            return "gated";
        case CorrectionResult::kInvalid:
            return "invalid";
    }
    return "unknown";
}

bool SideSpeeds(const double* wheel_rad_s, std::size_t wheel_count, double* left_rad_s,
                double* right_rad_s) {
    const std::size_t half = wheel_count / 2;
    if (half == 0) return false;
    double left = 0.0, right = 0.0;
    for (std::size_t i = 0; i < half; ++i) left += wheel_rad_s[i];
    for (std::size_t i = half; i < wheel_count; ++i) right += wheel_rad_s[i];
    *left_rad_s = left / static_cast<double>(half);
    *right_rad_s = right / static_cast<double>(wheel_count - half);
    return true;
}

Ekf::Ekf(const EkfParams& params)
    : params_(params), history_(params.history_max_extrapolation_s), held_(params.held) {
    Reset(Eigen::Isometry2d::Identity(), MonotonicTime{});
    initialized_ = false;
}

void Ekf::Reset(const Eigen::Isometry2d& pose, MonotonicTime t) {
    x_.setZero();
    x_[kX] = pose.translation().x();
    x_[kY] = pose.translation().y();
    x_[kYaw] = YawOf(pose);
    p_.setZero();
    const auto sq = [](double v) { return v * v; };
    p_(kX, kX) = p_(kY, kY) = sq(params_.initial_position_sigma_m);
    p_(kYaw, kYaw) = sq(params_.initial_yaw_sigma_rad);
    p_(kSpeed, kSpeed) = sq(params_.initial_speed_sigma_m_s);
    p_(kYawRate, kYawRate) = sq(params_.initial_yaw_rate_sigma_rad_s);
    p_(kBias, kBias) = sq(params_.initial_gyro_bias_sigma_rad_s);
    roll_rad_ = pitch_rad_ = z_m_ = 0.0;
    time_ = t;
    initialized_ = true;
    have_rate_ = false;
    have_attitude_ = false;
    body_rate_rad_s_.setZero();
    history_.Clear();
    held_.Reset();
    Record();
}

void Ekf::PredictStep(double dt) {
    const double v = x_[kSpeed];
    const double w = x_[kYawRate];
    const double cp = std::cos(pitch_rad_);
    const double mid = x_[kYaw] + 0.5 * w * dt;
    const double c = std::cos(mid), s = std::sin(mid);

    x_[kX] += v * cp * c * dt;
    x_[kY] += v * cp * s * dt;
    x_[kYaw] += w * dt;
    z_m_ -= v * std::sin(pitch_rad_) * dt;

    // Roll and pitch from the body rates (ZYX Euler kinematics).
    if (have_rate_) {
        const double sr = std::sin(roll_rad_), cr = std::cos(roll_rad_);
        const double tp = std::tan(std::clamp(pitch_rad_, -1.4, 1.4));
        const Eigen::Vector3d& om = body_rate_rad_s_;
        roll_rad_ += (om.x() + (om.y() * sr + om.z() * cr) * tp) * dt;
        pitch_rad_ += (om.y() * cr - om.z() * sr) * dt;
    }

    Covariance f = Covariance::Identity();
    f(kX, kYaw) = -v * cp * s * dt;
    f(kX, kSpeed) = cp * c * dt;
    f(kX, kYawRate) = -v * cp * s * 0.5 * dt * dt;
    f(kY, kYaw) = v * cp * c * dt;
    f(kY, kSpeed) = cp * s * dt;
    f(kY, kYawRate) = v * cp * c * 0.5 * dt * dt;
    f(kYaw, kYawRate) = dt;

    const auto sq = [](double a) { return a * a; };
    Covariance q = Covariance::Zero();
    q(kX, kX) = q(kY, kY) = sq(params_.position_noise_m_sqrt_s) * dt;
    q(kYaw, kYaw) = sq(params_.yaw_noise_rad_sqrt_s) * dt;
    q(kSpeed, kSpeed) = sq(params_.accel_noise_m_s2) * dt;
    q(kYawRate, kYawRate) = sq(params_.yaw_accel_noise_rad_s2) * dt;
    q(kBias, kBias) = sq(params_.gyro_bias_walk_rad_s_sqrt_s) * dt;
    p_ = f * p_ * f.transpose() + q;
}

void Ekf::Predict(MonotonicTime t) {
    if (!initialized_) {
        Reset(Eigen::Isometry2d::Identity(), t);
        return;
    }
    if (t <= time_) return;
    double dt = ToSeconds(t - time_);
    if (dt > params_.max_predict_gap_s) {
        // A silence that long: the speeds are unknown, not constant.
        ++counters_.long_gaps;
        x_[kSpeed] = 0.0;
        x_[kYawRate] = 0.0;
        p_(kSpeed, kSpeed) += params_.initial_speed_sigma_m_s * params_.initial_speed_sigma_m_s;
        p_(kYawRate, kYawRate) +=
            params_.initial_yaw_rate_sigma_rad_s * params_.initial_yaw_rate_sigma_rad_s;
        dt = params_.max_predict_step_s;
    }
    const double step = std::max(params_.max_predict_step_s, 1e-4);
    while (dt > 0.0) {
        const double h = std::min(dt, step);
        PredictStep(h);
        dt -= h;
    }
    time_ = t;
    ++counters_.predictions;
    Record();
}

void Ekf::AdvanceTo(MonotonicTime t) {
    if (!initialized_) {
        Reset(Eigen::Isometry2d::Identity(), t);
        return;
    }
    if (t < time_) {
        ++counters_.late_inputs;
        return;
    }
    Predict(t);
}

template <int M>
void Ekf::Update(const Eigen::Matrix<double, M, 1>& innovation,
                 const Eigen::Matrix<double, M, kStates>& h, const Eigen::Matrix<double, M, M>& r) {
    const Eigen::Matrix<double, M, M> s = h * p_ * h.transpose() + r;
    Eigen::Matrix<double, kStates, M> k = p_ * h.transpose() * s.inverse();
    // Rate rows of the gain only: wheel speeds and the gyro correct the speed, the yaw rate
    // and the bias, never the integrated pose. With the full gain every rate innovation moved
    // the pose through its cross-covariance with the rates and the bias, which grows without
    // bound between SLAM corrections: on a 23-minute simulated nsrrc drive the odometry
    // stepped sideways by 2.8 cm rms per lidar revolution (up to 0.35 m; 0.38 m rms per 10 s)
    // while the rover drove straight ahead, and SLAM's prior with it (ATE mean 0.36 m against
    // 0.16 m with this gain; 0.35 m when the heading row is kept). The price: a bias learnt
    // late no longer takes back the heading it turned meanwhile. A valid sub-optimal gain, as
    // for the registrations below; the Joseph form keeps P consistent.
    k.template topRows<3>().setZero();
    x_ += k * innovation;
    const Covariance ikh = Covariance::Identity() - k * h;
    p_ = ikh * p_ * ikh.transpose() + k * r * k.transpose();  // Joseph form
}

void Ekf::UpdateWheelOdometry(double left_rad_s, double right_rad_s, MonotonicTime t) {
    if (!std::isfinite(left_rad_s) || !std::isfinite(right_rad_s)) {
        ++counters_.invalid_inputs;
        return;
    }
    AdvanceTo(t);
    const double vl = left_rad_s * params_.wheel_radius_m;
    const double vr = right_rad_s * params_.wheel_radius_m;
    const double wheels_v = 0.5 * (vl + vr);
    const double w = (vr - vl) / (params_.track_width_m * params_.skid_factor);
    held_.AddWheelSpeed(wheels_v);
    const bool held = held_.held();
    const double v = held ? 0.0 : wheels_v;  // a held rover's wheels spin in place

    Eigen::Vector2d nu(v - x_[kSpeed], w - x_[kYawRate]);
    Eigen::Matrix<double, 2, kStates> h = Eigen::Matrix<double, 2, kStates>::Zero();
    h(0, kSpeed) = 1.0;
    h(1, kYawRate) = 1.0;
    const bool standing = std::abs(left_rad_s) < params_.standstill_wheel_rad_s &&
                          std::abs(right_rad_s) < params_.standstill_wheel_rad_s;
    const double sv =
        standing || held
            ? params_.standstill_speed_noise_m_s
            : params_.wheel_speed_noise_m_s + params_.wheel_speed_noise_fraction * std::abs(v);
    const double sw = standing ? params_.standstill_yaw_rate_noise_rad_s
                               : params_.wheel_yaw_rate_noise_rad_s +
                                     params_.wheel_yaw_rate_noise_fraction * std::abs(w);
    Eigen::Matrix2d r = Eigen::Matrix2d::Zero();
    r(0, 0) = sv * sv;
    r(1, 1) = sw * sw;
    Update<2>(nu, h, r);
    ++counters_.wheel_updates;
    if (standing) ++counters_.standstill_updates;
    if (held) ++counters_.held_wheel_updates;
    Record();
}

void Ekf::UpdateImu(const drivers::microstrain::ImuSample& sample) {
    using drivers::microstrain::ImuFrame;
    if (sample.frame != ImuFrame::kRoverFlu) {
        ++counters_.imu_wrong_frame;
        return;
    }
    if (!sample.angular_rate_rad_s.allFinite() || !sample.acceleration_m_s2.allFinite() ||
        !std::isfinite(sample.roll_rad) || !std::isfinite(sample.pitch_rad)) {
        ++counters_.invalid_inputs;
        return;
    }
    AdvanceTo(sample.receive_time);
    const double dt_attitude =
        have_rate_ || have_attitude_
            ? std::clamp(ToSeconds(sample.receive_time - last_rate_time_), 0.0, 1.0)
            : 0.0;
    last_rate_time_ = std::max(last_rate_time_, sample.receive_time);

    if (sample.has_angular_rate) {
        body_rate_rad_s_ = sample.angular_rate_rad_s;
        have_rate_ = true;
        // Yaw rate about the world vertical from the body rates (ZYX kinematics).
        const double cp = std::max(std::cos(pitch_rad_), 0.1);
        const double yaw_rate = (body_rate_rad_s_.y() * std::sin(roll_rad_) +
                                 body_rate_rad_s_.z() * std::cos(roll_rad_)) /
                                cp;
        Eigen::Matrix<double, 1, 1> nu;
        nu(0) = yaw_rate - (x_[kYawRate] + x_[kBias]);
        Eigen::Matrix<double, 1, kStates> h = Eigen::Matrix<double, 1, kStates>::Zero();
        h(0, kYawRate) = 1.0;
        h(0, kBias) = 1.0;
        Eigen::Matrix<double, 1, 1> r;
        r(0) = params_.gyro_noise_rad_s * params_.gyro_noise_rad_s;
        Update<1>(nu, h, r);
        ++counters_.gyro_updates;
    }

    // Measured roll and pitch: the unit's attitude, else gravity.
    bool measured = false;
    double roll = 0.0, pitch = 0.0, tau = params_.imu_attitude_time_constant_s;
    if (sample.has_euler || sample.has_orientation) {
        roll = sample.roll_rad;
        pitch = sample.pitch_rad;
        measured = true;
        ++counters_.attitude_from_imu;
    } else if (sample.has_acceleration) {
        const Eigen::Vector3d& a = sample.acceleration_m_s2;
        const double g = drivers::microstrain::kStandardGravity_m_s2;
        if (std::abs(a.norm() - g) <= params_.accel_gravity_tolerance * g) {
            // Specific force at rest is +g along the world vertical, seen in the base frame.
            roll = std::atan2(a.y(), a.z());
            pitch = std::atan2(-a.x(), std::hypot(a.y(), a.z()));
            tau = params_.accel_attitude_time_constant_s;
            measured = true;
            ++counters_.attitude_from_accel;
        } else {
            ++counters_.accel_not_gravity;
        }
    }
    if (measured) {
        if (!have_attitude_) {
            roll_rad_ = roll;
            pitch_rad_ = pitch;
            have_attitude_ = true;
        } else {
            const double gain = dt_attitude / (std::max(tau, 1e-6) + dt_attitude);
            roll_rad_ += gain * Wrap(roll - roll_rad_);
            pitch_rad_ += gain * Wrap(pitch - pitch_rad_);
        }
    }
    if (sample.has_acceleration && (sample.has_euler || sample.has_orientation)) {
        // Forward specific force less gravity's part along the rover's x axis (ROS pitch:
        // positive nose down, where gravity pulls the rover forward). Only with the unit's
        // own attitude: a pitch taken from the accelerometer holds the very acceleration
        // the detector looks for (0.1 rad for 1 m/s^2).
        const double forward_m_s2 = sample.acceleration_m_s2.x() +
                                    drivers::microstrain::kStandardGravity_m_s2 *
                                        std::sin(pitch_rad_);
        const std::uint64_t holds_before = held_.holds();
        held_.AddAcceleration(forward_m_s2, sample.receive_time);
        counters_.holds += held_.holds() - holds_before;
    }
    Record();
}

CorrectionResult Ekf::CorrectPose(const Eigen::Isometry2d& measured, const Eigen::Matrix3d& cov,
                                  MonotonicTime t) {
    const Eigen::LLT<Eigen::Matrix3d> cov_llt(cov);
    if (!measured.matrix().allFinite() || !cov.allFinite() || cov_llt.info() != Eigen::Success) {
        ++counters_.corrections_invalid;
        return CorrectionResult::kInvalid;
    }
    if (!initialized_ || history_.empty() || t < history_.oldest().time ||
        ToSeconds(time_ - t) > params_.max_correction_age_s) {
        ++counters_.corrections_too_old;
        return CorrectionResult::kTooOld;
    }
    if (t > time_) Predict(t);

    PoseSample past;
    history_.Query(t, &past);
    const Eigen::Vector3d nu(measured.translation().x() - past.x_m,
                             measured.translation().y() - past.y_m,
                             Wrap(YawOf(measured) - past.yaw_rad));

    // The covariance of the past pose is taken as the present one (the
    // correction is at most max_correction_age_s old; the present covariance
    // is the larger, so the correction is not over-trusted).
    const Eigen::Matrix3d p_pose = p_.topLeftCorner<3, 3>();
    const Eigen::Matrix3d s = p_pose + cov;
    const Eigen::Matrix3d s_inv = s.inverse();
    if (params_.correction_gate_chi2 > 0.0 && nu.dot(s_inv * nu) > params_.correction_gate_chi2) {
        ++counters_.corrections_gated;
        return CorrectionResult::kGated;
    }

    // Pose rows of the gain only: a registration tells the pose, not the
    // speeds (a valid sub-optimal gain; Joseph form keeps P consistent).
    Eigen::Matrix<double, kStates, 3> k = Eigen::Matrix<double, kStates, 3>::Zero();
    k.topRows<3>() = p_pose * s_inv;
    const Eigen::Vector3d dx = k.topRows<3>() * nu;

    const Eigen::Isometry2d before = MakePose(past.x_m, past.y_m, past.yaw_rad);
    const Eigen::Isometry2d after =
        MakePose(past.x_m + dx.x(), past.y_m + dx.y(), past.yaw_rad + dx.z());
    const Eigen::Isometry2d delta = after * before.inverse();

    const Eigen::Vector2d p_now = delta * Eigen::Vector2d(x_[kX], x_[kY]);
    x_[kX] = p_now.x();
    x_[kY] = p_now.y();
    x_[kYaw] += dx.z();
    history_.ApplyCorrection(t, delta);

    Eigen::Matrix<double, 3, kStates> h = Eigen::Matrix<double, 3, kStates>::Zero();
    h.leftCols<3>().setIdentity();
    const Covariance ikh = Covariance::Identity() - k * h;
    p_ = ikh * p_ * ikh.transpose() + k * cov * k.transpose();
    ++counters_.corrections_applied;
    Record();
    return CorrectionResult::kApplied;
}

EkfState Ekf::state() const {
    EkfState s;
    s.time = time_;
    s.x_m = x_[kX];
    s.y_m = x_[kY];
    s.yaw_rad = Wrap(x_[kYaw]);
    s.speed_m_s = x_[kSpeed];
    s.yaw_rate_rad_s = x_[kYawRate];
    s.gyro_bias_rad_s = x_[kBias];
    s.roll_rad = roll_rad_;
    s.pitch_rad = pitch_rad_;
    s.z_m = z_m_;
    s.held = held_.held();
    return s;
}

void Ekf::Record() {
    PoseSample s;
    s.time = time_;
    s.x_m = x_[kX];
    s.y_m = x_[kY];
    s.z_m = z_m_;
    s.yaw_rad = x_[kYaw];
    s.roll_rad = roll_rad_;
    s.pitch_rad = pitch_rad_;
    s.speed_m_s = x_[kSpeed];
    s.yaw_rate_rad_s = x_[kYawRate];
    history_.Push(s);
}

}  // namespace forager::estimation

#include "hal/sim/world/vehicle.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace forager::hal::sim {

VehicleModel::VehicleModel(const World& world, const VehicleParams& params, std::uint64_t seed)
    : world_(&world), params_(params), rng_(SplitMix64(seed ^ 0x7E41C1Eull)) {
    Place(world.start_pose());
}

void VehicleModel::TerrainTargets(double x, double y, double yaw, double* z, double* roll,
                                  double* pitch) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double hl = 0.5 * params_.wheelbase_m, hw = 0.5 * params_.track_width_m;
    auto contact = [&](double fx, double fy) {
        const double px = x + c * fx - s * fy, py = y + s * fx + c * fy;
        return Eigen::Vector3d(px, py, world_->HeightAt(px, py));
    };
    const Eigen::Vector3d fl = contact(hl, hw), fr = contact(hl, -hw);
    const Eigen::Vector3d rl = contact(-hl, hw), rr = contact(-hl, -hw);
    *z = 0.25 * (fl.z() + fr.z() + rl.z() + rr.z());
    // Body axes from the contacts: x from rear to front, z normal to x and the
    // right-to-left axle direction (exact on a plane).
    const Eigen::Vector3d ex = (fl + fr - rl - rr).normalized();
    const Eigen::Vector3d ez = ex.cross(fl + rl - fr - rr).normalized();
    Eigen::Matrix3d r;
    r.col(0) = ex;
    r.col(1) = ez.cross(ex);
    r.col(2) = ez;
    const Eigen::Vector3d rpy = RpyFromRotation(r);
    *roll = rpy.x();
    *pitch = rpy.y();
}

double VehicleModel::MeanSlip(GroundType g) const {
    switch (g) {
        case GroundType::kGreenGrass:
            return params_.slip_green_grass;
        case GroundType::kBrownGrass:
            return params_.slip_brown_grass;
        case GroundType::kSand:
            return params_.slip_sand;
    }
    return params_.slip_green_grass;
}

void VehicleModel::Place(const Pose2& pose) {
    const std::uint64_t collisions = state_.collisions;
    state_ = VehicleState{};
    state_.collisions = collisions;
    state_.x_m = pose.x_m;
    state_.y_m = pose.y_m;
    state_.yaw_rad = WrapAngle(pose.yaw_rad);
    TerrainTargets(state_.x_m, state_.y_m, state_.yaw_rad, &state_.z_m, &state_.roll_rad,
                   &state_.pitch_rad);
    z_rate_ = roll_rate_ = pitch_rate_ = 0.0;
    state_.in_collision = world_->Collides(state_.x_m, state_.y_m, params_.body_radius_m);
}

void VehicleModel::Step(double left_speed_m_s, double right_speed_m_s, double dt_s) {
    if (!(dt_s > 0.0)) return;
    if (!std::isfinite(left_speed_m_s)) left_speed_m_s = 0.0;
    if (!std::isfinite(right_speed_m_s)) right_speed_m_s = 0.0;
    VehicleState& st = state_;
    const Eigen::Vector3d old_position(st.x_m, st.y_m, st.z_m);
    const Eigen::Vector3d old_velocity = st.velocity_world;
    const double old_roll = st.roll_rad, old_pitch = st.pitch_rad;

    // Slip: Ornstein-Uhlenbeck around the ground's mean.
    const double tau = std::max(params_.slip_correlation_s, dt_s);
    const double decay = std::exp(-dt_s / tau);
    slip_noise_state_ = decay * slip_noise_state_ +
                        params_.slip_noise * std::sqrt(1.0 - decay * decay) * rng_.Gaussian();
    const double slip =
        std::clamp(MeanSlip(world_->GroundTypeAt(st.x_m, st.y_m)) + slip_noise_state_, 0.0, 0.9);

    double v = 0.5 * (left_speed_m_s + right_speed_m_s) * (1.0 - slip);
    const double w = (right_speed_m_s - left_speed_m_s) /
                     (params_.track_width_m * params_.skid_factor) * (1.0 - slip);
    v = std::clamp(v, -params_.max_speed_m_s, params_.max_speed_m_s);

    const double yaw_mid = st.yaw_rad + 0.5 * w * dt_s;
    const double horizontal = v * std::cos(st.pitch_rad) * dt_s;
    const double nx = st.x_m + horizontal * std::cos(yaw_mid);
    const double ny = st.y_m + horizontal * std::sin(yaw_mid);
    const double r = params_.body_radius_m;
    // Refuse moves into obstacles; moves that increase the clearance are allowed
    // (so a rover that ends up touching something can back away).
    const double clearance_new = world_->ObstacleClearance(nx, ny, r + 1.0);
    const double clearance_old = world_->ObstacleClearance(st.x_m, st.y_m, r + 1.0);
    const bool blocked = clearance_new < r && clearance_new <= clearance_old;
    const bool outside = !world_->terrain().Contains(nx, ny);
    if (!blocked && !outside) {
        st.odometer_m += std::hypot(nx - st.x_m, ny - st.y_m);
        st.x_m = nx;
        st.y_m = ny;
    }
    const bool contact = blocked || outside;
    if (contact && !st.in_collision) ++st.collisions;
    st.in_collision = contact;
    st.slip = contact ? 1.0 : slip;
    st.yaw_rad = WrapAngle(st.yaw_rad + w * dt_s);

    // Suspension: critically damped second order towards the terrain pose.
    double z_t = 0.0, roll_t = 0.0, pitch_t = 0.0;
    TerrainTargets(st.x_m, st.y_m, st.yaw_rad, &z_t, &roll_t, &pitch_t);
    const double wn = 2.0 * std::numbers::pi * params_.suspension_frequency_hz;
    auto settle = [&](double target, double* value, double* rate) {
        *rate += (wn * wn * (target - *value) - 2.0 * wn * *rate) * dt_s;
        *value += *rate * dt_s;
    };
    settle(z_t, &st.z_m, &z_rate_);
    settle(roll_t, &st.roll_rad, &roll_rate_);
    settle(pitch_t, &st.pitch_rad, &pitch_rate_);

    const Eigen::Vector3d position(st.x_m, st.y_m, st.z_m);
    st.velocity_world = (position - old_position) / dt_s;
    st.acceleration_world = (st.velocity_world - old_velocity) / dt_s;
    // Body rates from the Z-Y-X Euler rates.
    const double droll = (st.roll_rad - old_roll) / dt_s;
    const double dpitch = (st.pitch_rad - old_pitch) / dt_s;
    const double dyaw = w;
    const double sr = std::sin(st.roll_rad), cr = std::cos(st.roll_rad);
    const double sp = std::sin(st.pitch_rad), cp = std::cos(st.pitch_rad);
    st.angular_velocity_body = Eigen::Vector3d(droll - dyaw * sp, dpitch * cr + dyaw * cp * sr,
                                               -dpitch * sr + dyaw * cp * cr);
}

}  // namespace forager::hal::sim

#pragma once
// Skid-steer (differential-drive) rover on the world's terrain: wheel surface
// speeds in, ground-truth pose out, one fixed physics step at a time.
//
// Planar motion: v = (v_l + v_r) / 2 and w = (v_r - v_l) / (track * skid_factor),
// both reduced by the longitudinal slip of the ground under the rover (a
// per-ground-type mean plus a slowly varying random part); speed capped at
// max_speed_m_s. Height, roll and pitch follow the terrain under the four wheel
// contacts through a critically damped suspension, so the body motion (and
// the accelerations the IMU feels) is smooth. A move that would bring the
// collision disc into a blocking obstacle is refused: the rover stays put
// while its wheels spin (the encoders keep counting), and the contact is
// counted.
//
// Frames: world x east, y north, z up; body = base_link (x forward, y left,
// z up, origin on the ground between the wheels); roll/pitch/yaw are the ROS
// fixed-axis angles of world_from_base.

#include <Eigen/Core>
#include <cstdint>

#include "hal/sim/world/geometry.hpp"
#include "hal/sim/world/random.hpp"
#include "hal/sim/world/world.hpp"

namespace forager::hal::sim {

struct VehicleParams {
    double wheel_radius_m = 0.2;
    double track_width_m = 0.8;
    double wheelbase_m = 0.6;    // front to rear contact (terrain roll/pitch)
    double body_radius_m = 0.6;  // collision disc
    double max_speed_m_s = 2.0;  // the challenge's limit
    double skid_factor = 1.15;   // effective / geometric track width when turning
    double suspension_frequency_hz = 3.0;
    double slip_green_grass = 0.03;  // mean longitudinal slip per ground type
    double slip_brown_grass = 0.04;
    double slip_sand = 0.08;
    double slip_noise = 0.015;        // standard deviation of the random part
    double slip_correlation_s = 2.0;  // its correlation time
};

struct VehicleState {
    double x_m = 0.0;
    double y_m = 0.0;
    double z_m = 0.0;
    double roll_rad = 0.0;
    double pitch_rad = 0.0;
    double yaw_rad = 0.0;
    Eigen::Vector3d velocity_world = Eigen::Vector3d::Zero();         // m/s
    Eigen::Vector3d acceleration_world = Eigen::Vector3d::Zero();     // m/s^2 (of base_link)
    Eigen::Vector3d angular_velocity_body = Eigen::Vector3d::Zero();  // rad/s, base_link
    double slip = 0.0;
    bool in_collision = false;
    std::uint64_t collisions = 0;  // contacts begun
    double odometer_m = 0.0;       // horizontal distance actually travelled
};

class VehicleModel {
  public:
    // `world` must outlive the model.
    VehicleModel(const World& world, const VehicleParams& params, std::uint64_t seed);

    // Places the rover at `pose`, on the terrain, at rest.
    void Place(const Pose2& pose);
    // Advances by dt seconds with the mean surface speeds of the left and right wheels.
    void Step(double left_speed_m_s, double right_speed_m_s, double dt_s);

    const VehicleState& state() const { return state_; }
    const VehicleParams& params() const { return params_; }

  private:
    // Terrain-implied height, roll and pitch at (x, y, yaw).
    void TerrainTargets(double x, double y, double yaw, double* z, double* roll,
                        double* pitch) const;
    double MeanSlip(GroundType g) const;

    const World* world_;
    VehicleParams params_;
    Rng rng_;
    VehicleState state_;
    double z_rate_ = 0.0;
    double roll_rate_ = 0.0;
    double pitch_rate_ = 0.0;
    double slip_noise_state_ = 0.0;
};

}  // namespace forager::hal::sim
